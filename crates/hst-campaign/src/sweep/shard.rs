//! [`Shard`]: a slice of the run indices of a campaign, to spread one
//! campaign over several machines (`docs/campaigns.md`).

use std::fmt;

/// A slice of a campaign: `K/N` runs the indices i with i mod N = K − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, 1-based.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// The whole campaign, `1/1`.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with 1 ≤ K ≤ N; the error says what is wrong with `s`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a shard K/N with 1 ≤ K ≤ N, e.g. 3/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether run `i` belongs to this shard.
    pub fn contains(&self, i: u64) -> bool {
        i % self.count == self.index - 1
    }

    /// The runs of this shard in a campaign of `total`.
    pub fn len(&self, total: u64) -> u64 {
        let first = self.index - 1;
        if first >= total {
            0
        } else {
            (total - first).div_ceil(self.count)
        }
    }

    /// Whether this shard has no run in a campaign of `total`.
    pub fn is_empty(&self, total: u64) -> bool {
        self.len(total) == 0
    }

    /// The indices of this shard, in order.
    pub fn indices(&self, total: u64) -> impl Iterator<Item = u64> {
        (self.index - 1..total).step_by(self.count as usize)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_indices() {
        for total in [0u64, 1, 7, 10] {
            for n in 1..5u64 {
                let mut all: Vec<u64> = (1..=n)
                    .flat_map(|k| {
                        let s = Shard { index: k, count: n };
                        let idx: Vec<u64> = s.indices(total).collect();
                        assert_eq!(idx.len() as u64, s.len(total));
                        assert_eq!(s.is_empty(total), idx.is_empty());
                        assert!(idx.iter().all(|&i| s.contains(i)));
                        idx
                    })
                    .collect();
                all.sort();
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn parse_takes_k_of_n_and_names_what_it_refuses() {
        assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
        assert_eq!(Shard::parse(" 1 / 1 ").unwrap(), Shard::WHOLE);
        assert_eq!(Shard { index: 3, count: 8 }.to_string(), "3/8");
        for bad in ["0/2", "3/2", "x", "1/0", "1/", "/2", "-1/2"] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.contains(&format!("`{bad}`")) && !e.contains("--"), "{e}");
        }
    }
}

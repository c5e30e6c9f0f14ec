//! [`Summary`]: `summary.json` of a campaign (or shard), per metric over the
//! `ok` runs and per bound over all runs, and the table `hst sweep` prints.
//! It reads the rows pass by pass ([`RowSource`]), in memory that does not
//! grow with the campaign: one pass for the counts, extremes, means and
//! bounds, a few more for the exact median and p95 ([`order_statistics`]).
//! The fields are described in `docs/campaigns.md`.

use serde::{Serialize, Serializer};

use super::{metric_index, RowSource, RunStatus, SweepError, N_METRICS};
use hst_sim::metrics::METRIC_NAMES;

/// A map serialised in the order of its entries.
#[derive(Clone, Debug, PartialEq)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

/// One metric over the `ok` runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricStats {
    /// Smallest.
    pub min: f64,
    /// Median.
    pub median: f64,
    /// Mean.
    pub mean: f64,
    /// 95th percentile (linear interpolation between order statistics).
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// The run with the largest value (the first such).
    pub worst_index: u64,
}

/// Runs within a bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundStats {
    /// The bound.
    pub bound: f64,
    /// Runs with metric ≤ bound.
    pub within: u64,
    /// `within` / all runs (failed runs count as outside); none without runs.
    pub fraction: Option<f64>,
}

/// Runs within every bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WithinAll {
    /// Runs within every bound.
    pub within: u64,
    /// As a fraction of all runs.
    pub fraction: Option<f64>,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// All runs.
    pub runs: u64,
    /// Runs that ended `ok`.
    pub ok: u64,
    /// Runs that did not.
    pub failed: u64,
    /// Runs per status.
    pub status: Ordered<u64>,
    /// Per metric over the ok runs (none without ok runs).
    pub metrics: Ordered<Option<MetricStats>>,
    /// Per bound of the spec.
    pub bounds: Ordered<BoundStats>,
    /// Runs within every bound (none without bounds).
    pub within_all_bounds: Option<WithinAll>,
}

/// The `p`-quantile of sorted values, linear between order statistics.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    quantile_of(sorted.len() as u64, p, |i| sorted[i as usize])
}

/// The `p`-quantile of `n` values whose order statistic `i` (0-based) is
/// `at(i)`: at position (n − 1)·p, linear between its neighbours.
fn quantile_of(n: u64, p: f64, mut at: impl FnMut(u64) -> f64) -> f64 {
    match n {
        0 => f64::NAN,
        1 => at(0),
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let lo = h.floor() as u64;
            let hi = (lo + 1).min(n - 1);
            let (a, b) = (at(lo), at(hi));
            a + (h - lo as f64) * (b - a)
        }
    }
}

/// The quantiles of `summary.json`.
const QUANTILES: [f64; 2] = [0.5, 0.95];

/// One metric over the `ok` runs, as the first pass sums it up.
#[derive(Clone, Copy)]
struct Extremes {
    min: f64,
    max: f64,
    sum: f64,
    worst_index: u64,
}

impl Summary {
    /// The summary of a campaign's rows (read a few times, never held).
    pub fn of(rows: &dyn RowSource) -> Result<Self, SweepError> {
        let layout = rows.layout();
        let within = |m: &[f64; N_METRICS], name: &str, bound: f64| {
            metric_index(name).is_some_and(|j| m[j] <= bound)
        };
        // What `Iterator::sum` starts from, so that the means are its sums.
        let zero: f64 = std::iter::empty::<f64>().sum();
        let (mut n, mut ok) = (0u64, 0u64);
        let mut per_status = [0u64; RunStatus::ALL.len()];
        let mut extremes: Vec<Option<Extremes>> = vec![None; N_METRICS];
        let mut bound_within = vec![0u64; layout.bounds.len()];
        let mut all_within = 0u64;
        let mut select = OrderStatistics::new();
        rows.for_each_row(&mut |r| {
            n += 1;
            per_status[RunStatus::ALL
                .iter()
                .position(|s| *s == r.status)
                .unwrap_or(0)] += 1;
            let Some(m) = &r.metrics else {
                return Ok(());
            };
            ok += 1;
            for (e, &v) in extremes.iter_mut().zip(m) {
                let e = e.get_or_insert(Extremes {
                    min: v,
                    max: v,
                    sum: zero,
                    worst_index: r.index,
                });
                e.sum += v;
                if v.total_cmp(&e.min).is_lt() {
                    e.min = v;
                }
                if v.total_cmp(&e.max).is_gt() {
                    e.max = v;
                    e.worst_index = r.index;
                }
            }
            for (k, (name, bound)) in bound_within.iter_mut().zip(&layout.bounds) {
                *k += u64::from(within(m, name, *bound));
            }
            all_within += u64::from(layout.bounds.iter().all(|(name, b)| within(m, name, *b)));
            select.count(m);
            Ok(())
        })?;
        // The order statistics the quantiles read, then their values.
        for j in 0..N_METRICS {
            for p in QUANTILES {
                quantile_of(ok, p, |i| {
                    select.want(j, i);
                    0.0
                });
            }
        }
        let values = select.finish(rows)?;
        let metrics = Ordered(
            METRIC_NAMES
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let stats = extremes[j].map(|e| {
                        let [median, p95] =
                            QUANTILES.map(|p| quantile_of(ok, p, |i| values.get(j, i)));
                        MetricStats {
                            min: e.min,
                            median,
                            mean: e.sum / ok as f64,
                            p95,
                            max: e.max,
                            worst_index: e.worst_index,
                        }
                    });
                    (name.to_string(), stats)
                })
                .collect(),
        );
        let fraction = |k: u64| (n > 0).then(|| k as f64 / n as f64);
        let bounds = Ordered(
            layout
                .bounds
                .iter()
                .zip(bound_within)
                .map(|((name, bound), k)| {
                    (
                        name.clone(),
                        BoundStats {
                            bound: *bound,
                            within: k,
                            fraction: fraction(k),
                        },
                    )
                })
                .collect(),
        );
        let within_all_bounds = (!layout.bounds.is_empty()).then(|| WithinAll {
            within: all_within,
            fraction: fraction(all_within),
        });
        let status = Ordered(
            RunStatus::ALL
                .iter()
                .zip(per_status)
                .map(|(s, k)| (s.name().to_string(), k))
                .collect(),
        );
        Ok(Summary {
            runs: n,
            ok,
            failed: n - ok,
            status,
            metrics,
            bounds,
            within_all_bounds,
        })
    }

    /// `summary.json` as text.
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// A table for the terminal: the main metrics, the bounds.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{} runs: {} ok, {} failed ({})\n",
            self.runs,
            self.ok,
            self.failed,
            self.status
                .0
                .iter()
                .skip(1)
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        s.push_str(&format!(
            "  {:<22} {:>11} {:>11} {:>11} {:>11}  worst run\n",
            "metric", "min", "median", "p95", "max"
        ));
        for (name, stats) in &self.metrics.0 {
            if let Some(m) = stats {
                s.push_str(&format!(
                    "  {:<22} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e}  {}\n",
                    name, m.min, m.median, m.p95, m.max, m.worst_index
                ));
            }
        }
        let pct = |f: Option<f64>| {
            f.map(|f| format!("{:.1} %", 100.0 * f))
                .unwrap_or("-".into())
        };
        for (name, b) in &self.bounds.0 {
            s.push_str(&format!(
                "  within {name} <= {}: {} runs, {}\n",
                b.bound,
                b.within,
                pct(b.fraction)
            ));
        }
        if let Some(w) = &self.within_all_bounds {
            s.push_str(&format!(
                "  within every bound: {} runs, {}\n",
                w.within,
                pct(w.fraction)
            ));
        }
        s
    }
}

/// Bits of a key decided per pass.
const DIGIT_BITS: u32 = 16;
/// Values that share a prefix few enough to be collected and sorted.
const COLLECT: u64 = 1 << 16;

/// `v` as a key whose unsigned order is [`f64::total_cmp`]'s.
fn order_key(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b ^ (1 << 63)
    }
}

/// The value of an [`order_key`].
fn from_order_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k ^ (1 << 63) } else { !k })
}

/// Exact order statistics of the metrics over the `ok` rows (in
/// [`f64::total_cmp`] order), in memory that does not grow with the rows:
/// a radix selection on [`order_key`]. The first pass ([`Summary::of`]'s)
/// counts the values by their first [`DIGIT_BITS`] bits; each further pass
/// narrows every wanted statistic to the values that share its known
/// prefix, by their next digit, until at most [`COLLECT`] of them are left:
/// those are collected and sorted. Two passes for a campaign of up to a
/// few hundred thousand runs, at most four more beyond.
struct OrderStatistics {
    first: Vec<Vec<u64>>,
    wanted: Vec<(usize, u64)>,
}

/// A wanted statistic, rank `wanted` of `metric`: rank `rank` among the
/// values of `metric` whose key starts with the `bits` bits of `prefix`.
struct Target {
    metric: usize,
    wanted: u64,
    rank: u64,
    prefix: u64,
    bits: u32,
    collect: bool,
    group: usize,
    value: Option<f64>,
}

impl Target {
    /// Narrows to the digit of `counts` (by the next digit) that holds the rank.
    fn descend(&mut self, counts: &[u64]) {
        let mut below = 0;
        for (d, &c) in counts.iter().enumerate() {
            if below + c > self.rank {
                self.rank -= below;
                self.prefix = (self.prefix << DIGIT_BITS) | d as u64;
                self.bits += DIGIT_BITS;
                if self.bits == 64 {
                    self.value = Some(from_order_key(self.prefix));
                } else {
                    self.collect = c <= COLLECT;
                }
                return;
            }
            below += c;
        }
    }
}

/// The values of one metric with one prefix, in one pass: counted by
/// their next digit, or collected.
struct Group {
    metric: usize,
    prefix: u64,
    bits: u32,
    counts: Vec<u64>,
    keys: Option<Vec<u64>>,
}

impl Group {
    fn add(&mut self, k: u64) {
        if self.bits > 0 && k >> (64 - self.bits) != self.prefix {
            return;
        }
        match &mut self.keys {
            Some(keys) => keys.push(k),
            None => {
                let digit = (k >> (64 - self.bits - DIGIT_BITS)) & ((1 << DIGIT_BITS) - 1);
                self.counts[digit as usize] += 1;
            }
        }
    }
}

/// The order statistics found, by (metric, rank).
struct Selected(Vec<((usize, u64), f64)>);

impl Selected {
    fn get(&self, metric: usize, rank: u64) -> f64 {
        self.0
            .iter()
            .find(|(key, _)| *key == (metric, rank))
            .map_or(f64::NAN, |(_, v)| *v)
    }
}

impl OrderStatistics {
    fn new() -> Self {
        OrderStatistics {
            first: Vec::new(),
            wanted: Vec::new(),
        }
    }

    /// The first pass: one `ok` row's metrics.
    fn count(&mut self, m: &[f64; N_METRICS]) {
        if self.first.is_empty() {
            self.first = vec![vec![0; 1 << DIGIT_BITS]; N_METRICS];
        }
        for (counts, &v) in self.first.iter_mut().zip(m) {
            counts[(order_key(v) >> (64 - DIGIT_BITS)) as usize] += 1;
        }
    }

    /// Asks for order statistic `rank` of `metric`.
    fn want(&mut self, metric: usize, rank: u64) {
        if !self.wanted.contains(&(metric, rank)) {
            self.wanted.push((metric, rank));
        }
    }

    /// Every wanted statistic, reading `rows` again as often as needed.
    fn finish(self, rows: &dyn RowSource) -> Result<Selected, SweepError> {
        let mut targets: Vec<Target> = self
            .wanted
            .iter()
            .map(|&(metric, rank)| {
                let mut t = Target {
                    metric,
                    wanted: rank,
                    rank,
                    prefix: 0,
                    bits: 0,
                    collect: false,
                    group: 0,
                    value: None,
                };
                t.descend(&self.first[metric]);
                t
            })
            .collect();
        while targets.iter().any(|t| t.value.is_none()) {
            let mut groups: Vec<Group> = Vec::new();
            for t in targets.iter_mut().filter(|t| t.value.is_none()) {
                let same = |g: &Group| {
                    (g.metric, g.prefix, g.bits, g.keys.is_some())
                        == (t.metric, t.prefix, t.bits, t.collect)
                };
                t.group = match groups.iter().position(same) {
                    Some(g) => g,
                    None => {
                        groups.push(Group {
                            metric: t.metric,
                            prefix: t.prefix,
                            bits: t.bits,
                            counts: if t.collect {
                                Vec::new()
                            } else {
                                vec![0; 1 << DIGIT_BITS]
                            },
                            keys: t.collect.then(Vec::new),
                        });
                        groups.len() - 1
                    }
                };
            }
            rows.for_each_row(&mut |r| {
                if let Some(m) = &r.metrics {
                    for g in &mut groups {
                        g.add(order_key(m[g.metric]));
                    }
                }
                Ok(())
            })?;
            for g in &mut groups {
                if let Some(keys) = &mut g.keys {
                    keys.sort_unstable();
                }
            }
            for t in targets.iter_mut().filter(|t| t.value.is_none()) {
                let g = &groups[t.group];
                match &g.keys {
                    Some(keys) => t.value = keys.get(t.rank as usize).map(|&k| from_order_key(k)),
                    None => t.descend(&g.counts),
                }
            }
        }
        Ok(Selected(
            targets
                .iter()
                .map(|t| ((t.metric, t.wanted), t.value.unwrap_or(f64::NAN)))
                .collect(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{Layout, RunRow, SweepRuns};
    use crate::sweep::{RowSource, SweepError};

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.95), 4.8);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&[7.0], 0.95), 7.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn order_keys_sort_as_total_cmp() {
        let mut v = [
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1.5,
            -1.5,
            f64::MIN_POSITIVE,
            -5e-324,
        ];
        let mut by_key = v;
        v.sort_by(f64::total_cmp);
        by_key.sort_by_key(|x| order_key(*x));
        assert_eq!(v.map(f64::to_bits), by_key.map(f64::to_bits));
        for x in v {
            assert_eq!(from_order_key(order_key(x)).to_bits(), x.to_bits());
        }
    }

    /// Rows of one metric column with `values`, as `ok` runs.
    fn rows(values: &[f64]) -> SweepRuns {
        SweepRuns {
            layout: Layout {
                keys: Vec::new(),
                bounds: Vec::new(),
            },
            rows: values
                .iter()
                .enumerate()
                .map(|(i, &v)| RunRow {
                    index: i as u64,
                    seed: 0,
                    values: Vec::new(),
                    status: RunStatus::Ok,
                    metrics: Some([v; N_METRICS]),
                    error: String::new(),
                })
                .collect(),
        }
    }

    /// Counts the passes over its rows.
    struct Passes<'a>(&'a SweepRuns, std::cell::Cell<u32>);

    impl RowSource for Passes<'_> {
        fn layout(&self) -> &Layout {
            &self.0.layout
        }
        fn for_each_row(
            &self,
            f: &mut dyn FnMut(&RunRow) -> Result<(), SweepError>,
        ) -> Result<(), SweepError> {
            self.1.set(self.1.get() + 1);
            self.0.for_each_row(f)
        }
    }

    #[test]
    fn order_statistics_are_exact_by_every_path() {
        // 90 000 values within 1e-10 of 1 (so that two narrowing digits are
        // needed before few enough share a prefix), ties, negative values
        let mut values: Vec<f64> = (0..150_000u64)
            .map(|i| {
                let x = crate::sweep::splitmix64(i);
                match i % 5 {
                    0..=2 => 1.0 + (x >> 44) as f64 * 1e-16,
                    3 => -((x >> 11) as f64) * 1e-10,
                    _ => 0.5,
                }
            })
            .collect();
        let source = rows(&values);
        let mut select = OrderStatistics::new();
        for r in &source.rows {
            select.count(r.metrics.as_ref().unwrap());
        }
        let ranks = [
            0, 1, 29_999, 30_000, 59_999, 60_000, 77_777, 149_998, 149_999,
        ];
        for &rank in &ranks {
            select.want(3, rank);
        }
        let passes = Passes(&source, Default::default());
        let found = select.finish(&passes).unwrap();
        assert_eq!(passes.1.get(), 3, "two narrowing passes, one collecting");
        values.sort_by(f64::total_cmp);
        for rank in ranks {
            assert_eq!(found.get(3, rank), values[rank as usize], "rank {rank}");
        }
        // the summary's quantiles are those of the sorted values
        let summary = Summary::of(&rows(&values[..1001])).unwrap();
        let stats = summary.metrics.0[0].1.clone().unwrap();
        assert_eq!(stats.median, quantile(&values[..1001], 0.5));
        assert_eq!(stats.p95, quantile(&values[..1001], 0.95));
        assert_eq!((stats.min, stats.max), (values[0], values[1000]));
    }
}

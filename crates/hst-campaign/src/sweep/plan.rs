//! The plan of a campaign: run index → seed → draws and grid point
//! ([`Plan::inputs`]), and the [`Layout`] of the columns of `runs.csv` and of
//! the figures' axes. Both depend on the spec alone; the order is described
//! in `docs/campaigns.md`.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::runs_csv::value_text;
use super::{SweepSpec, Variation, METRIC_NAMES};

/// The golden-ratio increment of SplitMix64.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function of `x` (Steele, Lea, Flood 2014).
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` of a campaign: SplitMix64(seed ⊕ index·φ), φ =
/// 0x9E3779B97F4A7C15. It depends on nothing else.
pub fn run_seed(campaign_seed: u64, index: u64) -> u64 {
    splitmix64(campaign_seed ^ index.wrapping_mul(GOLDEN))
}

/// A varied key as the campaign applies it.
#[derive(Clone, Debug)]
pub(super) struct Key {
    /// The dotted scenario key.
    pub(super) name: String,
    /// Its distribution.
    pub(super) variation: Variation,
    /// A random key that takes integers only: draws are rounded.
    pub(super) integer: bool,
}

impl Key {
    /// A random draw `x` as the key takes it.
    fn value(&self, x: f64) -> toml::Value {
        if self.integer {
            toml::Value::Integer(x.round() as i64)
        } else {
            toml::Value::Float(x)
        }
    }

    /// The key at the centre of its distribution: the mid-point, the
    /// geometric mean, the mean, the first grid value.
    pub(super) fn centre(&self) -> toml::Value {
        match self.variation {
            Variation::Uniform { lo, hi } => self.value(0.5 * (lo + hi)),
            Variation::LogUniform { lo, hi } => self.value((lo * hi).sqrt()),
            Variation::Normal { mean, .. } => self.value(mean),
            Variation::Grid(ref values) => values[0].clone(),
        }
    }
}

/// What run `index` gets.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInputs {
    /// The run index.
    pub index: u64,
    /// [`run_seed`] of the run.
    pub run_seed: u64,
    /// The noise seed derived from it (`sensors.seed` unless `set`/`vary` give one).
    pub sensors_seed: u64,
    /// One value per varied key, in the spec's order.
    pub values: Vec<toml::Value>,
}

/// The runs of a campaign: its keys, draws per grid point and size.
#[derive(Clone, Debug)]
pub(super) struct Plan {
    /// The campaign seed.
    pub(super) seed: u64,
    /// The varied keys, in the spec's order.
    pub(super) keys: Vec<Key>,
    /// Draws per grid point.
    pub(super) draws: u64,
    /// Runs in the campaign: grid points × draws (saturating).
    pub(super) total: u64,
}

impl Plan {
    /// The plan of `keys` with `draws` per grid point.
    pub(super) fn new(seed: u64, keys: Vec<Key>, draws: u64) -> Self {
        let total = keys.iter().fold(draws, |n, k| match &k.variation {
            Variation::Grid(v) => n.saturating_mul(v.len() as u64),
            _ => n,
        });
        Plan {
            seed,
            keys,
            draws,
            total,
        }
    }

    /// Every key at its centre.
    pub(super) fn centre(&self) -> Vec<toml::Value> {
        self.keys.iter().map(Key::centre).collect()
    }

    /// What run `index` gets: draw `index mod draws` of grid point `index
    /// div draws`, the last grid key varying fastest; the noise seed first,
    /// then one draw per random key in the spec's order.
    pub(super) fn inputs(&self, index: u64) -> RunInputs {
        let seed = run_seed(self.seed, index);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // TOML integers are i64: 63 bits.
        let sensors_seed = rng.next_u64() >> 1;
        let mut g = index / self.draws;
        let mut grid_pick = vec![0usize; self.keys.len()];
        for (j, k) in self.keys.iter().enumerate().rev() {
            if let Variation::Grid(v) = &k.variation {
                let n = v.len() as u64;
                grid_pick[j] = (g % n) as usize;
                g /= n;
            }
        }
        let mut unit = || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let values = self
            .keys
            .iter()
            .zip(&grid_pick)
            .map(|(k, &pick)| match k.variation {
                Variation::Grid(ref v) => v[pick].clone(),
                Variation::Uniform { lo, hi } => k.value((lo + (hi - lo) * unit()).clamp(lo, hi)),
                Variation::LogUniform { lo, hi } => {
                    let (a, b) = (lo.ln(), hi.ln());
                    k.value((a + (b - a) * unit()).exp().clamp(lo, hi))
                }
                Variation::Normal { mean, std } => {
                    let u1 = 1.0 - unit(); // (0, 1]
                    let u2 = unit();
                    let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    k.value(mean + std * z)
                }
            })
            .collect();
        RunInputs {
            index,
            run_seed: seed,
            sensors_seed,
            values,
        }
    }
}

/// How a varied key is laid out on a figure's axis.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisScale {
    /// Uniform or normal: linear bins.
    Linear,
    /// Log-uniform: logarithmic bins.
    Log,
    /// Grid: one bin per value, labelled as in `runs.csv`, in the spec's order.
    Categories(Vec<String>),
}

/// A varied key as the figures see it.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyAxis {
    /// The dotted key.
    pub name: String,
    /// Its scale.
    pub scale: AxisScale,
}

/// The columns of `runs.csv`, the axes of the figures and the bounds: what
/// the spec alone determines.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The varied keys, in the spec's order.
    pub keys: Vec<KeyAxis>,
    /// (metric, upper bound), in the order of [`METRIC_NAMES`].
    pub bounds: Vec<(String, f64)>,
}

impl Layout {
    /// The layout of a spec.
    pub(super) fn of(spec: &SweepSpec) -> Self {
        Layout {
            keys: spec
                .vary
                .0
                .iter()
                .map(|(name, v)| KeyAxis {
                    name: name.clone(),
                    scale: match v {
                        Variation::Uniform { .. } | Variation::Normal { .. } => AxisScale::Linear,
                        Variation::LogUniform { .. } => AxisScale::Log,
                        Variation::Grid(values) => {
                            AxisScale::Categories(values.iter().map(value_text).collect())
                        }
                    },
                })
                .collect(),
            bounds: METRIC_NAMES
                .iter()
                .filter_map(|m| spec.bounds.get(*m).map(|b| (m.to_string(), *b)))
                .collect(),
        }
    }

    /// The header of `runs.csv`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["index".to_string(), "seed".to_string()];
        h.extend(self.keys.iter().map(|k| k.name.clone()));
        h.push("status".into());
        h.extend(METRIC_NAMES.iter().map(|m| m.to_string()));
        h.push("error".into());
        h.push("checksum".into());
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(name: &str, variation: Variation) -> Key {
        Key {
            name: name.into(),
            variation,
            integer: false,
        }
    }

    #[test]
    fn seeds_depend_on_seed_and_index_only() {
        assert_eq!(run_seed(7, 3), run_seed(7, 3));
        assert_ne!(run_seed(7, 3), run_seed(7, 4));
        assert_ne!(run_seed(7, 3), run_seed(8, 3));
        // SplitMix64 reference value (seed 0, first output).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn grid_points_in_mixed_radix_the_last_grid_key_fastest() {
        let grid = |v: &[i64]| Variation::Grid(v.iter().map(|&x| x.into()).collect());
        let plan = Plan::new(
            1,
            vec![
                key("a", grid(&[1, 2, 3])),
                key("u", Variation::Uniform { lo: 0.0, hi: 1.0 }),
                key("b", grid(&[10, 20])),
            ],
            2,
        );
        assert_eq!(plan.total, 12);
        let points: Vec<(i64, i64)> = (0..12)
            .map(|i| {
                let v = plan.inputs(i).values;
                (v[0].as_integer().unwrap(), v[2].as_integer().unwrap())
            })
            .collect();
        let expected: Vec<(i64, i64)> = [1, 2, 3]
            .iter()
            .flat_map(|&a| [10, 20].map(|b| (a, b)))
            .flat_map(|p| [p, p])
            .collect();
        assert_eq!(points, expected);
        let c = plan.centre();
        assert_eq!(
            c,
            [
                toml::Value::Integer(1),
                0.5.into(),
                toml::Value::Integer(10)
            ]
        );
    }

    #[test]
    fn draws_lie_in_their_ranges_and_integer_keys_are_rounded() {
        let mut counts = key("n", Variation::Uniform { lo: 1e3, hi: 5e3 });
        counts.integer = true;
        let plan = Plan::new(
            9,
            vec![
                key("l", Variation::LogUniform { lo: 0.5, hi: 2.0 }),
                counts,
                key(
                    "z",
                    Variation::Normal {
                        mean: 1.0,
                        std: 0.0,
                    },
                ),
            ],
            50,
        );
        for i in 0..50 {
            let r = plan.inputs(i);
            assert_eq!(r.run_seed, run_seed(9, i));
            assert!(r.sensors_seed < 1 << 63);
            let l = r.values[0].as_float().unwrap();
            assert!((0.5..=2.0).contains(&l), "{l}");
            let n = r.values[1].as_integer().unwrap();
            assert!((1000..=5000).contains(&n), "{n}");
            assert_eq!(r.values[2].as_float(), Some(1.0));
            assert_eq!(plan.inputs(i), r);
        }
    }
}

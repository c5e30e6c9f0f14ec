//! [`Summary`]: `summary.json` of a campaign (or shard), per metric over the
//! `ok` runs and per bound over all runs, and the table `hst sweep` prints.
//! The fields are described in `docs/campaigns.md`.

use serde::{Serialize, Serializer};

use super::{metric_index, RunRow, RunStatus, SweepRuns, METRIC_NAMES, N_METRICS};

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
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

impl Summary {
    /// The summary of a campaign's rows.
    pub fn of(runs: &SweepRuns) -> Self {
        let n = runs.rows.len() as u64;
        let ok_rows: Vec<(&RunRow, &[f64; N_METRICS])> = runs
            .rows
            .iter()
            .filter_map(|r| r.metrics.as_ref().map(|m| (r, m)))
            .collect();
        let ok = ok_rows.len() as u64;
        let status = Ordered(
            RunStatus::ALL
                .iter()
                .map(|s| {
                    (
                        s.name().to_string(),
                        runs.rows.iter().filter(|r| r.status == *s).count() as u64,
                    )
                })
                .collect(),
        );
        let metrics = Ordered(
            METRIC_NAMES
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let mut v: Vec<f64> = ok_rows.iter().map(|(_, m)| m[j]).collect();
                    let stats = (!v.is_empty()).then(|| {
                        let mean = v.iter().sum::<f64>() / v.len() as f64;
                        let worst = ok_rows
                            .iter()
                            .fold(None::<(u64, f64)>, |acc, (r, m)| match acc {
                                Some((_, w)) if m[j].total_cmp(&w).is_le() => acc,
                                _ => Some((r.index, m[j])),
                            })
                            .map(|(i, _)| i)
                            .unwrap_or(0);
                        v.sort_by(f64::total_cmp);
                        MetricStats {
                            min: v[0],
                            median: quantile(&v, 0.5),
                            mean,
                            p95: quantile(&v, 0.95),
                            max: v[v.len() - 1],
                            worst_index: worst,
                        }
                    });
                    (name.to_string(), stats)
                })
                .collect(),
        );
        let fraction = |k: u64| (n > 0).then(|| k as f64 / n as f64);
        let within = |m: &[f64; N_METRICS], name: &str, bound: f64| {
            metric_index(name).is_some_and(|j| m[j] <= bound)
        };
        let bounds = Ordered(
            runs.layout
                .bounds
                .iter()
                .map(|(name, bound)| {
                    let k = ok_rows
                        .iter()
                        .filter(|(_, m)| within(m, name, *bound))
                        .count() as u64;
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
        let within_all_bounds = (!runs.layout.bounds.is_empty()).then(|| {
            let k = ok_rows
                .iter()
                .filter(|(_, m)| {
                    runs.layout
                        .bounds
                        .iter()
                        .all(|(name, b)| within(m, name, *b))
                })
                .count() as u64;
            WithinAll {
                within: k,
                fraction: fraction(k),
            }
        });
        Summary {
            runs: n,
            ok,
            failed: n - ok,
            status,
            metrics,
            bounds,
            within_all_bounds,
        }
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

#[cfg(test)]
mod tests {
    use super::*;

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
}

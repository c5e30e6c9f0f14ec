//! How often the 95 % intervals of `hst fit` hold the truth: N machines
//! drawn from the ±40 % box around the reference vehicle (all five keys a
//! commanded rig log identifies: mass, internal leakage, bulk modulus, the
//! two servos' time constants; the fixed-seed generator and the log seeds
//! 10, 11, … of the test `machines_drawn_from_the_40_percent_box_are_recovered`,
//! whose four machines are the first four here), a log of each from the rig
//! of `crates/hst-sim/tests/rig` (not hst: its own equations, RK4, sampling
//! and sensors), each fitted from the reference vehicle's values.
//!
//! Printed per parameter and overall: the intervals that hold the truth,
//! the distribution of z = (ln θ̂ − ln θ)/se(ln θ̂) (the intervals are
//! θ̂ exp(±1.96 se), so a truth is inside exactly when |z| ≤ 1.96): its mean
//! (a bias, in standard errors) and standard deviation (1 where the
//! standard errors are right, above 1 where they are under-estimated), its
//! largest |z|, and the largest relative error of the estimate.
//!
//! `cargo run --release --example fit_coverage -- [N] [OPTIONS]`, N
//! machines (default 40), options for the diagnosis:
//! `--pressure-noise BAR` (0.1), `--angle-noise X` (0.002), `--speed
//! encoder|exact` (encoder: a 4096-count counter; exact: ω_M logged
//! without error), `--duration S` (12), `--first K` (start at machine K),
//! `--segments N` (1), `--cases` (a line per machine).

use hst_testkit::rig;

use hst_measured::fit::{fit, FitSpec};
use hst_measured::plant::Drive;
use hst_measured::replay::Window;
use hst_scenario::ScenarioSource;
use rig::{Logging, Machine};
use std::time::Instant;

const KEYS: [&str; 5] = [
    "plant.vehicle_mass_kg",
    "plant.internal_leakage_m3_per_s_pa",
    "plant.bulk_modulus_bar",
    "plant.pump_time_constant_s",
    "plant.motor_time_constant_s",
];

/// The reference vehicle's relief setting, bar: the control-oriented model
/// describes the machine below it.
const RELIEF_BAR: f64 = 450.0;

/// The quantile of |z| that a 95 % interval puts its bound at.
const Z95: f64 = 1.959_963_984_540_054;

struct Options {
    machines: usize,
    first: usize,
    pressure_noise_bar: f64,
    angle_noise: f64,
    encoder: bool,
    duration_s: f64,
    segments: usize,
    cases: bool,
}

fn options() -> anyhow::Result<Options> {
    let mut o = Options {
        machines: 40,
        first: 0,
        pressure_noise_bar: 0.1,
        angle_noise: 0.002,
        encoder: true,
        duration_s: 12.0,
        segments: 1,
        cases: false,
    };
    let mut args = std::env::args().skip(1);
    let number = |flag: &str, v: Option<String>| -> anyhow::Result<f64> {
        let v = v.ok_or_else(|| anyhow::anyhow!("{flag} needs a value"))?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x >= 0.0)
            .ok_or_else(|| anyhow::anyhow!("{flag} `{v}` is not a number ≥ 0"))
    };
    let count = |flag: &str, v: Option<String>| -> anyhow::Result<usize> {
        let v = v.ok_or_else(|| anyhow::anyhow!("{flag} needs a value"))?;
        v.parse::<usize>()
            .map_err(|_| anyhow::anyhow!("{flag} `{v}` is not a whole number"))
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--pressure-noise" => o.pressure_noise_bar = number(&a, args.next())?,
            "--angle-noise" => o.angle_noise = number(&a, args.next())?,
            "--duration" => o.duration_s = number(&a, args.next())?,
            "--first" => o.first = count(&a, args.next())?,
            "--segments" => o.segments = count(&a, args.next())?,
            "--cases" => o.cases = true,
            "--speed" => match args.next().as_deref() {
                Some("encoder") => o.encoder = true,
                Some("exact") => o.encoder = false,
                other => anyhow::bail!("--speed encoder|exact, not {other:?}"),
            },
            n => {
                o.machines = n
                    .parse()
                    .map_err(|_| anyhow::anyhow!("`{n}`: N (a whole number) or an option"))?
            }
        }
    }
    anyhow::ensure!(o.machines > 0, "N must be at least 1");
    Ok(o)
}

/// The test's generator: a factor in [0.6, 1.4) per call.
struct Draw(u64);

impl Draw {
    fn factor(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        0.6 + 0.8 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn machine(&mut self) -> Machine {
        let r = Machine::reference();
        Machine {
            mass_kg: r.mass_kg * self.factor(),
            internal_leakage: r.internal_leakage * self.factor(),
            bulk_modulus_bar: r.bulk_modulus_bar * self.factor(),
            pump_time_constant_s: r.pump_time_constant_s * self.factor(),
            motor_time_constant_s: r.motor_time_constant_s * self.factor(),
            ..r
        }
    }
}

fn truth(m: &Machine) -> [f64; 5] {
    [
        m.mass_kg,
        m.internal_leakage,
        m.bulk_modulus_bar,
        m.pump_time_constant_s,
        m.motor_time_constant_s,
    ]
}

/// z values, relative errors and relative standard errors of one key.
#[derive(Default)]
struct Tally {
    z: Vec<f64>,
    rel_err: Vec<f64>,
    rel_se: Vec<f64>,
}

impl Tally {
    fn line(&self, name: &str) -> String {
        let n = self.z.len() as f64;
        let inside = self.z.iter().filter(|z| z.abs() <= Z95).count();
        let mean = self.z.iter().sum::<f64>() / n;
        let sd =
            (self.z.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let rms = (self.z.iter().map(|z| z * z).sum::<f64>() / n).sqrt();
        let max_z = self.z.iter().fold(0.0f64, |m, z| m.max(z.abs()));
        let max_err = self.rel_err.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        let mut se = self.rel_se.clone();
        se.sort_by(f64::total_cmp);
        format!(
            "{name:<36} {inside:>4}/{:<4} {:>6.1} % {mean:>+7.3} {sd:>6.3} {rms:>6.3} {max_z:>6.2} \
             {:>9.2e} {:>9.2e}",
            self.z.len(),
            100.0 * inside as f64 / n,
            max_err,
            se[se.len() / 2],
        )
    }
}

fn main() -> anyhow::Result<()> {
    let o = options()?;
    let dir = tempfile::tempdir()?;
    let mut draw = Draw(0x2545_F491_4F6C_DD1D);
    for _ in 0..o.first {
        draw.machine();
    }
    let mut tallies: Vec<Tally> = KEYS.iter().map(|_| Tally::default()).collect();
    let mut lags = Vec::new();
    let mut fit_s = Vec::new();
    let (mut beyond, mut failed, mut excluded, mut warned) = (0, 0, 0, 0);
    let started = Instant::now();
    println!(
        "{} machines from the ±40 % box (first {}), {} s logs at 1 kHz, pressure noise {} bar, \
         angle noise {}, speed {}, {} segment(s)",
        o.machines,
        o.first,
        o.duration_s,
        o.pressure_noise_bar,
        o.angle_noise,
        if o.encoder {
            "from a 4096-count encoder"
        } else {
            "exact"
        },
        o.segments
    );
    for case in o.first..o.first + o.machines {
        let machine = draw.machine();
        let (csv, truth_rows) = rig::log(
            &machine,
            &Logging {
                seed: 10 + case as u64,
                duration_s: o.duration_s,
                pressure_noise_bar: o.pressure_noise_bar,
                angle_noise: o.angle_noise,
                encoder: o.encoder,
                ..Logging::default()
            },
        );
        let peak_bar = truth_rows.iter().fold(0.0f64, |m, r| m.max(r.0.abs()));
        if peak_bar >= RELIEF_BAR {
            // the rig has no relief valve; the model's range ends at it
            println!(
                "machine {case}: skipped: the rig reaches {peak_bar:.0} bar, beyond the model"
            );
            beyond += 1;
            continue;
        }
        let log = dir.path().join("rig.csv");
        std::fs::write(&log, csv)?;
        let spec = FitSpec {
            source: ScenarioSource::builtin("nominal").expect("a built-in")?,
            overrides: Vec::new(),
            log,
            drive: Some(Drive::Commands),
            window: Window::default(),
            params: vec![KEYS.join(",")],
            segments: o.segments,
        };
        let t0 = Instant::now();
        let report = match fit(&spec, &|_, _| {}) {
            Ok(r) => r,
            Err(e) => {
                println!("machine {case}: {e}");
                failed += 1;
                continue;
            }
        };
        if !report.warnings.is_empty() {
            // the plant at (or next to) the estimate leaves the model's
            // range: the fit says its intervals are not to be trusted
            println!("machine {case}: excluded: {}", report.warnings.join("; "));
            excluded += 1;
            continue;
        }
        if report.params.iter().any(|p| !p.warnings.is_empty()) {
            warned += 1;
        }
        lags.push(report.lag_rows);
        fit_s.push(t0.elapsed().as_secs_f64());
        let mut line = format!(
            "machine {case:>3}: {:>4} simulations {:>5.1} s, lag {:>3}, z",
            report.simulations,
            t0.elapsed().as_secs_f64(),
            report.lag_rows
        );
        for ((p, t), tally) in report.params.iter().zip(truth(&machine)).zip(&mut tallies) {
            let se = p.standard_error / p.value;
            let z = (p.value / t).ln() / se;
            line.push_str(&format!(" {z:>+6.2}"));
            tally.z.push(z);
            tally.rel_err.push(p.value / t - 1.0);
            tally.rel_se.push(se);
        }
        for p in report.params.iter().filter(|p| !p.warnings.is_empty()) {
            line.push_str(&format!(" [{}: {}]", p.param.key, p.warnings.join("; ")));
        }
        if o.cases {
            println!("{line}");
        }
    }
    let fitted = tallies[0].z.len();
    anyhow::ensure!(fitted > 0, "no fit ran");
    println!(
        "{fitted} fits ({beyond} machines skipped, {failed} failed, {excluded} excluded, \
         {warned} with a parameter's warning) in {:.1} s, {:.2} s per fit, Newey–West lag \
         {}–{} rows",
        started.elapsed().as_secs_f64(),
        fit_s.iter().sum::<f64>() / fitted as f64,
        lags.iter().min().unwrap_or(&0),
        lags.iter().max().unwrap_or(&0)
    );
    println!(
        "{:<36} {:>9} {:>8} {:>7} {:>6} {:>6} {:>6} {:>9} {:>9}",
        "z = (ln θ̂ − ln θ)/se",
        "inside",
        "cover",
        "mean",
        "std",
        "rms",
        "max|z|",
        "max|err|",
        "med se"
    );
    for (key, tally) in KEYS.iter().zip(&tallies) {
        println!("{}", tally.line(key.trim_start_matches("plant.")));
    }
    let all = Tally {
        z: tallies.iter().flat_map(|t| t.z.iter().copied()).collect(),
        rel_err: tallies
            .iter()
            .flat_map(|t| t.rel_err.iter().copied())
            .collect(),
        rel_se: tallies
            .iter()
            .flat_map(|t| t.rel_se.iter().copied())
            .collect(),
    };
    println!("{}", all.line("all"));
    Ok(())
}

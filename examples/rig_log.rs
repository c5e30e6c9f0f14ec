//! A test-rig log for `hst replay` and `hst fit`, written by a rig that is
//! not hst: eq. 11–16 written out anew, its own RK4 at 20 steps per row,
//! its own sensors (0.1 bar of noise per line, a 4096-count encoder, angle
//! sensors with 0.002 of noise), logged at 1 kHz. The machine differs from
//! the reference vehicle: mass +35 %, internal leakage −35 %, bulk modulus
//! +25 %, pump servo −30 %, motor servo +30 %.
//!
//! `cargo run --release --example rig_log -- [FILE [SEED [DURATION_S]]]`
//! (default `out/rig-log.csv`, seed 1, 12 s).

use hst_testkit::rig;

use rig::{Logging, Machine};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = std::path::PathBuf::from(args.next().unwrap_or_else(|| "out/rig-log.csv".into()));
    let seed: u64 = match args.next() {
        Some(s) => s
            .parse()
            .map_err(|_| anyhow::anyhow!("the seed `{s}` is not a whole number"))?,
        None => 1,
    };
    let duration_s: f64 = match args.next() {
        Some(s) => s
            .parse()
            .ok()
            .filter(|d: &f64| d.is_finite() && *d > 0.0 && *d <= 1e5)
            .ok_or_else(|| anyhow::anyhow!("the duration `{s}` is not a time in (0, 1e5] s"))?,
        None => 12.0,
    };
    let reference = Machine::reference();
    let machine = Machine {
        mass_kg: reference.mass_kg * 1.35,
        internal_leakage: reference.internal_leakage * 0.65,
        bulk_modulus_bar: reference.bulk_modulus_bar * 1.25,
        pump_time_constant_s: reference.pump_time_constant_s * 0.7,
        motor_time_constant_s: reference.motor_time_constant_s * 1.3,
        ..reference
    };
    let (csv, _) = rig::log(
        &machine,
        &Logging {
            seed,
            duration_s,
            ..Logging::default()
        },
    );
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(&path, &csv)?;
    println!(
        "wrote {} ({} rows): vehicle_mass_kg {:.0}, internal_leakage_m3_per_s_pa {:.4e}, \
         bulk_modulus_bar {:.0}, pump_time_constant_s {:.3}, motor_time_constant_s {:.3}",
        path.display(),
        csv.lines().count() - 1,
        machine.mass_kg,
        machine.internal_leakage,
        machine.bulk_modulus_bar,
        machine.pump_time_constant_s,
        machine.motor_time_constant_s
    );
    Ok(())
}

//! The driving functions (`[operator]`) on the reference vehicle: what the
//! README's "Driving functions" reports, measured.
//!
//! `cargo run --release --example driving`. Three cases, each a built-in
//! scenario with overrides (printed, so `hst run` reproduces them):
//! a shuttle at full speed on `nominal`; inching 0.8 against a 300 N·m
//! load; and a load the engine cannot carry on `paper-two-line` (an engine
//! of 160 N·m, 380 N·m at the motor from 6 s), with and without anti-stall.

use hst_scenario::Scenario;
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use std::io::Write;

const RPM: f64 = std::f64::consts::TAU / 60.0;

fn rows(
    name: &str,
    sets: &[&str],
    out: &mut impl Write,
) -> Result<Vec<TraceRow>, Box<dyn std::error::Error>> {
    let owned: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = Scenario::builtin(name, &owned).ok_or("not built in")??;
    write!(out, "hst run {name}")?;
    for s in sets {
        write!(out, " --set '{s}'")?;
    }
    writeln!(out)?;
    Ok(run(&sc)?.0)
}

fn max_of(r: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> f64 {
    r.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = &mut std::io::stdout().lock();
    // motor rad/s per m/s of the reference vehicle
    let k = 2.5 * 10.0 / 0.6;
    let shuttle = rows(
        "nominal",
        &[
            "duration_s=16.0",
            "operator={pedal=[[0.0,0.0],[0.5,1.0]], direction=[[0.0,1.0],[8.0,-1.0]]}",
        ],
        out,
    )?;
    writeln!(
        out,
        "  shuttle: {:.2} km/h forward at 7.9 s, {:.2} km/h at 16 s; largest |dp| {:.1} bar (relief 450); \
         largest tracking error {:.3} rad/s; largest jerk of the reference {:.2} m/s^3",
        shuttle[7900].omega_rad_s / k * 3.6,
        shuttle[16000].omega_rad_s / k * 3.6,
        max_of(&shuttle, |x| x.dp_bar.abs()),
        max_of(&shuttle, |x| (x.omega_rad_s - x.omega_ref_rad_s).abs()),
        max_of(&shuttle, |x| x.omega_ref_ddot_rad_s3.abs()) / k,
    )?;
    let inched = rows(
        "nominal",
        &[
            "duration_s=6.0",
            "operator={pedal=[[0.0,1.0]], inching=[[0.0,0.0],[2.0,0.8]]}",
            "disturbance=[{kind=\"load-torque-step\",at_s=3.0,torque_nm=300.0}]",
        ],
        out,
    )?;
    writeln!(
        out,
        "  inching 0.8 (cap 120 bar): largest dp_ref {:.1} bar, largest dp {:.1} bar after 2.5 s, dp at 5.9 s {:.1} bar",
        max_of(&inched[2500..], |x| x.dp_ref_bar.abs()),
        max_of(&inched[2500..], |x| x.dp_bar.abs()),
        inched[5900].dp_bar,
    )?;
    for anti_stall in [true, false] {
        let r = rows(
            "paper-two-line",
            &[
                "duration_s=12.0",
                &format!("operator={{pedal=[[0.0,0.0],[0.5,1.0]], anti_stall={anti_stall}}}"),
                "engine.full_load_torque=[[800.0,160.0],[2200.0,160.0]]",
                "disturbance=[{kind=\"load-torque-step\",at_s=6.0,torque_nm=380.0}]",
            ],
            out,
        )?;
        let lowest = -max_of(&r, |x| -x.omega_p_rad_s) / RPM;
        match r.iter().find(|x| x.omega_p_rad_s <= 0.0) {
            // the engine model knows no stall: past zero it would turn backwards
            Some(x) => writeln!(
                out,
                "  anti-stall {anti_stall}: the engine stalls, its speed at 0 at t = {:.3} s",
                x.t_s
            )?,
            None => writeln!(
                out,
                "  anti-stall {anti_stall}: lowest engine speed {lowest:.0} rpm"
            )?,
        }
    }
    Ok(())
}

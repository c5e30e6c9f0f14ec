//! The C examples `examples/c/step.c` and `drive.c`, compiled with the
//! system C compiler (`$CC`, else `cc`) against `include/hst.h` and the
//! static library of this test run's profile (`target/<profile>/libhst_ffi.a`),
//! print one line per sample (`drive.c`: per 20th); the same loop through
//! the Rust `DriveController` (and `DrivingFunctions`) must print the same
//! text, bit for bit (`%.17g` round-trips every f64).
#![cfg(unix)]

use crate::common::c_default_scenario;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use hst_core::controller::{ControllerConfig, DriveController, Measurements, Status};
use hst_core::driving::{Direction, DriveState, DrivingFunctions, OperatorInput};
use hst_core::params::DriveParams;
use hst_core::trajectory::SpeedReference;
use hst_ffi::*;

fn crate_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `target/<profile>` (or `target/<triple>/<profile>`): this test runs from
/// its `deps/` directory.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>")
        .to_path_buf()
}

/// The static library of this profile, current: `cargo test` builds it
/// (crate-type staticlib) but leaves it under `deps/` with a hash, so ask
/// cargo to build the library as such, which puts it at
/// `target/<profile>/libhst_ffi.a` (a no-op when it is up to date).
fn static_lib() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| {
        let profile_dir = profile_dir();
        let name = |p: &Path| p.file_name().and_then(|n| n.to_str()).map(str::to_string);
        let profile = match name(&profile_dir).as_deref() {
            Some("debug") => "dev".to_string(),
            Some(other) => other.to_string(),
            None => panic!("no profile directory in {}", profile_dir.display()),
        };
        let parent = profile_dir.parent().expect("target directory");
        // target/<profile>, or target/<triple>/<profile> with --target
        let (target_dir, triple) = if parent.join("CACHEDIR.TAG").is_file() {
            (parent, None)
        } else {
            (parent.parent().expect("target directory"), name(parent))
        };
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| env!("CARGO").to_string());
        let mut build = Command::new(cargo);
        build
            .args(["build", "-p", "hst-ffi", "--lib", "--profile", &profile])
            .arg("--target-dir")
            .arg(target_dir)
            .current_dir(crate_dir());
        if let Some(triple) = triple {
            build.args(["--target", &triple]);
        }
        let status = build.status().expect("run cargo build");
        assert!(status.success(), "cargo build -p hst-ffi failed");
        let lib = profile_dir.join("libhst_ffi.a");
        assert!(lib.is_file(), "{} is missing", lib.display());
        lib
    })
}

/// The system libraries the host static library needs (std), as
/// `rustc --print native-static-libs` lists them.
fn native_libs() -> &'static [&'static str] {
    if cfg!(target_os = "macos") {
        &["-lSystem", "-lc", "-lm"]
    } else {
        &[
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
        ]
    }
}

/// Compiles `examples/c/<name>.c` into `target/<profile>/hst-ffi-c/`.
fn compile(name: &str) -> PathBuf {
    let out_dir = profile_dir().join("hst-ffi-c");
    std::fs::create_dir_all(&out_dir).expect("create the output directory");
    let exe = out_dir.join(format!("{name}-{}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let src = crate_dir().join("examples/c").join(format!("{name}.c"));
    let output = Command::new(&cc)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
        ])
        // no fused multiply-add: the same rounding as the Rust replay
        .arg("-ffp-contract=off")
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg(&src)
        .arg(static_lib())
        .args(native_libs())
        .arg("-o")
        .arg(&exe)
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(
        output.status.success(),
        "{cc} failed on {}:\n{}",
        src.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    exe
}

fn run(exe: &Path, args: &[&str]) -> String {
    let output = Command::new(exe)
        .args(args)
        .output()
        .expect("run the C program");
    assert!(
        output.status.success(),
        "{} exited with {}:\n{}",
        exe.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8 output")
}

/// C's `printf("%.17g", x)`: 17 significant digits, trailing zeros removed,
/// exponent form below 1e-4 and from 1e17 on.
fn g17(x: f64) -> String {
    if x.is_nan() {
        return if x.is_sign_negative() { "-nan" } else { "nan" }.to_string();
    }
    if x.is_infinite() {
        return if x < 0.0 { "-inf" } else { "inf" }.to_string();
    }
    let e = format!("{x:.16e}"); // d.dddddddddddddddde±X, correctly rounded
    let (mantissa, exp) = e.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("exponent");
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if !(-4..17).contains(&exp) {
        let m = trim(format!("{}.{}", &digits[..1], &digits[1..]));
        let es = if exp < 0 { '-' } else { '+' };
        format!("{sign}{m}e{es}{:02}", exp.abs())
    } else if exp >= 0 {
        let point = exp as usize + 1;
        trim(format!("{sign}{}.{}", &digits[..point], &digits[point..]))
    } else {
        let zeros = "0".repeat((-exp - 1) as usize);
        trim(format!("{sign}0.{zeros}{digits}"))
    }
}

#[test]
fn g17_formats_like_printf() {
    for (x, c) in [
        (0.0, "0"),
        (-0.0, "-0"),
        (1.0, "1"),
        (0.25, "0.25"),
        (0.1, "0.10000000000000001"),
        (-0.8, "-0.80000000000000004"),
        (1e-5, "1.0000000000000001e-05"),
        (1.5e-4, "0.00014999999999999999"),
        (123456.0, "123456"),
        (1e17, "1e+17"),
        (12345678901234567.0, "12345678901234568"),
        (f64::NAN, "nan"),
    ] {
        assert_eq!(g17(x), c, "{x:e}");
    }
}

fn status_bits(s: &Status) -> u32 {
    [
        (s.pump_saturated, HST_STATUS_PUMP_SATURATED),
        (s.motor_saturated, HST_STATUS_MOTOR_SATURATED),
        (s.dp_ref_limited, HST_STATUS_DP_REF_LIMITED),
        (s.speed_valid, HST_STATUS_SPEED_VALID),
        (s.rejected != 0, HST_STATUS_REJECTED),
        (s.fault != 0, HST_STATUS_FAULT),
    ]
    .into_iter()
    .filter(|(on, _)| *on)
    .fold(0, |bits, (_, b)| bits | b)
}

/// `examples/c/plant.h` in Rust, operation for operation: the nominal model
/// integrated with Euler steps of one sample (no friction), from rest with
/// the pressure that holds the rolling resistance, the engine at 2000 rpm.
struct Plant {
    p: DriveParams,
    ts: f64,
    counts_per_rev: u32,
    pump_speed: f64,
    alpha_p: f64,
    alpha_m: f64,
    omega: f64,
    theta: f64,
    dp: f64,
}

impl Plant {
    fn at_rest(cfg: &ControllerConfig) -> Self {
        let p = cfg.nominal;
        let alpha_m = 0.8;
        Self {
            p,
            ts: cfg.sample_time_s,
            counts_per_rev: cfg.encoder_counts_per_rev,
            pump_speed: 2000.0 * TAU / 60.0,
            alpha_p: 0.0,
            alpha_m,
            omega: 0.0,
            theta: 0.0,
            dp: p.load_torque_nm / (p.motor_displacement_m3_per_rad * alpha_m),
        }
    }

    /// What the ECU measures, `ripple` Pa added to line A and taken from line B.
    fn measure(&self, ripple: f64) -> Measurements {
        let (p, dp) = (&self.p, self.dp);
        Measurements {
            p_a_pa: p.charge_pressure_pa + if dp > 0.0 { dp } else { 0.0 } + ripple,
            p_b_pa: p.charge_pressure_pa + if dp < 0.0 { -dp } else { 0.0 } - ripple,
            encoder_count: (self.theta / TAU * f64::from(self.counts_per_rev)).floor() as i64
                as i32,
            alpha_p: self.alpha_p,
            alpha_m: self.alpha_m,
            pump_speed_rad_s: self.pump_speed,
        }
    }

    /// Applies the commands `u_p`, `u_m` and holds them over the sample.
    fn step(&mut self, u_p: f64, u_m: f64) {
        let (p, ts) = (&self.p, self.ts);
        let dp_dot = (2.0
            * (p.pump_displacement_m3_per_rad * self.alpha_p * self.pump_speed
                - p.motor_displacement_m3_per_rad * self.alpha_m * self.omega)
            - 2.0 * p.internal_leakage_m3_per_s_pa * self.dp)
            / p.capacitance_m3_per_pa;
        let omega_dot = (p.motor_displacement_m3_per_rad * self.dp * self.alpha_m
            - p.damping_nm_s_per_rad * self.omega
            - p.load_torque_nm)
            / p.inertia_kg_m2;
        self.alpha_p += ts / p.pump_time_constant_s * (u_p - self.alpha_p);
        self.alpha_m += ts / p.motor_time_constant_s * (u_m - self.alpha_m);
        self.theta += ts * self.omega;
        self.omega += ts * omega_dot;
        self.dp += ts * dp_dot;
    }
}

/// The `paper` scenario with what `step.c kalman` selects: the Kalman front
/// end (with hst_config_default's leakage-coefficient walk, 0.0001
/// L/min/bar/√s) and the critically damped torque filter.
const KALMAN: &[&str] = &[
    "controller.estimator=kalman",
    "controller.kalman.leakage_coefficient_walk_l_min_bar_per_sqrt_s=0.0001",
    "controller.pressure_reference.torque_filter=critically-damped",
];

/// `step.c`'s loop through the Rust API, with the `paper` scenario's
/// controller configuration (what `hst_config_default` must give) changed
/// by `sets`.
fn rust_lines(sets: &[&str]) -> Vec<String> {
    const SAMPLES: i32 = 50;
    const FAULT_AT: i32 = 40;
    // what hst_config_default selects, stated: the scenario's own choice may differ
    let cfg = c_default_scenario(sets).controller_config();
    let mut ctrl = DriveController::new(cfg).expect("valid configuration");
    let ts = cfg.sample_time_s;
    let mut plant = Plant::at_rest(&cfg);
    let mut lines = Vec::new();
    for k in 0..SAMPLES {
        let ripple = f64::from((k * 37) % 11 - 5) * 100.0;
        let mut m = plant.measure(ripple);
        if k == FAULT_AT {
            m.p_a_pa = f64::NAN;
        }
        let t = f64::from(k) * ts;
        let a = 2000.0;
        let r = SpeedReference {
            omega_rad_s: a * t * t * t,
            omega_dot: 3.0 * a * t * t,
            omega_ddot: 6.0 * a * t,
            omega_dddot: 6.0 * a,
        };
        let out = ctrl.step(&m, &r);
        lines.push(format!(
            "{k} {} {} {} {} {}",
            g17(out.u_p),
            g17(out.u_m),
            status_bits(&out.status),
            out.status.rejected,
            out.status.fault
        ));
        plant.step(out.u_p, out.u_m);
    }
    lines
}

#[test]
fn c_example_matches_the_rust_controller_bit_for_bit() {
    let exe = compile("step");
    let paper = c_example_matches(&exe, &[], &[]);
    let kalman = c_example_matches(&exe, &["kalman"], KALMAN);
    let _ = std::fs::remove_file(&exe);
    assert_ne!(paper, kalman, "step.c kalman runs another front end");
}

/// `step.c args` prints what [`rust_lines`]`(sets)` gives, and the run is
/// what the example says. Returns the lines.
fn c_example_matches(exe: &Path, args: &[&str], sets: &[&str]) -> Vec<String> {
    let c_out = run(exe, args);
    let c_lines: Vec<&str> = c_out.lines().collect();
    let rust = rust_lines(sets);
    assert_eq!(c_lines.len(), rust.len(), "C printed:\n{c_out}");
    for (c, r) in c_lines.iter().zip(&rust) {
        assert_eq!(*c, r, "C (left) and Rust (right) differ ({args:?})");
    }
    // the run is what the example says: healthy until sample 40, then the
    // line-A fault latched and the commands on their way to the safe state
    let field = |line: &str, i: usize| line.split(' ').nth(i).expect("field").to_string();
    for line in &rust[..40] {
        assert_eq!(field(line, 5), "0", "no fault before sample 40: {line}");
    }
    assert_eq!(
        field(&rust[0], 3).parse::<u32>().unwrap() & HST_STATUS_SPEED_VALID,
        0
    );
    let at = &rust[40];
    let status: u32 = field(at, 3).parse().unwrap();
    assert_ne!(status & HST_STATUS_REJECTED, 0, "{at}");
    assert_ne!(status & HST_STATUS_FAULT, 0, "{at}");
    assert_eq!(field(at, 4), HST_SENSOR_PRESSURE_A.to_string());
    let last = rust.last().unwrap();
    assert_eq!(field(last, 4), "0", "rejected only at sample 40: {last}");
    assert_eq!(
        field(last, 5),
        HST_SENSOR_PRESSURE_A.to_string(),
        "latched: {last}"
    );
    rust
}

/// `drive.c`'s operator at `t_s`: the pedal floored from 0.2 s over 0.3 s,
/// half inching from 1.5 s to 2 s, reverse from 2.5 s, neutral from 4.5 s.
fn drive_operator(t: f64) -> OperatorInput {
    OperatorInput {
        pedal: if t < 0.2 {
            0.0
        } else if t < 0.5 {
            (t - 0.2) / 0.3
        } else {
            1.0
        },
        inching: if (1.5..2.0).contains(&t) { 0.5 } else { 0.0 },
        direction: if t < 2.5 {
            Direction::Forward
        } else if t < 4.5 {
            Direction::Reverse
        } else {
            Direction::Neutral
        },
    }
}

/// `drive.c`'s loop through the Rust API: the `paper` scenario's controller
/// (what `hst_config_default` must give) and its `[operator]` defaults
/// (what `hst_driving_config_default` must give), every 20th sample's line.
fn rust_drive_lines() -> Vec<String> {
    let s = c_default_scenario(&[]);
    let cfg = s.controller_config();
    let p = cfg.nominal;
    let dcfg = s
        .operator
        .clone()
        .unwrap_or_default()
        .to_driving_config(&s.plant, &s.engine.full_load_torque);
    let mut ctrl = DriveController::new(cfg).expect("valid configuration");
    let ts = cfg.sample_time_s;
    let mut driving = DrivingFunctions::try_new(dcfg, p, cfg.u_md, cfg.dp_ref_max_pa, ts, 0.0)
        .expect("valid settings");
    let mut plant = Plant::at_rest(&cfg);
    let (mut omega_hat, mut tau_hat) = (f64::NAN, f64::NAN);
    let mut lines = Vec::new();
    for k in 0..6000 {
        let m = plant.measure(0.0);
        let d = driving.step(
            &drive_operator(f64::from(k) * ts),
            &DriveState {
                pump_speed_rad_s: m.pump_speed_rad_s,
                alpha_p: m.alpha_p,
                omega_rad_s: omega_hat,
                tau_u_hat_nm: tau_hat,
            },
        );
        let out = ctrl.step_capped(&m, &d.reference, d.dp_cap_pa);
        if k % 20 == 0 {
            let bits = [
                (d.status.speed_limited, HST_DRIVING_SPEED_LIMITED),
                (d.status.flow_limited, HST_DRIVING_FLOW_LIMITED),
                (d.status.anti_stall, HST_DRIVING_ANTI_STALL),
                (d.status.ramp_limited, HST_DRIVING_RAMP_LIMITED),
            ];
            let driving_bits = bits.iter().filter(|(on, _)| *on).fold(0, |a, (_, b)| a | b);
            lines.push(format!(
                "{k} {} {} {driving_bits} {} {} {} {}",
                g17(d.reference.omega_rad_s),
                g17(d.dp_cap_pa),
                g17(out.u_p),
                g17(out.u_m),
                status_bits(&out.status),
                out.status.fault
            ));
        }
        (omega_hat, tau_hat) = (out.omega_hat_rad_s, out.disturbance.tau_u_nm);
        plant.step(out.u_p, out.u_m);
    }
    lines
}

/// `drive.c` prints what [`rust_drive_lines`] gives, bit for bit, and the
/// run is what the example says: the reference ramps up forward, the cap is
/// inching's while the operator inches (and holds the pressure reference
/// there), the shuttle brakes the reference through zero to reverse, in
/// neutral it comes back to rest; no fault.
#[test]
fn c_drive_example_matches_the_rust_loop_bit_for_bit() {
    let exe = compile("drive");
    let c_out = run(&exe, &[]);
    let _ = std::fs::remove_file(&exe);
    let rust = rust_drive_lines();
    let c_lines: Vec<&str> = c_out.lines().collect();
    assert_eq!(c_lines.len(), rust.len(), "C printed:\n{c_out}");
    for (c, r) in c_lines.iter().zip(&rust) {
        assert_eq!(*c, r, "C (left) and Rust (right) differ");
    }
    // k omega_ref dp_cap driving_status u_p u_m status fault, every 20 ms
    let rows: Vec<Vec<f64>> = rust
        .iter()
        .map(|l| l.split(' ').map(|x| x.parse().expect("a number")).collect())
        .collect();
    let omega_ref = |t: f64| rows[(t * 50.0).round() as usize][1];
    assert_eq!(omega_ref(0.2), 0.0);
    assert!(omega_ref(1.0) > 10.0 && omega_ref(2.4) > 2.0 * omega_ref(1.0));
    let inching = |r: &[f64]| (1500.0..2000.0).contains(&r[0]);
    for r in &rows {
        let cap = if inching(r) {
            4e7 - 0.5 * (4e7 - 5e6)
        } else {
            4e7
        };
        assert_eq!(r[2], cap, "sample {}", r[0]);
    }
    assert!(rows
        .iter()
        .any(|r| inching(r) && r[6] as u32 & HST_STATUS_DP_REF_LIMITED != 0));
    assert!(omega_ref(4.7) < -5.0, "reverse: {}", omega_ref(4.7));
    assert!(omega_ref(5.98).abs() < 0.1, "at rest: {}", omega_ref(5.98));
    assert!(rows.iter().all(|r| r[7] == 0.0), "no fault");
}

#[test]
fn c_bench_builds_and_runs() {
    let exe = compile("bench");
    for front_end in ["paper", "kalman"] {
        let out = run(&exe, &["2", front_end]);
        print!("{out}");
        assert!(
            out.contains(&format!("{front_end}: ")) && out.contains("ns per hst_controller_step"),
            "{out}"
        );
        assert!(out.contains("faults 0"), "{out}");
        assert!(
            out.contains(&format!(
                "controller state: {} bytes (hst_controller_size), {HST_CONTROLLER_SIZE} provided",
                hst_controller_size()
            )),
            "{out}"
        );
    }
    let _ = std::fs::remove_file(&exe);
}

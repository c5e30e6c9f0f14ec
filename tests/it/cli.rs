//! The `hst` binary end to end: outputs, listing, showing, exit statuses.

use crate::common::{
    assert_exit, assert_figures, assert_input_error, hst, hst_in, hst_ok, hst_text, names, p, read,
    read_json, run_args, run_into, stderr, write,
};
use hst_scenario::ControllerKind;
use std::path::Path;
use std::process::{Command, Stdio};

#[test]
fn run_writes_trace_metrics_scenario_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("leak");
    let stdout = run_into(&out, "paper-leak", &[]);
    assert!(
        stdout.contains("e_omega") && stdout.contains("e_dp"),
        "{stdout}"
    );
    let trace = read(&out.join("trace.csv"));
    let mut lines = trace.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, hst_sim::trace::TRACE_COLUMNS.join(","));
    assert_eq!(lines.count(), 10_001);
    let metrics = read(&out.join("metrics.json"));
    for key in [
        "omega_err_max_rad_s",
        "dp_err_rms_bar",
        "omega_iae",
        "chatter_u_p_per_s",
        "tau_u_err_rms_nm",
    ] {
        assert!(metrics.contains(key), "{key} missing in {metrics}");
    }
    assert_figures(
        &out,
        &[
            "fig5_references",
            "fig6_disturbances",
            "fig7_tracking",
            "fig8_tilt_angles",
            "fig9_extra_leakage",
        ],
    );
    let html = read(&out.join("report.html"));
    assert!(
        html.contains("<svg") && html.contains("dp_err_max_bar") && html.contains("[truth.scale]")
    );
    // the written scenario reruns to the same trace
    let again = dir.path().join("again");
    run_into(&again, p(&out.join("scenario.toml")), &[]);
    assert_eq!(
        std::fs::read(out.join("trace.csv")).unwrap(),
        std::fs::read(again.join("trace.csv")).unwrap()
    );
    // no temporary files left behind
    for name in names(&out) {
        assert!(!name.starts_with('.'), "left over: {name}");
    }
    assert!(!stdout.contains("driving:"), "{stdout}");
    assert!(!out.join("driving.png").exists());
}

#[test]
fn a_run_under_the_driving_functions_prints_their_metrics_and_draws_their_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shuttle");
    let stdout = run_into(&out, "shuttle", &["duration_s=4.0"]);
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("driving:"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let metrics = read_json(&out.join("metrics.json"));
    let top = metrics["vehicle_speed_max_km_h"].as_f64().unwrap();
    assert!(line.contains(&format!("top speed {top:.2} km/h")), "{line}");
    assert_eq!(metrics["stalled"], serde_json::Value::Bool(false));
    assert_figures(&out, &["driving"]);
    let html = read(&out.join("report.html"));
    assert!(
        html.contains("fig-driving"),
        "the report inlines the figure"
    );
}

#[test]
fn list_and_show() {
    let text = hst_text(&["list"]);
    for name in ["paper", "paper-leak", "nominal"] {
        assert!(
            text.lines().any(|l| l.trim_start().starts_with(name)),
            "{text}"
        );
    }
    let kinds = ControllerKind::CLOSED_LOOP
        .into_iter()
        .chain([ControllerKind::OpenLoop]);
    for kind in kinds.map(ControllerKind::name) {
        assert!(
            text.lines().any(|l| l.trim() == kind),
            "{kind} missing in {text}"
        );
    }
    let text = hst_text(&["show", "paper", "--set", "duration_s=3.5"]);
    assert!(text.contains("duration_s = 3.5"));
    assert!(text.contains("[truth.scale]") && text.contains("vehicle_mass_kg = 1.1"));
}

#[test]
fn bad_input_exits_with_status_2_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str, text: &str| p(&write(dir.path(), name, text)).to_string();
    let syntax = file("syntax.toml", "duration_s = 10.0\n[plant\n");
    assert_input_error(&["run", &syntax, "--out", "/nonexistent"], "line 2, column");
    let zero = file("zero.toml", "include = [\"/dev/zero\"]\n");
    assert_input_error(
        &["run", &zero],
        "include `/dev/zero`: not a regular file (a character device)",
    );
    file("secret", "s3cret line\n");
    let includer = file("includer.toml", "include = [\"secret\"]\n");
    assert_input_error(&["run", &includer], "secret: line 1, column 8: expected");
    assert!(!stderr(&hst(&["run", &includer])).contains("s3cret"));
    for (name, text, needle) in [
        (
            "unknown.toml",
            "[plant]\nvehicle_mas_kg = 1.0\n",
            "vehicle_mas_kg",
        ),
        (
            "mass.toml",
            "[plant]\nvehicle_mass_kg = -1.0\n",
            "plant.vehicle_mass_kg",
        ),
    ] {
        assert_input_error(&["run", &file(name, text)], needle);
    }
    for (set, needle) in [
        ("plant.motor_min_displacement=1.2", "motor_min_displacement"),
        ("controller.sample_time_s=0", "controller.sample_time_s"),
        ("controller.sample_time_s=11", "exceeds duration_s"),
        (
            "reference.segments=[{from_s=2.0,to_s=1.0,omega_rad_s=5.0}]",
            "reference.segments[0].to_s",
        ),
        ("novalue", "key=value"),
    ] {
        assert_input_error(&["run", "paper", "--set", set], needle);
    }
    assert_input_error(&["run", "no-such-scenario"], "neither a built-in scenario");
    assert!(!Path::new("/nonexistent").exists());
}

#[test]
fn the_example_cycle_runs_from_its_scenario_file_or_an_override_and_reruns_anywhere() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| p(&dir.path().join(name)).to_string();
    // the cycle beside the scenario file that names it, run from elsewhere
    let file = repo.join("examples/cycles/loader-cycle.toml");
    let stdout = hst_in(dir.path(), &["run", p(&file), "--out", &out("file")]);
    assert!(
        stdout.contains("scenario loader-cycle") && stdout.contains("in 40001 samples"),
        "{stdout}"
    );
    let trace = |name: &str| std::fs::read(dir.path().join(name).join("trace.csv")).unwrap();
    // an override is relative to the current folder
    hst_in(
        repo,
        &[
            "run",
            "paper",
            "--set",
            "reference.csv=examples/cycles/loader-cycle.csv",
            "--set",
            "reference.segments=[]",
            "--set",
            "duration_s=40.0",
            "--out",
            &out("set"),
        ],
    );
    assert_eq!(trace("file"), trace("set"));
    // the scenario.toml it wrote names the cycle absolute: moved, it reruns
    let moved = dir.path().join("moved.toml");
    std::fs::copy(dir.path().join("file/scenario.toml"), &moved).unwrap();
    let written = read(&moved);
    let csv = std::fs::canonicalize(repo.join("examples/cycles/loader-cycle.csv")).unwrap();
    assert!(
        written.contains(&format!(
            "csv = \"{}\"\ncsv_smoothing_s = 0.1\n",
            csv.display()
        )),
        "{written}"
    );
    hst_in(Path::new("/"), &["run", p(&moved), "--out", &out("again")]);
    assert_eq!(trace("file"), trace("again"));
    // a bad cycle is bad input, named by key, file, line and column
    let bad = write(
        dir.path(),
        "bad.csv",
        "t_s,omega_ref_rad_s\n0,0\n0.1,fast\n",
    );
    let set = format!("reference.csv={}", bad.display());
    assert_input_error(
        &[
            "run",
            "paper",
            "--set",
            &set,
            "--set",
            "reference.segments=[]",
        ],
        &format!(
            "paper: `reference.csv`: {}, line 3, column `omega_ref_rad_s`: `fast` is not a number",
            bad.display()
        ),
    );
}

#[test]
fn a_diverging_run_exits_with_status_1_naming_time_and_state() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stall");
    let sets = [
        "controller.kind=open-loop",
        "controller.u_p=[[0.0, 1.0]]",
        "controller.u_m=[[0.0, 0.25]]",
        "initial.alpha_m=0.25",
        "disturbance=[{kind=\"load-torque-step\",at_s=0.0,torque_nm=10000.0}]",
    ];
    let o = hst(&run_args(&out, "nominal", &sets));
    let e = assert_exit(&o, 1, "diverged at t = ");
    assert!(e.contains("Δp = ") && e.contains("ω_M = "), "{e}");
    assert!(!out.join("trace.csv").exists(), "no garbage output");
}

#[test]
fn compare_writes_tables_overlays_and_a_self_contained_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let stdout = hst_text(&[
        "compare",
        "paper",
        "nominal",
        "--controllers",
        "smc-observer,pi-scheduled",
        "--set",
        "duration_s=3.0",
        "--out",
        p(&out),
    ]);
    let csv = read(&out.join("comparison.csv"));
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "scenario,controller,omega_err_max_rad_s,omega_err_rms_rad_s,omega_iae,dp_err_max_bar,dp_err_rms_bar,dp_iae,chatter_u_p_per_s,chatter_u_m_per_s,effort_u_p,effort_u_m,engine_speed_min_rpm,stalled,dp_peak_bar,cycle_time_s,vehicle_jerk_rms_m_s3,engine_energy_kj,hold_creep_m,status"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4);
    assert!(
        rows[0].starts_with("paper,smc-observer,") && rows[3].starts_with("nominal,pi-scheduled,")
    );
    assert!(rows.iter().all(|r| r.ends_with(",ok")));
    let json = read(&out.join("comparison.json"));
    assert!(json.contains("\"controller\": \"pi-scheduled\""));
    for f in [
        "overlay_paper.png",
        "overlay_paper.svg",
        "overlay_nominal.png",
        "overlay_nominal.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let html = read(&out.join("report.html"));
    assert!(
        html.contains("<svg") && html.contains("pi-scheduled") && html.contains("[controller.smc]")
    );
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(
        stdout.contains("smc-observer") && stdout.contains("pi-scheduled"),
        "{stdout}"
    );
}

#[test]
fn tune_writes_a_fragment_that_a_scenario_includes() {
    let dir = tempfile::tempdir().unwrap();
    let gains = dir.path().join("inverse.toml");
    hst_ok(&[
        "tune",
        "paper",
        "--controller",
        "inverse-dynamics",
        "--budget",
        "20",
        "--set",
        "duration_s=2.0",
        "--out",
        p(&gains),
    ]);
    let text = read(&gains);
    assert!(
        text.starts_with("# Tuned gains of `inverse-dynamics`"),
        "{text}"
    );
    assert!(text.contains("kind = \"inverse-dynamics\"") && text.contains("lambda_p_per_s"));
    let scenario = write(
        dir.path(),
        "use.toml",
        "base = \"paper\"\nduration_s = 2.0\ninclude = [\"inverse.toml\"]\n",
    );
    assert!(hst_text(&["show", p(&scenario)]).contains("kind = \"inverse-dynamics\""));
    assert_input_error(
        &["tune", "paper", "--controller", "lqr"],
        "unknown controller `lqr`",
    );
    assert_input_error(
        &[
            "tune",
            "paper",
            "--controller",
            "smc-observer",
            "--budget",
            "3",
        ],
        "too small",
    );
}

/// `hst list | head -1` and the like: the reader closes the pipe before hst
/// has written; hst ends quietly with status 0 instead of panicking.
#[test]
fn a_closed_stdout_ends_quietly() {
    for args in [&["list"][..], &["show", "paper"], &["sweep", "--list"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_hst"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("hst starts");
        drop(child.stdout.take()); // the reader is gone before hst writes
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(o.stderr.is_empty(), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn hst_fmu_writes_an_fmu_or_says_why_not_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // `hst fmu --part PART --scenario nominal`, then `more`, then `--out OUT`
    let fmu = |part: &str, more: &[&str], out: &Path| -> Vec<String> {
        let mut args = vec!["fmu", "--part", part, "--scenario", "nominal"];
        args.extend(more);
        args.extend(["--out", p(out)]);
        args.into_iter().map(String::from).collect()
    };
    let file = dir.path().join("plant.fmu");
    let stdout = hst_text(&fmu("plant", &[], &file));
    assert!(
        stdout.contains("plant of scenario nominal") && stdout.contains("4 inputs, 14 outputs"),
        "{stdout}"
    );
    let bytes = std::fs::read(&file).unwrap();
    assert_eq!(&bytes[..2], b"PK", "a zip");
    let bad = dir.path().join("bad.fmu");
    assert_input_error(
        &fmu("plant", &[], &dir.path().join("x.zip")),
        "ends in .fmu",
    );
    let set = ["--set", "plant.vehicle_mass_kg=-5"];
    assert_input_error(&fmu("controller", &set, &bad), "vehicle_mass_kg");
    let none = dir.path().join("none.so");
    let o = hst(&fmu("closed-loop", &["--library", p(&none)], &bad));
    assert!(
        !o.status.success() && stderr(&o).contains("none.so"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
    // nothing but the one FMU in the folder: no temporary left behind
    assert_eq!(names(dir.path()), ["plant.fmu"]);
}

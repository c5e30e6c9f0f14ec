//! Measured data in: a recorded drive cycle as the reference
//! (`reference.csv`, smoothed: `hst_scenario::cycle`) and open-loop inputs from
//! a file (`controller.inputs_csv`). The cycle runs closed loop and tracks
//! as the built-in plans do, its derivatives are those of what the
//! controller tracks, the governor re-times it, input files are the inline
//! tables bit for bit, paths resolve as includes do, and every bad file or
//! key is an error naming it.

use hst_core::trajectory::SpeedTrajectory;
use hst_scenario::{Scenario, ScenarioError, ScenarioSource};
use hst_sim::error::RunError;
use hst_sim::metrics::metrics;
use hst_sim::runner::run;
use hst_sim::trace::TraceRow;
use hst_testkit::common::{all_finite, invalid_key, run_rows, scenario};
use std::path::{Path, PathBuf};

/// Writes `text` to `dir/name` and returns the path as text.
fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// The plan of the built-in `paper` sampled every 10 ms from 0 to 10 s, as
/// a cycle file (with a column hst does not know).
fn paper_plan_csv(dir: &Path) -> String {
    let paper = scenario("paper", &[]);
    let segments = paper.reference.core_segments();
    let plan = SpeedTrajectory::new(0.0, &segments).unwrap();
    let mut text = String::from("# paper's plan at 100 Hz\nt_s,gear,omega_ref_rad_s\n");
    for i in 0..=1000 {
        let t = f64::from(i) * 0.01;
        text.push_str(&format!("{t},F,{}\n", plan.at(t).omega_rad_s));
    }
    write(dir, "paper-plan.csv", &text)
}

/// `paper` with its plan replaced by the cycle `csv` and `sets`.
fn cycle_scenario(csv: &str, sets: &[&str]) -> Scenario {
    let cycle = format!("reference.csv={}", toml::Value::String(csv.into()));
    let mut all = vec![cycle.as_str(), "reference.segments=[]"];
    all.extend_from_slice(sets);
    scenario("paper", &all)
}

/// The loader cycle shipped in `examples/cycles/`.
fn loader_cycle() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/cycles/loader-cycle.csv")
}

#[test]
fn a_sampled_plan_runs_closed_loop_and_tracks_as_the_built_in_does() {
    let dir = tempfile::tempdir().unwrap();
    let csv = paper_plan_csv(dir.path());
    let built_in = scenario("paper", &[]);
    let sc = cycle_scenario(&csv, &[]);
    let (plan_rows, cycle_rows) = (
        run_rows(&built_in, "paper"),
        run_rows(&sc, "paper on its sampled plan"),
    );
    assert!(all_finite(&cycle_rows));
    let m_plan = metrics(&plan_rows, 0.5, built_in.reference.end_s());
    let m_cycle = metrics(&cycle_rows, 0.5, sc.reference.end_s());
    eprintln!(
        "max|e_ω| {:.4} vs {:.4} rad/s, RMS {:.4} vs {:.4}; max|e_Δp| {:.4} vs {:.4} bar, \
         RMS {:.4} vs {:.4} (cycle vs built-in)",
        m_cycle.omega_err_max_rad_s,
        m_plan.omega_err_max_rad_s,
        m_cycle.omega_err_rms_rad_s,
        m_plan.omega_err_rms_rad_s,
        m_cycle.dp_err_max_bar,
        m_plan.dp_err_max_bar,
        m_cycle.dp_err_rms_bar,
        m_plan.dp_err_rms_bar
    );
    // the errors against what each tracks are of the same order
    assert!(m_cycle.omega_err_max_rad_s < 2.0 * m_plan.omega_err_max_rad_s);
    assert!(m_cycle.omega_err_rms_rad_s < 1.5 * m_plan.omega_err_rms_rad_s);
    assert!(m_cycle.dp_err_max_bar < 1.5 * m_plan.dp_err_max_bar);
    assert!(m_cycle.dp_err_rms_bar < 1.5 * m_plan.dp_err_rms_bar);
    // and what it tracks is the plan, flattened by (7/24) h² |ω̈| at most
    // (h = 0.1 s; the plan's ω̈ peaks at 67 rad/s³ in its second move)
    let largest = |f: &dyn Fn(&TraceRow) -> f64, rows: &[TraceRow]| {
        rows.iter().map(|r| f(r).abs()).fold(0.0, f64::max)
    };
    let ddot = largest(&|r| r.omega_ref_ddot_rad_s3, &plan_rows);
    let apart = plan_rows
        .iter()
        .zip(&cycle_rows)
        .map(|(p, c)| (p.omega_ref_rad_s - c.omega_ref_rad_s).abs())
        .fold(0.0, f64::max);
    let flattening = 7.0 / 24.0 * 0.1 * 0.1 * ddot;
    eprintln!(
        "max |ω_Md,cycle − ω_Md,plan| = {apart:.4} rad/s ((7/24) h² max|ω̈| = {flattening:.4})"
    );
    assert!(
        apart <= 1.02 * flattening && apart > 0.9 * flattening,
        "{apart}"
    );
    // the plan is feasible: never re-timed, its end the last row's
    assert!(cycle_rows.iter().all(|r| r.reference_delay_s == 0.0));
    assert_eq!(sc.reference.end_s(), 10.0);
}

/// The largest |(y_{k+1} − y_k)/T_s − (ẏ_k + ẏ_{k+1})/2| of each of ω, ω̇,
/// ω̈ against the next derivative, and the largest step of ω⃛ between two
/// samples over its largest magnitude.
fn derivative_errors(rows: &[TraceRow]) -> ([f64; 3], f64) {
    let ts = rows[1].t_s - rows[0].t_s;
    let mut worst = [0.0f64; 3];
    let (mut step, mut peak) = (0.0f64, 0.0f64);
    for w in rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let series = [
            (
                a.omega_ref_rad_s,
                b.omega_ref_rad_s,
                a.omega_ref_dot_rad_s2,
                b.omega_ref_dot_rad_s2,
            ),
            (
                a.omega_ref_dot_rad_s2,
                b.omega_ref_dot_rad_s2,
                a.omega_ref_ddot_rad_s3,
                b.omega_ref_ddot_rad_s3,
            ),
            (
                a.omega_ref_ddot_rad_s3,
                b.omega_ref_ddot_rad_s3,
                a.omega_ref_dddot_rad_s4,
                b.omega_ref_dddot_rad_s4,
            ),
        ];
        for (i, (x, y, dx, dy)) in series.into_iter().enumerate() {
            worst[i] = worst[i].max(((y - x) / ts - 0.5 * (dx + dy)).abs());
        }
        step = step.max((b.omega_ref_dddot_rad_s4 - a.omega_ref_dddot_rad_s4).abs());
        peak = peak.max(b.omega_ref_dddot_rad_s4.abs());
    }
    (worst, step / peak)
}

/// The derivatives the controller got along `rows` are those of the
/// reference it tracked: within the trapezoid rule's own error, T_s² y‴/12
/// (5e-5, 6e-4, 8e-3 on the loader cycle), and ω⃛ continuous: no sample
/// moves it by more than 5 % of its range (the rows are 0.1 s apart, 100
/// samples: a kink of ω_lin there would be an impulse).
fn assert_the_derivatives_are_the_references(rows: &[TraceRow], what: &str) {
    let (worst, jerk_step) = derivative_errors(rows);
    eprintln!("{what}: trapezoid errors {worst:?}, largest step of ω⃛ {jerk_step:.4} of its peak");
    assert!(
        worst[0] < 1e-4 && worst[1] < 2e-3 && worst[2] < 0.05,
        "{what}: {worst:?}"
    );
    assert!(jerk_step < 0.05, "{what}: {jerk_step}");
}

#[test]
fn the_controller_gets_the_derivatives_of_the_reference_it_tracks() {
    let sc = cycle_scenario(loader_cycle().to_str().unwrap(), &["duration_s=40.0"]);
    let rows = run_rows(&sc, "loader cycle");
    assert_the_derivatives_are_the_references(&rows, "loader cycle");
    // the re-timed cycle too (a heavy vehicle): λ's derivatives enter
    let heavy = cycle_scenario(
        loader_cycle().to_str().unwrap(),
        &["duration_s=40.0", "plant.vehicle_mass_kg=12000.0"],
    );
    let rows = run_rows(&heavy, "heavy loader cycle");
    assert!(rows.last().unwrap().reference_delay_s > 0.0);
    assert_the_derivatives_are_the_references(&rows, "re-timed");
}

#[test]
fn a_heavy_vehicle_on_a_cycle_is_re_timed_within_the_pressure_limit() {
    let dir = tempfile::tempdir().unwrap();
    let csv = paper_plan_csv(dir.path());
    // twice as heavy, nominal and truth (+10 %): the cycle as recorded
    // needs more than dp_max_bar = 400 bar
    let sc = cycle_scenario(&csv, &["plant.vehicle_mass_kg=12000.0", "duration_s=14.0"]);
    let rows = run_rows(&sc, "heavy on the sampled plan");
    assert!(all_finite(&rows));
    let m = metrics(&rows, sc.metrics.from_s, sc.reference.end_s());
    let dp_max = rows.iter().map(|r| r.dp_bar.abs()).fold(0.0, f64::max);
    eprintln!(
        "arrival delay {:.3} s, max |Δp| {dp_max:.1} bar, max|e_ω| {:.4} rad/s",
        m.arrival_delay_s, m.omega_err_max_rad_s
    );
    assert!(m.arrival_delay_s > 0.5 && m.arrival_delay_s < 3.0, "{m:?}");
    assert!(dp_max <= 402.0, "{dp_max} bar");
    assert!(m.omega_err_max_rad_s <= 0.5, "{m:?}");
    // not re-timed, the pressure reference is held at the limit and ω lags
    let held = cycle_scenario(
        &csv,
        &[
            "plant.vehicle_mass_kg=12000.0",
            "duration_s=14.0",
            "reference.retime=false",
        ],
    );
    let m_held = metrics(&run_rows(&held, "held"), 0.5, held.reference.end_s());
    assert!(m_held.omega_err_max_rad_s > 4.0, "{m_held:?}");
    assert_eq!(m_held.arrival_delay_s, 0.0);
}

#[test]
fn open_loop_inputs_from_a_file_are_the_inline_tables_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let points = [
        (0.0, 0.0, 1.0),
        (0.25, 0.1, 1.0),
        (0.7, 0.45, 0.95),
        (1.0, 0.6, 0.9),
        (1.9, 0.35, 0.8),
        (2.5, 0.3, 0.8),
    ];
    let inline = |col: usize| {
        let list: Vec<String> = points
            .iter()
            .map(|p| format!("[{}, {}]", p.0, [p.1, p.2][col]))
            .collect();
        format!("[{}]", list.join(", "))
    };
    let (u_p, u_m) = (
        format!("controller.u_p={}", inline(0)),
        format!("controller.u_m={}", inline(1)),
    );
    let mut text = String::from("u_m,note,t_s,u_p\n");
    for (t, p, m) in points {
        text.push_str(&format!("{m},x,{t},{p}\n"));
    }
    let csv = write(dir.path(), "inputs.csv", &text);
    let from_file = format!("controller.inputs_csv={}", toml::Value::String(csv));
    let a = run_rows(&scenario("relief", &[&u_p, &u_m]), "inline");
    let b = run_rows(
        &scenario(
            "relief",
            &["controller.u_p=[]", "controller.u_m=[]", &from_file],
        ),
        "from the file",
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let (x, y) = (x.values(), y.values());
        assert!(
            x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{x:?}\n{y:?}"
        );
    }
    // and the file's tables are what is applied
    let at = |t: f64| a.iter().find(|r| r.t_s >= t - 1e-9).unwrap();
    assert!((at(0.7).u_p - 0.45).abs() < 1e-12 && at(0.7).u_m == 0.95);
    assert_eq!((at(2.6).u_p, at(2.6).u_m), (0.3, 0.8));
}

#[test]
fn relative_paths_are_relative_to_the_file_that_names_them_and_stored_absolute() {
    let dir = tempfile::tempdir().unwrap();
    let (sub, shared) = (dir.path().join("study"), dir.path().join("shared"));
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::create_dir_all(&shared).unwrap();
    let csv = std::fs::read_to_string(loader_cycle()).unwrap();
    write(&sub, "cycle.csv", &csv);
    write(&shared, "inputs.csv", "t_s,u_p,u_m\n0,0,1\n1,0.5,1\n");
    // the cycle beside the scenario; the inputs beside the include
    write(
        &shared,
        "open-loop.toml",
        "[controller]\nkind = \"open-loop\"\ninputs_csv = \"inputs.csv\"\n",
    );
    let file = write(
        &sub,
        "study.toml",
        "base = \"paper\"\ninclude = [\"../shared/open-loop.toml\"]\nduration_s = 2.0\n\
         [reference]\ncsv = \"cycle.csv\"\nsegments = []\n",
    );
    let sc = ScenarioSource::file(Path::new(&file))
        .and_then(|s| s.build(&[]))
        .unwrap();
    let absolute = |p: PathBuf| {
        std::fs::canonicalize(p)
            .unwrap()
            .to_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(sc.reference.csv, Some(absolute(sub.join("cycle.csv"))));
    assert_eq!(sc.reference.csv_smoothing_s, Some(0.1));
    let inputs = absolute(sub.join("../shared/inputs.csv"));
    assert!(!inputs.contains(".."), "{inputs}");
    assert_eq!(sc.controller.inputs_csv, Some(inputs));
    // the scenario as written reruns, from anywhere, to the same trace
    let rows = run_rows(&sc, "study");
    let again = ScenarioSource::from_toml(&sc.to_toml(), "scenario.toml", Some(Path::new("/")))
        .and_then(|s| s.build(&[]))
        .unwrap();
    assert_eq!(again, sc);
    let bits = |rows: &[TraceRow]| -> Vec<u64> {
        rows.iter()
            .flat_map(|r| r.values().map(f64::to_bits))
            .collect()
    };
    assert_eq!(bits(&run_rows(&again, "again")), bits(&rows));
    // an override is relative to the current folder (a test's: the crate's)
    let sc = scenario(
        "paper",
        &[
            "reference.csv=../../examples/cycles/loader-cycle.csv",
            "reference.segments=[]",
        ],
    );
    assert_eq!(
        sc.reference.csv,
        Some(absolute(PathBuf::from(
            "../../examples/cycles/loader-cycle.csv"
        )))
    );
}

#[test]
fn a_scenario_changed_in_code_runs_only_once_its_files_are_read_again() {
    let dir = tempfile::tempdir().unwrap();
    let csv = paper_plan_csv(dir.path());
    let mut sc = cycle_scenario(&csv, &["duration_s=1.0"]);
    sc.reference.csv = Some(loader_cycle().to_str().unwrap().to_string());
    match run(&sc) {
        Err(RunError::NotLoaded(e)) => assert!(
            e.to_string().starts_with("`reference.csv` = \"")
                && e.to_string().contains("load_files"),
            "{e}"
        ),
        other => panic!("must be refused: {:?}", other.map(|r| r.1)),
    }
    sc.reference.csv_smoothing_s = Some(0.2);
    sc.load_files("code").unwrap();
    assert_eq!(sc.reference.cycle().unwrap().unwrap().smoothing_s(), 0.2);
    assert!(run(&sc).is_ok());
}

/// A key of the scenario that names a file or sets a rule, with the file's
/// text (`None`: no file is written) and the overrides.
struct Case {
    file: Option<&'static str>,
    sets: &'static [&'static str],
    key: &'static str,
    message: &'static str,
}

/// Every way a cycle or an input file can be wrong: `{file}` in `sets` is
/// the written file's path.
const BAD: &[Case] = &[
    // the keys' rules
    Case { file: Some(GOOD_CYCLE), sets: &["reference.csv={file}"], key: "reference.segments", message: "`reference.segments` = [2 segments]: reference.csv and reference.segments are two plans: give one (reference.segments = [] to run the cycle)" },
    Case { file: None, sets: &["reference.csv_smoothing_s=0.2"], key: "reference.csv_smoothing_s", message: "`reference.csv_smoothing_s` = 0.2: belongs to reference.csv, which is not given" },
    Case { file: Some(GOOD_CYCLE), sets: &["reference.csv={file}", "reference.segments=[]", "reference.csv_smoothing_s=0.0"], key: "reference.csv_smoothing_s", message: "`reference.csv_smoothing_s` = 0: must be a finite number greater than 0" },
    Case { file: Some(GOOD_CYCLE), sets: &["reference.csv={file}", "reference.segments=[]", "reference.csv_smoothing_s=nan"], key: "reference.csv_smoothing_s", message: "= NaN" },
    Case { file: Some(GOOD_CYCLE), sets: &["reference.csv={file}", "reference.segments=[]", "reference.initial_omega_rad_s=5.0"], key: "reference.initial_omega_rad_s", message: "the cycle gives ω_Md from its first row" },
    Case { file: None, sets: &["reference.csv=\"\"", "reference.segments=[]"], key: "reference.csv", message: "`reference.csv` = \"\": must name a CSV file" },
    // the cycle's file
    Case { file: None, sets: &["reference.csv=/nonexistent/cycle.csv", "reference.segments=[]"], key: "reference.csv", message: "`reference.csv`: /nonexistent/cycle.csv: No such file" },
    Case { file: None, sets: &["reference.csv=/tmp", "reference.segments=[]"], key: "reference.csv", message: "`reference.csv`: /tmp: not a regular file (a directory)" },
    Case { file: Some("t_s,omega_rad_s\n0,1\n1,2\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ", line 1, column `omega_ref_rad_s`: missing: a cycle's header names `t_s` and `omega_ref_rad_s`" },
    Case { file: Some("omega_ref_rad_s\n1\n2\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ", line 1, column `t_s`: missing" },
    Case { file: Some("t_s,omega_ref_rad_s\n0,1\n1,abc\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ", line 3, column `omega_ref_rad_s`: `abc` is not a number" },
    Case { file: Some("t_s,omega_ref_rad_s\n0,1\n1,NaN\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ", line 3, column `omega_ref_rad_s`: `NaN` is not a finite number" },
    Case { file: Some("t_s,omega_ref_rad_s\n0,1\n1,2\n0.5,3\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ", line 4, column `t_s`: 0.5 does not come after 1 (line 3): the time must increase strictly" },
    Case { file: Some("t_s,omega_ref_rad_s\n0,1\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ": 1 row: a cycle needs at least 2" },
    Case { file: Some("t_s,omega_ref_rad_s\n"), sets: &["reference.csv={file}", "reference.segments=[]"], key: "reference.csv", message: ": no rows: a cycle needs at least 2" },
    Case { file: Some(GOOD_CYCLE), sets: &["reference.csv={file}", "reference.segments=[]", "duration_s=0.005", "metrics.from_s=0.0", "limits.max_samples=10"], key: "reference.csv", message: ": more than 10 rows, the limit of limits.max_samples" },
    Case { file: Some(GOOD_CYCLE), sets: &["reference.csv={file}", "reference.segments=[]", "duration_s=0.05", "metrics.from_s=0.0", "limits.max_samples=100", "reference.csv_smoothing_s=0.001"], key: "reference.csv", message: ": more than 100 cells of the smoothing, the limit of limits.max_samples" },
    // open-loop inputs
    Case { file: Some(GOOD_INPUTS), sets: &["controller.inputs_csv={file}"], key: "controller.inputs_csv", message: "input tables belong to kind = \"open-loop\"" },
    Case { file: Some(GOOD_INPUTS), sets: &["controller.kind=open-loop", "controller.inputs_csv={file}", "controller.u_p=[[0.0, 0.1]]"], key: "controller.u_p", message: "`controller.u_p` = [...]: controller.inputs_csv gives the input tables: give them inline (controller.u_p, controller.u_m) or in controller.inputs_csv, not both" },
    Case { file: None, sets: &["controller.kind=open-loop"], key: "controller.u_p", message: "open-loop needs at least one [t_s, value] point (or controller.inputs_csv)" },
    Case { file: Some("t_s,u_p\n0,0.1\n"), sets: &["controller.kind=open-loop", "controller.inputs_csv={file}"], key: "controller.inputs_csv", message: ", line 1, column `u_m`: missing: an input file's header names `t_s`, `u_p` and `u_m`" },
    Case { file: Some("t_s,u_p,u_m\n0,0.1,1\n0.1,x,1\n"), sets: &["controller.kind=open-loop", "controller.inputs_csv={file}"], key: "controller.inputs_csv", message: ", line 3, column `u_p`: `x` is not a number" },
    Case { file: Some("t_s,u_p,u_m\n"), sets: &["controller.kind=open-loop", "controller.inputs_csv={file}"], key: "controller.inputs_csv", message: ": no rows: open loop needs at least one [t_s, u_p, u_m]" },
    Case { file: Some(GOOD_INPUTS), sets: &["controller.kind=open-loop", "controller.inputs_csv={file}", "duration_s=0.002", "metrics.from_s=0.0", "limits.max_samples=3"], key: "controller.inputs_csv", message: ": more than 3 rows, the limit of limits.max_samples" },
];

/// A cycle of 11 rows.
const GOOD_CYCLE: &str = "t_s,omega_ref_rad_s\n0,0\n0.1,1\n0.2,2\n0.3,3\n0.4,4\n0.5,5\n0.6,6\n0.7,7\n0.8,8\n0.9,9\n1,10\n";
/// Open-loop inputs of 4 rows.
const GOOD_INPUTS: &str = "t_s,u_p,u_m\n0,0,1\n0.1,0.1,1\n0.2,0.2,1\n0.3,0.3,1\n";

/// The key of a rejected scenario (an invalid value or a bad file), and
/// the whole message.
fn rejected_key(e: &ScenarioError) -> (&str, String) {
    match e {
        ScenarioError::Series { key, .. } => (key, e.to_string()),
        _ => invalid_key(e),
    }
}

#[test]
fn every_bad_cycle_or_input_file_names_the_key_the_file_and_why() {
    let dir = tempfile::tempdir().unwrap();
    for (i, case) in BAD.iter().enumerate() {
        let file = case
            .file
            .map(|text| write(dir.path(), &format!("case-{i}.csv"), text))
            .unwrap_or_default();
        let sets: Vec<String> = case
            .sets
            .iter()
            .map(|s| s.replace("{file}", &file))
            .collect();
        let e = match Scenario::from_toml("base = \"paper\"\n", "test.toml", &sets) {
            Ok(_) => panic!("case {i} must be rejected: {sets:?}"),
            Err(e) => e,
        };
        assert!(e.is_input());
        let (key, text) = rejected_key(&e);
        assert_eq!(key, case.key, "case {i}: {text}");
        assert!(
            text.starts_with(&format!("test.toml: `{}`", case.key)),
            "case {i}: {text}"
        );
        assert!(text.contains(case.message), "case {i}: {text}");
        if !file.is_empty() && matches!(e, ScenarioError::Series { .. }) {
            assert!(text.contains(&format!("`: {file}")), "case {i}: {text}");
        }
    }
}

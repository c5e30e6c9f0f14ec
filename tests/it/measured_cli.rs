//! `hst replay` and `hst fit` on the command line: the folders, the fitted
//! fragment that a scenario includes, and the errors (exit status 2) of a
//! bad log or a bad parameter.

use hst_testkit::rig;

use crate::common::{assert_input_error, hst, hst_ok, hst_text, p, read, read_json, write};

fn rig_log(dir: &std::path::Path) -> std::path::PathBuf {
    let machine = rig::Machine {
        mass_kg: 7200.0,
        ..rig::Machine::reference()
    };
    let (csv, _) = rig::log(
        &machine,
        &rig::Logging {
            duration_s: 6.0,
            interval_s: 2e-3,
            ..rig::Logging::default()
        },
    );
    write(dir, "rig.csv", &csv)
}

#[test]
fn replay_and_fit_write_their_folders_and_the_fit_is_included() {
    let tmp = tempfile::tempdir().unwrap();
    let log = rig_log(tmp.path());
    let out = tmp.path().join("replay");
    let stdout = hst_text(&["replay", p(&log), "--out", p(&out)]);
    assert!(stdout.contains("dp_bar"), "{stdout}");
    for f in [
        "trace.csv",
        "replay.json",
        "scenario.toml",
        "replay_dp_bar.png",
        "replay_omega_m_rad_s.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let nrmse = |out: &std::path::Path| {
        read_json(&out.join("replay.json"))["channels"]["dp_bar"]["nrmse"]
            .as_f64()
            .unwrap()
    };
    let before = nrmse(&out);
    assert!(before > 0.02, "a 20 % heavier vehicle shows: {before}");

    let fit = tmp.path().join("fit");
    hst_ok(&[
        "fit",
        p(&log),
        "--params",
        "plant.vehicle_mass_kg",
        "--out",
        p(&fit),
    ]);
    let fragment = read(&fit.join("fit.toml"));
    assert!(
        fragment.contains("[plant]") && fragment.contains("95 % interval"),
        "{fragment}"
    );
    // a scenario that includes the fragment replays the log better
    let text = "format = 3\nbase = \"nominal\"\ninclude = [\"fit/fit.toml\"]\n";
    let fitted = write(tmp.path(), "fitted.toml", text);
    let again = tmp.path().join("again");
    hst_ok(&[
        "replay",
        p(&log),
        "--scenario",
        p(&fitted),
        "--out",
        p(&again),
    ]);
    let after = nrmse(&again);
    assert!(after < 0.2 * before, "{before} -> {after}");
}

#[test]
fn a_bad_log_or_parameter_is_an_input_error() {
    let tmp = tempfile::tempdir().unwrap();
    // two samples at the same time
    let text = "t_s,u_p,u_m,dp_bar,omega_m_rad_s\n0,0,1,0,0\n0,0,1,0,0\n";
    let bad = write(tmp.path(), "bad.csv", text);
    let log = rig_log(tmp.path());
    for (args, needle) in [
        (
            &["replay", p(&bad)][..],
            "bad.csv, line 3, column `t_s`: 0 does not come after 0",
        ),
        (&["replay", "no-such.csv"], "no-such.csv"),
        (
            &["fit", p(&log), "--params", "plant.nothing"],
            "--params `plant.nothing`: no such numeric key",
        ),
        (
            &["replay", p(&log), "--from-s", "3", "--to-s", "1"],
            "--from-s 3 lies after --to-s 1",
        ),
    ] {
        assert_input_error(args, needle);
    }
    // the output folder holds something else: refused, left as it was
    let mine = tmp.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    let o = hst(&["replay", p(&log), "--out", p(&mine)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(mine.join("notes.txt").is_file());
}

//! Golden outputs: every file that `hst run`, `compare`, `sweep` and `merge`
//! write for the built-in scenarios and specs, and what `list`, `show` and
//! `sweep --show-run` print, hashed (SHA-256) and compared with
//! `tests/golden/outputs.txt`. A refactoring must leave every byte as it
//! was; a change that is meant to move an output regenerates the file with
//! `HST_UPDATE_GOLDEN=1 cargo test --release --test it golden` and says why in
//! its commit.
//!
//! `tests/golden/*-scenario.toml` are `scenario.toml` files written by an
//! earlier release (scenario format 1: the paper's front end): they must
//! still run and reproduce their trace, that of the built-in with what
//! format 1 meant (`defaults_of_format(1)`: the paper's front end, the
//! first-order torque filter, no pressure priority, the gains of then).

use crate::common::hst_ok as hst;
use hst_scenario::defaults_of_format;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Every file in `dir` (not recursive: the outputs are flat), by name.
fn hash_dir(label: &str, dir: &Path, into: &mut BTreeMap<String, String>) {
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().to_string_lossy().into_owned();
        assert!(entry.file_type().unwrap().is_file(), "{label}/{name}");
        into.insert(
            format!("{label}/{name}"),
            hex(&std::fs::read(entry.path()).unwrap()),
        );
        n += 1;
    }
    assert!(n > 0, "{label}: no files in {}", dir.display());
}

fn golden_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/outputs.txt")
}

const SCENARIOS: [&str; 5] = ["paper", "paper-leak", "nominal", "paper-two-line", "relief"];
const VARIANTS: [(&str, &[&str]); 4] = [
    ("paper-sign", &["--set", "controller.smc.switching=sign"]),
    (
        "paper-difference",
        &["--set", "controller.speed_estimator.method=difference"],
    ),
    ("paper-dopri5", &["--set", "integrator.method=dopri5"]),
    ("paper-pi", &["--set", "controller.kind=pi-scheduled"]),
];
const SWEEPS: [&str; 5] = [
    "paper-box-smc-observer",
    "paper-box-smc",
    "paper-box-inverse-dynamics",
    "paper-box-super-twisting",
    "paper-box-pi-scheduled",
];

#[test]
fn outputs_are_the_golden_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let p = |d: &Path| d.to_str().unwrap().to_string();
    let mut got = BTreeMap::new();

    got.insert("list/stdout".into(), hex(&hst(&["list"])));
    got.insert("sweep-list/stdout".into(), hex(&hst(&["sweep", "--list"])));
    for name in SCENARIOS {
        got.insert(format!("show-{name}/stdout"), hex(&hst(&["show", name])));
        let out = tmp.path().join(format!("run-{name}"));
        hst(&["run", name, "--out", &p(&out)]);
        hash_dir(&format!("run-{name}"), &out, &mut got);
    }
    for (label, args) in VARIANTS {
        let out = tmp.path().join(format!("run-{label}"));
        let mut a = vec!["run", "paper", "--out"];
        let o = p(&out);
        a.push(&o);
        a.extend_from_slice(args);
        hst(&a);
        hash_dir(&format!("run-{label}"), &out, &mut got);
    }
    // scenario.toml files written by an earlier release (no `format`) still
    // run, to the trace of the built-in with what format 1 meant
    for name in ["paper", "paper-two-line"] {
        let file = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("tests/golden/{name}-scenario.toml"));
        let out = tmp.path().join(format!("rerun-{name}"));
        hst(&["run", &p(&file), "--out", &p(&out)]);
        let rerun = std::fs::read(out.join("trace.csv")).unwrap();
        let label = format!("run-{name}-paper-front-end");
        let then = tmp.path().join(&label);
        let then_dir = p(&then);
        let mut args = vec!["run", name, "--out", &then_dir];
        let format_1 = defaults_of_format(1);
        for set in &format_1 {
            args.extend(["--set", set]);
        }
        hst(&args);
        hash_dir(&label, &then, &mut got);
        assert_eq!(
            hex(&rerun),
            got[&format!("{label}/trace.csv")],
            "tests/golden/{name}-scenario.toml does not reproduce the trace of `hst run {name}` \
             with the paper's front end"
        );
    }

    let out = tmp.path().join("compare");
    hst(&["compare", "--out", &p(&out)]);
    hash_dir("compare", &out, &mut got);

    for spec in SWEEPS {
        let out = tmp.path().join(format!("sweep-{spec}"));
        hst(&["sweep", spec, "--out", &p(&out)]);
        hash_dir(&format!("sweep-{spec}"), &out, &mut got);
        got.insert(
            format!("sweep-{spec}-show-run-17/stdout"),
            hex(&hst(&["sweep", spec, "--show-run", "17"])),
        );
    }
    // two shards merged: the unsharded campaign's files, byte for byte
    let spec = "paper-box-smc";
    let shards: Vec<String> = (1..=2)
        .map(|k| {
            let out = tmp.path().join(format!("shard-{k}"));
            hst(&[
                "sweep",
                spec,
                "--shard",
                &format!("{k}/2"),
                "--threads",
                "1",
                "--out",
                &p(&out),
            ]);
            hash_dir(&format!("sweep-{spec}-shard-{k}-of-2"), &out, &mut got);
            p(&out)
        })
        .collect();
    let merged = tmp.path().join("merged");
    hst(&["merge", "--out", &p(&merged), &shards[0], &shards[1]]);
    let mut merged_hashes = BTreeMap::new();
    hash_dir("m", &merged, &mut merged_hashes);
    for (k, v) in &merged_hashes {
        let file = k.trim_start_matches("m/");
        assert_eq!(
            Some(v),
            got.get(&format!("sweep-{spec}/{file}")),
            "merged {file} differs from the unsharded campaign's"
        );
    }

    let text: String = got.iter().map(|(k, v)| format!("{v}  {k}\n")).collect();
    if std::env::var_os("HST_UPDATE_GOLDEN").is_some() {
        std::fs::write(golden_file(), &text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(golden_file()).expect(
        "tests/golden/outputs.txt (HST_UPDATE_GOLDEN=1 cargo test --release --test it golden writes it)",
    );
    let want: BTreeMap<&str, &str> = want
        .lines()
        .filter_map(|l| l.split_once("  ").map(|(h, k)| (k, h)))
        .collect();
    let mut differ = Vec::new();
    for (k, v) in &got {
        match want.get(k.as_str()) {
            Some(w) if *w == v => {}
            Some(_) => differ.push(format!("changed: {k}")),
            None => differ.push(format!("new: {k}")),
        }
    }
    for k in want.keys() {
        if !got.contains_key(*k) {
            differ.push(format!("missing: {k}"));
        }
    }
    assert!(
        differ.is_empty(),
        "{} outputs differ from tests/golden/outputs.txt:\n{}",
        differ.len(),
        differ.join("\n")
    );
}

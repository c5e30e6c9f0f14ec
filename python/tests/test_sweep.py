"""sweep: a campaign's runs as the rows of `hst sweep`'s runs.csv."""

import csv
import math
import struct
import subprocess

import numpy as np
import pytest

import hst_drive

SPEC = """
description = "a small box for the tests"
scenario = "paper"
controller = "smc"
runs = 6
seed = 3
set = ["duration_s=1.0", "metrics.from_s=0.2"]

[vary]
"truth.scale.vehicle_mass_kg" = { uniform = [0.9, 1.3] }
"truth.scale.internal_leakage_m3_per_s_pa" = { log_uniform = [0.5, 3.0] }

[bounds]
omega_err_max_rad_s = 0.5
"""


def bits(x):
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def test_the_runs_are_the_clis_runs_csv(hst_bin, tmp_path):
    spec = tmp_path / "box.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    done = subprocess.run([hst_bin, "sweep", str(spec), "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with open(out / "runs.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    campaign = hst_drive.sweep(spec, threads=2)
    assert campaign.name == "box"
    assert list(campaign.runs) == header[:-1]
    assert len(data) == 6
    for j, column in enumerate(header[:-1]):
        got = campaign.runs[column]
        want = [r[j] for r in data]
        if column in ("status", "error"):
            assert got == want, column
        elif column in ("index", "seed"):
            assert got.dtype == np.uint64 and [int(v) for v in got] == [int(v) for v in want]
        else:
            assert got.dtype == np.float64
            assert [bits(v) for v in got] == [bits(float(w)) if w else bits(math.nan) for w in want], column


def test_the_same_runs_whatever_the_threads_and_as_text():
    one = hst_drive.sweep(SPEC, threads=1)
    two = hst_drive.sweep(SPEC, threads=2)
    assert one.name == "sweep"
    for k, v in one.runs.items():
        if isinstance(v, list):
            assert v == two.runs[k]
        else:
            np.testing.assert_array_equal(v, two.runs[k])
    pd = pytest.importorskip("pandas")
    frame = one.to_pandas()
    assert isinstance(frame, pd.DataFrame) and len(frame) == 6


def test_bad_specs_and_threads():
    with pytest.raises(hst_drive.ScenarioError, match="neither a built-in sweep"):
        hst_drive.sweep("no-such-sweep")
    with pytest.raises(hst_drive.ScenarioError):
        hst_drive.sweep(SPEC.replace('scenario = "paper"', 'scenario = "nope"'))
    with pytest.raises(ValueError, match="threads = 0"):
        hst_drive.sweep(SPEC, threads=0)
    with pytest.raises(ValueError, match="more than the 1000000"):
        hst_drive.sweep(SPEC.replace("runs = 6", "runs = 2000000"))

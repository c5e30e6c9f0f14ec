"""compare: controllers on scenarios as `hst compare` runs them."""

import json
import struct
import subprocess

import numpy as np
import pytest

import hst_drive


def bits(x):
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def test_the_rows_are_the_clis_comparison_json(hst_bin, tmp_path):
    out = tmp_path / "cmp"
    done = subprocess.run(
        [hst_bin, "compare", "paper", "nominal", "--controllers", "smc,pi-scheduled",
         "--set", "duration_s=2.0", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    want = json.loads((out / "comparison.json").read_text())
    got = hst_drive.compare(["paper", "nominal"], ["smc", "pi-scheduled"], set={"duration_s": 2.0})
    assert len(got) == len(want) == 4
    for g, w in zip(got, want):
        # comparison.json's keys are sorted; the dict has comparison.csv's order
        assert set(g) == set(w) | {"trace", "scenario_toml"}
        assert list(g)[:2] == ["scenario", "controller"] and list(g)[-3] == "status"
        for k, v in w.items():
            if isinstance(v, float):
                assert bits(g[k]) == bits(v), k
            else:
                assert g[k] == v, k
        assert len(g["trace"]["t_s"]) == 2001
    # a compared run is the run of its scenario with the kind's shipped gains
    alone = hst_drive.run('base = "paper"\ninclude = ["gains:smc"]\n[controller]\nkind = "smc"\n',
                          set={"duration_s": 2.0})
    np.testing.assert_array_equal(alone.trace["u_p"], got[0]["trace"]["u_p"])


def test_bad_input_is_a_scenario_error():
    with pytest.raises(hst_drive.ScenarioError, match="unknown controller `fuzzy`"):
        hst_drive.compare(["paper"], ["fuzzy"])
    with pytest.raises(hst_drive.ScenarioError, match="open-loop is not a controller"):
        hst_drive.compare(["paper"], ["open-loop"])
    with pytest.raises(hst_drive.ScenarioError, match="no scenario to compare"):
        hst_drive.compare([], ["smc"])


def test_ctrl_c_interrupts_a_long_comparison(interrupted_after):
    # two runs of 300 s at 100 substeps in parallel: some 8 s of computing
    seconds = interrupted_after(
        'hst_drive.compare(["paper"], ["pi-scheduled", "smc"], '
        'set={"duration_s": 300.0, "integrator.substeps": 100})'
    )
    assert seconds < 1.0, seconds

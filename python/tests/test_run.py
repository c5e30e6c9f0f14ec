"""list_scenarios, show, run and their errors, against the `hst` binary."""

import csv
import json
import os
import pathlib
import struct
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import hst_drive


def bits(x):
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def cli(hst_bin, *args, cwd=None):
    return subprocess.run(
        [hst_bin, *args], capture_output=True, text=True, cwd=cwd, check=False
    )


def test_list_scenarios_are_the_builtins():
    names = hst_drive.list_scenarios()
    assert names[0] == "paper"
    assert {"paper", "paper-leak", "nominal", "paper-two-line", "relief"} <= set(names)


def test_show_is_the_clis_show(hst_bin):
    for args, kwargs in [(["paper"], {}), (["nominal", "--set", "duration_s=2.5"], {"duration_s": 2.5})]:
        out = cli(hst_bin, "show", *args)
        assert out.returncode == 0, out.stderr
        assert hst_drive.show(args[0], set=kwargs or None) == out.stdout


@pytest.mark.parametrize(
    "name, sets",
    [
        ("paper", {}),
        ("paper-two-line", {"duration_s": 1.5}),
        ("paper-leak", {"duration_s": 5.0, "controller.kind": "pi-scheduled"}),
    ],
)
def test_run_is_the_clis_run_bit_for_bit(hst_bin, tmp_path, name, sets):
    out_dir = tmp_path / "out"
    args = ["run", name, "--out", str(out_dir)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    done = cli(hst_bin, *args)
    assert done.returncode == 0, done.stderr
    run = hst_drive.run(name, set=sets)
    with open(out_dir / "trace.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == hst_drive.TRACE_COLUMNS
    assert list(run.trace) == hst_drive.TRACE_COLUMNS
    data = rows[1:]
    for j, column in enumerate(rows[0]):
        got = run.trace[column]
        assert got.dtype == np.float64 and got.ndim == 1 and len(got) == len(data)
        want = [bits(float(r[j])) for r in data]
        assert [bits(v) for v in got] == want, column
    with open(out_dir / "metrics.json") as f:
        metrics = json.load(f)
    assert list(run.metrics) == list(metrics)
    assert [bits(v) for v in run.metrics.values()] == [bits(v) for v in metrics.values()]
    assert run.metrics["stalled"] is False and metrics["stalled"] is False
    assert run.scenario == (out_dir / "scenario.toml").read_text()
    assert run.stats["samples"] == len(data)


def test_a_scenario_as_a_path_or_as_toml_text(tmp_path):
    text = 'base = "paper"\nduration_s = 0.75\n'
    path = tmp_path / "short.toml"
    path.write_text(text)
    by_path = hst_drive.run(path)
    by_str = hst_drive.run(str(path))
    by_text = hst_drive.run(text)
    by_set = hst_drive.run("paper", set={"duration_s": 0.75})
    assert by_path.name == "short" and by_text.name == "scenario"
    assert len(by_text.trace["t_s"]) == 751
    for r in (by_str, by_text, by_set):
        for c in hst_drive.TRACE_COLUMNS:
            np.testing.assert_array_equal(r.trace[c], by_path.trace[c])


def test_override_values_are_written_as_toml():
    r = hst_drive.run(
        "paper",
        set={
            "duration_s": 0.75,
            "sensors.seed": 7,
            "reference.retime": False,
            "controller.kind": "smc",
            "integrator.method": '"rk4"',
        },
    )
    assert len(r.trace["t_s"]) == 751
    assert "seed = 7" in r.scenario and "retime = false" in r.scenario
    assert 'kind = "smc"' in r.scenario


def test_bad_input_is_a_scenario_error_worded_as_the_cli(hst_bin):
    cases = [
        ("nope", {}, ["run", "nope"]),
        ("paper", {"controller.sample_time_s": -1}, ["run", "paper", "--set", "controller.sample_time_s=-1"]),
        ("paper", {"truth.scale.leak": 2.0}, ["run", "paper", "--set", "truth.scale.leak=2.0"]),
        ("paper", {"a..b": 1}, ["run", "paper", "--set", "a..b=1"]),
        ("duration_s = [", {}, None),
    ]
    for scenario, sets, args in cases:
        with pytest.raises(hst_drive.ScenarioError) as e:
            hst_drive.run(scenario, set=sets)
        assert isinstance(e.value, ValueError)
        if args is not None:
            done = cli(hst_bin, *args)
            assert done.returncode == 2
            assert done.stderr == f"error: {e.value}\n"
    with pytest.raises(hst_drive.ScenarioError, match="override `duration_s`"):
        hst_drive.run("paper", set={"duration_s": object()})


DIVERGING = {
    "controller.kind": "open-loop",
    "controller.u_p": "[[0.0, 1.0]]",
    "controller.u_m": "[[0.0, 0.25]]",
    "disturbance": '[{kind="load-torque-step",at_s=0.0,torque_nm=10000.0}]',
    "initial.alpha_m": 0.25,
}


def test_a_diverged_run_is_a_simulation_error_with_time_and_state(hst_bin, tmp_path):
    with pytest.raises(hst_drive.SimulationError) as e:
        hst_drive.run("nominal", set=DIVERGING)
    err = e.value
    assert "t = " in str(err) and "Δp = " in str(err) and "relief" in str(err)
    assert 0.0 < err.t_s < 1.0 and err.dp_bar > 450.0
    assert "relief" in err.reason
    assert isinstance(err.omega_rad_s, float) and isinstance(err.alpha_p, float)
    args = ["run", "nominal", "--out", str(tmp_path / "o")]
    for k, v in DIVERGING.items():
        args += ["--set", f"{k}={v}"]
    done = cli(hst_bin, *args)
    assert done.returncode == 1
    assert done.stderr == f"error: {err}\n"


def test_to_pandas():
    pd = pytest.importorskip("pandas")
    r = hst_drive.run("paper", set={"duration_s": 0.75})
    frame = r.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert frame.index.name == "t_s" and list(frame.columns) == hst_drive.TRACE_COLUMNS[1:]
    np.testing.assert_array_equal(frame["omega_rad_s"].to_numpy(), r.trace["omega_rad_s"])


def test_the_gil_is_released_while_it_runs():
    done = threading.Event()
    result = {}

    def work():
        # 100 RK4 substeps: some 0.3 s of computing
        result["run"] = hst_drive.run(
            "paper", set={"duration_s": 20.0, "integrator.substeps": 100}
        )
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert len(result["run"].trace["t_s"]) == 20001
    # with the GIL held for the whole run, this thread would not tick at all
    assert ticks > 20, ticks


def test_ctrl_c_interrupts_a_long_run():
    script = textwrap.dedent(
        """
        import os, signal, threading, time, hst_drive
        # Python's own Ctrl-C handler, also where SIGINT was inherited
        # ignored (a CI job started in the background, say)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        t0 = time.monotonic()
        try:
            hst_drive.run("paper", set={"duration_s": 300.0, "integrator.substeps": 100})
            print("finished after", time.monotonic() - t0)
        except KeyboardInterrupt:
            print("interrupted after", time.monotonic() - t0)
        """
    )
    t0 = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60
    )
    elapsed = time.monotonic() - t0
    assert done.returncode == 0, done.stderr
    assert "interrupted after" in done.stdout
    # the whole run would take some 4 s, 10000 samples some 0.13 s
    assert float(done.stdout.split()[-1]) < 1.5, done.stdout
    assert elapsed < 10.0

"""fit: plant keys fitted to a log as `hst fit` fits them."""

import csv
import json
import struct
import subprocess

import pytest

import hst_drive

LOG_COLUMNS = ["t_s", "u_p", "u_m", "alpha_p", "alpha_m", "p_a_bar", "p_b_bar", "omega_rad_s"]


def bits(x):
    """The float's bits; None (a JSON null) stays None."""
    return None if x is None else struct.unpack("<q", struct.pack("<d", float(x)))[0]


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """A log of a machine 20 % heavier than the reference vehicle: a run of
    hst with its truth scaled, written with the log's column names."""
    run = hst_drive.run("paper", set={"duration_s": 3.0, "truth.scale.vehicle_mass_kg": 1.2,
                                      "sensors.pressure_noise_std_bar": 0.0})
    path = tmp_path_factory.mktemp("log") / "heavy.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([c if c != "omega_rad_s" else "omega_m_rad_s" for c in LOG_COLUMNS])
        for row in zip(*(run.trace[c] for c in LOG_COLUMNS)):
            w.writerow([repr(float(v)) for v in row])
    return path


def test_the_fit_is_the_clis_fit_json(hst_bin, log, tmp_path):
    out = tmp_path / "fit"
    done = subprocess.run(
        [hst_bin, "fit", str(log), "--scenario", "paper", "--drive", "commands",
         "--params", "plant.vehicle_mass_kg", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    want = json.loads((out / "fit.json").read_text())
    got = hst_drive.fit(log, "paper", "plant.vehicle_mass_kg", drive="commands")
    for k in want:
        if k == "fit_time_s":
            continue
        if k == "params":
            for g, w in zip(got["params"], want["params"]):
                assert g["key"] == w["key"]
                for f in ("start", "lower", "upper", "value", "standard_error"):
                    assert bits(g[f]) == bits(w[f]), f
        elif k in ("nrmse_before", "nrmse_after"):
            assert {c: bits(v) for c, v in got[k].items()} == {c: bits(v) for c, v in want[k].items()}
        else:
            assert got[k] == want[k], k
    # paper's truth scaled the mass by 1.2 here (its actuators stay 2x
    # faster than its [plant] says): the fit moves the mass towards it
    p = got["params"][0]
    truth = 1.2 * p["start"]
    assert abs(p["value"] - truth) < abs(p["start"] - truth)
    (override,) = got["overrides"]
    key, value = override.split("=")
    assert key == "plant.vehicle_mass_kg" and bits(float(value)) == bits(p["value"])
    assert "vehicle_mass_kg" in got["scenario"]


def test_bad_fits_are_errors(log):
    with pytest.raises(hst_drive.ScenarioError, match="nope"):
        hst_drive.fit(log, "paper", "plant.nope")
    with pytest.raises(hst_drive.ScenarioError):
        hst_drive.fit(log.parent / "missing.csv", "paper", "plant.vehicle_mass_kg")
    with pytest.raises(hst_drive.ScenarioError, match="segments 0"):
        hst_drive.fit(log, "paper", "plant.vehicle_mass_kg", segments=0)
    with pytest.raises(ValueError, match="drive"):
        hst_drive.fit(log, "paper", "plant.vehicle_mass_kg", drive="wishes")


def test_ctrl_c_interrupts_a_long_fit(interrupted_after, tmp_path):
    # a log of 60 s and three keys: many simulations of 60 000 rows
    log = tmp_path / "long.csv"
    setup = "\n".join([
        "import csv",
        'run = hst_drive.run("paper", set={"duration_s": 60.0, '
        '"truth.scale.vehicle_mass_kg": 1.2, "sensors.pressure_noise_std_bar": 0.0})',
        f"cols = {LOG_COLUMNS!r}",
        f"with open({str(log)!r}, 'w', newline='') as f:",
        "    w = csv.writer(f)",
        "    w.writerow([c if c != 'omega_rad_s' else 'omega_m_rad_s' for c in cols])",
        "    for row in zip(*(run.trace[c] for c in cols)):",
        "        w.writerow([repr(float(v)) for v in row])",
    ])
    seconds = interrupted_after(
        f'hst_drive.fit({str(log)!r}, "paper", "plant.vehicle_mass_kg,plant.bulk_modulus_bar,'
        'plant.motor_friction_nm", drive="commands")',
        setup=setup,
        delay_s=0.5,
    )
    assert seconds < 1.0, seconds

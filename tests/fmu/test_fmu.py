"""The FMUs of `hst fmu` in FMPy: valid, runnable, and the same numbers as
`hst run` when the plant and the controller FMU are connected by name."""

import math

import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

from conftest import Slave  # noqa: E402

PARTS = ["plant", "controller", "closed-loop"]
# the trace columns a plant + controller pair gives: plant's true values and
# the controller's commands, with the FMU output that holds each (of the
# column's name but for the tilt angles)
PLANT_OUTPUTS = ["omega_rad_s", "dp_bar", "p_a_bar", "p_b_bar", "omega_p_rad_s"]
CONTROLLER_OUTPUTS = ["u_p", "u_m", "dp_ref_bar", "omega_ref_rad_s", "omega_meas_rad_s", "tau_u_hat_nm"]
PAIR_COLUMNS = {
    **{c: ("plant", c) for c in PLANT_OUTPUTS},
    "alpha_p": ("plant", "alpha_p_true"),
    "alpha_m": ("plant", "alpha_m_true"),
    **{c: ("controller", c) for c in CONTROLLER_OUTPUTS},
}
MEASUREMENTS = ["p_a_pa", "p_b_pa", "encoder_count", "alpha_p", "alpha_m", "pump_speed_rad_s"]


def close_to(a, b, rel=1e-9):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-6)


@pytest.mark.parametrize("scenario", ["nominal", "paper", "paper-two-line"])
@pytest.mark.parametrize("part", PARTS)
def test_every_fmu_is_valid_and_runs_in_fmpy(export, part, scenario):
    path = export(part, scenario)
    assert validate_fmu(str(path)) == []
    result = fmpy.simulate_fmu(str(path), stop_time=0.2)
    assert len(result) == 201
    names = result.dtype.names[1:]
    assert names, "no outputs recorded"
    if part == "controller":
        # alone, its inputs held at their start values: the pump does not
        # follow its command, the supervision latches a fault, the commands
        # ramp to the safe state (its estimates are then NaN: none)
        assert result["fault"][-1] != 0
        names = ["u_p", "u_m"]
    for n in names:
        assert all(math.isfinite(float(x)) for x in result[n]), n


def operator_at(trace, k):
    """The operator's inputs of row k of a trace, as the FMUs take them."""
    return {
        "operator_pedal": trace["pedal"][k],
        "operator_direction": int(trace["direction"][k]),
        "operator_inching": trace["inching"][k],
    }


def connected(export, slave, scenario, seconds, *sets, operator=None):
    """The plant and the controller FMU of `scenario`, connected by equal
    names at the controller's sample time by a master loop: the rows. With
    `operator` (a trace), the master gives the controller the operator's
    inputs of each row (`operator_from_inputs`)."""
    plant = slave(export("plant", scenario, *sets), "plant")
    ctrl = slave(export("controller", scenario, *sets), "controller")
    plant.init()
    if operator is None:
        ctrl.init()
    else:
        ctrl.init(operator_from_inputs=True, **operator_at(operator, 0))
    h = ctrl.vars["controller.sample_time_s"].start
    h = float(h)
    rows = []
    n = round(seconds / h)
    for k in range(n + 1):
        t = k * h
        ctrl.set(**dict(zip(MEASUREMENTS, plant.get(*MEASUREMENTS))))
        if operator is not None:
            ctrl.set(**operator_at(operator, k))
        u_p, u_m = ctrl.get("u_p", "u_m")
        row = {}
        for column, (part, name) in PAIR_COLUMNS.items():
            row[column] = (plant if part == "plant" else ctrl).get(name)[0]
        rows.append(row)
        if k == n:
            break
        plant.set(u_p=u_p, u_m=u_m)
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    plant.close()
    ctrl.close()
    return rows


@pytest.mark.parametrize(
    "scenario,sets",
    [
        ("nominal", ()),
        ("paper", ()),
        ("paper", ("sensors.seed=7",)),
        ("paper-leak", ()),
        ("paper-two-line", ("duration_s=3.0",)),
        # the driving functions inside the controller FMU
        ("nominal", ("duration_s=6.0", "operator={pedal=[[0.0,0.0],[0.5,1.0]], direction=[[0.0,1.0],[3.0,-1.0]]}")),
    ],
)
def test_plant_and_controller_connected_by_name_are_hst_run(export, slave, hst_trace, scenario, sets):
    trace = hst_trace(scenario, *sets)
    seconds = trace["t_s"][-1]
    rows = connected(export, slave, scenario, seconds, *sets)
    assert len(rows) == len(trace["t_s"])
    worst = 0.0
    for k, row in enumerate(rows):
        for column, value in row.items():
            want = trace[column][k]
            # trace.csv prints 17 significant digits: equal to the last bit
            assert close_to(value, want), f"{scenario} {column} at {trace['t_s'][k]}: {value} vs {want}"
            worst = max(worst, abs(value - want) / max(abs(want), 1e-6))
    print(f"{scenario}: largest relative difference {worst:.2e}")


@pytest.mark.parametrize("scenario", ["nominal", "paper", "paper-leak"])
def test_the_closed_loop_fmu_is_hst_run(export, slave, hst_trace, scenario):
    trace = hst_trace(scenario)
    fmu = slave(export("closed-loop", scenario))
    fmu.init()
    columns = [c for c in trace if c != "t_s"]
    h = 0.001
    for k, t in enumerate(trace["t_s"]):
        values = fmu.get(*columns)
        for c, v in zip(columns, values):
            assert close_to(float(v), trace[c][k]), f"{scenario} {c} at {t}: {v} vs {trace[c][k]}"
        if k + 1 < len(trace["t_s"]):
            fmu.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    fmu.close()


def test_the_operator_from_the_master_is_the_scenarios_operator(export, slave, hst_trace):
    """`operator_from_inputs`: the master gives the pedals and the lever
    (here those `hst run` read from the built-in shuttle's tables, which the
    trace holds) and the FMUs drive exactly as `hst run` does."""
    trace = hst_trace("shuttle", "duration_s=10.0")
    # the controller FMU under a plant FMU
    rows = connected(export, slave, "shuttle", 10.0, "duration_s=10.0", operator=trace)
    for k, row in enumerate(rows):
        for column, value in row.items():
            assert close_to(value, trace[column][k]), f"{column} at {trace['t_s'][k]}"
    # the closed loop
    fmu = slave(export("closed-loop", "shuttle", "duration_s=10.0"))
    fmu.init(operator_from_inputs=True, **operator_at(trace, 0))
    columns = ["omega_rad_s", "dp_bar", "omega_ref_rad_s", "pedal", "direction", "vehicle_speed_km_h"]
    for k, t in enumerate(trace["t_s"]):
        for c, v in zip(columns, fmu.get(*columns)):
            assert close_to(float(v), trace[c][k]), f"{c} at {t}: {v} vs {trace[c][k]}"
        if k + 1 < len(trace["t_s"]):
            fmu.set(**operator_at(trace, k + 1))
            fmu.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
    # the lever to neutral from the master: the drive stops the vehicle
    fmu2 = slave(export("closed-loop", "shuttle", "duration_s=10.0"), "second")
    fmu2.init(operator_from_inputs=True, operator_pedal=1.0, operator_direction=1, operator_inching=0.0)
    for k in range(3000):
        if k == 1500:
            fmu2.set(operator_direction=7)  # not 1 or -1: neutral
        fmu2.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
    (v,) = fmu2.get("vehicle_speed_km_h")
    (d,) = fmu2.get("direction")
    assert d == 0.0 and abs(v) < 0.5, (d, v)
    fmu2.close()
    fmu.close()


def test_a_parameter_is_its_scenario_key(export, slave, hst_trace):
    trace = hst_trace("nominal", "plant.vehicle_mass_kg=9000.0", "duration_s=2.0")
    fmu = slave(export("closed-loop", "nominal"))
    fmu.init(**{"plant.vehicle_mass_kg": 9000.0})
    for k, t in enumerate(trace["t_s"]):
        (omega,) = fmu.get("omega_rad_s")
        assert close_to(omega, trace["omega_rad_s"][k]), t
        if k + 1 < len(trace["t_s"]):
            fmu.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
    # and it differs from the default mass: the parameter took effect
    default = hst_trace("nominal", "duration_s=2.0")
    assert max(abs(a - b) for a, b in zip(default["omega_rad_s"], trace["omega_rad_s"])) > 1e-3


def test_a_state_got_and_set_replays_the_same_steps(export, slave):
    fmu = slave(export("closed-loop", "paper"))
    fmu.init()
    t = 0.0
    for _ in range(500):
        fmu.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
        t += 0.001
    state = fmu.fmu.getFMUstate()
    first = []
    for _ in range(300):
        fmu.fmu.doStep(currentCommunicationPoint=t + 0.001 * len(first), communicationStepSize=0.001)
        first.append(fmu.get("omega_rad_s", "dp_bar", "u_p"))
    fmu.fmu.setFMUstate(state)
    again = []
    for _ in range(300):
        fmu.fmu.doStep(currentCommunicationPoint=t + 0.001 * len(again), communicationStepSize=0.001)
        again.append(fmu.get("omega_rad_s", "dp_bar", "u_p"))
    fmu.fmu.freeFMUstate(state)
    assert first == again
    assert first[0] != first[-1]


def test_instances_in_one_process_are_independent(export, slave):
    path = export("closed-loop", "paper")
    solo = slave(path, "solo")
    solo.init()
    alone = []
    for k in range(400):
        solo.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        alone.append(solo.get("dp_bar")[0])
    solo.close()
    a, b = slave(path, "a"), slave(path, "b")
    a.init()
    b.init(**{"sensors.seed": 99})
    together = []
    for k in range(400):
        a.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        b.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        together.append(a.get("dp_bar")[0])
    assert together == alone
    assert b.get("dp_bar")[0] != a.get("dp_bar")[0]


def test_a_controller_step_other_than_its_sample_time_is_an_error_in_the_log(export):
    s = Slave(export("controller", "nominal"))
    s.init()
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.002)
    assert any("sample time" in m and "0.002" in m for _, m in s.log), s.log
    s.fmu.freeInstance()


def test_a_bad_parameter_is_refused_with_its_key(export):
    s = Slave(export("plant", "nominal"))
    s.fmu.setupExperiment(startTime=0.0)
    s.set(**{"plant.vehicle_mass_kg": -5.0})
    s.fmu.enterInitializationMode()
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        s.fmu.exitInitializationMode()
    assert any("vehicle_mass_kg" in m for _, m in s.log), s.log
    s.fmu.freeInstance()


def test_a_diverging_plant_stops_with_the_time_and_state(export):
    s = Slave(export("plant", "nominal"))
    s.init(u_p=1.0, u_m=0.2)
    from fmpy.fmi1 import FMICallException

    t = 0.0
    with pytest.raises(FMICallException):
        for _ in range(20000):
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
            t += 0.001
    assert any("diverged at t =" in m and "Δp" in m for _, m in s.log), s.log
    s.fmu.freeInstance()


def test_the_plant_takes_its_load_and_pump_speed_inputs(export, slave):
    def final(**inputs):
        p = slave(export("plant", "nominal"))
        p.init(u_p=0.05, u_m=1.0, **inputs)
        for k in range(2000):
            p.fmu.doStep(currentCommunicationPoint=k * 0.001, communicationStepSize=0.001)
        return p.get("omega_rad_s", "dp_bar", "pump_speed_rad_s")

    base = final()
    loaded = final(load_torque_nm=100.0)
    slower = final(pump_speed_rpm=1500.0)
    assert loaded[1] > base[1] + 30.0  # more pressure to carry the load
    assert loaded[0] < base[0]
    assert slower[0] < 0.8 * base[0]  # less flow, less speed
    assert close_to(slower[2], 1500.0 * 2 * math.pi / 60)


def test_a_plant_step_longer_than_the_sample_is_taken_in_samples(export, slave):
    # one step of 10 ms against ten of 1 ms: the same plant to integration
    # accuracy (the sensors' noise aside: nominal has none)
    def after(h, n):
        p = slave(export("plant", "nominal"))
        p.init(u_p=0.05, u_m=1.0)
        for k in range(n):
            p.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        return p.get("omega_rad_s", "dp_bar")

    fine, coarse = after(0.001, 500), after(0.01, 50)
    assert abs(fine[0] - coarse[0]) < 1e-6 * abs(fine[0])
    assert abs(fine[1] - coarse[1]) < 1e-6 * abs(fine[1])


def test_the_cosimulation_example_runs_and_matches(hst_bin, tmp_path):
    import os
    import pathlib
    import subprocess
    import sys

    script = pathlib.Path(__file__).resolve().parents[2] / "examples" / "fmu" / "cosim.py"
    done = subprocess.run(
        [sys.executable, str(script), "nominal"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
        env={**os.environ, "HST_BIN": hst_bin},
    )
    assert done.returncode == 0, done.stderr
    line = next(x for x in done.stdout.splitlines() if x.startswith("largest relative difference"))
    assert float(line.rsplit(" ", 1)[1]) <= 1e-9, done.stdout


def test_a_scenario_that_names_a_file_carries_it(export, slave, hst_trace):
    import pathlib

    scenario = str(pathlib.Path(__file__).resolve().parents[2] / "examples" / "cycles" / "loader-cycle.toml")
    trace = hst_trace(scenario, "duration_s=3.0")
    fmu = slave(export("closed-loop", scenario, "duration_s=3.0"))
    fmu.init()
    for k, t in enumerate(trace["t_s"]):
        w, wr = fmu.get("omega_rad_s", "omega_ref_rad_s")
        assert close_to(w, trace["omega_rad_s"][k]) and close_to(wr, trace["omega_ref_rad_s"][k]), t
        if k + 1 < len(trace["t_s"]):
            fmu.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.001)
    assert max(trace["omega_ref_rad_s"]) > 1.0  # the cycle moves within these 3 s

"""Controller and Plant: hst's loop closed in Python is hst run, bit for bit."""

import math
import struct

import pytest

import hst_drive


def bits(x):
    return struct.unpack("<q", struct.pack("<d", float(x)))[0]


def closed_loop(name, sets, n, operator=None):
    """``n`` samples of hst's controller around hst's plant, driven from
    Python as the runner drives them: the plan at t = k T_s, one step per
    sample; or, with ``operator`` (a trace), the operator's inputs of each
    row given to ``step``."""
    controller = hst_drive.Controller(name, set=sets)
    plant = hst_drive.Plant(name, set=sets)
    ts = plant.sample_time_s
    assert controller.sample_time_s == ts
    reading = plant.reading
    rows = []
    k = 0
    while True:
        t = k * ts
        assert reading["t_s"] == t
        if operator is None:
            out = controller.step(**reading["sensors"], t_s=t)
        else:
            op = (operator["pedal"][k], int(operator["direction"][k]), operator["inching"][k])
            out = controller.step(**reading["sensors"], operator=op)
        s = reading["state"]
        rows.append((t, s["omega_m_rad_s"], s["dp_pa"] * 1e-5, s["alpha_p"], out["u_p"], out["u_m"],
                     out["omega_ref_rad_s"], out["reference_delay_s"]))
        if len(rows) == n:
            return rows
        reading = plant.step(out["u_p"], out["u_m"])
        k += 1


@pytest.mark.parametrize(
    "name, sets",
    [
        ("paper", {}),
        ("paper-two-line", {"duration_s": 1.5}),
        ("paper-leak", {"duration_s": 6.0, "controller.kind": "pi-scheduled"}),
    ],
)
def test_hsts_loop_closed_in_python_is_the_run_bit_for_bit(name, sets):
    run = hst_drive.run(name, set=sets)
    tr = run.trace
    rows = closed_loop(name, sets, len(tr["t_s"]))
    columns = ["t_s", "omega_rad_s", "dp_bar", "alpha_p", "u_p", "u_m", "omega_ref_rad_s",
               "reference_delay_s"]
    for j, c in enumerate(columns):
        assert [bits(r[j]) for r in rows] == [bits(v) for v in tr[c]], c


def test_the_operator_given_to_step_drives_as_the_scenarios_operator():
    # the shuttle's pedals and lever as hst run read them from its tables
    sets = {"duration_s": 10.0}
    run = hst_drive.run("shuttle", set=sets)
    tr = run.trace
    rows = closed_loop("shuttle", sets, len(tr["t_s"]), operator=tr)
    for j, c in enumerate(["t_s", "omega_rad_s", "dp_bar", "alpha_p", "u_p", "u_m", "omega_ref_rad_s"]):
        assert [bits(r[j]) for r in rows] == [bits(v) for v in tr[c]], c
    # full inching: the cap is inching_dp_bar's 50 bar
    c = hst_drive.Controller("shuttle")
    m = dict(p_a_pa=2.0e6, p_b_pa=2.0e6, encoder_count=0, alpha_p=0.0, alpha_m=1.0,
             pump_speed_rad_s=200.0)
    out = c.step(**m, operator=(1.0, 1, 1.0))
    assert out["dp_cap_pa"] == 50e5
    assert c.step(**m, operator=(1.0, 1, 0.0))["dp_cap_pa"] == 400e5


def test_controller_step_takes_a_given_reference_and_resets():
    c = hst_drive.Controller("paper")
    m = dict(p_a_pa=2.0e6, p_b_pa=2.0e6, encoder_count=0, alpha_p=0.0, alpha_m=1.0,
             pump_speed_rad_s=200.0)
    first = [c.step(**m, reference=(1.0, 0.5, 0.0, 0.0)) for _ in range(5)]
    c.reset()
    again = [c.step(**m, reference=(1.0, 0.5, 0.0, 0.0)) for _ in range(5)]
    assert first == again
    out = first[-1]
    assert out["omega_ref_rad_s"] == 1.0 and out["reference_delay_s"] == 0.0
    assert -1.0 <= out["u_p"] <= 1.0 and 0.0 < out["u_m"] <= 1.0
    for flag in ("pump_saturated", "motor_saturated", "dp_ref_limited", "speed_valid"):
        assert isinstance(out[flag], bool)
    assert out["fault"] == 0 and out["rejected"] == 0


def test_controller_step_wants_one_reference():
    c = hst_drive.Controller("paper")
    m = dict(p_a_pa=2.0e6, p_b_pa=2.0e6, encoder_count=0, alpha_p=0.0, alpha_m=1.0,
             pump_speed_rad_s=200.0)
    with pytest.raises(ValueError, match="exactly one of t_s"):
        c.step(**m)
    with pytest.raises(ValueError, match="exactly one of t_s"):
        c.step(**m, t_s=0.0, reference=(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="exactly one of t_s"):
        c.step(**m, t_s=0.0, operator=(0.5, 1, 0.0))
    with pytest.raises(ValueError, match="must be finite"):
        c.step(**m, t_s=math.nan)
    # a measurement out of range is the supervisor's: a fault, not an exception
    bad = c.step(**{**m, "p_a_pa": math.nan}, t_s=0.0)
    assert bad["rejected"] != 0 and math.isfinite(bad["u_p"])
    with pytest.raises(hst_drive.ScenarioError, match="controller.kind"):
        hst_drive.Controller("paper", set={"controller.kind": "fuzzy"})


def test_plant_steps_any_interval_and_rejects_bad_ones():
    p = hst_drive.Plant("paper")
    assert p.state_names == ["dp_pa", "omega_m_rad_s", "theta_m_rad", "omega_p_rad_s"]
    assert len(p.state) == 4 and p.t_s == 0.0
    r = p.step(0.5, 1.0, dt_s=0.0125)
    assert r["t_s"] == 0.0125 == p.t_s
    assert r["state"]["alpha_p"] > 0.0 and r["state"]["omega_m_rad_s"] > 0.0
    assert set(r["sensors"]) == {"p_a_pa", "p_b_pa", "encoder_count", "alpha_p", "alpha_m",
                                 "pump_speed_rad_s"}
    with pytest.raises(ValueError, match="dt_s"):
        p.step(0.0, 1.0, dt_s=-1.0)
    with pytest.raises(hst_drive.SimulationError, match="not finite"):
        p.step(math.inf, 1.0)
    two = hst_drive.Plant("paper-two-line")
    assert two.state_names[:2] == ["p_a_pa", "p_b_pa"]


def test_plant_divergence_is_a_simulation_error():
    # full pump stroke against a locked load: Δp runs past the relief setting
    p = hst_drive.Plant("nominal", set={"initial.alpha_m": 0.25,
                                        "disturbance": '[{kind="load-torque-step",at_s=0.0,torque_nm=10000.0}]'})
    with pytest.raises(hst_drive.SimulationError) as e:
        for _ in range(100_000):
            p.step(1.0, 0.25)
    assert e.value.dp_bar > 450.0 and "relief" in e.value.reason

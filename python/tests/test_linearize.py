"""linearize: the matrices of eq. 16 and of the two-line plant at an operating point."""

import math
import re

import numpy as np
import pytest

import hst_drive


def test_shapes_ordering_and_entries():
    assert hst_drive.LINEAR_STATES == ["alpha_p", "alpha_m", "dp_pa", "omega_m_rad_s"]
    assert hst_drive.LINEAR_INPUTS == ["u_p", "u_m"]
    assert hst_drive.LINEAR_OUTPUTS == ["dp_pa", "omega_m_rad_s"]
    A, B, C, D = hst_drive.linearize("paper", t_s=2.0)
    assert A.shape == (4, 4) and B.shape == (4, 2) and C.shape == (2, 4) and D.shape == (2, 2)
    assert all(m.dtype == np.float64 for m in (A, B, C, D))
    # the actuators: first-order lags of the nominal time constants
    assert A[0, 0] < 0 and B[0, 0] == -A[0, 0] and A[1, 1] < 0 and B[1, 1] == -A[1, 1]
    # Δp rises with the pump angle, ω_M with Δp; the linear model is stable
    assert A[2, 0] > 0 and A[3, 2] > 0 and A[2, 3] < 0
    assert np.all(np.linalg.eigvals(A).real < 0)
    np.testing.assert_array_equal(C, [[0, 0, 1, 0], [0, 0, 0, 1]])
    assert not D.any()


def test_the_point_is_the_runs_and_can_be_replaced():
    run = hst_drive.run("paper")
    k = int(np.searchsorted(run.trace["t_s"], 3.0))
    A, B, _, _ = hst_drive.linearize("paper", t_s=3.0)
    A2, _, _, _ = hst_drive.linearize(
        "paper",
        state={
            "alpha_p": run.trace["alpha_p"][k],
            "alpha_m": run.trace["alpha_m"][k],
            "dp_pa": run.trace["dp_bar"][k] * 1e5,
            "omega_m_rad_s": run.trace["omega_rad_s"][k],
        },
    )
    np.testing.assert_array_equal(A, A2)
    # ∂ω̇/∂Δp = Ṽ_M α̃_M / J: linear in α̃_M
    A3, _, _, _ = hst_drive.linearize("paper", t_s=3.0, state={"alpha_m": 0.5})
    assert math.isclose(A3[3, 2] / A[3, 2], 0.5 / run.trace["alpha_m"][k], rel_tol=1e-12)
    # an actuator held at its stop has no dynamics
    A4, B4, _, _ = hst_drive.linearize("paper", state={"alpha_p": 1.0}, inputs={"u_p": 1.5})
    assert A4[0, 0] == 0.0 and B4[0, 0] == 0.0


def test_bad_points_are_value_errors():
    with pytest.raises(ValueError, match="unknown key `alpha`"):
        hst_drive.linearize("paper", state={"alpha": 1.0})
    with pytest.raises(ValueError, match="unknown key `dp_pa`"):
        hst_drive.linearize("paper", inputs={"dp_pa": 1.0})
    with pytest.raises(ValueError, match="must be finite"):
        hst_drive.linearize("paper", state={"dp_pa": math.nan})
    with pytest.raises(ValueError, match="t_s = 99"):
        hst_drive.linearize("paper", t_s=99.0)
    with pytest.raises(hst_drive.ScenarioError):
        hst_drive.linearize("paper", set={"duration_s": -1.0})


def test_python_control_takes_it():
    control = pytest.importorskip("control")
    A, B, C, D = hst_drive.linearize("paper", t_s=2.0)
    sys = control.ss(A, B, C, D)
    assert sys.nstates == 4 and sys.ninputs == 2 and sys.noutputs == 2


# -- the two-line plant -------------------------------------------------------

#: A two-line plant whose truth is its [plant] (no deviation, constant pump
#: speed): what `linearize` linearises is then what `Plant` integrates.
TWO_LINE = 'base = "nominal"\n[plant]\nmodel = "two-line"\n'


def test_two_line_shapes_names_and_outputs():
    assert hst_drive.LINEAR_STATES_TWO_LINE == [
        "alpha_p", "alpha_m", "p_a_pa", "p_b_pa", "omega_m_rad_s"]
    assert hst_drive.LINEAR_OUTPUTS_TWO_LINE == ["dp_pa", "omega_m_rad_s", "p_a_pa", "p_b_pa"]
    lin = hst_drive.linearize("paper-two-line", t_s=2.0)
    assert isinstance(lin, tuple) and len(lin) == 4
    A, B, C, D = lin
    assert (lin.A is A, lin.B is B, lin.C is C, lin.D is D) == (True,) * 4
    assert lin.model == "two-line"
    assert lin.states == hst_drive.LINEAR_STATES_TWO_LINE
    assert lin.inputs == hst_drive.LINEAR_INPUTS
    assert lin.outputs == hst_drive.LINEAR_OUTPUTS_TWO_LINE
    assert A.shape == (5, 5) and B.shape == (5, 2) and C.shape == (4, 5) and D.shape == (4, 2)
    assert all(m.dtype == np.float64 for m in lin)
    # Δp = p_A − p_B, ω_M, p_A, p_B
    np.testing.assert_array_equal(
        C, [[0, 0, 1, -1, 0], [0, 0, 0, 0, 1], [0, 0, 1, 0, 0], [0, 0, 0, 1, 0]])
    assert not D.any()
    # the point is the run's (paper-two-line's truth at t = 2 s)
    run = hst_drive.run("paper-two-line")
    k = int(np.searchsorted(run.trace["t_s"], 2.0))
    assert lin.t_s == run.trace["t_s"][k]
    np.testing.assert_array_equal(lin.x0, [
        run.trace["alpha_p"][k], run.trace["alpha_m"][k], run.trace["p_a_bar"][k] * 1e5,
        run.trace["p_b_bar"][k] * 1e5, run.trace["omega_rad_s"][k]])
    np.testing.assert_array_equal(lin.u0, [run.trace["u_p"][k], run.trace["u_m"][k]])
    assert lin.omega_p_rad_s == run.trace["omega_p_rad_s"][k]
    # the pump fills A and empties B; the motor turns with p_A, against p_B
    assert A[2, 0] > 0 and A[3, 0] < 0 and A[4, 2] > 0 and A[4, 3] < 0
    assert B[0, 0] == -A[0, 0] > 0 and B[1, 1] == -A[1, 1] > 0
    assert "two-line" in repr(lin)


def test_the_model_follows_plant_model_unless_named():
    assert hst_drive.linearize("paper").model == "control-oriented"
    eq16 = hst_drive.linearize("paper-two-line", t_s=2.0, model="control-oriented")
    assert eq16.states == hst_drive.LINEAR_STATES and eq16.A.shape == (4, 4)
    two = hst_drive.linearize("paper", t_s=2.0, model="two-line")
    assert two.states == hst_drive.LINEAR_STATES_TWO_LINE and two.A.shape == (5, 5)
    # eq. 16 and the two-line plant share their actuators and inertia: the
    # same ∂ω̇/∂Δp at α̃_M = 1 (where the sin law is the linear one)
    e = hst_drive.linearize(TWO_LINE, state={"alpha_m": 1.0}, model="control-oriented")
    t = hst_drive.linearize(TWO_LINE, state={"alpha_m": 1.0})
    assert math.isclose(e.A[3, 2], t.A[4, 2], rel_tol=1e-12)
    assert e.A[0, 0] == t.A[0, 0] and e.A[1, 1] == t.A[1, 1]


def differences(scenario, lin, below=(), **kw):
    """∂rate/∂x and ∂rate/∂u at lin's point by central differences of
    `linearize`'s own rate (the core's right-hand side through the
    binding), in the names of lin's states and inputs; the states in
    `below` from below (a kink, the side `linearize` documents); for an
    angle at its stop (a step beyond it is refused) one-sided, from
    within. Also the states differenced so."""
    steps = {"alpha_p": 1e-6, "alpha_m": 1e-6, "p_a_pa": 10.0, "p_b_pa": 10.0,
             "dp_pa": 10.0, "omega_m_rad_s": 1e-5, "u_p": 1e-6, "u_m": 1e-6}
    state = dict(zip(lin.states, lin.x0))
    inputs = dict(zip(lin.inputs, lin.u0))

    def rate(s, u):
        return hst_drive.linearize(scenario, t_s=lin.t_s, state=s, inputs=u, **kw).rate

    cols_a, cols_b, one_sided = [], [], []
    for name in lin.states:
        h = steps[name]
        up, down = dict(state), dict(state)
        up[name] += h
        down[name] -= h
        if name in below:
            cols_a.append((lin.rate - rate(down, inputs)) / h)
            continue
        try:
            cols_a.append((rate(up, inputs) - rate(down, inputs)) / (2 * h))
        except hst_drive.ScenarioError as e:
            assert "stops" in str(e), e
            one_sided.append(name)
            try:
                cols_a.append((lin.rate - rate(down, inputs)) / h)
            except hst_drive.ScenarioError:
                cols_a.append((rate(up, inputs) - lin.rate) / h)
    for name in lin.inputs:
        h = steps[name]
        up, down = dict(inputs), dict(inputs)
        up[name] += h
        down[name] -= h
        cols_b.append((rate(state, up) - rate(state, down)) / (2 * h))
    return np.array(cols_a).T, np.array(cols_b).T, one_sided


def assert_close_scaled(exact, fd, states):
    """exact ≈ fd entry by entry, in units of order one (p: 10⁷ Pa, ω: 10 rad/s)."""
    unit = {"p_a_pa": 1e7, "p_b_pa": 1e7, "dp_pa": 1e7, "omega_m_rad_s": 10.0}
    s = np.array([unit.get(n, 1.0) for n in states])
    if exact.shape[1] == len(states):
        exact, fd = exact * s / s[:, None], fd * s / s[:, None]
    else:
        exact, fd = exact / s[:, None], fd / s[:, None]
    np.testing.assert_allclose(exact, fd, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("scenario,t_s,kw,below", [
    ("paper-two-line", 2.0, {}, ()),         # accelerating, the engine pulled down
    ("paper-two-line", 6.0, {}, ()),         # cruising at 120 rad/s
    ("relief", 2.5, {}, ()),                 # stalled, a relief valve open, α̃_M at its stop
    # the paper's plant as two lines at its run's point: p_B exactly at the
    # charge pressure (a kink: the side below is taken)
    ("paper", 3.0, {"model": "two-line"}, ("p_b_pa",)),
])
def test_two_line_jacobians_are_the_differences_of_its_rate(scenario, t_s, kw, below):
    lin = hst_drive.linearize(scenario, t_s=t_s, **kw)
    assert lin.model == "two-line"
    fa, fb, one_sided = differences(scenario, lin, below, **kw)
    for name in one_sided:
        # an actuator held at its stop: a zero row (the outer side, which
        # the differences from within do not see); the other rows' slopes
        # in its angle are smooth
        i = lin.states.index(name)
        assert not lin.A[i].any() and not lin.B[i].any(), name
        fa[i, i] = 0.0
        fb[i] = 0.0
    assert one_sided == (["alpha_m"] if scenario == "relief" else [])
    assert_close_scaled(lin.A, fa, lin.states)
    assert_close_scaled(lin.B, fb, lin.states)


def test_the_relief_valve_open_is_seen():
    lin = hst_drive.linearize("relief", t_s=2.5)
    dp = lin.x0[2] - lin.x0[3]
    setting = re.search(r"^relief_pressure_bar = (.+)$", hst_drive.show("relief"), re.M)
    relief_pa = float(setting.group(1)) * 1e5
    assert abs(dp) > relief_pa, dp
    shut = hst_drive.linearize("relief", t_s=2.5, state={"p_a_pa": lin.x0[3] + 0.9 * relief_pa})
    # the open valve's conductance dominates ∂ṗ_A/∂p_A
    assert lin.A[2, 2] < 10 * shut.A[2, 2] < 0


def test_two_line_actuator_held_at_its_stop():
    lin = hst_drive.linearize(TWO_LINE, state={"alpha_p": 1.0}, inputs={"u_p": 1.5})
    assert not lin.A[0].any() and not lin.B[0].any()
    assert lin.rate[0] == 0.0
    assert lin.A[1, 1] < 0


def test_the_rate_and_A_are_those_of_plant_step():
    """The right-hand side and its Jacobian are the truth's that `Plant`
    integrates: ẋ from a step of 0.1 µs, and A's columns from steps of plants
    started from neighbouring states."""
    dt = 1e-7
    u = (0.3, 0.8)

    def plant_rate(sets):
        plant = hst_drive.Plant(TWO_LINE, set=sets)
        x0 = plant.reading["state"]
        x1 = plant.step(*u, dt_s=dt)["state"]
        return np.array([(x1[k] - x0[k]) / dt for k in
                         ("alpha_p", "alpha_m", "p_a_pa", "p_b_pa", "omega_m_rad_s")]), x0

    base = {"initial.dp_from_reference": False, "initial.dp_bar": 150.0,
            "initial.omega_rad_s": 40.0, "initial.alpha_p": 0.5, "initial.alpha_m": 0.7}
    f, x0 = plant_rate(base)
    lin = hst_drive.linearize(TWO_LINE, inputs=dict(zip(["u_p", "u_m"], u)), set=base)
    np.testing.assert_array_equal(
        lin.x0, [x0["alpha_p"], x0["alpha_m"], x0["p_a_pa"], x0["p_b_pa"], x0["omega_m_rad_s"]])
    np.testing.assert_allclose(f, lin.rate, rtol=1e-4, atol=1e-3)
    # columns α̃_P, α̃_M, p_A (Δp over the charge pressure), ω_M
    for col, key, h, unit in [(0, "initial.alpha_p", 1e-3, 1.0), (1, "initial.alpha_m", 1e-3, 1.0),
                              (2, "initial.dp_bar", 0.1, 1e5), (4, "initial.omega_rad_s", 1e-2, 1.0)]:
        up, down = dict(base), dict(base)
        up[key] += h
        down[key] -= h
        fd = (plant_rate(up)[0] - plant_rate(down)[0]) / (2 * h * unit)
        np.testing.assert_allclose(fd, lin.A[:, col], rtol=2e-3, atol=1e-3 * np.abs(lin.A[:, col]).max(),
                                   err_msg=lin.states[col])


def test_two_line_bad_points_are_scenario_errors():
    with pytest.raises(hst_drive.ScenarioError, match="unknown key `dp_pa`.*p_a_pa"):
        hst_drive.linearize("paper-two-line", state={"dp_pa": 1e7})
    with pytest.raises(hst_drive.ScenarioError, match="`p_b_pa` = -200000: below the vapour floor"):
        hst_drive.linearize("paper-two-line", state={"p_b_pa": -2e5})
    with pytest.raises(hst_drive.ScenarioError, match="`alpha_p` = 1.5: must lie within"):
        hst_drive.linearize("paper-two-line", state={"alpha_p": 1.5})
    with pytest.raises(hst_drive.ScenarioError, match="`alpha_m` = 0.1: must lie within"):
        hst_drive.linearize("paper", state={"alpha_m": 0.1})
    with pytest.raises(hst_drive.ScenarioError, match='model = "eq16": one of "control-oriented", "two-line"'):
        hst_drive.linearize("paper", model="eq16")
    with pytest.raises(hst_drive.ScenarioError, match="t_s = -1"):
        hst_drive.linearize("paper-two-line", t_s=-1.0)


def test_python_control_takes_the_two_line_plant():
    control = pytest.importorskip("control")
    lin = hst_drive.linearize("paper-two-line", t_s=2.0)
    sys = control.ss(*lin)
    assert sys.nstates == 5 and sys.ninputs == 2 and sys.noutputs == 4

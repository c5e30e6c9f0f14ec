"""linearize: the matrices of eq. 16 at an operating point."""

import math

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

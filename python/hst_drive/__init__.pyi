"""Type stubs of hst_drive: hst (hydrostatic drive trains) in Python.

Units are SI unless a name says otherwise (``_bar``, ``_rpm``); the unit is
in every name. A scenario is a built-in name, a path, or TOML text; ``set``
is ``{"dotted.key": value}`` as ``hst run --set dotted.key=value``.
"""

import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

#: The state of :func:`linearize`'s eq. 16: A's rows and columns.
LINEAR_STATES: List[str]
#: The inputs of either model: B's columns.
LINEAR_INPUTS: List[str]
#: The outputs of eq. 16's: C's rows.
LINEAR_OUTPUTS: List[str]
#: The state of the two-line plant's: ``alpha_p, alpha_m, p_a_pa, p_b_pa,
#: omega_m_rad_s``.
LINEAR_STATES_TWO_LINE: List[str]
#: The outputs of the two-line plant's: ``dp_pa, omega_m_rad_s, p_a_pa, p_b_pa``.
LINEAR_OUTPUTS_TWO_LINE: List[str]

ScenarioLike = Union[str, "os.PathLike[str]"]
Overrides = Optional[Mapping[str, Any]]

#: The columns of ``trace.csv`` and the keys of :attr:`Run.trace`, in order.
TRACE_COLUMNS: List[str]

class ScenarioError(ValueError):
    """A scenario, file, TOML text or override that cannot be used; the
    message is the one ``hst`` prints (after ``error: ``)."""

class SimulationError(RuntimeError):
    """A run (or a Plant) that left physics, or a configuration the core
    rejected. For a diverged state the attributes hold it (else None)."""

    #: The time, s.
    t_s: Optional[float]
    #: What was wrong.
    reason: Optional[str]
    #: Δp, bar.
    dp_bar: Optional[float]
    #: ω_M, rad/s.
    omega_rad_s: Optional[float]
    #: α̃_P.
    alpha_p: Optional[float]
    #: α̃_M.
    alpha_m: Optional[float]

def list_scenarios() -> List[str]:
    """The names of the built-in scenarios, in ``hst list`` order."""

def show(scenario: ScenarioLike, set: Overrides = None) -> str:
    """The complete TOML of a scenario, every key, as ``hst show`` prints it.

    Raises:
        ScenarioError: the scenario cannot be used.
    """

class RunStats(TypedDict):
    """The counters of a run."""

    samples: int
    rate_evaluations: int
    rejected_steps: int

class Run:
    """A finished run (:func:`run`)."""

    #: The scenario's short name: the built-in's, the file's stem, or
    #: ``"scenario"`` for TOML text.
    name: str
    #: Column of ``trace.csv`` -> 1-D float64 array, one value per sample.
    trace: Dict[str, npt.NDArray[np.float64]]
    #: The metrics, as ``metrics.json``.
    #: As metrics.json: floats (None where not finite), `stalled` a bool.
    metrics: Dict[str, Union[float, bool, None]]
    #: The resolved scenario's complete TOML, as ``scenario.toml``.
    scenario: str
    #: The counters.
    stats: RunStats
    def to_pandas(self) -> Any:
        """The trace as a ``pandas.DataFrame`` indexed by ``t_s``
        (``ImportError`` without pandas)."""

def run(scenario: ScenarioLike, set: Overrides = None) -> Run:
    """Runs a scenario as ``hst run`` does: the same numbers, bit for bit.

    The GIL is released while it runs; Ctrl-C raises ``KeyboardInterrupt``
    at once (looked for every 50 ms).

    Raises:
        ScenarioError: the scenario cannot be used (the CLI's message).
        SimulationError: the run left physics (time and state).
    """

class StepOutput(TypedDict):
    """What :meth:`Controller.step` returns."""

    #: Pump valve command u_P ∈ [−1, 1], to hold until the next sample.
    u_p: float
    #: Motor valve command u_M ∈ [ε_M, 1].
    u_m: float
    #: Δp_d, Pa, and its derivatives, Pa/s, Pa/s².
    dp_ref_pa: float
    dp_ref_dot_pa_s: float
    dp_ref_ddot_pa_s2: float
    #: Δp the law used, Pa (as measured, or the Kalman filter's estimate).
    dp_pa: float
    #: ω̂_M, rad/s.
    omega_hat_rad_s: float
    #: Sliding variables s_P, Pa/s, and s_M, rad/s² (0 for the PI).
    s_p_pa_s: float
    s_m_rad_s2: float
    #: Disturbance estimates q̂_U, m³/s, and τ̂_U, N·m.
    q_u_hat_m3_s: float
    tau_u_hat_nm: float
    #: The reference tracked: ω_Md and its derivatives.
    omega_ref_rad_s: float
    omega_ref_dot_rad_s2: float
    omega_ref_ddot_rad_s3: float
    omega_ref_dddot_rad_s4: float
    #: How much later than planned the reference follows the plan, s.
    reference_delay_s: float
    #: The cap on |Δp_d| in effect, Pa: the driving functions' where lower.
    dp_cap_pa: float
    pump_saturated: bool
    motor_saturated: bool
    dp_ref_limited: bool
    speed_valid: bool
    #: Sensors rejected at this sample (bits of hst_core::supervisor::sensor).
    rejected: int
    #: Sensors rejected since the last reset: non-zero = the safe state.
    fault: int

class Controller:
    """The deployable controller (``DriveController``) of a scenario."""

    def __init__(self, scenario: ScenarioLike, set: Overrides = None) -> None: ...
    @property
    def sample_time_s(self) -> float:
        """T_s, s: call :meth:`step` every T_s."""
    def step(
        self,
        *,
        p_a_pa: float,
        p_b_pa: float,
        encoder_count: int,
        alpha_p: float,
        alpha_m: float,
        pump_speed_rad_s: float,
        t_s: Optional[float] = None,
        reference: Optional[Tuple[float, float, float, float]] = None,
        operator: Optional[Tuple[float, int, float]] = None,
    ) -> StepOutput:
        """One sample: measurements to commands. Exactly one of ``t_s``
        (the scenario's plan at t, re-timed with ``reference.retime``, or
        its ``[operator]`` tables at t), ``reference`` ``(ω, ω̇, ω̈, ω⃛)`` in
        rad/s, rad/s², rad/s³, rad/s⁴, and ``operator`` ``(pedal, direction,
        inching)``: the operator's input through the driving functions
        (direction 1 forward, -1 reverse, any other value neutral)."""
    def reset(self) -> None:
        """Back to the state after construction."""

class PlantState(TypedDict):
    """The true quantities at an instant."""

    p_a_pa: float
    p_b_pa: float
    dp_pa: float
    omega_m_rad_s: float
    theta_m_rad: float
    omega_p_rad_s: float
    alpha_p: float
    alpha_m: float

class Sensors(TypedDict):
    """What the sensors read: the keyword arguments of :meth:`Controller.step`."""

    p_a_pa: float
    p_b_pa: float
    encoder_count: int
    alpha_p: float
    alpha_m: float
    pump_speed_rad_s: float

class Reading(TypedDict):
    """A plant's reading at an instant."""

    t_s: float
    state: PlantState
    sensors: Sensors

class Plant:
    """The simulated truth of a scenario, stepped by the caller; under hst's
    :class:`Controller` every T_s, the truth of ``hst run`` bit for bit."""

    def __init__(self, scenario: ScenarioLike, set: Overrides = None) -> None: ...
    @property
    def sample_time_s(self) -> float:
        """The scenario's T_s, s (the default step)."""
    @property
    def t_s(self) -> float:
        """The current time, s."""
    @property
    def state_names(self) -> List[str]:
        """The names of the integrated state's components."""
    @property
    def state(self) -> List[float]:
        """The integrated state, in the order of :attr:`state_names`."""
    @property
    def reading(self) -> Reading:
        """The reading at the current time."""
    def step(self, u_p: float, u_m: float, dt_s: Optional[float] = None) -> Reading:
        """Holds u_P, u_M over ``dt_s`` (default T_s); the reading at the end.

        Raises:
            ValueError: ``dt_s`` not finite and > 0.
            SimulationError: the state left physics, or a command is not finite.
        """

Matrix = npt.NDArray[np.float64]

class Linearization(Tuple[Matrix, Matrix, Matrix, Matrix]):
    """``(A, B, C, D)`` of :func:`linearize`, with the names and the point."""

    #: ``"control-oriented"`` (eq. 16) or ``"two-line"``.
    model: str
    #: A's rows and columns.
    states: List[str]
    #: B's columns.
    inputs: List[str]
    #: C's rows.
    outputs: List[str]
    #: The state at the point (order of ``states``, SI).
    x0: Matrix
    #: The commands at the point.
    u0: Matrix
    #: ẋ = f(x0, u0) at the point.
    rate: Matrix
    #: The pump speed, held, rad/s.
    omega_p_rad_s: float
    #: The time of the run's sample the point was taken at, s.
    t_s: float
    @property
    def A(self) -> Matrix: ...
    @property
    def B(self) -> Matrix: ...
    @property
    def C(self) -> Matrix: ...
    @property
    def D(self) -> Matrix: ...

def linearize(
    scenario: ScenarioLike,
    t_s: Optional[float] = None,
    state: Optional[Mapping[str, float]] = None,
    inputs: Optional[Mapping[str, float]] = None,
    set: Overrides = None,
    model: Optional[str] = None,
) -> Linearization:
    """(A, B, C, D) of the scenario's ``[plant]`` (its ``plant.model``, or
    ``model``: ``"control-oriented"``, eq. 16; ``"two-line"``) at the run's
    operating point at ``t_s`` (default 0; entries of ``state`` and
    ``inputs`` replace the run's); exact Jacobians. eq. 16: state
    ``[alpha_p, alpha_m, dp_pa, omega_m_rad_s]``, output ``[dp_pa,
    omega_m_rad_s]``; two-line: state ``[alpha_p, alpha_m, p_a_pa, p_b_pa,
    omega_m_rad_s]``, output ``[dp_pa, omega_m_rad_s, p_a_pa, p_b_pa]``;
    input ``[u_p, u_m]``. Ctrl-C raises ``KeyboardInterrupt``.

    Raises:
        ScenarioError: the scenario cannot be used, an unknown ``model``, a
            bad key or value of ``state``/``inputs``, or ``t_s``.
        SimulationError: the run diverged before ``t_s``.
    """

class Campaign:
    """A campaign's runs (:func:`sweep`)."""

    #: The spec's short name.
    name: str
    #: The spec's TOML.
    spec: str
    #: The columns of ``runs.csv`` (but the checksum), in index order:
    #: ``index``, ``seed`` (uint64), each varied key (float64, or list of
    #: str), ``status`` (list of str), each metric (float64, NaN where not
    #: finished), ``error`` (list of str).
    runs: Dict[str, Union[npt.NDArray[Any], List[str]]]
    def to_pandas(self) -> Any:
        """The runs as a ``pandas.DataFrame`` indexed by ``index``."""

def sweep(spec: ScenarioLike, threads: Optional[int] = None) -> Campaign:
    """Runs a campaign as ``hst sweep`` runs it (the rows of its
    ``runs.csv``, whatever the thread count), held in memory (at most 10^6
    runs). The GIL is released; Ctrl-C raises ``KeyboardInterrupt``.

    Raises:
        ScenarioError: the spec or its scenario cannot be used.
        ValueError: ``threads`` = 0, or a campaign too large to hold.
    """

def compare(
    scenarios: Optional[List[ScenarioLike]] = None,
    controllers: Optional[List[str]] = None,
    set: Overrides = None,
) -> List[Dict[str, Any]]:
    """Every controller on every scenario as ``hst compare`` runs them: per
    (scenario, controller) the keys of a ``comparison.json`` row
    (``scenario``, ``controller``, the compared metrics or None, ``status``),
    ``trace`` (columns as :attr:`Run.trace`) and ``scenario_toml``. The
    GIL is released; Ctrl-C raises ``KeyboardInterrupt``, the runs under
    way stopped at their next sample.

    Raises:
        ScenarioError: a scenario, controller kind or override that cannot
            be used.
    """

def fit(
    log: Union[str, "os.PathLike[str]"],
    scenario: ScenarioLike,
    params: Union[str, List[str]],
    set: Overrides = None,
    drive: Optional[str] = None,
    from_s: Optional[float] = None,
    to_s: Optional[float] = None,
    segments: int = 1,
) -> Dict[str, Any]:
    """``[plant]`` keys (``KEY`` or ``KEY=LO:HI``) fitted to a measured log
    as ``hst fit`` fits them: the keys of ``fit.json``, ``overrides`` and
    the fitted ``scenario`` TOML. The GIL is released; Ctrl-C raises
    ``KeyboardInterrupt`` within a row of the fit's simulations.

    Raises:
        ScenarioError: the scenario, the log or a parameter cannot be used.
    """

"""hst in Python: simulation and robust control of hydrostatic drive trains.

Built from the same Rust crates as the ``hst`` command line, so every number
is the one ``hst`` computes:

* :func:`list_scenarios`, :func:`show` -- the built-in scenarios and the
  complete TOML of any scenario (as ``hst list``, ``hst show``).
* :func:`run` -- one run as ``hst run`` runs it: the trace as numpy arrays
  keyed by the ``trace.csv`` columns, the metrics as ``metrics.json``.
* :class:`Controller` -- the deployable controller of a scenario, for a
  loop closed around your own plant.
* :class:`Plant` -- the scenario's simulated truth, for your own controller.
* :func:`compare` -- controllers on scenarios as ``hst compare`` runs them.
* :func:`fit` -- ``[plant]`` keys fitted to a measured log, as ``hst fit``.
* :func:`sweep` -- a campaign's runs as ``hst sweep`` runs them, as columns.
* :func:`linearize` -- A, B, C, D of the plant (eq. 16, or the two-line
  plant) at an operating point, exact Jacobians (for ``control.ss`` of
  python-control), with the names of states, inputs and outputs.

A scenario is named as on the command line: a built-in name (``"paper"``),
a path to a TOML file, or TOML text (anything with a ``=`` or a line break
that is not a file). Overrides ``set`` are a dict ``{"dotted.key": value}``,
as ``--set dotted.key=value``: a ``str`` is taken as TOML (a bare word is a
string), ``bool``, ``int``, ``float`` and lists of them are written as TOML.

Bad input raises :class:`ScenarioError` (a ``ValueError``) with the message
``hst`` prints; a run that leaves physics raises :class:`SimulationError`.
"""

from __future__ import annotations

import math
import os
from operator import itemgetter
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

from . import _native
from ._native import ScenarioError, SimulationError

__all__ = [
    "LINEAR_INPUTS",
    "LINEAR_OUTPUTS",
    "LINEAR_OUTPUTS_TWO_LINE",
    "LINEAR_STATES",
    "LINEAR_STATES_TWO_LINE",
    "Linearization",
    "TRACE_COLUMNS",
    "Controller",
    "Plant",
    "Run",
    "ScenarioError",
    "SimulationError",
    "linearize",
    "list_scenarios",
    "run",
    "show",
    "sweep",
    "Campaign",
    "compare",
    "fit",
]

#: The columns of ``trace.csv`` (and the keys of :attr:`Run.trace`), in order.
TRACE_COLUMNS: List[str] = list(_native.TRACE_COLUMNS)

#: The state of :func:`linearize`'s eq. 16 (``model="control-oriented"``),
#: in the order of A's rows and columns.
LINEAR_STATES: List[str] = list(_native.LINEAR_STATES)
#: The inputs of either model, in the order of B's columns.
LINEAR_INPUTS: List[str] = list(_native.LINEAR_INPUTS)
#: The outputs of eq. 16's, in the order of C's rows.
LINEAR_OUTPUTS: List[str] = list(_native.LINEAR_OUTPUTS)
#: The state of the two-line plant's (``model="two-line"``).
LINEAR_STATES_TWO_LINE: List[str] = list(_native.LINEAR_STATES_TWO_LINE)
#: The outputs of the two-line plant's.
LINEAR_OUTPUTS_TWO_LINE: List[str] = list(_native.LINEAR_OUTPUTS_TWO_LINE)

ScenarioLike = Union[str, "os.PathLike[str]"]


def _toml_value(key: str, value: Any) -> str:
    """``value`` as the TOML text of an override of ``key``."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(key, v) for v in value) + "]"
    raise ScenarioError(
        f"override `{key}`: a value must be a str (TOML), bool, int, float "
        f"or a list of them, not {type(value).__name__}"
    )


def _overrides(set: Optional[Mapping[str, Any]]) -> List[str]:
    """The overrides as the command line's ``key=value`` strings."""
    if set is None:
        return []
    if not isinstance(set, Mapping):
        raise ScenarioError(
            f"set: expected a dict of key -> value, not {type(set).__name__}"
        )
    out = []
    for key, value in set.items():
        if not isinstance(key, str):
            raise ScenarioError(f"set: a key must be a str, not {key!r}")
        out.append(f"{key}={_toml_value(key, value)}")
    return out


def _scenario_arg(scenario: ScenarioLike) -> str:
    """A scenario argument as the text the Rust side resolves."""
    if isinstance(scenario, str):
        return scenario
    if isinstance(scenario, os.PathLike):
        return os.fspath(scenario)
    raise ScenarioError(
        "scenario: expected a built-in name, a path or TOML text, "
        f"not {type(scenario).__name__}"
    )


def list_scenarios() -> List[str]:
    """The names of the built-in scenarios, in ``hst list`` order."""
    return _native.list_scenarios()


def show(scenario: ScenarioLike, set: Optional[Mapping[str, Any]] = None) -> str:
    """The complete TOML of a scenario, every key, as ``hst show`` prints it."""
    return _native.show(_scenario_arg(scenario), _overrides(set))


class Run:
    """The result of :func:`run`.

    Attributes:
        name: the scenario's short name (the built-in's, the file's stem,
            or ``"scenario"`` for TOML text), as ``hst run`` names its folder.
        trace: ``{column: numpy.ndarray}``, 1-D float64, one value per
            controller sample, keyed by the ``trace.csv`` columns
            (:data:`TRACE_COLUMNS`; units in the names).
        metrics: the metrics as ``metrics.json`` holds them.
        scenario: the resolved scenario's complete TOML (``scenario.toml``).
        stats: ``samples``, ``rate_evaluations`` (of the plant's right-hand
            side) and ``rejected_steps`` (DP5).
    """

    __slots__ = ("name", "trace", "metrics", "scenario", "stats")

    def __init__(self, result: Dict[str, Any]) -> None:
        self.name: str = result["name"]
        self.trace: Dict[str, Any] = result["trace"]
        self.metrics: Dict[str, Any] = result["metrics"]
        self.scenario: str = result["scenario"]
        self.stats: Dict[str, int] = result["stats"]

    def to_pandas(self) -> Any:
        """The trace as a ``pandas.DataFrame`` indexed by ``t_s``.

        Raises ``ImportError`` if pandas is not installed.
        """
        import pandas as pd

        frame = pd.DataFrame({c: self.trace[c] for c in TRACE_COLUMNS})
        return frame.set_index("t_s")

    def __repr__(self) -> str:
        n = len(self.trace["t_s"])
        return f"<hst_drive.Run {self.name!r}: {n} samples>"


def run(scenario: ScenarioLike, set: Optional[Mapping[str, Any]] = None) -> Run:
    """Runs a scenario as ``hst run`` does (the same numbers, bit for bit).

    Args:
        scenario: a built-in name, a path or TOML text.
        set: overrides ``{"dotted.key": value}``, as ``--set``.

    The GIL is released while it runs; Ctrl-C stops it at once
    (``KeyboardInterrupt``; the signal is looked for every 50 ms).

    Raises:
        ScenarioError: the scenario cannot be used (the CLI's message).
        SimulationError: the run left physics (time and state in the
            message and as attributes).
    """
    return Run(_native.run(_scenario_arg(scenario), _overrides(set)))


class _OfScenario:
    """The native object (:attr:`_NATIVE`) of a scenario with overrides:
    what :class:`Controller` and :class:`Plant` are made from."""

    __slots__ = ("_native",)
    _NATIVE: Any

    def __init__(
        self, scenario: ScenarioLike, set: Optional[Mapping[str, Any]] = None
    ) -> None:
        self._native = self._NATIVE(_scenario_arg(scenario), _overrides(set))


class Controller(_OfScenario):
    """The deployable controller of a scenario (``DriveController``, the
    code an ECU runs), configured from the scenario's ``[controller]``.

    Call :meth:`step` every :attr:`sample_time_s` with what the ECU
    measures. The reference is either given, or taken from the scenario's
    plan at ``t_s`` (re-timed by the reference governor where the scenario
    says ``reference.retime``, as ``hst run`` does).
    """

    __slots__ = ()
    _NATIVE = _native.Controller

    @property
    def sample_time_s(self) -> float:
        """The sample time T_s, s."""
        return self._native.sample_time_s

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
        reference: Optional[tuple] = None,
        operator: Optional[tuple] = None,
    ) -> Dict[str, Any]:
        """One sample, from the measurements to the commands.

        Args:
            p_a_pa, p_b_pa: the line pressures, Pa (gauge).
            encoder_count: the motor encoder's counter (may wrap, i32).
            alpha_p, alpha_m: the measured normalised tilt angles.
            pump_speed_rad_s: the pump (engine) speed, rad/s.
            t_s: the sample's time, to track the scenario's plan at t.
            reference: or the reference itself, ``(omega_rad_s,
                omega_dot_rad_s2, omega_ddot_rad_s3, omega_dddot_rad_s4)``.
            operator: or the operator's input, ``(pedal, direction,
                inching)``: pedal and inching 0…1, direction 1 forward, -1
                reverse, any other value neutral; the reference is then made
                by the driving functions of the scenario's ``[operator]``
                settings (its defaults without one). Exactly one of ``t_s``,
                ``reference`` and ``operator``.

        Returns a dict: ``u_p``, ``u_m`` (the valve commands, to hold until
        the next sample), ``dp_ref_pa`` (Δp_d) with ``dp_ref_dot_pa_s``,
        ``dp_ref_ddot_pa_s2``, ``dp_pa`` (Δp the law used),
        ``omega_hat_rad_s``, ``s_p_pa_s``, ``s_m_rad_s2`` (sliding
        variables), ``q_u_hat_m3_s``, ``tau_u_hat_nm`` (disturbance
        estimates), the reference tracked (``omega_ref_rad_s`` and its
        derivatives, ``reference_delay_s``), ``dp_cap_pa`` (the cap on
        |Δp_d| in effect) and the status flags
        ``pump_saturated``, ``motor_saturated``, ``dp_ref_limited``,
        ``speed_valid`` (bools), ``rejected``, ``fault`` (sensor bit masks;
        ``fault`` non-zero: the latched safe state).
        """
        return self._native.step(
            p_a_pa=p_a_pa,
            p_b_pa=p_b_pa,
            encoder_count=encoder_count,
            alpha_p=alpha_p,
            alpha_m=alpha_m,
            pump_speed_rad_s=pump_speed_rad_s,
            t_s=t_s,
            reference=reference,
            operator=operator,
        )

    def reset(self) -> None:
        """Back to the state after construction: estimators, integrals, the
        latched faults and the reference governor."""
        self._native.reset()


class Plant(_OfScenario):
    """The simulated truth of a scenario (``plant.model``, ``[truth]``,
    ``[engine]``, ``[[disturbance]]``, its sensors and sensor faults, its
    integrator), stepped by your controller.

    Stepped every :attr:`sample_time_s` under hst's own :class:`Controller`
    it is the truth of ``hst run``, bit for bit. A reading (:attr:`reading`,
    and what :meth:`step` returns) is ``{"t_s": t, "state": {...},
    "sensors": {...}}``: the true ``p_a_pa``, ``p_b_pa``, ``dp_pa``,
    ``omega_m_rad_s``, ``theta_m_rad``, ``omega_p_rad_s``, ``alpha_p``,
    ``alpha_m``; and the measurements, the keyword arguments of
    :meth:`Controller.step`. The sensors are read once per instant (the
    noise advances per step).
    """

    __slots__ = ()
    _NATIVE = _native.Plant

    @property
    def sample_time_s(self) -> float:
        """The scenario's sample time T_s, s (the default step)."""
        return self._native.sample_time_s

    @property
    def t_s(self) -> float:
        """The current time, s."""
        return self._native.t_s

    @property
    def state_names(self) -> List[str]:
        """The names of the integrated state's components: ``dp_pa,
        omega_m_rad_s, theta_m_rad, omega_p_rad_s`` (control-oriented
        model) or ``p_a_pa, p_b_pa, omega_m_rad_s, theta_m_rad,
        omega_p_rad_s`` (two-line)."""
        return self._native.state_names

    @property
    def state(self) -> List[float]:
        """The integrated state, in the order of :attr:`state_names`."""
        return self._native.state

    @property
    def reading(self) -> Dict[str, Any]:
        """The reading at the current time (at t = 0 the first)."""
        return self._native.reading

    def step(self, u_p: float, u_m: float, dt_s: Optional[float] = None) -> Dict[str, Any]:
        """Holds the valve commands ``u_p``, ``u_m`` over ``dt_s`` (default
        the sample time), integrates, and returns the reading at the end.

        Raises:
            ValueError: ``dt_s`` not finite and > 0.
            SimulationError: the state left physics (or a command is not
                finite); the plant is then not to be stepped further.
        """
        return self._native.step(u_p, u_m, dt_s)


class Linearization(tuple):
    """The result of :func:`linearize`: the tuple ``(A, B, C, D)`` (so
    ``A, B, C, D = linearize(...)`` and ``control.ss(*linearize(...))``
    work), with the names and the point.

    Attributes:
        A, B, C, D: the matrices (numpy float64), also ``self[0]`` to
            ``self[3]``.
        model: ``"control-oriented"`` (eq. 16) or ``"two-line"``.
        states: the names of the state, A's rows and columns
            (:data:`LINEAR_STATES` or :data:`LINEAR_STATES_TWO_LINE`).
        inputs: of the inputs, B's columns (:data:`LINEAR_INPUTS`).
        outputs: of the outputs, C's rows (:data:`LINEAR_OUTPUTS` or
            :data:`LINEAR_OUTPUTS_TWO_LINE`).
        x0: the state at the point (in the order of ``states``, SI).
        u0: the commands at the point.
        rate: ẋ = f(x0, u0), the right-hand side at the point (zero only
            at an equilibrium): near it ẋ ≈ rate + A (x − x0) + B (u − u0).
        omega_p_rad_s: the pump speed, held.
        t_s: the time of the run's sample the point was taken at, s.
    """

    def __new__(cls, result: Dict[str, Any]) -> "Linearization":
        self = super().__new__(cls, (result["a"], result["b"], result["c"], result["d"]))
        self.model = result["model"]
        self.states = list(result["states"])
        self.inputs = list(result["inputs"])
        self.outputs = list(result["outputs"])
        self.x0 = result["x0"]
        self.u0 = result["u0"]
        self.rate = result["rate"]
        self.omega_p_rad_s = result["omega_p_rad_s"]
        self.t_s = result["t_s"]
        return self

    A = property(itemgetter(0), doc="∂f/∂x, rows and columns in the order of :attr:`states`.")
    B = property(itemgetter(1), doc="∂f/∂u, rows of :attr:`states`, columns of :attr:`inputs`.")
    C = property(itemgetter(2), doc="The outputs over the state: rows of :attr:`outputs`.")
    D = property(itemgetter(3), doc="Zero: no input reaches an output directly.")

    def __repr__(self) -> str:
        return (
            f"<hst_drive.Linearization {self.model} at t = {self.t_s:g} s: "
            f"states {self.states}, inputs {self.inputs}, outputs {self.outputs}>"
        )


def linearize(
    scenario: ScenarioLike,
    t_s: Optional[float] = None,
    state: Optional[Mapping[str, float]] = None,
    inputs: Optional[Mapping[str, float]] = None,
    set: Optional[Mapping[str, Any]] = None,
    model: Optional[str] = None,
) -> Linearization:
    """The linearised plant at an operating point: ``(A, B, C, D)`` of
    ``ẋ = A x + B u``, ``y = C x + D u`` (deviations from the point), from
    the exact, analytic Jacobians, as a :class:`Linearization` (a tuple of
    the four numpy matrices that also carries the names and the point).

    The plant is the scenario's ``[plant]``: its parameters (not the
    ``[truth]`` deviations; ``[engine]`` and ``[[disturbance]]`` do not
    enter) and its ``plant.model``, unless ``model`` names one:

    * ``"control-oriented"``: eq. 11-16 (``hst_core::model::jacobians``),
      what the controllers are designed on. State :data:`LINEAR_STATES` =
      ``[alpha_p, alpha_m, dp_pa, omega_m_rad_s]`` (the actuators of
      eq. 13-14, Δp, ω_M), output :data:`LINEAR_OUTPUTS` = ``[dp_pa,
      omega_m_rad_s]``. The leakage's slope is one-sided at Δp = 0 (line A
      taken as the high-pressure line).
    * ``"two-line"``: the two-line plant (``hst_core::two_line::jacobians``:
      both line pressures, the tan/sin displacement laws of eq. 1 and 3,
      the charge circuit, flushing and relief valves, the vapour floor,
      entrained air). State :data:`LINEAR_STATES_TWO_LINE` = ``[alpha_p,
      alpha_m, p_a_pa, p_b_pa, omega_m_rad_s]`` (gauge pressures), output
      :data:`LINEAR_OUTPUTS_TWO_LINE` = ``[dp_pa, omega_m_rad_s, p_a_pa,
      p_b_pa]`` (Δp = p_A − p_B). At a kink the slope is one-sided, that of
      the branch the plant takes at the point: a relief valve exactly at
      its setting is closed; a line exactly at the charge pressure (as the
      control-oriented model's low line) takes the side below (its check
      valve open, the flushing valve closed); the charge pump exactly at
      its limit is limited; a line at the vapour floor whose pressure
      would fall is held (its row is 0).

    Input :data:`LINEAR_INPUTS` = ``[u_p, u_m]``; ``D`` is zero; the pump
    speed is held (a parameter; θ_M, which no rate depends on, is not a
    state). An actuator at a stop under a command at or beyond it is held
    there and has no dynamics (its row is 0).

    The operating point is the run's at the first sample at or after
    ``t_s`` (default 0): its true angles, Δp and line pressures, ω_M, pump
    speed and commands; ``state`` (keys of the model's states and
    ``omega_p_rad_s``) and ``inputs`` (``u_p``, ``u_m``) replace entries of
    it. The GIL is released while the run goes to ``t_s``; Ctrl-C stops it
    (``KeyboardInterrupt``).

    Raises:
        ScenarioError: the scenario cannot be used; ``model`` is not one of
            the two; a key of ``state``/``inputs`` that is not the model's,
            a value that is not finite, a tilt angle beyond its stops, a
            line pressure below the vapour floor; ``t_s`` outside the run.
        SimulationError: the run diverged before ``t_s``.
    """
    return Linearization(
        _native.linearize(
            _scenario_arg(scenario),
            _overrides(set),
            t_s,
            None if state is None else dict(state),
            None if inputs is None else dict(inputs),
            model,
        )
    )


class Campaign:
    """The result of :func:`sweep`.

    Attributes:
        name: the spec's short name (the built-in's, the file's stem, or
            ``"sweep"`` for TOML text).
        spec: the spec's TOML.
        runs: the columns of ``runs.csv`` (but its checksum), one entry per
            run in index order: ``index``, ``seed`` (uint64 arrays), each
            varied key (a float64 array, or a list of str for non-numbers),
            ``status`` (list of str: ``ok``, ``diverged``, ``invalid``,
            ``failed``), each metric (float64, NaN where the run did not
            finish) and ``error`` (list of str, empty where ok).
    """

    __slots__ = ("name", "spec", "runs")

    def __init__(self, result: Dict[str, Any]) -> None:
        self.name: str = result["name"]
        self.spec: str = result["spec"]
        self.runs: Dict[str, Any] = result["runs"]

    def to_pandas(self) -> Any:
        """The runs as a ``pandas.DataFrame`` indexed by ``index``
        (``ImportError`` without pandas)."""
        import pandas as pd

        return pd.DataFrame(self.runs).set_index("index")

    def __repr__(self) -> str:
        return f"<hst_drive.Campaign {self.name!r}: {len(self.runs['index'])} runs>"


def sweep(spec: Union[str, "os.PathLike[str]"], threads: Optional[int] = None) -> Campaign:
    """Runs a campaign as ``hst sweep`` runs it: every run's row is the
    row of its ``runs.csv``, the same whatever ``threads`` (default: one
    per core). The rows are held in memory (at most 10^6 runs; a larger
    campaign is for ``hst sweep``, which streams them to its folder). No
    files are written, no summary or figures made.

    Args:
        spec: a built-in sweep name, a spec file, or the spec's TOML text.
        threads: worker threads (>= 1).

    The GIL is released while it runs; Ctrl-C stops it within a few runs
    per thread (``KeyboardInterrupt``).

    Raises:
        ScenarioError: the spec or its scenario cannot be used.
        ValueError: ``threads`` = 0, or a campaign too large to hold.
    """
    return Campaign(_native.sweep(_scenario_arg(spec), threads))


def compare(
    scenarios: Optional[List[ScenarioLike]] = None,
    controllers: Optional[List[str]] = None,
    set: Optional[Mapping[str, Any]] = None,
) -> List[Dict[str, Any]]:
    """Runs every controller on every scenario as ``hst compare`` does:
    each kind with its shipped tuned gains, then the overrides ``set``,
    the same seed; in parallel, in a fixed order.

    Args:
        scenarios: built-in names, paths or TOML texts (default: every
            built-in closed-loop study).
        controllers: controller kinds (default: every closed-loop kind).
        set: overrides, as ``--set``.

    Returns one dict per (scenario, controller), in order: the keys of a
    ``comparison.json`` row (``scenario``, ``controller``, the compared
    metrics -- None where the run failed -- and ``status``: ``"ok"`` or
    the error), ``trace`` (the run's columns as in :attr:`Run.trace`, up to
    a failure) and ``scenario_toml``. The GIL is released; Ctrl-C stops
    the runs under way at their next sample (``KeyboardInterrupt``; the
    signal is looked for every 50 ms).

    Raises:
        ScenarioError: a scenario, a controller kind or an override that
            cannot be used (the CLI's message).
    """
    names = None if scenarios is None else [_scenario_arg(s) for s in scenarios]
    kinds = None if controllers is None else list(controllers)
    return _native.compare(names, kinds, _overrides(set))


def fit(
    log: Union[str, "os.PathLike[str]"],
    scenario: ScenarioLike,
    params: Union[str, List[str]],
    set: Optional[Mapping[str, Any]] = None,
    drive: Optional[str] = None,
    from_s: Optional[float] = None,
    to_s: Optional[float] = None,
    segments: int = 1,
) -> Dict[str, Any]:
    """Fits keys of the scenario's ``[plant]`` to a measured log, as
    ``hst fit LOG --scenario SCENARIO --params PARAMS`` does (output-error
    least squares; the same numbers).

    Args:
        log: the log's CSV file (columns as ``hst replay`` reads them).
        scenario: a built-in name, a path or TOML text.
        params: ``"KEY"`` or ``"KEY=LO:HI"``, a list or comma-separated.
        set: overrides of the scenario, as ``--set``.
        drive: ``"commands"`` or ``"angles"`` (default: what the log has).
        from_s, to_s: the window of the log used, s.
        segments: multiple shooting's segments (1: single shooting).

    Returns a dict with the keys of ``fit.json`` (``params``: per key its
    ``value``, ``standard_error``, ``interval_95``, ``warnings``;
    ``correlation``, ``nrmse_before``, ``nrmse_after``, ``simulations``,
    ``termination``, ...), ``overrides`` (the fitted values as
    ``key=value``) and ``scenario`` (the fitted scenario's TOML). The GIL is
    released; Ctrl-C stops the fit within a row of its simulations
    (``KeyboardInterrupt``; the signal is looked for every 50 ms).

    Raises:
        ScenarioError: the scenario, the log or a parameter cannot be used.
    """
    names = [params] if isinstance(params, str) else list(params)
    return _native.fit(
        os.fspath(log), _scenario_arg(scenario), names, _overrides(set), drive, from_s, to_s,
        segments,
    )

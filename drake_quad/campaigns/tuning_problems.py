"""Tuning problems of ``drake-quad tune`` (thesis 4.6): the requirements
(piecewise-linear step envelope, effort bounds), the gain variables and
solver options, the closed loops (:data:`PROBLEMS`: ``(gains, setup) -> (t,
y, u)`` with fixed-step integration, so responses are smooth in the gains)
and the evaluation of one response against the requirements. The SQP loop
is :mod:`drake_quad.campaigns.tuning`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_quad.checks.ranges import (
    check_choice, check_int, check_range, outside)

#: The tuning loops' integrator (SimulatorConfig fields): fixed-step RK3 at
#: 2 ms, so the responses are smooth in the gains.
DEFAULT_SIMULATOR = {
    "integration_scheme": "runge_kutta3", "max_step_size": 0.002,
    "accuracy": 1e-4, "use_error_control": False, "start_time": 0.0,
    "target_realtime_rate": 0.0, "publish_every_time_step": False}


def check_simulator(path: str, simulator: dict) -> None:
    """``simulator`` (SimulatorConfig fields) is a fixed-step integrator
    with a step in [1e-5, 0.05] s."""
    if not isinstance(simulator, dict) or set(simulator) != set(
            DEFAULT_SIMULATOR):
        raise ValueError(f"{path} must hold the fields "
                         f"{', '.join(DEFAULT_SIMULATOR)}; got {simulator!r}")
    check_range(f"{path}.max_step_size", simulator["max_step_size"], 1e-5,
                0.05, unit="s")
    if simulator["use_error_control"]:
        raise ValueError(f"{path}.use_error_control must be false: a fixed "
                         "step keeps the responses smooth in the gains")


# --------------------------------------------------------------------------
# Requirements


@dataclass(frozen=True, kw_only=True)
class StepRequirement:
    """Step-response envelope (Simulink Design Optimization's
    StepResponseEnvelope), on the response normalised so the step goes 0 -> 1."""
    # [s] time by which the response must have reached rise_percent.
    rise_time: float = 3.0
    # [%] rise level.
    rise_percent: float = 80.0
    # [s] time after which the response stays within settling_percent.
    settling_time: float = 6.0
    # [%] settling band around the final value.
    settling_percent: float = 2.0
    # [%] maximum overshoot.
    overshoot_percent: float = 10.0
    # [%] maximum undershoot (response going the wrong way).
    undershoot_percent: float = 1.0

    def __post_init__(self):
        o = "StepRequirement"
        check_range(f"{o}.rise_time", self.rise_time, 0.0, 1e4, lo_open=True)
        check_range(f"{o}.rise_percent", self.rise_percent, 0.0, 100.0,
                     lo_open=True)
        check_range(f"{o}.settling_time", self.settling_time, 0.0, 1e4,
                     lo_open=True)
        check_range(f"{o}.settling_percent", self.settling_percent, 0.0, 50.0,
                     lo_open=True)
        check_range(f"{o}.overshoot_percent", self.overshoot_percent, 0.0,
                     1000.0)
        check_range(f"{o}.undershoot_percent", self.undershoot_percent, 0.0,
                     100.0)
        if self.settling_time < self.rise_time:
            raise outside(f"{o}.settling_time", self.settling_time,
                          self.rise_time, 1e4, unit="s",
                          note="the response settles after its rise_time")
        if self.overshoot_percent < self.settling_percent:
            raise outside(f"{o}.overshoot_percent", self.overshoot_percent,
                          self.settling_percent, 1000.0, unit="%",
                          note="at least settling_percent")
        if 100.0 - self.settling_percent < self.rise_percent:
            raise outside(f"{o}.rise_percent", self.rise_percent, 0.0,
                          100.0 - self.settling_percent, lo_open=True,
                          unit="%", note="at most 100 - settling_percent")

    def bounds(self, duration: float) -> tuple[list, list]:
        """(upper, lower) piecewise-linear bounds as [(t0, t1, y0, y1), ...]."""
        os_, st = self.overshoot_percent / 100.0, self.settling_percent / 100.0
        upper = [(0.0, self.settling_time, 1 + os_, 1 + os_),
                 (self.settling_time, duration, 1 + st, 1 + st)]
        lower = [(0.0, self.rise_time, -self.undershoot_percent / 100.0,
                  -self.undershoot_percent / 100.0),
                 (self.rise_time, self.settling_time,
                  self.rise_percent / 100.0, self.rise_percent / 100.0),
                 (self.settling_time, duration, 1 - st, 1 - st)]
        return upper, lower


def bound_values(segments, t: np.ndarray) -> np.ndarray:
    """Piecewise-linear bound evaluated at t (NaN where no segment applies;
    at a shared edge the later segment wins)."""
    out = np.full(len(t), np.nan)
    for t0, t1, y0, y1 in segments:
        m = (t >= t0) & (t <= t1)
        frac = (t[m] - t0) / (t1 - t0) if t1 > t0 else 0.0
        out[m] = y0 + (y1 - y0) * frac
    return out


def _check_segments(owner, name, segs):
    if not isinstance(segs, (list, tuple)):
        raise ValueError(f"{owner}.{name} must be a list of [t0, t1, y0, y1]")
    out = []
    for i, seg in enumerate(segs):
        if not isinstance(seg, (list, tuple)) or len(seg) != 4:
            raise ValueError(f"{owner}.{name}[{i}] must be [t0, t1, y0, y1], "
                             f"got {seg!r}")
        for j, v in enumerate(seg):
            check_range(f"{owner}.{name}[{i}][{j}]", v, -1e6, 1e6)
        if seg[1] < seg[0]:
            raise outside(f"{owner}.{name}[{i}][1]", seg[1], seg[0], 1e6,
                          unit="s", note="t1 >= t0")
        out.append(tuple(float(v) for v in seg))
    return tuple(out)


@dataclass(frozen=True, kw_only=True)
class EffortRequirement:
    """Bounds on the control signal u [N or N m], piecewise linear in time."""
    upper: tuple = ()
    lower: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "upper", _check_segments(
            "EffortRequirement", "upper", self.upper))
        object.__setattr__(self, "lower", _check_segments(
            "EffortRequirement", "lower", self.lower))


@dataclass(frozen=True, kw_only=True)
class GainVariable:
    """One decision variable."""
    initial: float
    lower: float
    upper: float
    # Table value to compare with (Tables 6.2-6.4), or None.
    table: float | None = None

    def check(self, name: str):
        o = f"gains.{name}"
        check_range(f"{o}.lower", self.lower, 0.0, 1e7, lo_open=True)
        check_range(f"{o}.upper", self.upper, 0.0, 1e7, lo_open=True)
        check_range(f"{o}.initial", self.initial, 0.0, 1e7, lo_open=True)
        if self.table is not None:
            check_range(f"{o}.table", self.table, 0.0, 1e7, lo_open=True)
        if not self.lower < self.upper:
            raise outside(f"{o}.upper", self.upper, self.lower, 1e7,
                          lo_open=True, note="above lower")
        check_range(f"{o}.initial", self.initial, self.lower, self.upper,
                    note="within [lower, upper]")


@dataclass(frozen=True, kw_only=True)
class SolverOptions:
    # [-] SLSQP iteration limit.
    max_iterations: int = 30
    # [-] SLSQP ftol on the objective.
    tolerance: float = 1e-5
    # [-] forward-difference step in the log-scaled coordinates x in [0, 1].
    finite_difference_step: float = 2e-3
    # [-] weight of the effort term in the objective.
    effort_weight: float = 0.0
    # "ise": after reaching the envelope, minimise the tracking error inside
    # it (a unique answer); "feasibility": stop as soon as every bound is met
    # (what SDO does when the requirements are bounds only).
    objective: str = "ise"

    def __post_init__(self):
        o = "solver"
        check_int(f"{o}.max_iterations", self.max_iterations, 1, 1000)
        check_range(f"{o}.tolerance", self.tolerance, 0.0, 1.0, lo_open=True)
        check_range(f"{o}.finite_difference_step", self.finite_difference_step,
                     1e-6, 0.1)
        check_range(f"{o}.effort_weight", self.effort_weight, 0.0, 1e3)
        check_choice(f"{o}.objective", self.objective, ("ise", "feasibility"))


@dataclass(frozen=True, kw_only=True)
class TuningProblem:
    """A tuning scenario (``diagrams/tune_<name>.yaml``)."""
    # Closed loop, a key of PROBLEMS.
    problem: str
    # [s] simulated duration of each step response.
    duration: float = 8.0
    # The integrator: the fields of Drake's SimulatorConfig (JSON-ready:
    # the workers build theirs from it); fixed-step RK3 at 2 ms.
    simulator: dict = field(default_factory=lambda: dict(DEFAULT_SIMULATOR))
    # [s] spacing of the constraint samples.
    sample_interval: float = 0.05
    # Step: response starts at `initial`, reference jumps to `final` at t = 0.
    initial: float = 0.0
    final: float = 1.0
    step: StepRequirement = field(default_factory=StepRequirement)
    effort: EffortRequirement = field(default_factory=EffortRequirement)
    gains: dict = field(default_factory=dict)   # name -> GainVariable
    # Gains of the closed loop that are held fixed.
    fixed: dict = field(default_factory=dict)
    solver: SolverOptions = field(default_factory=SolverOptions)
    # Worker processes for the simulations of one SQP iteration.
    workers: int = 2

    def __post_init__(self):
        check_choice("TuningProblem.problem", self.problem, sorted(PROBLEMS))
        o = "TuningProblem"
        check_range(f"{o}.duration", self.duration, 0.0, 600.0, lo_open=True)
        check_simulator(f"{o}.simulator", self.simulator)
        check_range(f"{o}.sample_interval", self.sample_interval, 1e-3,
                     self.duration)
        check_range(f"{o}.initial", self.initial, -1e4, 1e4)
        check_range(f"{o}.final", self.final, -1e4, 1e4)
        if self.final == self.initial:
            raise ValueError("TuningProblem.final must differ from initial "
                             "(the step height normalises the bounds)")
        if self.step.settling_time > self.duration:
            raise outside("step.settling_time", self.step.settling_time,
                          self.step.rise_time, self.duration, unit="s",
                          note="within the duration")
        if not isinstance(self.gains, dict) or not self.gains:
            raise ValueError("TuningProblem.gains must name at least one gain")
        allowed = PROBLEMS[self.problem].gain_names
        for name, g in self.gains.items():
            if name not in allowed:
                raise ValueError(f"gains.{name}: unknown gain for problem "
                                 f"{self.problem!r}; allowed: {list(allowed)}")
            if not isinstance(g, GainVariable):
                raise ValueError(f"gains.{name} must be a GainVariable")
            g.check(name)
        for name, v in self.fixed.items():
            if name not in allowed or name in self.gains:
                raise ValueError(f"fixed.{name}: not a fixed gain of problem "
                                 f"{self.problem!r}; allowed: "
                                 f"{[n for n in allowed if n not in self.gains]}")
            check_range(f"fixed.{name}", v, 0.0, 1e7, lo_open=True)
        check_int(f"{o}.workers", self.workers, 0, 256)

    @property
    def names(self) -> list[str]:
        return list(self.gains)

    def sample_times(self) -> np.ndarray:
        n = int(math.floor(self.duration / self.sample_interval + 1e-9))
        return np.arange(0, n + 1) * self.sample_interval


# --------------------------------------------------------------------------
# Closed loops


@dataclass(frozen=True)
class ProblemSpec:
    simulate: object          # (gains: dict, setup: dict) -> (t, y, u)
    gain_names: tuple
    description: str


def simulate_double_integrator_pd(gains: dict, setup: dict):
    """y'' = u with u = kp (r - y) - kd y' (a Drake LinearSystem): the
    reference problem with a closed-form step response."""
    from pydrake.systems.analysis import (
        ApplySimulatorConfig, Simulator, SimulatorConfig)
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import (
        ConstantVectorSource, LinearSystem, VectorLogSink)
    kp, kd = float(gains["kp"]), float(gains["kd"])
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    B = np.array([[0.0], [kp]])
    C = np.array([[1.0, 0.0], [-kp, -kd]])
    D = np.array([[0.0], [kp]])
    b = DiagramBuilder()
    loop = b.AddNamedSystem("closed_loop", LinearSystem(A, B, C, D))
    ref = b.AddNamedSystem("reference", ConstantVectorSource([setup["final"]]))
    log = b.AddNamedSystem("log", VectorLogSink(2, setup["sample_interval"]))
    b.Connect(ref.get_output_port(), loop.get_input_port())
    b.Connect(loop.get_output_port(), log.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    loop.GetMyMutableContextFromRoot(ctx).SetContinuousState(
        [setup["initial"], 0.0])
    ApplySimulatorConfig(SimulatorConfig(**setup["simulator"]), sim)
    sim.AdvanceTo(setup["duration"])
    data = log.FindLog(ctx)
    return data.sample_times(), data.data()[0], data.data()[1], None


def _altitude_problem(controller: str):
    def simulate(gains: dict, setup: dict):
        from drake_quad.campaigns.channels import simulate_altitude_step
        return simulate_altitude_step(controller=controller, gains=gains,
                                      setup=setup)
    return simulate


PROBLEMS: dict[str, ProblemSpec] = {
    "double_integrator_pd": ProblemSpec(
        simulate_double_integrator_pd, ("kp", "kd"),
        "PD on y'' = u (closed-form reference problem)"),
    "altitude_backstepping": ProblemSpec(
        _altitude_problem("backstepping"), ("p7", "p8"),
        "altitude channel of the backstepping controller (Eq 4.62, Table 6.2)"),
    "altitude_adrc": ProblemSpec(
        _altitude_problem("adrc"), ("k1z", "k2z", "p1", "p2", "p3"),
        "altitude channel of ADRC (Eq 4.76/4.83 form, Table 6.3)"),
}


def simulate_step_task(payload: dict) -> dict:
    """Worker entry point: one step response for one set of gains."""
    spec = PROBLEMS[payload["problem"]]
    t, y, u, failure = spec.simulate(payload["gains"], payload["setup"])
    return {"t": np.asarray(t).tolist(), "y": np.asarray(y).tolist(),
            "u": np.asarray(u).tolist(), "failure": failure}


# --------------------------------------------------------------------------
# Evaluation of one response against the requirements


def step_metrics(t, y, *, initial: float, final: float,
                 rise_percent: float = 80.0, settling_percent: float = 2.0) -> dict:
    """Rise time (to rise_percent), overshoot [%], settling time (last exit
    from the settling band) of a step response."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    yn = (y - initial) / (final - initial)
    above = np.nonzero(yn >= rise_percent / 100.0)[0]
    rise = float(t[above[0]]) if above.size else math.nan
    overshoot = max(0.0, float(np.max(yn)) - 1.0) * 100.0
    outside = np.nonzero(np.abs(yn - 1.0) > settling_percent / 100.0)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(t) - 1:
        settling = math.nan
    else:
        settling = float(t[outside[-1] + 1])
    return {"rise_time": rise, "overshoot_percent": overshoot,
            "settling_time": settling, "final_error": float(yn[-1] - 1.0)}


def response_margins(problem: TuningProblem, t, y, u):
    """(objective, margins) for one response; margins >= 0 means met.

    Response margins are in step-normalised units; effort margins are
    divided by the largest |bound| value so both weigh alike.
    """
    ts = problem.sample_times()
    t, y, u = np.asarray(t), np.asarray(y), np.asarray(u)
    yi = np.interp(ts, t, y)
    ui = np.interp(ts, t, u)
    yn = (yi - problem.initial) / (problem.final - problem.initial)
    upper, lower = problem.step.bounds(problem.duration)
    ub, lb = bound_values(upper, ts), bound_values(lower, ts)
    margins = [ub - yn, yn - lb]
    eff = problem.effort
    scale = max([abs(s[2]) for s in eff.upper + eff.lower]
                + [abs(s[3]) for s in eff.upper + eff.lower] + [1.0])
    # Effort on the full logged grid: a short spike (direct feedthrough of
    # a step into u at t = 0) must not fall between constraint samples.
    te = t
    if eff.upper:
        eu = bound_values(eff.upper, te)
        m = (eu - u) / scale
        margins.append(np.where(np.isnan(eu), 1.0, m))
    if eff.lower:
        el = bound_values(eff.lower, te)
        m = (u - el) / scale
        margins.append(np.where(np.isnan(el), 1.0, m))
    margins = np.concatenate(margins)
    margins = np.where(np.isnan(margins), 1.0, margins)
    dt = problem.sample_interval
    ise = float(np.sum((yn - 1.0) ** 2) * dt / problem.duration)
    if problem.solver.effort_weight > 0:
        ise += problem.solver.effort_weight * float(
            np.sum((ui / scale) ** 2) * dt / problem.duration)
    return ise, margins

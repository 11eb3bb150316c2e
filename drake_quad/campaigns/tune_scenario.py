"""The tuning scenario (``diagrams/tune_<name>.yaml``): a dataclass that IS
its YAML format, loaded strictly with the project's one loader
(:func:`drake_quad.scenario.loading.load_typed`: pydrake's typed YAML, a
misspelt key or a wrong type fails naming the field), then turned into the
frozen :class:`~drake_quad.campaigns.tuning.TuningProblem`, whose own checks
give the ranges; every error names the field path from ``tune``.

The defaults are the tuning dataclasses' own (read from them, not
repeated here).

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints at run time.)
"""

import dataclasses as dc
import pathlib
import typing

from pydrake.systems.analysis import SimulatorConfig

from drake_quad.campaigns.tuning import (
    EffortRequirement, GainVariable, SolverOptions, StepRequirement,
    TuningProblem)
from drake_quad.campaigns.tuning_problems import DEFAULT_SIMULATOR
from drake_quad.scenario.deprecated import move_key
from drake_quad.scenario.loading import config_values, load_typed

_STEP, _SOLVER, _PROBLEM = StepRequirement, SolverOptions, TuningProblem


@dc.dataclass(kw_only=True)
class StepSection:
    """StepRequirement (the step-response envelope); units there."""
    rise_time: float = _STEP.rise_time
    rise_percent: float = _STEP.rise_percent
    settling_time: float = _STEP.settling_time
    settling_percent: float = _STEP.settling_percent
    overshoot_percent: float = _STEP.overshoot_percent
    undershoot_percent: float = _STEP.undershoot_percent


@dc.dataclass(kw_only=True)
class EffortSection:
    """EffortRequirement: piecewise-linear bounds [t0, t1, y0, y1] on u."""
    upper: list[list[float]] = dc.field(default_factory=list)
    lower: list[list[float]] = dc.field(default_factory=list)


@dc.dataclass(kw_only=True)
class GainSection:
    """GainVariable: one decision variable (initial, lower, upper are
    required; table is the Tables 6.2-6.4 value to compare with)."""
    initial: typing.Optional[float] = None
    lower: typing.Optional[float] = None
    upper: typing.Optional[float] = None
    table: typing.Optional[float] = None


@dc.dataclass(kw_only=True)
class SolverSection:
    """SolverOptions (SLSQP); meaning there."""
    max_iterations: int = _SOLVER.max_iterations
    tolerance: float = _SOLVER.tolerance
    finite_difference_step: float = _SOLVER.finite_difference_step
    effort_weight: float = _SOLVER.effort_weight
    objective: str = _SOLVER.objective


@dc.dataclass(kw_only=True)
class TuneScenario:
    """A tuning scenario; the fields of TuningProblem."""
    # Closed loop, a key of campaigns.tuning.PROBLEMS (required).
    problem: str = ""
    duration: float = _PROBLEM.duration
    # The integrator (Drake's SimulatorConfig): fixed-step RK3 at 2 ms.
    simulator: SimulatorConfig = dc.field(
        default_factory=lambda: SimulatorConfig(**DEFAULT_SIMULATOR))
    sample_interval: float = _PROBLEM.sample_interval
    initial: float = _PROBLEM.initial
    final: float = _PROBLEM.final
    step: StepSection = dc.field(default_factory=StepSection)
    effort: EffortSection = dc.field(default_factory=EffortSection)
    # Decision variables by gain name (at least one).
    gains: dict[str, GainSection] = dc.field(default_factory=dict)
    # Gains of the closed loop held fixed, by name.
    fixed: dict[str, float] = dc.field(default_factory=dict)
    solver: SolverSection = dc.field(default_factory=SolverSection)
    workers: int = _PROBLEM.workers


# The owner names the tuning dataclasses' own messages start with -> the
# path of their section.
_OWNERS = {"TuningProblem": "", "StepRequirement": ".step",
           "step": ".step", "EffortRequirement": ".effort",
           "solver": ".solver", "gains": ".gains", "fixed": ".fixed"}


def _with_path(e: ValueError, root: str) -> ValueError:
    msg = str(e)
    owner, dot, rest = msg.partition(".")
    if dot and owner in _OWNERS:
        return ValueError(f"{root}{_OWNERS[owner]}.{rest}")
    return ValueError(f"{root}: {msg}")


def to_problem(s: TuneScenario, root: str = "tune") -> TuningProblem:
    """The frozen TuningProblem of a loaded scenario (its checks run)."""
    gains = {}
    for name, g in s.gains.items():
        missing = [f for f in ("initial", "lower", "upper")
                   if getattr(g, f) is None]
        if missing:
            raise ValueError(f"{root}.gains.{name}: missing required "
                             f"field(s): {', '.join(missing)}")
        gains[name] = GainVariable(initial=g.initial, lower=g.lower,
                                   upper=g.upper, table=g.table)
    try:
        return TuningProblem(
            problem=s.problem, duration=s.duration,
            simulator=dict(config_values(s.simulator)),
            sample_interval=s.sample_interval, initial=s.initial,
            final=s.final, step=StepRequirement(**dc.asdict(s.step)),
            effort=EffortRequirement(upper=s.effort.upper,
                                     lower=s.effort.lower),
            gains=gains, fixed=dict(s.fixed),
            solver=SolverOptions(**dc.asdict(s.solver)), workers=s.workers)
    except ValueError as e:
        raise _with_path(e, root) from None


def _migrate(data, path: str):
    """Deprecated keys: ``time_step`` is ``simulator.max_step_size``."""
    return move_key(data, path, "time_step", "simulator.max_step_size")


def tuning_problem_from_dict(data: dict, path: str = "tune"
                             ) -> TuningProblem:
    """A TuningProblem from an already parsed YAML mapping."""
    return to_problem(load_typed(TuneScenario, data=data, root=path,
                                 migrate=_migrate), path)


def load_tuning_problem(filename: str | pathlib.Path,
                        overrides: str | None = None) -> TuningProblem:
    """Strictly loads ``diagrams/tune_<name>.yaml`` (``overrides``: YAML
    merged last)."""
    return to_problem(load_typed(TuneScenario, filename=filename,
                                 overrides=overrides, root="tune",
                                 migrate=_migrate))


__all__ = ["EffortSection", "GainSection", "SolverSection", "StepSection",
           "TuneScenario", "load_tuning_problem", "to_problem",
           "tuning_problem_from_dict"]

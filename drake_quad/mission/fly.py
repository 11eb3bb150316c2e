"""Flying missions: one mission, or a batch of n missions as one diagram of
width n (drake_quad.plants.width), through the one guarded run loop
(:func:`drake_quad.analysis.guard.run_samples`).

:func:`start_missions` builds the mission diagram of the resolved missions
(:func:`~drake_quad.mission.diagram.MakeMissionDiagram`), its simulator and
initial state; :func:`run_missions` runs it: per sample and per step the
numerical guard, then the stop at DONE or ABORTED (:func:`terminal_step`,
or the caller's ``on_step``). A sample that has ended while others fly is
frozen through the context (its plant's derivatives are zero, its logic no
longer steps, its camera renders no more); the run ends when every sample
has. Each sample then becomes a :class:`MissionRun` of its own (its logs up
to its end, its :class:`~drake_quad.mission.outcome.MissionOutcome`), so a
sample of a batch is reported (``mission_report``, a campaign's
``mission_row``) by the same code as a mission flown alone.
:func:`fly_missions` does both for a list of scenarios;
``drake_quad.mission.run.simulate_mission`` is the single mission with
frame capture, progress and Meshcat on the same path.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from drake_quad.analysis.guard import run_samples
from drake_quad.vision.camera_scene import AnchorRestingCapsules
from drake_quad.mission.diagram import (
    MakeMissionDiagram, SetMissionInitialState)
from drake_quad.mission.supervisor.mode_spec import TERMINAL_MODES
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.outcome import MissionOutcome, outcome_of
from drake_quad.mission.resolve import ResolvedMission, resolve_mission
from drake_quad.mission.scenario import MissionScenario
from drake_quad.planning.obstacle_monitor import COLLISION
from drake_quad.plants.width import FreezeSamples


@dataclasses.dataclass
class MissionRun:
    scenario: MissionScenario
    # Every parameter the mission flew (drake_quad.mission.resolve).
    resolved: ResolvedMission
    # The flown diagram and its root context (None for a sample of a batch
    # of n > 1).
    diagram: object
    context: object
    # How it ended (what the report reads).
    outcome: MissionOutcome
    logs: dict                 # logger name -> (t, data[rows, n])
    final_time: float
    wall_time: float
    frames: list               # (t, label, rgb uint8 (H, W, 3))
    meshcat_html: str | None
    # The named numerical fault that stopped the run (analysis.guard), or
    # a collision with an obstacle (planning.obstacle_monitor.COLLISION),
    # or None; and when [s].
    fault: str | None = None
    fault_time: float | None = None
    # The obstacle monitor's result (min clearance, collisions) and the
    # online planner's statistics and events; None without them.
    obstacles: dict | None = None
    planner: dict | None = None


@dataclasses.dataclass(frozen=True)
class MissionFlight:
    """The built flight of n resolved missions: the diagram (width n), its
    simulator and the simulator's root context (in the initial state)."""
    missions: tuple
    diagram: object
    simulator: object
    context: object

    @property
    def n(self) -> int:
        return len(self.missions)


def start_missions(missions, *, meshcat=None) -> MissionFlight:
    """The :class:`MissionFlight` of ``missions`` (one ResolvedMission or a
    list of them): MakeMissionDiagram, a Simulator with the missions'
    simulator settings (shared), SetMissionInitialState."""
    missions = tuple(missions) if isinstance(missions, (list, tuple)) \
        else (missions,)
    diagram = MakeMissionDiagram(list(missions) if len(missions) > 1
                                 else missions[0], meshcat=meshcat)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(missions[0].run.simulator, simulator)
    context = simulator.get_mutable_context()
    SetMissionInitialState(diagram, context, list(missions))
    return MissionFlight(missions=missions, diagram=diagram,
                         simulator=simulator, context=context)


def terminal_step(flight: MissionFlight):
    """``on_step(root_context, running) -> {j: mode name}`` of
    :func:`run_samples`: the running samples whose supervisor is in a
    terminal mode (DONE, ABORTED). The modes are read again only when the
    mission states change (they are held in the context between ticks)."""
    sup = flight.diagram.GetSubsystemByName("supervisor")
    sup_ctx = sup.GetMyContextFromRoot(flight.context)
    terminal = np.array(sorted(float(int(m)) for m in TERMINAL_MODES))
    checked = [None]

    def on_step(root_context, running):
        states = sup.supervisor_states(sup_ctx)
        if states is checked[0]:
            return None
        checked[0] = states
        modes = np.array([s.mode for s in states], dtype=float)
        return {int(j): Mode(int(modes[j])).name for j in np.flatnonzero(
            np.isin(modes, terminal) & running)}
    return on_step


def sample_logs(diagram, context, j: int, n: int, t_end: float) -> dict:
    """Sample j's logs (logger name -> (t, data[rows, k])) up to t_end."""
    logs = {}
    for s in diagram.GetSystems():
        name = s.get_name()
        if not name.startswith("logger_"):
            continue
        log = s.FindLog(context)
        t, data = log.sample_times(), log.data()
        if n == 1:
            logs[name] = (t.copy(), data.T.copy())
            continue
        keep = t <= t_end + 1e-9
        logs[name] = (t[keep].copy(), data.reshape(
            data.shape[0] // n, n, -1)[:, j, keep].T.copy())
    return logs


def _state_of(flight: MissionFlight):
    """The run loop's ``state_of``: the plant's continuous state (12 n)."""
    plant = flight.diagram.GetSubsystemByName("plant")
    pctx = plant.GetMyContextFromRoot(flight.context)
    if flight.n == 1:
        return lambda _: pctx.get_continuous_state_vector().CopyToVector()
    return lambda _: pctx.get_continuous_state_vector().value()


def anchoring_step(flight: MissionFlight, on_step):
    """``on_step`` after :func:`~drake_quad.vision.camera_scene.
    AnchorRestingCapsules` once per camera period: a capsule resting on
    the ground is drawn as anchored geometry, so the render engine bakes
    the sun's shadow map once instead of at every frame (the camera sees
    no other moving geometry)."""
    diagram = flight.diagram
    period = 1.0 / flight.missions[0].camera.rate_hz
    due = [0.0]

    def step(root_context, running):
        t = root_context.get_time()
        if t >= due[0]:
            AnchorRestingCapsules(diagram, root_context)
            due[0] = t + period
        return on_step(root_context, running)
    return step


def run_missions(flight: MissionFlight, scenarios, *,
                 on_step=None) -> list:
    """Runs ``flight`` to its missions' duration (shared) under
    :func:`run_samples`; ``on_step`` (its signature; default
    :func:`terminal_step`) ends the samples it names. Returns one
    :class:`MissionRun` per sample (``scenarios[j]``: its scenario; with
    its diagram and context at n = 1; ``wall_time`` the run's share)."""
    n, diagram, context = flight.n, flight.diagram, flight.context
    freeze = None if n == 1 else (
        lambda j: FreezeSamples(diagram, context, [j]))
    wall = time.perf_counter()
    results = run_samples(
        flight.simulator, flight.missions[0].run.duration,
        state_of=_state_of(flight), n=n,
        on_step=anchoring_step(
            flight, terminal_step(flight) if on_step is None else on_step),
        freeze=freeze)
    wall = (time.perf_counter() - wall) / n
    runs = []
    for j, (sc, r, res) in enumerate(zip(scenarios, flight.missions,
                                         results)):
        fault, fault_time = res.cause, res.fault_time
        obstacles = planner = None
        if n == 1:
            obstacles, planner = _obstacle_results(diagram, context)
            if fault is None and obstacles is not None and \
                    obstacles["collisions"]:
                fault, fault_time = COLLISION, obstacles["collision_time"]
        runs.append(MissionRun(
            scenario=sc, resolved=r,
            diagram=diagram if n == 1 else None,
            context=context if n == 1 else None,
            outcome=outcome_of(diagram, context, j),
            logs=sample_logs(diagram, context, j, n, res.final_time),
            final_time=res.final_time, wall_time=wall, frames=[],
            meshcat_html=None, fault=fault, fault_time=fault_time,
            obstacles=obstacles, planner=planner))
    return runs


def _obstacle_results(diagram, context):
    """(the obstacle monitor's result, the online planner's statistics and
    events), each None without that block."""
    obstacles = planner = None
    if diagram.HasSubsystemNamed("obstacle_monitor"):
        mon = diagram.GetSubsystemByName("obstacle_monitor")
        obstacles = mon.result(mon.GetMyContextFromRoot(context))
    if diagram.HasSubsystemNamed("online_planner"):
        p = diagram.GetSubsystemByName("online_planner")
        pctx = p.GetMyContextFromRoot(context)
        planner = dict(statistics=p.statistics(pctx), events=p.events(pctx))
    return obstacles, planner


def fly_missions(scenarios: list) -> list:
    """Builds and flies the missions of ``scenarios`` (MissionScenario, each
    resolved once) as one diagram of width len(scenarios); one
    :class:`MissionRun` per scenario. What a batch of n > 1 shares or does
    not fly is refused with the field's name before anything is built
    (:func:`~drake_quad.mission.diagram.check_shared`; saved frames are the
    single mission's, ``simulate_mission``)."""
    if not scenarios:
        raise ValueError("mission batch: missions must hold at least one "
                         "mission")
    missions = [resolve_mission(s) for s in scenarios]
    if len(missions) > 1:
        for k, r in enumerate(missions):
            if r.run.save_frames:
                raise ValueError(f"mission batch: missions[{k}].run."
                                 "save_frames must be false in a batch "
                                 "(frames: simulate_mission)")
    return run_missions(start_missions(missions), scenarios)


__all__ = ["MissionFlight", "MissionRun", "fly_missions", "run_missions",
           "sample_logs", "start_missions", "terminal_step"]

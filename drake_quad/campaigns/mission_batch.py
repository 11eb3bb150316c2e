"""Whole missions of N samples flown as ONE Drake diagram (the batched
path of mission campaigns).

:func:`fly_mission_batch` builds the diagram of
:mod:`~drake_quad.campaigns.mission_batch_diagram` and runs it under one
monitor that does, per sample and per step, what ``simulate_mission`` does
for one mission: the numerical guard (analysis.guard) and the stop at DONE
or ABORTED. A finished sample is frozen through the context (drake_quad.plants.
width: its plant's derivatives are zero, its logic no longer steps, its
camera renders no more); the run ends when every sample has. Each sample
then becomes a :class:`~drake_quad.mission.run.MissionRun` of its own (its
logs up to its end, its :class:`~drake_quad.mission.outcome.MissionOutcome`),
so its campaign row comes from the same ``mission_row`` as a mission flown
alone.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from drake_quad.analysis.guard import SimulationGuard, flagged_samples
from drake_quad.campaigns.kinds import mission_row
from drake_quad.campaigns.mc_schema import MonteCarloConfig
from drake_quad.campaigns.mission_batch_diagram import MakeMissionBatchDiagram
from drake_quad.campaigns.sampling import mission_scenario_for
from drake_quad.mission import faults
from drake_quad.mission.supervisor.mode_spec import TERMINAL_MODES
from drake_quad.mission.outcome import MissionOutcome
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.run import MissionRun
from drake_quad.plants.width import FreezeSamples


class _MissionBatchMonitor:
    """Per sample, what ``simulate_mission``'s guard and ``on_step`` do at
    each step: the numerical guard first (a fault ends the sample with its
    cause), then the stop at a terminal mode (DONE, ABORTED)."""

    def __init__(self, n, *, plant, plant_ctx, supervisor, sup_ctx,
                 freeze, duration):
        self.n = n
        self.plant_ctx = plant_ctx
        self.supervisor, self.sup_ctx = supervisor, sup_ctx
        self._freeze = freeze
        self.guard = SimulationGuard(state_of=lambda _: None)
        self.active = np.ones(n, dtype=bool)
        self.cause = [None] * n
        self.fault_time = [None] * n
        self.final_time = np.full(n, float(duration))
        self._terminal = np.array(sorted(float(int(m))
                                         for m in TERMINAL_MODES))
        self._checked = None  # the mission states the last check read

    def states(self) -> np.ndarray:
        return self.plant_ctx.get_continuous_state_vector().value() \
            .reshape(12, self.n)

    def finish(self, j, t, cause=None):
        self.active[j] = False
        self.final_time[j] = t
        if cause is not None:
            self.cause[j], self.fault_time[j] = cause, t
        self._freeze(j)

    def __call__(self, root):
        t = root.get_time()
        X = self.states()
        for j in np.flatnonzero(flagged_samples(self.guard.limits, X)
                                & self.active):
            cause = self.guard.check(X[:, j].tolist())
            if cause is not None:
                self.finish(j, t, cause=cause)
        states = self.supervisor.supervisor_states(self.sup_ctx)
        if states is not self._checked:  # the modes change only with them
            self._checked = states
            modes = [s.mode for s in states]
            for j in np.flatnonzero(np.isin(modes, self._terminal)
                                    & self.active):
                self.finish(j, t)
        if not self.active.any():
            return EventStatus.ReachedTermination(self.supervisor, "all_done")
        return EventStatus.Succeeded()



def _initial_state(diagram, context, missions, h) -> None:
    """SetMissionInitialState per sample: at rest on the skids at the base,
    the ADRC's ESO on that state with f_z = -g, the true plant parameters,
    the Dryden filters' stationary state, the supervisor's hold point and
    the held flare ceiling."""
    plant, n = h["plant"], len(missions)
    r0 = missions[0]
    x0 = np.zeros((12, n))
    x0[6] = r0.plant.quad.skid_height
    x0[8] = [r.plan.base_xy[0] for r in missions]
    x0[10] = [r.plan.base_xy[1] for r in missions]
    pctx = plant.GetMyMutableContextFromRoot(context)
    pctx.SetContinuousState(x0.ravel())
    h["landing_controller"].SetInitialEstimate(
        context, x0.T, np.tile([0.0, 0.0, 0.0, -r0.plant.quad.gravity],
                               (n, 1)))
    faults.SetFaultInitialState(diagram, context, [r.faults for r in missions])
    sup = h["supervisor"]
    sup_ctx = sup.GetMyMutableContextFromRoot(context)
    sup.set_initial_position(sup_ctx, x0[[8, 10, 6]].T)
    hold = h["thrust_limit_hold"]
    hold.SetVectorState(hold.GetMyMutableContextFromRoot(context),
                        sup.GetOutputPort("thrust_limit").Eval(sup_ctx))


def _sample_logs(loggers, context, j, n, t_end) -> dict:
    """Sample j's logs (logger name -> (t, data[rows, k])) up to t_end."""
    logs = {}
    for name, sink in loggers.items():
        log = sink.FindLog(context)
        t = log.sample_times()
        keep = t <= t_end + 1e-9
        data = log.data()
        rows = data.shape[0] // n
        logs[name] = (t[keep].copy(),
                      data.reshape(rows, n, -1)[:, j, keep].T.copy())
    return logs


def fly_mission_batch(scenarios: list) -> list:
    """Builds and flies the missions of ``scenarios`` (MissionScenario, each
    resolved once) as one batch; one :class:`MissionRun` per scenario
    (``diagram`` and ``context`` None; ``wall_time`` the batch's share)."""
    missions = [resolve_mission(s) for s in scenarios]
    diagram, h = MakeMissionBatchDiagram(missions)
    n = len(missions)
    sim = Simulator(diagram)
    ApplySimulatorConfig(missions[0].run.simulator, sim)
    context = sim.get_mutable_context()
    _initial_state(diagram, context, missions, h)
    plant, sup, camera = h["plant"], h["supervisor"], h["camera"]

    monitor = _MissionBatchMonitor(
        n, plant=plant, plant_ctx=plant.GetMyContextFromRoot(context),
        supervisor=sup, sup_ctx=sup.GetMyContextFromRoot(context),
        freeze=lambda j: FreezeSamples(diagram, context, [j]),
        duration=missions[0].run.duration)
    sim.set_monitor(monitor)
    wall = time.perf_counter()
    try:
        sim.AdvanceTo(missions[0].run.duration)
    except RuntimeError as e:  # the integrator threw: every open sample
        msg = str(e).splitlines()[0][:200]
        for j in np.flatnonzero(monitor.active):
            monitor.finish(j, context.get_time(),
                           cause=f"simulator_error: {msg}")
    wall = (time.perf_counter() - wall) / n
    sup_ctx = sup.GetMyContextFromRoot(context)
    caps_ctx = h["capsules"].GetMyContextFromRoot(context)
    cam_ctx = camera.GetMyContextFromRoot(context)
    runs = []
    for j, (sc, r) in enumerate(zip(scenarios, missions)):
        t_end = float(monitor.final_time[j])
        outcome = MissionOutcome(
            state=sup.mission_state(sup_ctx, j),
            capsule_records=h["capsules"].records(caps_ctx, j),
            frames_rendered=camera.frames_processed(cam_ctx, j))
        runs.append(MissionRun(
            scenario=sc, resolved=r, diagram=None, context=None,
            outcome=outcome,
            logs=_sample_logs(h["loggers"], context, j, n, t_end),
            final_time=t_end, wall_time=wall, frames=[], meshcat_html=None,
            fault=monitor.cause[j], fault_time=monitor.fault_time[j]))
    return runs


def run_mission_batch(config: MonteCarloConfig, samples: list) -> list:
    """The result rows of the mission ``samples`` (drawn dicts) flown as one
    batch: the rows kinds.run_mission_sample gives per sample (to the
    tolerance of tests/test_campaigns_mission_batch.py). ``wall_time`` and
    ``cpu_time`` are the batch's shared out evenly."""
    wall, cpu = time.perf_counter(), time.process_time()
    runs = fly_mission_batch([mission_scenario_for(config, s)
                              for s in samples])
    rows = [mission_row(config, run, s) for run, s in zip(runs, samples)]
    n = max(len(rows), 1)
    wall = (time.perf_counter() - wall) / n
    cpu = (time.process_time() - cpu) / n
    for r in rows:
        r.update(wall_time=wall, cpu_time=cpu, batch_size=len(rows))
    return rows


__all__ = ["fly_mission_batch", "run_mission_batch"]

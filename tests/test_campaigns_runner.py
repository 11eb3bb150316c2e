"""Parallel runner: processes, Dask and in-process give the same rows; the
numerical guard stops runs with a named cause; replay is exact."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.batching import (
    batch_payloads, batch_rows, batch_task)
from drake_quad.campaigns.runner import (
    GuardLimits, SimulationGuard, advance_guarded, run_tasks,
    validate_backend)
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant, hover_state

# A short landing (descent 2 s after the start) keeps each sample < 0.5 s.
SHORT = {"seed": 1,
         "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                      "faults": {"turbulence": {}}},
         "draws": {"position_error_max": 0.5},
         "landing": {"duration": 10.0, "transfer_time": 2.0,
                     "descent_start": 2.0}}


def _rows_key(rows):
    return [(r["index"], r["seed"], r["outcome"], r["landing_error"],
             r["touchdown_speed"]) for r in rows]


def test_processes_dask_and_in_process_agree_and_replay_is_exact():
    config = mc.montecarlo_from_dict(dict(SHORT, n=3))
    payloads = mc.campaign_payloads(config)
    serial = run_tasks(mc.sample_task, payloads, workers=0)
    procs = run_tasks(mc.sample_task, payloads, workers=2)
    assert _rows_key(procs) == _rows_key(serial)
    dask = run_tasks(mc.sample_task, payloads[:2], workers=2,
                     scheduler="local")
    assert _rows_key(dask) == _rows_key(serial[:2])
    # Batches (the CLI's default path) go through Dask as well: one batch
    # per worker, the single rows back in sample order.
    batches = batch_payloads(config, payloads, workers=2)
    assert len(batches) == 2
    batched = batch_rows(batches, run_tasks(batch_task, batches, workers=2,
                                            scheduler="local"))
    for b, s in zip(batched, serial):
        assert (b["index"], b["seed"], b["outcome"]) == (
            s["index"], s["seed"], s["outcome"])
        assert b["landing_error"] == pytest.approx(s["landing_error"],
                                                   abs=1e-9)
    # Every sample has its own seed, and the seed alone reproduces it.
    assert len({r["seed"] for r in serial}) == 3
    r = serial[2]
    replay = mc.run_landing_sample(config, mc.draw_sample(config, r["seed"]))
    assert replay["landing_error"] == r["landing_error"]
    assert replay["touchdown_time"] == r["touchdown_time"]
    # ... and a different seed gives a different sample.
    other = mc.draw_sample(config, r["seed"] + 1)
    assert other["capsule_x"] != mc.draw_sample(config, r["seed"])["capsule_x"]


def test_a_raising_task_is_recorded_not_lost():
    from drake_quad.campaigns.tuning import simulate_step_task
    rows = run_tasks(simulate_step_task, [{"problem": "double_integrator_pd"}],
                     workers=1)
    assert rows[0]["failure"].startswith("exception: KeyError")


def _open_loop(U):
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(PlantConfig(model="B",
                                                   ground_contact=False)))
    src = b.AddSystem(ConstantVectorSource(np.asarray(U, float)))
    b.Connect(src.get_output_port(), plant.GetInputPort("U"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(hover_state(5.0))
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme="runge_kutta2", max_step_size=0.01,
        use_error_control=False), sim)
    guard = SimulationGuard(state_of=lambda c: plant.GetMyContextFromRoot(c)
                            .get_continuous_state_vector().CopyToVector())
    return sim, guard


def test_guard_names_a_fly_away_and_stops_the_run():
    # 100 N on 2 kg: z'' = 50 - 9.81 - 0.3729 z' -> 30 m/s after ~0.76 s.
    sim, guard = _open_loop([100.0, 0, 0, 0])
    cause = advance_guarded(sim, guard, 20.0)
    assert cause == "diverged_velocity"
    t = sim.get_context().get_time()
    # Closed form of z' = (a/k)(1 - exp(-k t)) reaching 30 m/s.
    a, k = 100.0 / 2.0 - 9.81, 0.3729
    t_cross = -math.log(1 - 30.0 * k / a) / k
    assert t_cross <= t < t_cross + 0.05
    assert guard.fault_time == t


def test_guard_names_a_non_finite_state():
    sim, guard = _open_loop([math.nan, 0, 0, 0])
    assert advance_guarded(sim, guard, 5.0) == "non_finite_state"
    assert sim.get_context().get_time() < 0.05


def test_guard_names_a_flip():
    # A roll moment with no counter-action flips the vehicle.
    sim, guard = _open_loop([19.62, 2.0, 0, 0])
    assert advance_guarded(sim, guard, 5.0) == "diverged_attitude"


def test_guard_and_backend_validation():
    with pytest.raises(ValueError, match="attitude"):
        GuardLimits(attitude=0.0)
    for workers, scheduler in [(-1, None), (1.5, None), (0, "local"),
                               (2, "no-such-thing"), (True, None)]:
        with pytest.raises(ValueError):
            validate_backend(workers, scheduler)
    validate_backend(2, "tcp://127.0.0.1:8786")


def test_run_guarded_stops_on_a_step_reason_and_reports_how_it_ended():
    from drake_quad.analysis.guard import run_guarded
    # Hover thrust on 2 kg: no fault; the step callback ends the run at 1 s.
    sim, guard = _open_loop([2.0 * 9.81, 0, 0, 0])
    result = run_guarded(sim, 5.0, guard, on_step=lambda c: (
        "one_second" if c.get_time() >= 1.0 else None))
    assert result.cause is None and result.fault_time is None
    assert result.stop_reason == "one_second"
    assert 1.0 <= result.final_time < 1.0 + 0.011
    # A fault wins over the callback and is named with its time.
    sim, guard = _open_loop([100.0, 0, 0, 0])
    result = run_guarded(sim, 20.0, guard, on_step=lambda c: None)
    assert result.cause == "diverged_velocity" and result.stop_reason is None
    assert result.fault_time == result.final_time < 1.0

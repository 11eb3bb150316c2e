"""Batches of missions the campaigns' draws do not cover, flown as one
diagram of width n (mission.fly.fly_missions) against each mission flown
alone (simulate_mission), on the mission's fixed-step RK2 (10 ms): every
sample takes the steps it takes alone, so transitions, events, final
mode and time are identical and the capsule records and logged states
agree within 1e-9 (numpy's summation order against the scalar path's).

- retrieval-only missions with their own ground capsules and descent
  offsets (one misses the zone of reach and aborts, one grasps);
- deploy missions with their own optimised transit legs (TRANSIT_LQR
  per sample, each sample its own plan and events).
"""

import dataclasses as dc
import math

import numpy as np
import pytest

from drake_quad.mission.diagram import MakeMissionDiagram
from drake_quad.mission.fly import fly_missions
from drake_quad.mission.run import mission_report, simulate_mission
from drake_quad.mission.scenario import FaultSection, short_scenario
from drake_quad.mission.transit.section import TransitSection
from drake_quad.plants.width import SAMPLE_MASK

TOL = 1e-9


def _retrieval_only(ground, descent_offset=(0.0, 0.0), seed=0):
    base = short_scenario()
    return short_scenario(
        deploy=False, seed=seed,
        faults=FaultSection(ground_capsules=ground,
                            descent_offset=list(descent_offset)),
        supervisor=dc.replace(base.supervisor, max_retries=0))


def _close(a, b):
    """Equal structure, floats within TOL."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return (a is None and b is None) or (
            math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOL
    return a == b


def _assert_each_flies_alone(scenarios):
    runs = fly_missions(scenarios)
    for k, (sc, run) in enumerate(zip(scenarios, runs)):
        alone = simulate_mission(sc)
        rb, rs = mission_report(run), mission_report(alone)
        assert rb["transitions"] == rs["transitions"], k
        assert rb["final_mode"] == rs["final_mode"], k
        assert run.final_time == alone.final_time, k
        assert _close(rb["capsules"], rs["capsules"]), k
        assert _close(rb["events"], rs["events"]), k
        assert _close(rb["transit"], rs["transit"]), k
        (tb, xb), (ts, xs) = run.logs["logger_state"], \
            alone.logs["logger_state"]
        assert np.array_equal(tb, ts), k
        assert np.max(np.abs(xb - xs)) <= TOL, k
    return runs


@pytest.mark.slow
def test_ground_capsules_and_descent_offsets_per_sample():
    # Sample 0 descends 0.3 m off its capsule: outside the 0.12 m zone of
    # reach, no retry left, it aborts; sample 1 grasps its own capsule.
    scenarios = [_retrieval_only([[2.0, 1.5]], descent_offset=(0.3, 0.0)),
                 _retrieval_only([[1.7, 1.9]], seed=3)]
    runs = _assert_each_flies_alone(scenarios)
    reps = [mission_report(r) for r in runs]
    assert reps[0]["final_mode"] == "ABORTED"
    assert "zone of reach" in reps[0]["reason"]
    assert reps[1]["success"], reps[1]["reason"]
    assert reps[1]["capsules"][0]["grasp"] == "success"


@pytest.mark.slow
def test_transit_legs_per_sample():
    def deploy(point, seed):
        return short_scenario(
            duration=14.0, deploy=True, retrieve=False, seed=seed,
            survey_points=[point],
            transit=TransitSection(enabled=True, num_segments=20))
    scenarios = [deploy([5.0, 4.0], 0), deploy([3.0, -4.5], 1)]
    d = MakeMissionDiagram(scenarios)
    ctrl = d.GetSubsystemByName("transit_controller")
    assert ctrl.n == 2 and d.HasSubsystemNamed(SAMPLE_MASK)
    assert ctrl.planned_legs(0)[0].leg.goal != ctrl.planned_legs(1)[0].leg.goal
    runs = _assert_each_flies_alone(scenarios)
    for run in runs:
        kinds = [e["kind"] for e in run.outcome.transit_events]
        assert kinds and kinds[0] == "leg_start", kinds

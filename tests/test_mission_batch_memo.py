"""The batch set-point generator's per-sample memos:
a settled segment's reference held by its p1 tuple, the time-free thrust
ceilings and the state-only outputs held by the state object. Outputs
are compared EXACTLY (bytes) with the single generator's functions over
times before, at and after the segments' ends, after a state change that
keeps p1 (and one that gives an equal but new p1), and in two contexts
of one system."""

import numpy as np
import pytest

from drake_quad.control.landing_profile import LandingProfileParams
from drake_quad.mission.batch_supervisor import (
    BatchSetpointGenerator, SampleStates)
from drake_quad.mission.logic_state import MissionState, replace
from drake_quad.mission.modes import Mode
from drake_quad.mission.params import SupervisorParams
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario
from drake_quad.mission.setpoints import (
    SCALAR_OUTPUTS, arm_command, reference, reference_settled,
    segment_values, thrust_limit, thrust_limit_constant)

R = resolve_mission(short_scenario())
PARAMS = SupervisorParams()
PLANS = [R.plan] * 4

# A moving transfer, a hold (T = 0), a descent (Eq 4.85) and a flare.
STATES = [
    MissionState(mode=Mode.FLY_TO_SURVEY, p0=(0.0, 0.0, 2.0),
                 p1=(3.0, -1.0, 2.5), t0=1.0, T=2.0),
    MissionState(mode=Mode.HOVER_CAMERA, p0=(1.0, 1.0, 2.0),
                 p1=(1.0, 1.0, 2.0), t0=0.5, T=0.0),
    MissionState(mode=Mode.DESCEND, p0=(2.0, 0.5, 3.0), p1=(2.0, 0.5, 3.0),
                 t0=0.0, T=0.0, landing=LandingProfileParams(start_time=0.5)),
    MissionState(mode=Mode.LAND, p0=(0.0, 0.0, 0.5), p1=(0.0, 0.0, 0.3),
                 t0=0.0, T=1.5, flare=(2.0, 15.0)),
]


def _expected(states, t):
    ref = np.array([reference(s, t, p.yaw) for s, p in zip(states, PLANS)])
    lim = np.array([thrust_limit(s, PARAMS, t) for s in states])
    scal = {name: np.array([fn(s, p) for s, p in zip(states, PLANS)])
            for name, fn in SCALAR_OUTPUTS}
    scal["arm_command"] = np.array(
        [arm_command(s, PARAMS) for s in states], float).T.ravel()
    scal["segment"] = np.array(
        [segment_values(s) for s in states], float).T.ravel()
    return ref.T.ravel(), lim, scal


def _check(gen, ctx, states, t):
    gen.get_input_port(0).FixValue(ctx, SampleStates(states))
    ctx.SetTime(t)
    ref, lim, scal = _expected(states, t)
    got = gen.GetOutputPort("reference").Eval(ctx)
    assert got.tobytes() == ref.tobytes()
    assert gen.GetOutputPort("thrust_limit").Eval(ctx).tobytes() == \
        lim.tobytes()
    for name, value in scal.items():
        assert gen.GetOutputPort(name).Eval(ctx).tobytes() == \
            value.tobytes(), name


def test_memoised_outputs_equal_the_single_functions_exactly():
    gen = BatchSetpointGenerator(plans=PLANS, params=PARAMS)
    ctx, other = gen.CreateDefaultContext(), gen.CreateDefaultContext()
    states = list(STATES)
    times = (0.0, 1.0, 2.5, 3.0, 3.0 + 1e-12, 3.7, 10.0, 2.0)
    for t in times:
        _check(gen, ctx, states, t)
    # A new state object with the same p1 tuple (a dwell timer ticking)
    # and one with an equal but new p1 tuple; then -0.0 where 0.0 was.
    states[0] = replace(states[0], timers=(("g", 1.0),))
    states[1] = replace(states[1], p1=tuple(states[1].p1))
    states[3] = replace(states[3], p1=(-0.0, 0.0, 0.3), flare=None)
    for t in (10.0, *times):  # first at a settled time: a stale memo shows
        _check(gen, ctx, states, t)
        _check(gen, other, STATES, t)  # the memo serves both contexts


@pytest.mark.parametrize("k", range(len(STATES)))
def test_the_memo_predicates_mean_time_independence(k):
    s = STATES[k]
    for t in (0.0, 1.0, 3.0, 5.0, 50.0):
        if reference_settled(s, t):
            for later in (t, t + 1e-9, t + 1.0, 1e6):
                assert reference(s, later, 0.2).tobytes() == \
                    reference(s, t, 0.2).tobytes()
    if thrust_limit_constant(s):
        assert len({thrust_limit(s, PARAMS, t) for t in (0.0, 2.0, 9.0)}) \
            == 1

"""The supervisor's three boxes (Fig 5.1) as Drake systems: the state
monitor against the closed form of its discrete filter, the set-point
generator's outputs against the table for every mode and its reference
against the quintic and Eq 4.85, and the diagram's names and wiring."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_quad.control.landing_profile import (
    LandingProfileParams, landing_profile)
from drake_quad.mission.supervisor.logic_state import MissionState
from drake_quad.mission.supervisor.mode_spec import MODE_SPEC
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.supervisor.monitor import StateMonitor
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.supervisor.setpoints import SetpointGenerator, reference
from drake_quad.mission.supervisor.params import MissionPlan, quintic
from drake_quad.mission.supervisor.system import Supervisor

P = resolve_mission(MissionScenario()).supervisor
PLAN = MissionPlan()


def test_state_monitor_is_the_first_order_filter_in_closed_form():
    mon = StateMonitor(rate_hz=P.rate_hz, time_constant=P.monitor_time_constant)
    ctx = mon.CreateDefaultContext()
    x0, x1 = np.full(12, 1.0), np.arange(12.0)
    port = mon.GetInputPort("state")
    port.FixValue(ctx, x0)
    sim = Simulator(mon, ctx)
    sim.AdvanceTo(0.0)                 # the first sample initialises it
    out = mon.GetOutputPort("filtered_state")
    assert np.allclose(out.Eval(sim.get_context()), x0)
    port.FixValue(sim.get_mutable_context(), x1)
    h = 1.0 / P.rate_hz
    a = 1.0 - math.exp(-h / P.monitor_time_constant)
    for k in (1, 5, 20):
        sim.AdvanceTo((k - 0.5) * h)   # k - 1 samples of x1 stored
        # The output includes the sample at this instant: k samples.
        expected = x1 + (x0 - x1) * (1.0 - a) ** k
        assert np.allclose(out.Eval(sim.get_context()), expected,
                           atol=1e-12), k
    with pytest.raises(ValueError, match="time_constant"):
        StateMonitor(rate_hz=50.0, time_constant=0.0)


@pytest.mark.parametrize("mode", list(Mode))
def test_setpoint_outputs_read_the_table(mode):
    gen = SetpointGenerator(plan=PLAN, params=P)
    ctx = gen.CreateDefaultContext()
    gen.GetInputPort("mission_state").FixValue(
        ctx, MissionState(mode=mode, phase="retrieve"))
    spec = MODE_SPEC[mode]

    def out(name):
        return gen.GetOutputPort(name).Eval(ctx)

    assert out("controller_mode")[0] == float(spec.controller)
    assert out("camera_enabled")[0] == float(spec.camera)
    assert out("release")[0] == float(spec.release)
    assert out("gripper_command")[0] == (0.0 if spec.gripper_open else 1.0)
    assert out("arm_command")[0] == (P.arm_extend_stroke
                                     if spec.arm_extended else 0.0)
    assert out("unload")[0] == float(spec.at_base)
    assert out("reload")[0] == 0.0     # phase "retrieve": nothing to load
    limit = out("thrust_limit")[0]
    assert limit == (0.0 if spec.on_ground else math.inf)  # no flare yet


@pytest.mark.parametrize("t", [0.0, 0.4, 1.0, 2.9, 3.0, 7.5])
def test_reference_is_the_quintic_or_the_landing_profile(t):
    """The 18-entry reference against numpy's quintic (params.quintic) and
    Eq 4.85 (landing_profile): a transfer from 1 s over 2 s (moving, then
    over: p1 at rest), a hold (T = 0) and a descent."""
    moving = MissionState(mode=Mode.FLY_TO_SURVEY, p0=(0.0, 1.0, 2.0),
                          p1=(3.0, -1.0, 2.5), t0=1.0, T=2.0)
    hold = MissionState(mode=Mode.HOVER_CAMERA, p0=(1.0, 1.0, 2.0),
                        p1=(1.0, 1.0, 2.0), t0=0.5, T=0.0)
    descent = dataclasses.replace(
        hold, mode=Mode.DESCEND, landing=LandingProfileParams(start_time=0.5))
    gen = SetpointGenerator(plan=PLAN, params=P)
    ctx = gen.CreateDefaultContext()
    ctx.SetTime(t)
    for s in (moving, hold, descent):
        gen.GetInputPort("mission_state").FixValue(ctx, s)
        ref = gen.GetOutputPort("reference").Eval(ctx).reshape(6, 3)
        val, rate, acc = quintic(s.p0, s.p1, t - s.t0, s.T)
        want = np.zeros((6, 3))
        want[2, 0] = PLAN.yaw
        want[[4, 5, 3]] = np.stack([val, rate, acc], axis=1)  # x, y, z
        if s.landing is not None:
            want[3] = [float(v) for v in landing_profile(t, s.landing)]
        np.testing.assert_allclose(ref, want, rtol=1e-15, atol=1e-15,
                                   err_msg=f"{s.mode.name} at {t}")
        assert np.array_equal(ref, reference(s, t, PLAN.yaw).reshape(6, 3))
    # Before its start and once over, the transfer is at rest.
    assert (1.0 < t < 3.0) == bool(
        np.any(reference(moving, t, 0.0)[[10, 13, 16]]))


def test_supervisor_diagram_names_and_wiring():
    sup = Supervisor(plan=PLAN, params=P)
    names = {s.get_name() for s in sup.GetSystems()}
    assert names == {"state_monitor", "mission_logic", "setpoint_generator"}
    assert [sup.get_input_port(i).get_name()
            for i in range(sup.num_input_ports())] == [
        "state", "U", "capsule_position_W", "capsule_valid", "capsule_age",
        "arm_state", "holding", "frozen"]
    assert {sup.get_output_port(i).get_name()
            for i in range(sup.num_output_ports())} == {
        "reference", "controller_mode", "camera_enabled", "arm_command",
        "gripper_command", "release", "thrust_limit", "reload", "unload",
        "segment", "mode"}
    # No output is direct feedthrough of an input (the monitor's filter is,
    # but only into the logic's periodic update).
    for i in range(sup.num_input_ports()):
        for j in range(sup.num_output_ports()):
            assert not sup.HasDirectFeedthrough(i, j), (i, j)

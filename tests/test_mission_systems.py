"""The supervisor's three boxes (Fig 5.1) as Drake systems: the state
monitor against the closed form of its discrete filter, the set-point
generator's outputs against the table for every mode, and the diagram's
names and wiring."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_quad.mission.logic_state import MissionState
from drake_quad.mission.mode_spec import MODE_SPEC
from drake_quad.mission.modes import Mode
from drake_quad.mission.monitor import StateMonitor
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.setpoints import SetpointGenerator
from drake_quad.mission.params import MissionPlan
from drake_quad.mission.supervisor import Supervisor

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

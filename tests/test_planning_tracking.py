"""Backstepping tracking an optimised trajectory (planning.tracking): the
position loop's per-axis tilt bound (20 deg, thesis Section 4.2.4) cannot
produce the accelerations of a plan made with a larger bound, so it
saturates and loses the plan; given the plan's own bound it tracks it.
And the offline legs' body-axis tilt bound: a diagonal hop planned with
``tilt_bound="body_axis"`` keeps acos(cos phi cos theta) within max_tilt
at every knot, where the per-axis bound lets it reach
acos(cos^2 max_tilt)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_quad.control.gains import BacksteppingGains
from drake_quad.planning.collocation import solve_trajectory
from drake_quad.planning.constraints import tilt_of
from drake_quad.planning.problem import TrajectoryProblem
from drake_quad.planning.tracking import MakeTrackingDiagram, simulate_tracking
from drake_quad.plants.quadrotor import hover_state


def _hop(max_tilt_deg, goal=(5.0, 0.0), **changes):
    return TrajectoryProblem(
        model="plant_a", start=tuple(hover_state(3.0)),
        goal=tuple(hover_state(3.0, *goal)), num_segments=20,
        duration_bounds=(0.5, 10.0), max_tilt=math.radians(max_tilt_deg),
        max_refinements=2, position_tolerance=1e-2,
        attitude_tolerance=1e-2, **changes)


@pytest.mark.slow
def test_backstepping_tracks_a_plan_only_with_its_tilt_bound():
    # 6 m in 2.6 s: the plan tilts to 31.6 deg per axis.
    res = solve_trajectory(_hop(40.0, goal=(6.0, 0.0), duration=2.6))
    peak = np.abs(res.knot_states[[0, 2]]).max()
    assert peak > math.radians(30.0)      # the plan needs > 20 deg
    good = simulate_tracking(res, mode="backstepping")
    # What is left is the cascade's lag: the position loop's tilt
    # set-points carry no rate (Eq 4.44), the attitude loop follows them
    # about 0.25 s late (docs/online_planner.md).
    assert good["rms_error"] < 0.3
    # The same loop with the position loop's default 20 deg bound.
    d, x_log, _ = MakeTrackingDiagram(res, mode="backstepping")
    ctrl = d.GetSubsystemByName("controller")
    assert ctrl.gains.max_tilt == pytest.approx(math.radians(40.0))
    from drake_quad.control.backstepping import BacksteppingController
    from drake_quad.planning.tracking import _reference_trajectory
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
    from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant
    cfg = PlantConfig(model="A", ground_contact=False)
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(cfg))
    c20 = b.AddSystem(BacksteppingController(
        plant_config=cfg, gains=BacksteppingGains(), period=None))
    ref = b.AddSystem(TrajectorySource(_reference_trajectory(res)))
    b.Connect(plant.get_output_port(), c20.GetInputPort("state"))
    b.Connect(ref.get_output_port(), c20.GetInputPort("reference"))
    b.Connect(c20.GetOutputPort("U_command"), plant.get_input_port(0))
    log = LogVectorOutput(plant.get_output_port(), b, 0.01)
    sim = Simulator(b.Build())
    ctx = sim.get_mutable_context()
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(
        res.knot_states[:, 0])
    sim.AdvanceTo(res.final_time)
    L = log.FindLog(ctx)
    X = L.data()
    R = np.column_stack([res.state_trajectory.value(t).ravel()
                         for t in L.sample_times()])
    err = np.linalg.norm(X[[8, 10, 6]] - R[[8, 10, 6]], axis=0)
    assert np.sqrt(np.mean(err ** 2)) > 3.0 * good["rms_error"]


@pytest.mark.slow
def test_the_body_axis_bound_holds_the_tilt_of_a_diagonal_hop():
    per_axis = solve_trajectory(_hop(25.0, goal=(5.0, 5.0)))
    cone = solve_trajectory(_hop(25.0, goal=(5.0, 5.0),
                                 tilt_bound="body_axis"))
    bound = math.radians(25.0)
    # Per axis: both angles at the bound, the body axis beyond it.
    assert np.abs(per_axis.knot_states[[0, 2]]).max() == pytest.approx(
        bound, abs=1e-5)
    assert tilt_of(per_axis.knot_states).max() > bound + math.radians(5.0)
    assert tilt_of(per_axis.knot_states).max() <= math.acos(
        math.cos(bound) ** 2) + 1e-6
    # The cone: at every knot, and active.
    assert tilt_of(cone.knot_states).max() <= bound + 1e-6
    assert tilt_of(cone.knot_states).max() == pytest.approx(bound, abs=1e-4)
    # A smaller tilt takes longer.
    assert cone.final_time > per_axis.final_time
    assert dataclasses.replace(cone.problem).tilt_bound == "body_axis"


def test_a_bad_tilt_bound_names_the_field():
    with pytest.raises(ValueError, match=r"TrajectoryProblem\.tilt_bound = "
                       r"'diagonal'; allowed values"):
        _hop(25.0, tilt_bound="diagonal")

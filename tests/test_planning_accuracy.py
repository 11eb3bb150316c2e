"""Accuracy you can read: the per-segment error estimate, mesh refinement
to the scenario's tolerance, checked by the test's own integration of the
input through the plant (Drake Simulator, default integrator) and by
closed-form optima."""

import dataclasses
import math
import pathlib

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource

from drake_quad.planning import TrajectoryProblem, solve_trajectory
from drake_quad.planning.accuracy import refine_mesh, segment_accuracy
from drake_quad.planning.scenario import load_scenario, to_problem
from drake_quad.planning.transcriptions import channel_optimum
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant
from drake_quad.scenario.catalog import scenario_file

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = PlantConfig(model="A", ground_contact=False)


def _worst_segment_errors(result):
    """(position [m], attitude [rad]): the largest per-segment miss of the
    next knot, integrating the input through QuadrotorPlant with Drake's
    default integrator (RK3) from each knot -- not the module's code."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(QuadrotorPlant(CONFIG))
    src = builder.AddSystem(TrajectorySource(result.input_trajectory))
    builder.Connect(src.get_output_port(), plant.get_input_port(0))
    sim = Simulator(builder.Build())
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    ctx = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    t, X = result.knot_times, result.knot_states
    pos = att = 0.0
    for k in range(len(t) - 1):
        ctx.SetTime(t[k])
        pc.SetContinuousState(X[:, k])
        sim.Initialize()
        sim.AdvanceTo(t[k + 1])
        e = pc.get_continuous_state_vector().CopyToVector() - X[:, k + 1]
        pos = max(pos, float(np.linalg.norm(e[[8, 10, 6]])))
        att = max(att, float(np.max(np.abs(e[[0, 2, 4]]))))
    return pos, att


@pytest.fixture(scope="module")
def full():
    s = load_scenario(scenario_file("trajopt_full"))
    problem = to_problem(s)
    return problem, solve_trajectory(problem, initial_guess=s.initial_guess)


def test_refined_full_solution_meets_the_tolerance_by_independent_integration(
        full):
    problem, r = full
    assert (problem.position_tolerance, problem.attitude_tolerance) == \
        (1e-3, 1e-3)
    assert r.solver == "casadi_ipopt" and r.status == "Solve_Succeeded"
    assert r.refinements >= 1 and r.num_segments > 50
    assert r.accuracy.met
    pos, att = _worst_segment_errors(r)
    assert pos <= 1e-3 and att <= 1e-3, (pos, att)
    # The module's estimate agrees with the test's own integration.
    assert r.accuracy.attitude_error.max() == pytest.approx(att, rel=0.05)
    # The waypoint moved with the refinement and is still met at rest.
    (w,) = r.problem.waypoints
    np.testing.assert_allclose(r.knot_states[[8, 10, 6], w.knot],
                               (5.0, 5.0, 5.0), atol=1e-7)
    np.testing.assert_allclose(r.knot_states[[1, 3, 5, 7, 9, 11], w.knot],
                               0.0, atol=1e-7)


def test_refinement_reduces_the_error(full):
    problem, r = full
    once = solve_trajectory(problem, refine=False)
    assert once.refinements == 0 and once.num_segments == 50
    pos, att = _worst_segment_errors(once)
    assert max(pos / 1e-3, att / 1e-3) > 5.0      # 50 segments miss it
    ratios = [h["max_error_ratio"] for h in r.history]
    assert ratios[0] == pytest.approx(once.accuracy.ratio.max(), rel=1e-6)
    assert ratios[-1] <= 1.0 < ratios[0]
    # and the optimum itself barely moves (cost within 1 %).
    assert r.cost == pytest.approx(once.cost, rel=1e-2)


def test_segment_accuracy_measures_a_planted_knot_error():
    # Double-integrator roll channel: Hermite-Simpson is exact for a
    # first-order-hold input, so the estimate is ~0 -- until one knot is
    # moved by 3 mrad, which segment k-1 then misses by exactly that.
    p = TrajectoryProblem(model="roll", start=(0.0, 0.0),
                          goal=(0.0872665, 0.0), num_segments=10,
                          duration_bounds=(0.05, 5.0))
    r = solve_trajectory(p)
    acc = r.accuracy
    assert acc.attitude_error.max() < 1e-9
    assert np.all(acc.position_error == 0.0)     # no position row
    X = r.knot_states.copy()
    X[0, 4] += 3e-3
    planted = segment_accuracy(p, CONFIG, r.knot_times, X,
                               r.input_trajectory)
    assert planted.attitude_error[3] == pytest.approx(3e-3, rel=1e-6)
    assert planted.attitude_error[4] == pytest.approx(3e-3, rel=1e-3)
    assert not planted.met
    assert np.delete(planted.attitude_error, [3, 4]).max() < 1e-9


def test_refine_mesh_splits_only_the_bad_segments():
    mesh = np.array([0.25, 0.25, 0.5])
    new, index = refine_mesh(mesh, np.array([0.5, 3.0, 300.0]), 500)
    # 3^(1/4) -> 2 pieces, 300^(1/4) = 4.2 -> capped at 4.
    np.testing.assert_allclose(new, [0.25, 0.125, 0.125] + [0.125] * 4)
    assert list(index) == [0, 1, 3, 7]
    assert refine_mesh(mesh, np.array([2.0, 2.0, 2.0]), 5) == (None, None)


@pytest.mark.parametrize("channel", ["roll", "pitch"])
def test_thesis_transcription_reaches_the_closed_form_optimum(channel):
    # Roll/pitch with the rest at rest: phi'' = (l / Ixx) U2, so the
    # optimum of int (u^2 + 1) dt has T* = (36 d^2 Ixx^2 / l^2)^(1/4) and
    # J* = 4 T*/3 (transcriptions.channel_optimum, derived there).
    p = TrajectoryProblem(model=channel, start=(0.0, 0.0),
                          goal=(math.radians(5.0), 0.0), num_segments=20,
                          duration_bounds=(0.02, 5.0))
    T, J = channel_optimum(p, CONFIG)
    q = CONFIG.quad
    inertia = q.Ixx if channel == "roll" else q.Iyy
    assert T == pytest.approx((36 * math.radians(5.0) ** 2 * inertia ** 2
                               / q.arm_length ** 2) ** 0.25, rel=1e-12)
    assert J == pytest.approx(4.0 * T / 3.0, rel=1e-12)
    thesis = solve_trajectory(p, transcription="thesis")
    hold = solve_trajectory(p, transcription="first_order_hold")
    # Linear optimal input: midpoint controls + Simpson are exact, the
    # trapezoid on a first-order hold is not (O(h^2) high).
    assert thesis.cost == pytest.approx(J, rel=1e-8)
    assert thesis.final_time == pytest.approx(T, rel=1e-6)
    assert hold.cost > J * (1 + 1e-5)
    assert hold.cost == pytest.approx(J, rel=2e-3)


def test_tolerance_fields_are_validated_naming_the_field():
    f = scenario_file("trajopt_full")
    with pytest.raises(ValueError, match=r"trajopt.position_tolerance.*\] m"):
        load_scenario(f, "{position_tolerance: 0.0}")
    with pytest.raises(ValueError, match=r"trajopt.attitude_tolerance.*\] rad"):
        load_scenario(f, "{attitude_tolerance: 2.0}")
    with pytest.raises(ValueError, match="trajopt.max_refinements"):
        load_scenario(f, "{max_refinements: -1}")
    with pytest.raises(ValueError, match="trajopt.transcription"):
        load_scenario(f, "{transcription: trapezoid}")
    with pytest.raises(ValueError, match="casadi_ipopt"):
        load_scenario(f, "{transcription: thesis, solver: drake_ipopt}")
    p = TrajectoryProblem(model="yaw", start=(0, 0), goal=(0.1, 0))
    with pytest.raises(ValueError, match="transcription"):
        solve_trajectory(p, transcription="thesis", solver="drake_ipopt")
    assert dataclasses.replace(p, max_refinements=0).max_refinements == 0

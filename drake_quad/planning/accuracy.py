"""How accurate a collocation optimum is, and where to refine its mesh.

:func:`segment_accuracy` integrates the reconstructed input of each
segment through the plant from the segment's start knot to its end time,
with Drake's Simulator (Runge-Kutta 5, target accuracy 1e-8), and compares
the result with the next knot: the position error [m] and the attitude
error [rad] of every segment. For Plant A the plant is the QuadrotorPlant
TemplateSystem itself, whose gyroscopic term Omega_r comes from its own
Eq 3.8 rotor speeds (the transcription uses a smoothed form), integrated by
a different scheme: an estimate independent of the collocation equations.
A problem with drag (``TrajectoryProblem.drag``) is integrated through
Plant A with that drag as a SymbolicVectorSystem (the planning model's
equations, by another scheme).

:func:`refine_mesh` splits every segment whose error exceeds the tolerance
(GPOPS-II / OptimTraj style h-refinement): into 2, 3 or 4 equal parts by
the error ratio, the Hermite-Simpson local error falling as about h^4.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource

from drake_quad.planning.constraints import ATTITUDE_ROWS, POSITION_ROWS
from drake_quad.planning.dynamics import ChannelPlant, MakeSymbolicPlantA
from drake_quad.planning.result import SegmentAccuracy
from drake_quad.plants.quadrotor import QuadrotorPlant

# Target accuracy of the independent integration (well below the
# tolerances it checks, 1e-3 by default).
INTEGRATION_ACCURACY = 1e-8


def _rows(model: str):
    """(position rows, attitude rows) of the model's state vector."""
    if model == "plant_a":
        return list(POSITION_ROWS), list(ATTITUDE_ROWS)
    if model == "altitude":
        return [0], []
    return [], [0]


def segment_accuracy(problem, config, knot_times, knot_states,
                     input_trajectory) -> SegmentAccuracy:
    """Per-segment error of (knot_times, knot_states) against integrating
    ``input_trajectory`` through the plant from each knot."""
    builder = DiagramBuilder()
    if problem.model != "plant_a":
        system = ChannelPlant(problem.model, config)
    elif problem.drag:
        system = MakeSymbolicPlantA(config, drag=problem.drag)
    else:
        system = QuadrotorPlant(config)
    plant = builder.AddSystem(system)
    src = builder.AddSystem(TrajectorySource(input_trajectory))
    builder.Connect(src.get_output_port(), plant.get_input_port(0))
    sim = Simulator(builder.Build())
    ResetIntegratorFromFlags(sim, "runge_kutta5", 0.1)
    sim.get_mutable_integrator().set_target_accuracy(INTEGRATION_ACCURACY)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    prow, arow = _rows(problem.model)
    S = len(knot_times) - 1
    pos, att = np.zeros(S), np.zeros(S)
    for k in range(S):
        ctx.SetTime(float(knot_times[k]))
        pctx.SetContinuousState(knot_states[:, k])
        sim.Initialize()
        sim.AdvanceTo(float(knot_times[k + 1]))
        x1 = pctx.get_continuous_state_vector().CopyToVector()
        e = x1 - knot_states[:, k + 1]
        if prow:
            pos[k] = float(np.linalg.norm(e[prow]))
        if arow:
            att[k] = float(np.max(np.abs(e[arow])))
    return SegmentAccuracy(
        segment_times=np.asarray(knot_times, float), position_error=pos,
        attitude_error=att, position_tolerance=problem.position_tolerance,
        attitude_tolerance=problem.attitude_tolerance)


def refine_mesh(mesh, ratio, max_segments: int):
    """(new fractions, old knot index -> new knot index, or None if the
    mesh would exceed ``max_segments``). Segments with ratio > 1 are split
    into ceil(ratio^(1/4)) parts, at least 2, at most 4."""
    mesh = np.asarray(mesh, float)
    pieces = np.ones(len(mesh), int)
    bad = ratio > 1.0
    pieces[bad] = np.clip(np.ceil(ratio[bad] ** 0.25), 2, 4).astype(int)
    if pieces.sum() > max_segments:
        return None, None
    new = np.concatenate([np.full(p, s / p) for s, p in zip(mesh, pieces)])
    index = np.concatenate([[0], np.cumsum(pieces)])
    return new, index


def uniform_mesh(num_segments: int) -> np.ndarray:
    return np.full(num_segments, 1.0 / num_segments)


def mesh_from_breaks(times, num_segments: int) -> np.ndarray:
    """Fractions of a guess's own breaks if it has one per knot (the flat
    legs through waypoints), else uniform."""
    times = np.asarray(times, float)
    if len(times) != num_segments + 1 or not math.isfinite(times[-1]):
        return uniform_mesh(num_segments)
    d = np.diff(times)
    if np.any(d <= 0.0):
        return uniform_mesh(num_segments)
    return d / d.sum()

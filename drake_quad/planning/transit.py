"""Optimised transit legs around obstacles, flown under the mission's
disturbances (thesis Section 7.3), against the set-point (quintic) legs.

Each transit leg (base -> survey point, survey point -> base, at the
cruise altitude, rest to rest) is planned by Hermite-Simpson collocation
with mesh refinement (:func:`solve_trajectory`) around the scenario's
keep-out cylinders, on Plant A with the mass and inertia of the
quadrotor-manipulator for that leg (capsule on board outbound, not on the
way back). It is tracked by a time-varying LQR (Drake's finite-horizon LQR
of Plant A along the plan) on Plant B (Eq 4.2, drag, the arm's CoM offset)
under the sinusoidal wind of Eq 3.26 and the Gaussian measurement noise of
Section 3.5.4 (sigma_z = 0.14 m), the controller seeing the noisy state.
When the position error exceeds ``replan_error`` the leg is re-planned
from the current (true) state, warm-started from the shifted plan.

The set-point leg is the mission's: a quintic (minimum-jerk) transfer of
duration max(min_segment_time, 1.875 d / cruise_speed,
sqrt(5.77 d / max_acceleration)) along the straight line, flown by the
same TV-LQR about its differentially flat state and input, so the two legs
differ only in the reference. Metrics per leg: flight time, energy (the
thrust integral of U1 [N s]), peak tilt, tracking error, the closest
approach to an obstacle surface, re-plans.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import (
    FiniteHorizonLinearQuadraticRegulatorOptions,
    MakeFiniteHorizonLinearQuadraticRegulator)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_quad.planning.collocation import replan, solve_trajectory
from drake_quad.planning.constraints import tilt_of
from drake_quad.planning.dynamics import MakeSymbolicPlantA
from drake_quad.planning.guess import quintic_flat_trajectory
from drake_quad.planning.problem import CylinderObstacle, TrajectoryProblem
from drake_quad.planning.transit_settings import TransitPlan, map_obstacles
from drake_quad.plants.disturbances import (NoiseParams, SensorNoise,
                                            SinusoidalWind, WindParams)
from drake_quad.plants.parameters import (QuadrotorParams,
                                          manipulator_mass_properties)
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant, hover_state

# [1/s] the translational drag of Plant B, which flies the legs (Table
# 6.1 row 4, Eq 3.18).
FLOWN_DRAG = QuadrotorParams().drag_translation

# TV-LQR weights (state in thesis order, U1..U4), as planning/tracking.py.
Q = np.diag([10, 1, 10, 1, 10, 1, 100, 10, 100, 10, 100, 10.0])
R = np.diag([0.1, 1.0, 1.0, 10.0])


@dataclasses.dataclass(frozen=True, kw_only=True)
class TransitSettings(TransitPlan):
    """Validated settings of :func:`fly_transit` (from a transit
    scenario, :mod:`drake_quad.planning.transit_scenario`): the plan
    settings of :class:`TransitPlan` and these."""
    base: tuple                      # [m] (x, y)
    survey_point: tuple              # [m] (x, y)
    cruise_altitude: float           # [m]
    cruise_speed: float              # [m/s] set-point legs
    min_segment_time: float          # [s] set-point legs
    max_acceleration: float          # [m/s^2] set-point legs
    wind: WindParams
    noise: NoiseParams
    seed: int


def planning_config(with_capsule: bool) -> PlantConfig:
    """Plant A with the quadrotor-manipulator's mass and inertia (the
    vehicle Plant B flies, with or without the capsule)."""
    base = PlantConfig(model="B", ground_contact=False)
    mp = manipulator_mass_properties(base.quad, base.arm, base.capsule,
                                     with_capsule=with_capsule)
    quad = dataclasses.replace(base.quad, mass=mp.mass, Ixx=mp.Ixx,
                               Iyy=mp.Iyy, Izz=mp.Izz)
    return PlantConfig(model="A", ground_contact=False, quad=quad)


def leg_problem(s: TransitPlan, p0, p1) -> TrajectoryProblem:
    """Rest to rest from hover over p0 to hover over p1 at the cruise
    altitude (``s.cruise_altitude``: TransitSettings or the mission's
    ResolvedTransit), free time, around the keep-out cylinders on the map
    (``map_obstacles(s)``), tilted at most ``max_tilt - tilt_reserve`` (on
    the body axis or per axis, ``tilt_bound``), on Plant A with Plant B's
    drag when ``plan_drag``."""
    return TrajectoryProblem(
        model="plant_a",
        start=tuple(hover_state(s.cruise_altitude, p0[0], p0[1])),
        goal=tuple(hover_state(s.cruise_altitude, p1[0], p1[1])),
        num_segments=s.num_segments, duration_bounds=s.duration_bounds,
        max_tilt=s.max_tilt - s.tilt_reserve, tilt_bound=s.tilt_bound,
        drag=FLOWN_DRAG if s.plan_drag else 0.0,
        position_tolerance=s.position_tolerance,
        attitude_tolerance=s.attitude_tolerance,
        cylinders=tuple(CylinderObstacle(center=o.center,
                                         radius=o.radius + s.keep_out_margin)
                        for o in map_obstacles(s)))


def setpoint_duration(s: TransitSettings, p0, p1) -> float:
    """The mission's quintic transfer time for a horizontal distance d."""
    d = float(np.hypot(p1[0] - p0[0], p1[1] - p0[1]))
    return max(s.min_segment_time, 1.875 * d / s.cruise_speed,
               math.sqrt(5.77 * d / s.max_acceleration))


def _tracking_simulator(x_traj, u_traj, s: TransitSettings, model_config,
                        with_capsule: bool, seed: int, drag: float = 0.0):
    """Plant B + wind + noise + TV-LQR about (x_traj, u_traj) on its own
    time axis (linearising Plant A with ``drag``, the plan's model);
    returns (simulator, plant, state log, input log)."""
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(PlantConfig(
        model="B", ground_contact=False, payload_attached=with_capsule)))
    wind = b.AddNamedSystem("wind", SinusoidalWind(params=s.wind))
    noise = b.AddNamedSystem("noise", SensorNoise(params=s.noise, seed=seed))
    model = MakeSymbolicPlantA(model_config, drag=drag)
    opts = FiniteHorizonLinearQuadraticRegulatorOptions()
    opts.x0, opts.u0, opts.Qf = x_traj, u_traj, Q
    lqr = b.AddNamedSystem("controller", MakeFiniteHorizonLinearQuadraticRegulator(
        model, model.CreateDefaultContext(), t0=x_traj.start_time(),
        tf=x_traj.end_time(), Q=Q, R=R, options=opts))
    b.Connect(wind.get_output_port(), plant.GetInputPort("wind"))
    b.Connect(plant.get_output_port(), noise.GetInputPort("state"))
    b.Connect(noise.GetOutputPort("measured_state"), lqr.get_input_port())
    b.Connect(lqr.get_output_port(), plant.get_input_port(0))
    x_log = LogVectorOutput(plant.get_output_port(), b, 0.01)
    u_log = LogVectorOutput(lqr.get_output_port(), b, 0.01)
    diagram = b.Build()
    sim = Simulator(diagram)
    return sim, plant, x_log, u_log


def _shifted(traj, dt):
    out = copy.copy(traj)
    out.shiftRight(dt)
    return out


def track(plan_x, plan_u, s: TransitSettings, *, with_capsule: bool,
          model_config, t_start: float, x0, result=None, seed: int = 0):
    """Fly one leg from x0 at absolute time t_start along the plan (plan
    time 0..T); re-plan (if ``result``, a TrajectoryResult, is given) when
    the position error exceeds ``s.replan_error`` with more than
    ``s.min_replan_horizon`` of the plan left. Returns a dict of the
    logged times, states, inputs, references and the number of re-plans."""
    T = plan_x.end_time()
    x_ref, u_ref = _shifted(plan_x, t_start), _shifted(plan_u, t_start)
    ts, xs, us, refs, replans = [], [], [], [], 0
    x = np.asarray(x0, float)
    t = t_start
    while True:
        sim, plant, x_log, u_log = _tracking_simulator(
            x_ref, u_ref, s, model_config, with_capsule, seed + replans,
            drag=0.0 if result is None else result.problem.drag)
        ctx = sim.get_mutable_context()
        ctx.SetTime(t)
        plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x)
        sim.Initialize()
        t_end = x_ref.end_time()
        replanned = False
        while t < t_end - 1e-9:
            t = min(t + s.check_interval, t_end)
            sim.AdvanceTo(t)
            x = plant.GetMyContextFromRoot(ctx) \
                .get_continuous_state_vector().CopyToVector()
            err = np.linalg.norm(x[[8, 10, 6]]
                                 - x_ref.value(t).ravel()[[8, 10, 6]])
            if (result is not None and err > s.replan_error
                    and replans < s.max_replans
                    and t_end - t > s.min_replan_horizon):
                replanned = True
                break
        xl, ul = x_log.FindLog(ctx), u_log.FindLog(ctx)
        keep = xl.sample_times() <= t + 1e-9
        ts.append(xl.sample_times()[keep])
        xs.append(xl.data()[:, keep])
        us.append(ul.data()[:, keep])
        refs.append(np.column_stack([x_ref.value(ti).ravel()
                                     for ti in ts[-1]]))
        if not replanned:
            break
        replans += 1
        result = replan(result, t_now=t - t_start, current_state=x,
                        config=model_config)
        t_start = t
        x_ref = _shifted(result.state_trajectory, t)
        u_ref = _shifted(result.input_trajectory, t)
    return {"times": np.concatenate(ts), "states": np.hstack(xs),
            "inputs": np.hstack(us), "references": np.hstack(refs),
            "replans": replans, "planned_time": T}


def leg_metrics(run: dict, obstacles) -> dict:
    """Flight time, energy (thrust integral), peak tilt of the body axis
    (acos(cos phi cos theta)) and of roll or pitch alone, tracking error
    and the closest approach of the vehicle's centre to an obstacle's
    surface (negative: through it) of a flown leg."""
    t, X, U = run["times"], run["states"], run["inputs"]
    err = np.linalg.norm(X[[8, 10, 6]] - run["references"][[8, 10, 6]],
                         axis=0)
    clearance = min((float(np.min(np.hypot(X[8] - c.center[0],
                                            X[10] - c.center[1])) - c.radius)
                     for c in obstacles), default=math.inf)
    return {"flight_time_s": float(t[-1] - t[0]),
            "thrust_integral_Ns": float(np.trapezoid(U[0], t)),
            "peak_tilt_deg": float(np.degrees(np.max(tilt_of(X)))),
            "peak_roll_pitch_deg": float(np.degrees(np.max(np.abs(
                X[[0, 2]])))),
            "rms_tracking_error_m": float(np.sqrt(np.mean(err ** 2))),
            "max_tracking_error_m": float(np.max(err)),
            "min_clearance_m": clearance, "replans": run["replans"]}


def fly_leg(s: TransitSettings, p0, p1, *, with_capsule: bool,
            t_start: float = 0.0):
    """One leg p0 -> p1, optimised and set-point, flown from hover over p0
    at absolute time ``t_start``. Returns (plan, optimised run, set-point
    run)."""
    cfg = planning_config(with_capsule)
    problem = leg_problem(s, p0, p1)
    x0 = np.array(problem.start)
    plan = solve_trajectory(problem, config=cfg)
    opt = track(plan.state_trajectory, plan.input_trajectory, s,
                with_capsule=with_capsule, model_config=cfg, t_start=t_start,
                x0=x0, result=plan, seed=s.seed)
    sx, su = quintic_flat_trajectory(x0, problem.goal,
                                     setpoint_duration(s, p0, p1), cfg)
    sp = track(sx, su, s, with_capsule=with_capsule, model_config=cfg,
               t_start=t_start, x0=x0, seed=s.seed)
    return plan, opt, sp


def fly_transit(s: TransitSettings) -> dict:
    """Both legs (capsule on board outbound, not on the way back),
    optimised and set-point, flown under the disturbances. Returns
    {"legs": [metrics...], "plans": [TrajectoryResult, ...], "runs": [...]}."""
    legs, plans, runs = [], [], []
    for name, p0, p1, capsule in (
            ("base -> survey point", s.base, s.survey_point, True),
            ("survey point -> base", s.survey_point, s.base, False)):
        plan, opt, sp = fly_leg(s, p0, p1, with_capsule=capsule)
        plans.append(plan)
        runs.append({"optimised": opt, "set-point": sp})
        for kind, run in (("optimised", opt), ("set-point", sp)):
            legs.append({"leg": name, "kind": kind,
                         **leg_metrics(run, s.obstacles)})
    return {"legs": legs, "plans": plans, "runs": runs}


def markdown_table(legs) -> str:
    lines = ["| leg | reference | flight time [s] | thrust integral [N s] "
             "| peak tilt, body axis / roll or pitch [deg] | rms / max "
             "tracking error [m] | closest obstacle surface [m] | re-plans |",
             "|---|---|---|---|---|---|---|---|"]
    for m in legs:
        lines.append(
            f"| {m['leg']} | {m['kind']} | {m['flight_time_s']:.2f} | "
            f"{m['thrust_integral_Ns']:.1f} | {m['peak_tilt_deg']:.1f} / "
            f"{m['peak_roll_pitch_deg']:.1f} | "
            f"{m['rms_tracking_error_m']:.3f} / "
            f"{m['max_tracking_error_m']:.3f} | {m['min_clearance_m']:.2f} "
            f"| {m['replans']} |")
    return "\n".join(lines)


__all__ = ["TransitSettings", "fly_leg", "fly_transit",
           "leg_metrics", "leg_problem", "markdown_table", "planning_config",
           "setpoint_duration", "track"]

"""Figures of thesis Section 6.5 (Figs 6.60-6.67): each channel's optimised
state (q and q') and its control input; for Plant A the position, attitude
and the four inputs with the tracking runs overlaid."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_quad.planning.dynamics import CHANNELS  # noqa: E402

# channel -> (dynamics figure, input figure)
FIGURES = {"altitude": ("Fig 6.60", "Fig 6.61"), "yaw": ("Fig 6.62", "Fig 6.63"),
           "roll": ("Fig 6.64", "Fig 6.65"), "pitch": ("Fig 6.66", "Fig 6.67")}
_INPUT = {"altitude": "U1 [N]", "roll": "U2 [N]", "pitch": "U3 [N]",
          "yaw": "U4 [N m]"}


def plot_channel(result, out_dir: pathlib.Path, tracking=()) -> list[pathlib.Path]:
    """Writes <channel>_dynamics.png and <channel>_input.png."""
    ch = result.problem.model
    _, _, label, unit = CHANNELS[ch]
    t = np.linspace(0.0, result.final_time, 400)
    X = np.column_stack([result.state_trajectory.value(ti).ravel() for ti in t])
    U = np.column_stack([result.input_trajectory.value(ti).ravel() for ti in t])
    scale = 1.0 if unit == "m" else 180.0 / np.pi
    shown = "m" if unit == "m" else "deg"
    f_dyn, f_in = FIGURES[ch]
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    ax[0].plot(t, X[0] * scale, label="optimised")
    ax[0].plot(result.knot_times, result.knot_states[0] * scale, ".", ms=3,
               label="knots")
    for run in tracking:
        ax[0].plot(run["times"], run["states"][0] * scale, "--",
                   label=run["mode"].replace("_", " "))
    ax[0].set_ylabel(f"{label} [{shown}]")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, X[1] * scale)
    ax[1].set_ylabel(f"{label}' [{shown}/s]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle(f"{f_dyn}: {ch} dynamics (Hermite-Simpson, "
                 f"{result.problem.num_segments} segments)")
    p1 = out_dir / f"{ch}_dynamics.png"
    fig.savefig(p1, dpi=90)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(t, U[0], label="u*(t)")
    ax.plot(result.knot_times, result.knot_inputs[0], ".", ms=3)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(_INPUT[ch])
    ax.set_title(f"{f_in}: {ch} control input, cost {result.cost:.4g}")
    fig.tight_layout()
    p2 = out_dir / f"{ch}_input.png"
    fig.savefig(p2, dpi=90)
    plt.close(fig)
    return [p1, p2]


def plot_full(result, out_dir: pathlib.Path, tracking=()) -> list[pathlib.Path]:
    """Writes plant_a_states.png (position, attitude) and plant_a_inputs.png."""
    t = np.linspace(0.0, result.final_time, 400)
    X = np.column_stack([result.state_trajectory.value(ti).ravel() for ti in t])
    U = np.column_stack([result.input_trajectory.value(ti).ravel() for ti in t])
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for i, n in ((8, "x"), (10, "y"), (6, "z")):
        line, = ax[0].plot(t, X[i], label=n)
        for run in tracking:
            ax[0].plot(run["times"], run["states"][i], "--", lw=0.8,
                       color=line.get_color())
    ax[0].set_ylabel("position [m] (dashed: tracking)")
    ax[0].legend(fontsize=8)
    for i, n in ((0, "roll"), (2, "pitch"), (4, "yaw")):
        ax[1].plot(t, np.degrees(X[i]), label=n)
    ax[1].set_ylabel("angle [deg]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=8)
    fig.suptitle(f"Plant A, Hermite-Simpson {result.problem.num_segments} "
                 f"segments: T = {result.final_time:.3f} s, cost "
                 f"{result.cost:.5g}")
    p1 = out_dir / "plant_a_states.png"
    fig.savefig(p1, dpi=90)
    plt.close(fig)
    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(7, 7))
    for i, n in enumerate(("U1 [N]", "U2 [N]", "U3 [N]", "U4 [N m]")):
        ax[i].plot(t, U[i])
        ax[i].set_ylabel(n)
    ax[-1].set_xlabel("t [s]")
    p2 = out_dir / "plant_a_inputs.png"
    fig.savefig(p2, dpi=90)
    plt.close(fig)
    return [p1, p2]


def plot_accuracy(result, out_dir: pathlib.Path) -> pathlib.Path:
    """Writes <model>_accuracy.png: each segment's position and attitude
    error (input integrated through the plant from the segment's start
    knot) against the tolerances, and the segment lengths."""
    acc = result.accuracy
    t = result.knot_times
    mid = 0.5 * (t[:-1] + t[1:])
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    floor = 1e-12
    if np.any(acc.position_error > 0):
        ax[0].semilogy(mid, np.maximum(acc.position_error, floor), ".-",
                       ms=3, label="position [m]")
        ax[0].axhline(acc.position_tolerance, color="C0", ls="--", lw=0.8,
                      label="position tolerance")
    if np.any(acc.attitude_error > 0):
        ax[0].semilogy(mid, np.maximum(acc.attitude_error, floor), ".-",
                       ms=3, color="C1", label="attitude [rad]")
        ax[0].axhline(acc.attitude_tolerance, color="C1", ls=":", lw=0.8,
                      label="attitude tolerance")
    ax[0].set_ylabel("segment error")
    ax[0].legend(fontsize=7)
    ax[1].semilogy(mid, np.diff(t), ".", ms=3)
    ax[1].set_ylabel("segment length [s]")
    ax[1].set_xlabel("t [s]")
    fig.suptitle(f"{result.problem.model}: {result.num_segments} segments "
                 f"after {result.refinements} refinements, tolerance "
                 f"{'met' if acc.met else 'NOT met'} ({result.solver}, "
                 f"{result.transcription})", fontsize=9)
    path = out_dir / f"{result.problem.model}_accuracy.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_transit(out: dict, settings, out_dir: pathlib.Path) -> pathlib.Path:
    """Writes transit_paths.png: plan view of the flown legs (optimised
    and set-point), the plans, the obstacles and their keep-out circles."""
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    th = np.linspace(0.0, 2 * np.pi, 100)
    for o in settings.obstacles:
        ax.fill(o.center[0] + o.radius * np.cos(th),
                o.center[1] + o.radius * np.sin(th), color="m", alpha=0.6)
        r = o.radius + settings.keep_out_margin
        ax.plot(o.center[0] + r * np.cos(th), o.center[1] + r * np.sin(th),
                "m:", lw=0.8)
    for i, (plan, runs) in enumerate(zip(out["plans"], out["runs"])):
        ax.plot(plan.knot_states[8], plan.knot_states[10], "k.", ms=2,
                label="plan knots" if i == 0 else None)
        for kind, style in (("optimised", "C0-"), ("set-point", "C1--")):
            X = runs[kind]["states"]
            ax.plot(X[8], X[10], style, lw=1,
                    label=f"flown, {kind}" if i == 0 else None)
    ax.plot(*settings.base, "ks")
    ax.plot(*settings.survey_point, "k^")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8)
    ax.set_title("transit legs (dotted: keep-out)", fontsize=9)
    path = out_dir / "transit_paths.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path

"""The thesis's Chapter 6 figures, drawn from a :class:`SimulationLog`.

One PNG per figure, named after it (``fig6_24_altitude_adrc.png``), drawn
by the figure's ``kind`` (see ``drake_quad.experiments.scenario.FIGURE_KINDS``).
Angles are plotted in degrees.
"""

from __future__ import annotations

import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_quad.analysis.logging import CHANNELS, SimulationLog  # noqa: E402
from drake_quad.experiments.scenario import FigureSpec, figure_file  # noqa: E402

_STATE_INDEX = {"phi": 0, "theta": 2, "psi": 4, "z": 6, "x": 8, "y": 10}
_ANGLE = ("phi", "theta", "psi")
_LABEL = {"phi": "roll phi [deg]", "theta": "pitch theta [deg]",
          "psi": "yaw psi [deg]", "z": "altitude z [m]", "x": "x [m]",
          "y": "y [m]"}
_RATE_LABEL = {"phi": "roll rate [deg/s]", "theta": "pitch rate [deg/s]",
               "psi": "yaw rate [deg/s]", "z": "vertical velocity [m/s]",
               "x": "x velocity [m/s]", "y": "y velocity [m/s]"}
_U_LABEL = {"U1": "U1 thrust [N]", "U2": "U2 [N]", "U3": "U3 [N]",
            "U4": "U4 [N m]"}


def _scale(channel: str) -> float:
    return math.degrees(1.0) if channel in _ANGLE else 1.0


def _draw(ax, fig: FigureSpec, log: SimulationLog) -> None:
    t, k, ch = log.t, fig.kind, fig.channel
    if k in ("state", "velocity"):
        i = _STATE_INDEX[ch] + (1 if k == "velocity" else 0)
        s = _scale(ch)
        if log.has("measured_state") and k == "state" and not np.allclose(
                log["measured_state"][:, i], log["state"][:, i]):
            ax.plot(t, s * log["measured_state"][:, i], color="0.75",
                    lw=0.6, label="measured (noisy)")
        ax.plot(t, s * log["state"][:, i], lw=1.5, label="true")
        if log.has("estimated_state"):
            ax.plot(t, s * log["estimated_state"][:, i], "--", lw=1.2,
                    label="estimated (ESO)")
        if k == "state":
            ax.plot(t, s * log.reference_value(ch), ":", color="k", lw=1.2,
                    label="set-point (Eq 4.44)" if ch in ("phi", "theta")
                    and log.has("attitude_setpoint") else "reference")
        ax.set_ylabel(_LABEL[ch] if k == "state" else _RATE_LABEL[ch])
    elif k == "input":
        j = int(ch[1]) - 1
        ax.plot(t, log["U"][:, j], lw=1.2, label="achieved (mixer)")
        if not np.allclose(log["U_command"][:, j], log["U"][:, j]):
            ax.plot(t, log["U_command"][:, j], "--", lw=0.8,
                    label="commanded")
        ax.set_ylabel(_U_LABEL[ch])
    elif k == "disturbance":
        j = CHANNELS.index(ch)
        ax.plot(t, log["true_disturbance"][:, j], lw=1.5,
                label="true f (plant model)")
        if log.has("total_disturbance"):
            ax.plot(t, log["total_disturbance"][:, j], "--", lw=1.2,
                    label="ESO estimate")
        ax.set_ylabel(f"total disturbance, {ch} channel")
    elif k == "estimation_error":
        i = _STATE_INDEX[ch]
        s = _scale(ch)
        est = log["estimated_state"]
        ax.plot(t, s * (log["state"][:, i] - est[:, i]), label="value error")
        ax.plot(t, s * (log["state"][:, i + 1] - est[:, i + 1]),
                label="rate error")
        ax.set_ylabel(f"ESO error, {ch}")
    elif k == "ground_effect":
        ax.plot(t, log["ground_effect"][:, 0], label="G (Eq 3.25)")
        ax2 = ax.twinx()
        ax2.plot(t, log["state"][:, 6], color="C1", lw=0.8,
                 label="altitude z")
        ax2.set_ylabel("z [m]")
        ax.set_ylabel("ground-effect factor G")
    elif k == "noise_integrator":
        # Fig 6.50: the noisy measurement and its integral (Eq 4.74) against
        # the integral of the true altitude.
        dt = np.diff(t, prepend=t[0])
        noisy = log["measured_state"][:, 6]
        ax.plot(t, noisy - log["state"][:, 6], color="0.6", lw=0.6,
                label="noise n_z")
        ax.plot(t, np.cumsum((noisy - log["state"][:, 6]) * dt), lw=1.5,
                label="integral of n_z (Eq 4.74)")
        ax.set_ylabel("[m], [m s]")
    elif k == "arm_position":
        ax.plot(t, 100 * log["arm_state"][:, 0], label="q")
        ax.set_ylabel("end-effector position [cm]")
    elif k == "arm_velocity":
        ax.plot(t, 100 * log["arm_state"][:, 1], label="q'")
        ax.set_ylabel("end-effector velocity [cm/s]")
    elif k == "arm_input":
        ax.plot(t, log["arm_U"][:, 0], label="U_tau")
        ax.set_ylabel("U_tau [N]")
    else:
        raise ValueError(f"figure kind {k!r} unknown")


def plot_figure(fig: FigureSpec, log: SimulationLog,
                out_dir: pathlib.Path) -> pathlib.Path:
    """Draws one thesis figure; returns the PNG path."""
    f, ax = plt.subplots(figsize=(6.4, 3.6), dpi=110)
    try:
        _draw(ax, fig, log)
        ax.set_xlabel("time [s]")
        ax.set_title(f"Fig {fig.number}: {fig.title}", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        f.tight_layout()
        path = out_dir / f"{figure_file(fig)}.png"
        f.savefig(path)
    finally:
        plt.close(f)
    return path


def plot_figures(figures, log: SimulationLog, out_dir: pathlib.Path
                 ) -> list[pathlib.Path]:
    return [plot_figure(fig, log, out_dir) for fig in figures]


def plot_bars(table: list[dict], metric: str, path: pathlib.Path,
              title: str) -> pathlib.Path:
    """A grouped bar chart of one metric: one group per case, one bar per
    controller (for ``drake-quad compare``)."""
    cases = list(dict.fromkeys(r["case"] for r in table))
    ctrls = list(dict.fromkeys(r["controller"] for r in table))
    f, ax = plt.subplots(figsize=(7.5, 3.8), dpi=110)
    try:
        width = 0.8 / max(1, len(ctrls))
        for j, c in enumerate(ctrls):
            vals = []
            for case in cases:
                row = [r for r in table if r["case"] == case and
                       r["controller"] == c]
                v = row[0].get(metric) if row else None
                vals.append(np.nan if v is None else v)
            ax.bar(np.arange(len(cases)) + j * width, vals, width, label=c)
        ax.set_xticks(np.arange(len(cases)) + 0.4 - width / 2)
        ax.set_xticklabels(cases, rotation=20, fontsize=8)
        ax.set_ylabel(metric)
        ax.set_title(title, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
        f.tight_layout()
        f.savefig(path)
    finally:
        plt.close(f)
    return path


def plot_overlay(runs: dict[str, SimulationLog], signal: str, column: int,
                 path: pathlib.Path, title: str, ylabel: str,
                 reference: bool = False) -> pathlib.Path:
    """One signal of several runs on one axis (disturbance rejection)."""
    f, ax = plt.subplots(figsize=(6.4, 3.6), dpi=110)
    try:
        for label, log in runs.items():
            ax.plot(log.t, log[signal][:, column], lw=1.2, label=label)
        if reference and runs:
            log = next(iter(runs.values()))
            ax.plot(log.t, log["reference"][:, 9], ":", color="k",
                    label="reference")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        f.tight_layout()
        f.savefig(path)
    finally:
        plt.close(f)
    return path

"""Mission plots: 3D path, altitude with the modes shaded, x-y track with the
capsules and their zones of reach (Eq 5.1), control inputs."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_quad.mission.modes import Mode  # noqa: E402


def _mode_spans(run):
    t, m = run.logs["logger_mode"]
    m = m[:, 0].astype(int)
    spans, start = [], 0
    for k in range(1, len(m) + 1):
        if k == len(m) or m[k] != m[start]:
            spans.append((t[start], t[min(k, len(t) - 1)], Mode(m[start])))
            start = k
    return spans


def plot_mission(run, report, out_dir: pathlib.Path) -> dict:
    out_dir = pathlib.Path(out_dir)
    ts, X = run.logs["logger_state"]
    tr, R = run.logs["logger_reference"]
    paths = {}
    caps = report["capsules"]
    impacts = [c.get("impact_point") for c in caps]
    impacts = [p for p in impacts if p is not None]
    if not impacts and run.scenario.faults.ground_capsules:
        impacts = [list(p) + [0.0] for p in run.scenario.faults.ground_capsules]
    surveys = np.array([c["survey_point"] for c in caps])
    stored = np.array([c["stored_point"] for c in caps])

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(X[:, 8], X[:, 10], X[:, 6], lw=1.2, label="vehicle")
    for p in impacts:
        ax.scatter(p[0], p[1], 0.0, c="b", marker="o", s=30)
    ax.scatter(surveys[:, 0], surveys[:, 1], 0 * surveys[:, 0], c="k",
               marker="x", label="survey points")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.set_title("Mission path (blue: capsules)")
    ax.legend(loc="upper left")
    paths["path_3d.png"] = out_dir / "path_3d.png"
    fig.savefig(paths["path_3d.png"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(11, 4.5))
    cmap = plt.get_cmap("tab20")
    seen = set()
    for t0, t1, mode in _mode_spans(run):
        ax.axvspan(t0, t1, color=cmap(int(mode) % 20), alpha=0.25, lw=0,
                   label=None if mode in seen else mode.name)
        seen.add(mode)
    ax.plot(ts, X[:, 6], "k", lw=1.2, label="z (true)")
    ax.plot(tr, R[:, 9], "r--", lw=1.0, label="z reference")
    ax.set_xlabel("t [s]"), ax.set_ylabel("altitude z [m]")
    ax.set_title("Altitude with the supervisor's modes shaded")
    ax.legend(fontsize=6, ncol=2, loc="upper right")
    fig.tight_layout()
    paths["altitude_modes.png"] = out_dir / "altitude_modes.png"
    fig.savefig(paths["altitude_modes.png"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    ax.plot(X[:, 8], X[:, 10], lw=1.0, label="vehicle track")
    zeta = report["zone_of_reach_radius"]
    th = np.linspace(0, 2 * np.pi, 100)
    for k, p in enumerate(impacts):
        ax.plot(p[0], p[1], "bo", ms=5, label="capsule" if k == 0 else None)
        ax.plot(p[0] + zeta * np.cos(th), p[1] + zeta * np.sin(th), "g-",
                lw=1.0, label="zone of reach (Eq 5.1)" if k == 0 else None)
    ax.plot(surveys[:, 0], surveys[:, 1], "kx", label="survey points")
    ax.plot(stored[:, 0], stored[:, 1], "m+", ms=10,
            label="stored points (x*, y*)")
    ax.plot(*run.scenario.base, "ks", label="base")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]")
    ax.set_title("x-y track, capsules and zones of reach")
    ax.legend(fontsize=7)
    paths["xy_track.png"] = out_dir / "xy_track.png"
    fig.savefig(paths["xy_track.png"], dpi=110)
    plt.close(fig)

    # Zoom on each capsule's landing.
    tu, U = run.logs["logger_U"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 7), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("U1 [N]", "U2 [N]", "U3 [N]",
                                              "U4 [N m]"))):
        ax.plot(tu, U[:, k], lw=0.8)
        ax.set_ylabel(name)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Control inputs (achieved by the mixer)")
    fig.tight_layout()
    paths["inputs.png"] = out_dir / "inputs.png"
    fig.savefig(paths["inputs.png"], dpi=110)
    plt.close(fig)
    return paths


__all__ = ["plot_mission"]

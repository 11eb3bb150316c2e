"""Mission plots: 3D path, altitude with the modes shaded, x-y track with the
capsules and their zones of reach (Eq 5.1), control inputs."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_quad.mission.supervisor.modes import Mode  # noqa: E402


def _mode_spans(run):
    t, m = run.logs["logger_mode"]
    m = m[:, 0].astype(int)
    spans, start = [], 0
    for k in range(1, len(m) + 1):
        if k == len(m) or m[k] != m[start]:
            spans.append((t[start], t[min(k, len(t) - 1)], Mode(m[start])))
            start = k
    return spans


def _shade_modes(ax, run, *, legend: bool):
    cmap = plt.get_cmap("tab20")
    seen = set()
    for t0, t1, mode in _mode_spans(run):
        ax.axvspan(t0, t1, color=cmap(int(mode) % 20), alpha=0.35, lw=0,
                   label=None if (mode in seen or not legend) else mode.name)
        seen.add(mode)


def _moving_average(y, n):
    if n <= 1 or len(y) < n:
        return y
    k = np.ones(n) / n
    return np.convolve(y, k, mode="same")


def plot_mission(run, report, out_dir: pathlib.Path) -> dict:
    out_dir = pathlib.Path(out_dir)
    ts, X = run.logs["logger_state"]
    tr, R = run.logs["logger_reference"]
    paths = {}
    caps = report["capsules"]
    impacts = [c.get("impact_point") for c in caps]
    if not any(p is not None for p in impacts) and \
            run.scenario.faults.ground_capsules:
        impacts = [list(p) + [0.0] for p in run.scenario.faults.ground_capsules]
    impacts = [p for p in impacts if p is not None]
    surveys = np.array([c["survey_point"] for c in caps])
    stored = np.array([c["stored_point"] for c in caps])
    touchdowns = [e for e in report["events"] if e["kind"] == "touchdown"]

    fig = plt.figure(figsize=(8, 6.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(X[:, 8], X[:, 10], X[:, 6], lw=1.0, label="vehicle")
    for k, p in enumerate(impacts):
        ax.scatter(p[0], p[1], 0.0, c="b", marker="o", s=30,
                   label="capsule impact" if k == 0 else None)
    ax.scatter(surveys[:, 0], surveys[:, 1], 0 * surveys[:, 0], c="r",
               marker="x", s=60, label="survey points")
    ax.scatter(*run.scenario.base, 0.0, c="k", marker="s", s=40,
               label="base")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.set_title("Mission path")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    paths["path_3d.png"] = out_dir / "path_3d.png"
    fig.savefig(paths["path_3d.png"], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(13, 4.8))
    _shade_modes(ax, run, legend=True)
    ax.plot(ts, X[:, 6], "k", lw=1.0, label="z (true)")
    ax.plot(tr, R[:, 9], "r--", lw=1.0, label="z reference")
    ax.set_xlim(ts[0], ts[-1])
    ax.set_xlabel("t [s]"), ax.set_ylabel("altitude z [m]")
    ax.set_title("Altitude with the supervisor's modes shaded")
    ax.legend(fontsize=7, ncol=1, loc="upper left",
              bbox_to_anchor=(1.005, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    paths["altitude_modes.png"] = out_dir / "altitude_modes.png"
    fig.savefig(paths["altitude_modes.png"], dpi=110)
    plt.close(fig)

    # x-y track (left) and a zoom on every capsule (right): the 0.12 m
    # zone of reach is invisible at the mission's scale.
    zeta = report["zone_of_reach_radius"]
    th = np.linspace(0, 2 * np.pi, 100)
    n_zoom = len(caps)
    cols = min(2, n_zoom)
    rows = int(np.ceil(n_zoom / cols))
    fig = plt.figure(figsize=(6.5 + 3.2 * cols, max(6.0, 3.7 * rows)))
    gs = fig.add_gridspec(rows, 2 + cols, width_ratios=[1, 1] + [0.75] * cols)
    ax = fig.add_subplot(gs[:, :2])
    ax.plot(X[:, 8], X[:, 10], lw=1.0, label="vehicle track")
    for k, p in enumerate(impacts):
        ax.plot(p[0], p[1], "bo", ms=5, label="capsule" if k == 0 else None)
    ax.plot(surveys[:, 0], surveys[:, 1], "rx", ms=8, label="survey points")
    ax.plot(stored[:, 0], stored[:, 1], "m+", ms=10,
            label="stored points (x*, y*)")
    for c in caps:
        ax.annotate(str(c["index"]), c["survey_point"], xytext=(6, 6),
                    textcoords="offset points", fontsize=9, color="r")
    ax.plot(*run.scenario.base, "ks", label="base")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]")
    ax.set_title("x-y track (numbers: visiting order)")
    ax.legend(fontsize=7, loc="best")
    for k, c in enumerate(caps):
        zx = fig.add_subplot(gs[k // cols, 2 + k % cols])
        centre = c.get("impact_point") or (impacts[k] if k < len(impacts)
                                           else None)
        if centre is None:
            centre = list(c["survey_point"]) + [0.0]
        cx, cy = centre[0], centre[1]
        near = (np.abs(X[:, 8] - cx) < 0.6) & (np.abs(X[:, 10] - cy) < 0.6) \
            & (X[:, 6] < 1.5)
        zx.plot(np.where(near, X[:, 8], np.nan),
                np.where(near, X[:, 10], np.nan), lw=0.8, color="C0")
        zx.plot(cx + zeta * np.cos(th), cy + zeta * np.sin(th), "g-", lw=1.2,
                label=f"zone of reach {zeta} m")
        if k < len(impacts):
            zx.plot(cx, cy, "bo", ms=6, label="capsule")
        zx.plot(*c["survey_point"], "rx", ms=8, label="survey point")
        for e in touchdowns:
            if e.get("index") == k:
                zx.plot(e["x"], e["y"], "k^", ms=6, label="touchdown")
        err = c.get("landing_error")
        zx.set_title(f"capsule {k}" + (f": landing error {err:.3f} m"
                                       if err is not None else ""),
                     fontsize=8)
        zx.set_xlim(cx - 0.4, cx + 0.4), zx.set_ylim(cy - 0.4, cy + 0.4)
        zx.set_aspect("equal")
        zx.tick_params(labelsize=6)
        if k == 0:
            zx.legend(fontsize=6, loc="lower left")
    fig.suptitle("x-y track, capsules and zones of reach (Eq 5.1)")
    fig.tight_layout()
    paths["xy_track.png"] = out_dir / "xy_track.png"
    fig.savefig(paths["xy_track.png"], dpi=110)
    plt.close(fig)

    # Control inputs: raw (thin; the sigma_z = 0.14 m noise passes through
    # the controllers) and a 0.5 s moving average.
    tu, U = run.logs["logger_U"]
    n_avg = max(1, int(round(0.5 / run.scenario.log_period)))
    fig, axes = plt.subplots(4, 1, figsize=(13, 8), sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ("U1 [N]", "U2 [N]", "U3 [N]",
                                              "U4 [N m]"))):
        _shade_modes(ax, run, legend=False)
        ax.plot(tu, U[:, k], lw=0.4, color="0.55", label="applied")
        ax.plot(tu, _moving_average(U[:, k], n_avg), lw=1.2, color="C0",
                label="0.5 s moving average")
        ax.set_ylabel(name)
        ax.set_xlim(tu[0], tu[-1])
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Control inputs (achieved by the mixer; modes shaded "
                      "as in altitude_modes.png)")
    fig.tight_layout()
    paths["inputs.png"] = out_dir / "inputs.png"
    fig.savefig(paths["inputs.png"], dpi=110)
    plt.close(fig)
    return paths


def annotate_frame(img, label: str, t: float, altitude: float):
    """The camera frame with the detection drawn (centre cross, blob circle,
    vector; vision.detection) and a caption (moment, time, altitude)."""
    import cv2
    from drake_quad.vision.capsule_vision import detect_at_altitude
    from drake_quad.vision.detection import draw_detection
    det = detect_at_altitude(img, altitude)  # with CapsuleVision's size gate
    out = draw_detection(img, det)
    text = f"{label}  t = {t:.1f} s  z = {altitude:.2f} m"
    cv2.rectangle(out, (0, 0), (out.shape[1], 22), (0, 0, 0), -1)
    cv2.putText(out, text, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (255, 255, 255), 1, cv2.LINE_AA)
    found = "cap detected" if det is not None else "no detection"
    cv2.putText(out, found, (6, out.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX,
                0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def contact_sheet(frames, path: pathlib.Path) -> pathlib.Path:
    """All annotated frames in one figure."""
    n = len(frames)
    cols = min(4, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.3 * rows),
                             squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (t, label, img) in zip(axes.ravel(), frames):
        ax.imshow(img)
        ax.set_title(f"{label} (t = {t:.1f} s)", fontsize=8)
    fig.suptitle("Eye-in-hand camera at key moments (white cross: image "
                 "centre; yellow: detected cap)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


__all__ = ["annotate_frame", "contact_sheet", "plot_mission"]

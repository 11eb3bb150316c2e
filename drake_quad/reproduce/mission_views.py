"""Chapter 5 figures and claims from one mission log (the shortened
deploy-and-retrieve mission of drake_quad.mission.scenario.short_scenario):

- Figs 5.4/5.5: the deployment and retrieval phases (altitude and horizontal
  distance against time, the supervisor's modes shaded);
- Section 5.1 (and Chapter 7): "switching is sufficiently slow so that
  transients dissipate after each switch" (the dwell-time argument),
  measured at every switch between the flight controller and the landing
  ADRC: the jump in U1 across the switch, the dwell until the next switch,
  and the growth of the position error after the switch.

``quick`` stops the mission after MISSION_QUICK_DURATION simulated seconds
(the deployment phase only).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from drake_quad.mission.supervisor.modes import ControllerMode, Mode

# [s] simulated time of the quick mission (takes off, flies, releases).
MISSION_QUICK_DURATION = 18.0
# The modes of the two phases (Section 5.2.1 deployment, 5.2.2 retrieval).
DEPLOY_MODES = (Mode.TAKEOFF, Mode.FLY_TO_SURVEY, Mode.ALTITUDE_ADJUST,
                Mode.HOVER_RELEASE, Mode.RELEASE, Mode.CLIMB)
# (RETRACT is entered only on an abort or a retry, not on the nominal path.)
RETRIEVE_MODES = (Mode.FLY_TO_STORED, Mode.HOVER_CAMERA, Mode.ALIGN,
                  Mode.ATTITUDE_LOCK, Mode.DESCEND, Mode.TOUCHDOWN,
                  Mode.EXTEND_ARM, Mode.GRASP, Mode.LIFT_OFF)


@functools.lru_cache(maxsize=2)
def mission_run(quick: bool):
    """The short mission's MissionRun (cached per process)."""
    import dataclasses

    from drake_quad.mission.run import simulate_mission
    from drake_quad.mission.scenario import short_scenario
    s = short_scenario()
    if quick:
        s = dataclasses.replace(s, duration=MISSION_QUICK_DURATION)
    return simulate_mission(s, capture_frames=False)


def _series(run, name):
    t, d = run.logs[name]
    return t, d


def mode_spans(run):
    """[(t0, t1, Mode)] of the supervisor's mode log."""
    t, m = _series(run, "logger_mode")
    m = m[:, 0].astype(int)
    spans, start = [], 0
    for k in range(1, len(m) + 1):
        if k == len(m) or m[k] != m[start]:
            spans.append((float(t[start]), float(t[min(k, len(t) - 1)]),
                          Mode(m[start])))
            start = k
    return spans


def state_in_mode(run, mode: Mode, *, fraction: float = 0.5):
    """The vehicle state part-way through the first span of ``mode``
    (None if the mission never entered it)."""
    for t0, t1, m in mode_spans(run):
        if m == mode:
            ts, X = _series(run, "logger_state")
            k = int(np.searchsorted(ts, t0 + fraction * (t1 - t0)))
            return X[min(k, len(ts) - 1)].copy()
    return None


def plot_phase(run, modes, path, title: str) -> bool:
    """Altitude and distance from the base against time over the spans of
    ``modes``, each mode shaded and named; False (and a figure saying so)
    if none was entered."""
    import matplotlib.pyplot as plt
    spans = [s for s in mode_spans(run) if s[2] in modes]
    if not spans:
        fig, ax = plt.subplots(figsize=(8, 2))
        ax.text(0.5, 0.5, f"{title}: not reached in this run (ends at "
                f"{run.final_time:.1f} s in {mode_spans(run)[-1][2].name})",
                ha="center", va="center")
        ax.set_axis_off()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        return False
    t0, t1 = spans[0][0], spans[-1][1]
    ts, X = _series(run, "logger_state")
    k = (ts >= t0) & (ts <= t1)
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(ts[k], X[k, 6], "k")
    axes[0].set_ylabel("z [m]")
    axes[1].plot(ts[k], np.hypot(X[k, 8], X[k, 10]), "k")
    axes[1].set_ylabel("distance from base [m]")
    axes[1].set_xlabel("t [s]")
    cmap = plt.get_cmap("tab20")
    for a, b, m in spans:
        for ax in axes:
            ax.axvspan(a, b, color=cmap(int(m) % 20), alpha=0.35, lw=0)
        axes[0].text((a + b) / 2, axes[0].get_ylim()[1], m.name.lower(),
                     rotation=90, va="top", ha="center", fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def controller_switches(run, *, window: float = 0.2) -> list[dict]:
    """Every switch between FLIGHT and LANDING_ADRC: time, direction, the
    step in U1 across it [N] (mean over ``window`` after minus before: the
    flight controller's U1 carries the 0.14 m altitude noise sample to
    sample), the dwell until the next switch [s], the position error's
    growth after it [m] (max of the horizontal |p - p_ref| over the dwell minus its value
    at the switch) and that error over the last 0.5 s of the dwell (max)."""
    t, c = _series(run, "logger_controller_mode")
    c = c[:, 0].astype(int)
    tu, U = _series(run, "logger_U")
    ts, X = _series(run, "logger_state")
    tr, R = _series(run, "logger_reference")
    # Horizontal only: the landing references end below the skids on
    # purpose (mission.supervisor), so z - z_ref is not a transient there.
    err = np.linalg.norm(X[:, [8, 10]] - R[:, [12, 15]], axis=1)
    active = (ControllerMode.FLIGHT, ControllerMode.LANDING_ADRC)
    idx = [k for k in range(1, len(c)) if c[k] != c[k - 1]]
    out = []
    for j, k in enumerate(idx):
        if c[k] not in active or c[k - 1] not in active:
            continue
        t_sw = float(t[k])
        t_next = float(t[idx[j + 1]]) if j + 1 < len(idx) else \
            float(t[-1])
        before = (tu >= t_sw - window) & (tu < t_sw)
        after = (tu >= t_sw) & (tu < t_sw + window)
        step = float(abs(np.mean(U[after, 0]) - np.mean(U[before, 0])))
        w = (ts >= t_sw) & (ts < t_next)
        end = (ts >= t_next - 0.5) & (ts < t_next)
        e0 = float(err[min(int(np.searchsorted(ts, t_sw)), len(ts) - 1)])
        out.append(dict(
            t=t_sw, to=ControllerMode(c[k]).name, step_U1=step,
            dwell=t_next - t_sw,
            error_growth=float(np.max(err[w]) - e0) if w.any() else 0.0,
            error_end=float(np.max(err[end])) if end.any() else math.nan))
    return out


def phase_summary(run) -> str:
    names = [m.name.lower() for _, _, m in mode_spans(run)]
    ordered = []
    for n in names:
        if not ordered or ordered[-1] != n:
            ordered.append(n)
    end = mode_spans(run)[-1][2].name
    return (f"{len(ordered)} mode intervals, ends in {end} at "
            f"{run.final_time:.1f} s: " + " -> ".join(ordered))


def final_mode(run) -> Mode:
    return mode_spans(run)[-1][2]


def reached(run, mode: Mode) -> bool:
    return any(m == mode for _, _, m in mode_spans(run))



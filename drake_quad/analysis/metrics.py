"""Step-response and tracking metrics per channel.

For a response y(t) to a reference r(t) that moves from y(0) to r_f = r(end):

- rise time: 10 % -> 90 % of the way from y(0) to r_f (linear interpolation
  between samples), the classical definition;
- settling time: the last time |y - r_f| exceeds 2 % of |r_f - y(0)|
  (interpolated), measured from t(0); 0 when it never leaves the band;
- overshoot [%]: max(0, peak beyond r_f) / |r_f - y(0)| * 100;
- steady-state error: r_f - mean(y) over the last ``tail`` fraction of the run;
- IAE = int |r - y| dt, ISE = int (r - y)^2 dt (trapezoid; r may vary, e.g. a
  landing profile);
- control effort: int u^2 dt and int |u| dt.

NaN marks a metric that does not exist (a response that never reaches 90 %
has no rise time); json output writes it as null.
"""

from __future__ import annotations

import math

import numpy as np


def _trapz(y, t):
    return float(np.trapezoid(y, t))


def _first_crossing(t, s, level):
    """First time the normalised response s reaches ``level`` (interpolated)."""
    idx = np.nonzero(s >= level)[0]
    if idx.size == 0:
        return math.nan
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    s0, s1 = s[i - 1], s[i]
    frac = (level - s0) / (s1 - s0) if s1 != s0 else 0.0
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def step_metrics(t, y, r, *, band: float = 0.02, tail: float = 0.05) -> dict:
    """Rise/settling time, overshoot, steady-state error, IAE, ISE of y vs r.

    Args:
      t: sample times [s], increasing; y: response; r: reference (array of
        the same length, or a scalar for a constant step).
      band: settling band as a fraction of the step (2 %).
      tail: fraction of the run averaged for the steady-state error.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.broadcast_to(np.asarray(r, dtype=float), y.shape)
    if t.ndim != 1 or t.size < 2 or y.shape != t.shape:
        raise ValueError(f"step_metrics: t and y must be 1-D of the same "
                         f"length >= 2; got {t.shape}, {y.shape}")
    r_f, y0 = float(r[-1]), float(y[0])
    step = r_f - y0
    e = r - y
    n_tail = max(1, int(round(tail * t.size)))
    out = {
        "steady_state_error": float(r_f - np.mean(y[-n_tail:])),
        "IAE": _trapz(np.abs(e), t),
        "ISE": _trapz(e * e, t),
        "rise_time": math.nan,
        "settling_time": math.nan,
        "overshoot_percent": math.nan,
    }
    if abs(step) < 1e-12:
        return out
    s = (y - y0) / step  # 0 at the start, 1 at the reference
    t10, t90 = _first_crossing(t, s, 0.1), _first_crossing(t, s, 0.9)
    out["rise_time"] = t90 - t10 if not math.isnan(t90) else math.nan
    out["overshoot_percent"] = float(max(0.0, np.max(s) - 1.0) * 100.0)
    dev = np.abs(s - 1.0)
    outside = np.nonzero(dev > band)[0]
    if outside.size == 0:
        out["settling_time"] = 0.0
    elif outside[-1] == t.size - 1:
        out["settling_time"] = math.nan  # never settles within the run
    else:
        i = int(outside[-1])
        d0, d1 = dev[i], dev[i + 1]
        frac = (d0 - band) / (d0 - d1) if d0 != d1 else 0.0
        out["settling_time"] = float(t[i] + frac * (t[i + 1] - t[i]) - t[0])
    return out


def control_effort(t, u) -> dict:
    """int u^2 dt and int |u| dt of one input."""
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    return {"effort_u2": _trapz(u * u, t), "effort_abs": _trapz(np.abs(u), t)}


def rms(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def json_safe(obj):
    """Replaces NaN/inf by None, recursively (strict JSON)."""
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, np.floating):
        return json_safe(float(obj))
    return obj


_CHANNELS = ("phi", "theta", "psi", "z", "x", "y")
_STATE_INDEX = {"phi": 0, "theta": 2, "psi": 4, "z": 6, "x": 8, "y": 10}


def closed_loop_metrics(log, *, settle_fraction: float = 0.5) -> dict:
    """metrics.json of one run (a :class:`SimulationLog`).

    ``channels``: step metrics of each channel's true state against its
    reference; ``inputs``: effort of U1..U4 (achieved); ``disturbance``
    (ADRC): RMS of (estimate - true f) per channel over the last
    ``1 - settle_fraction`` of the run; ``saturation_fraction``: share of
    samples with a saturated rotor.
    """
    t = log.t
    out = {"channels": {}, "inputs": {}}
    for c in _CHANNELS:
        i = _STATE_INDEX[c]
        out["channels"][c] = step_metrics(
            t, log["state"][:, i], log.reference_value(c))
    for j in range(4):
        out["inputs"][f"U{j + 1}"] = control_effort(t, log["U"][:, j])
    if log.has("saturated"):
        out["saturation_fraction"] = float(np.mean(log["saturated"][:, 0]
                                                   > 0.5))
    if log.has("total_disturbance"):
        late = t >= t[0] + settle_fraction * (t[-1] - t[0])
        err = log["total_disturbance"][late] - log["true_disturbance"][late]
        out["disturbance"] = {
            c: {"rms_error": rms(err[:, k]),
                "rms_true": rms(log["true_disturbance"][late, k])}
            for k, c in enumerate(_CHANNELS[:4])}
    if log.has("estimated_state"):
        late = t >= t[0] + settle_fraction * (t[-1] - t[0])
        out["estimation"] = {
            c: {"rms_error": rms(log["estimated_state"][late, i]
                                 - log["state"][late, i])}
            for c, i in _STATE_INDEX.items()}
    if log.has("arm_state"):
        q_r = log.meta.get("arm_reference")
        out["arm"] = step_metrics(t, log["arm_state"][:, 0],
                                  q_r if q_r is not None
                                  else log["arm_state"][-1, 0])
    return json_safe(out)

"""Verdicts for the reproduce entries that come without one (the planning and
vision modules report a claim and a check string): each rule reads the
numbers out of the check and states the threshold that decides.

An entry whose check does not carry the numbers a rule needs gets
``"not judged"`` and the reason, so a changed check string shows in the
report instead of passing silently.
"""

from __future__ import annotations

import re

_NUM = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def _nums(pattern: str, text: str):
    m = re.search(pattern, text)
    return None if m is None else [float(g) for g in m.groups()]


def _trajopt_solution(check: str):
    err = _nums(rf"final-state error ({_NUM})", check)
    if err is None:
        return None
    ok = "Success" in check or "kSolutionFound" in check
    return (("agree" if ok and err[0] < 1e-3 else "disagree"),
            "agree if the solver reports success and the final-state error "
            "< 1e-3")


def _trajopt_bounds(check: str):
    v = _nums(rf"u in \[({_NUM}), ({_NUM})\] within the mixer bounds "
              rf"\[({_NUM}), ({_NUM})\]", check)
    if v is None:
        return None
    lo, hi, blo, bhi = v
    tol = 1e-6 * max(1.0, abs(blo), abs(bhi))
    return (("agree" if lo >= blo - tol and hi <= bhi + tol else "disagree"),
            "agree if the input stays within the rotor (mixer) bounds")


def _calibration(check: str):
    v = _nums(rf"errors fx ({_NUM}) %, fy ({_NUM}) %, cx ({_NUM}) %, cy "
              rf"({_NUM}) %", check)
    if v is None:
        return None
    ok = max(abs(x) for x in v) < 1.0
    return (("partly" if ok else "disagree"),
            "agree if the calibration recovers K within 1 % and the thesis's "
            "printed K fits its camera; partly if only the first (fx = "
            "1315.9 px cannot belong to a 512x512, 60 deg camera)")


def _visible(check: str):
    v = _nums(rf"pixel \(({_NUM}), ({_NUM})\), ({_NUM}) px across", check)
    if v is None:
        return None
    u, w, d = v
    ok = 0 <= u < 512 and 0 <= w < 512 and d > 5
    return (("agree" if ok else "disagree"),
            "agree if the cap projects inside the 512x512 image and spans "
            "> 5 px")


def _cap_colour(check: str):
    v = _nums(rf"cap centre pixel RGB = \(({_NUM}), ({_NUM}), ({_NUM})\)",
              check)
    if v is None:
        return None
    r, g, b = v
    blue = b - max(r, g) > 150
    exact = (r, g, b) == (0.0, 0.0, 255.0)
    return (("partly" if blue and exact else "agree" if blue else
             "disagree"),
            "agree if the cap is blue-dominant (B - max(R, G) > 150) and not "
            "exactly (0, 0, 255); partly if exact (the render keeps the "
            "colour the thesis says the sensor loses)")


def _channels(check: str):
    v = _nums(rf"R, G, B over the cap mask = ({_NUM}), ({_NUM}), ({_NUM})",
              check)
    if v is None:
        return None
    r, g, b = v
    return (("agree" if b > 2 * max(r, g) else "disagree"),
            "agree if the mean B over the cap is > 2 x mean R and G")


def _world_error(check: str):
    v = _nums(rf"world error ({_NUM}) mm", check)
    if v is None:
        return None
    return (("agree" if v[0] < 10.0 else "disagree"),
            "agree if the centroid's world error < 10 mm (a quarter of the "
            "0.04 m cap)")


def _capsule_position(check: str):
    v = _nums(rf"capsule at \(({_NUM}), ({_NUM})\) m, true \(({_NUM}), "
              rf"({_NUM})\) m", check)
    if v is None:
        return None
    x, y, xt, yt = v
    ok = abs(x - xt) < 0.01 and abs(y - yt) < 0.01
    return (("agree" if ok else "disagree"),
            "agree if the mapped capsule position is within 0.01 m per axis")


# figure number -> rule (check string -> (verdict, threshold) or None).
RULES = {
    "6.60": _trajopt_solution, "6.62": _trajopt_solution,
    "6.64": _trajopt_solution, "6.66": _trajopt_solution,
    "6.61": _trajopt_bounds, "6.63": _trajopt_bounds,
    "6.65": _trajopt_bounds, "6.67": _trajopt_bounds,
    "5.11": _calibration, "5.15": _visible, "5.16": _cap_colour,
    "5.17": _channels, "5.18": _world_error, "5.19": _world_error,
    "5.20": _capsule_position,
}


def figure_number(entry: dict) -> str:
    """'6.50' from an entry's 'Fig 6.50'."""
    return str(entry.get("figure", "")).replace("Fig", "").strip()


def judge(entry: dict) -> tuple[str, str]:
    """(verdict, threshold) of an entry: its own, else by RULES."""
    if entry.get("verdict"):
        return entry["verdict"], entry.get("threshold", "")
    rule = RULES.get(figure_number(entry))
    if rule is None:
        return "not judged", "no rule for this figure's check"
    out = rule(str(entry.get("check", "")))
    if out is None:
        return "not judged", "the check does not carry the numbers its " \
            "rule reads"
    return out

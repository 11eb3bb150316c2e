"""The thesis's transcription (Eq 4.92 Simpson cost, Eq 4.94 midpoint
controls) against the first-order hold on the Figs 6.60-6.67 problems:
both reach feasible optima, and the comparison is computed (the README
table is :func:`markdown_table` of these rows)."""

import math

import numpy as np
import pytest

from drake_quad.planning import TrajectoryProblem, solve_trajectory
from drake_quad.planning.constraints import channel_input_bounds
from drake_quad.planning.transcriptions import (compare_transcriptions,
                                                markdown_table)
from drake_quad.plants.quadrotor import PlantConfig

CONFIG = PlantConfig(model="A", ground_contact=False)


@pytest.fixture(scope="module")
def rows():
    return compare_transcriptions()


def test_both_transcriptions_reach_feasible_optima(rows):
    assert {(r["channel"], r["transcription"]) for r in rows} == {
        (c, t) for c in ("altitude", "roll", "pitch", "yaw")
        for t in ("first_order_hold", "thesis")}
    for r in rows:
        assert r["status"] == "Solve_Succeeded", r
        assert r["tolerance_met"] and r["max_error"] <= 1e-3
    by = {(r["channel"], r["transcription"]): r for r in rows}
    for ch in ("altitude", "roll", "pitch", "yaw"):
        hold, thesis = by[ch, "first_order_hold"], by[ch, "thesis"]
        # Same manoeuvre: final times agree to a fraction of a percent.
        assert thesis["final_time"] == pytest.approx(hold["final_time"],
                                                     rel=5e-3)
        # The midpoint controls add freedom and Simpson is exact for the
        # quadratic-in-time u^2 of the unconstrained optimum: lower cost.
        assert thesis["cost"] < hold["cost"]
        assert thesis["cost"] == pytest.approx(hold["cost"], rel=1e-3)
    for ch in ("roll", "pitch"):      # closed form exists (bounds inactive)
        assert by[ch, "thesis"]["cost_error"] < 1e-8
        assert 1e-5 < by[ch, "first_order_hold"]["cost_error"] < 2e-3
    for ch in ("altitude", "yaw"):    # the rotor limits are active
        assert by[ch, "thesis"]["closed_form_cost"] is None
    table = markdown_table(rows)
    assert table.count("\n") == len(rows) + 1
    assert f"{by['roll', 'thesis']['cost']:.6g}" in table


def test_thesis_midpoint_inputs_respect_the_rotor_limits():
    # The yaw optimum rides the U4 limits; with midpoint controls the limit
    # holds at the midpoints too, so the quadratic input stays inside it
    # at the knots and midpoints.
    p = TrajectoryProblem(model="yaw", start=(0.0, 0.0),
                          goal=(math.radians(5.0), 0.0), num_segments=20,
                          duration_bounds=(0.05, 5.0))
    r = solve_trajectory(p, transcription="thesis")
    lo, hi = channel_input_bounds("yaw", CONFIG)
    t = r.knot_times
    mid = 0.5 * (t[:-1] + t[1:])
    u = np.array([r.input_trajectory.value(x)[0, 0]
                  for x in np.concatenate([t, mid])])
    assert u.min() >= lo - 1e-6 and u.max() <= hi + 1e-6
    assert u.max() > hi - 1e-3 * (hi - lo)      # the limit is active
    assert r.transcription == "thesis"

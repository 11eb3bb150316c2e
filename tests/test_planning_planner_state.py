"""The online planner's discrete state layouts and plain functions
(drake_quad.planning.planner_state, drake_quad.planning.online_planner's
plan_start), against their closed forms."""

import math

import numpy as np
import pytest

from drake_quad.control.reference import make_reference
from drake_quad.planning.online_planner import plan_start
from drake_quad.planning.planner_state import (
    HISTOGRAM_BIN, HISTOGRAM_BINS, PLAN_HEADER, STAT_NAMES, STATS_SIZE,
    count_failure, count_step, histogram_percentile, hold_plan, pack_plan,
    plan_size, split_plan, statistics_of)


@pytest.mark.parametrize("N", [1, 4, 20])
def test_a_plan_vector_splits_into_what_was_packed(N):
    rng = np.random.default_rng(N)
    header = rng.normal(size=PLAN_HEADER)
    parts = (rng.normal(size=(N + 1, 3)), rng.normal(size=(N + 1, 3)),
             rng.normal(size=(N + 1, 2)), rng.normal(size=(N + 1, 2)),
             rng.normal(size=(N, 3)), rng.integers(0, 5, size=N))
    vec = pack_plan(header, *parts)
    # Header, 2 x 3 (N+1) + 2 x 2 (N+1) knots, 3 N commands, N corridors.
    assert vec.size == plan_size(N) == PLAN_HEADER + 10 * (N + 1) + 4 * N
    np.testing.assert_array_equal(vec[:PLAN_HEADER], header)
    for got, want in zip(split_plan(vec, N), parts):
        assert got.shape == want.shape
        np.testing.assert_array_equal(got, want)


def test_a_hold_plan_rests_at_its_point_without_wind():
    N, p0 = 3, np.array([1.0, -2.0, 5.0])
    header = np.arange(1.0, PLAN_HEADER + 1.0)
    p, v, f, df, u, assignment = split_plan(hold_plan(header, p0, N), N)
    np.testing.assert_array_equal(p, np.tile(p0, (N + 1, 1)))
    for a in (v, f, df, u, assignment):
        assert not a.any()
    held = hold_plan(header, p0, N)[:PLAN_HEADER]
    np.testing.assert_array_equal(held[:7], header[:7])
    np.testing.assert_array_equal(held[7:9], 0.0)   # the wind (x, y)
    assert header[7] == 8.0                          # the argument kept


def test_histogram_percentiles_are_bin_edges():
    hist = np.zeros(HISTOGRAM_BINS)
    assert math.isnan(histogram_percentile(hist, 50.0))
    hist[3] = 10                       # every step in [3, 4) bins
    assert histogram_percentile(hist, 50.0) == pytest.approx(
        4 * HISTOGRAM_BIN)
    hist[-1] = 30                      # 3/4 of them in the open bin
    assert histogram_percentile(hist, 20.0) == pytest.approx(
        4 * HISTOGRAM_BIN)
    assert histogram_percentile(hist, 95.0) == pytest.approx(
        (HISTOGRAM_BINS - 1) * HISTOGRAM_BIN)


def test_counted_steps_and_failures_make_the_statistics():
    stats = np.zeros(STATS_SIZE)
    n = len(STAT_NAMES)
    count_step(stats, 1.2e-3, 0.7e-3)
    count_step(stats, 3.2e-3, 1.0)     # CPU beyond the last bin's edge
    count_failure(stats, 2.5)
    st = statistics_of(stats)
    assert st["solves"] == 2 and st["failures"] == 1
    assert st["last_failure_time"] == 2.5
    assert st["max_step_time"] == 3.2e-3
    assert st["sum_step_time"] == pytest.approx(4.4e-3)
    assert st["max_step_cpu"] == 1.0
    assert st["sum_step_cpu"] == pytest.approx(1.0007)
    wall, cpu = np.array(st["histogram"]), np.array(st["histogram_cpu"])
    assert wall[2] == 1 and wall[6] == 1 and wall.sum() == 2
    assert cpu[1] == 1 and cpu[-1] == 1 and cpu.sum() == 2
    np.testing.assert_array_equal(stats[n:n + HISTOGRAM_BINS], wall)
    # Of two steps the median is the first one's bin's upper edge.
    assert st["median_step_time"] == pytest.approx(3 * HISTOGRAM_BIN)
    assert st["p95_step_cpu"] == pytest.approx(
        (HISTOGRAM_BINS - 1) * HISTOGRAM_BIN)


def test_a_new_plan_starts_at_the_reference_against_drag_and_wind():
    ref = make_reference(x=(1.0, 0.5, 0.2), y=(2.0, -1.0, 0.0),
                         z=(5.0, 0.3, -0.1), psi=0.4)
    wind = np.array([0.05, -0.02])
    p0, v0, f0, df0, u = plan_start(ref, wind, drag=0.3)
    np.testing.assert_array_equal(p0, [1.0, 2.0, 5.0])
    np.testing.assert_array_equal(v0, [0.5, -1.0, 0.3])
    # a = f - k v + w: the force that gives the reference's acceleration.
    np.testing.assert_allclose(f0, [0.2 + 0.3 * 0.5 - 0.05,
                                    0.0 - 0.3 * 1.0 + 0.02], atol=1e-15)
    np.testing.assert_array_equal(df0, 0.0)
    np.testing.assert_array_equal(u, [*f0, -0.1])

"""The online planner's discrete state (drake_quad.planning.online_planner):
the stored plan vector and the statistics vector, their layouts and the
plain functions that read and write them.

The plan vector of a horizon of N steps: a header of PLAN_HEADER entries
(active, t_plan, segment t0, goal (x, y, z), j_min, the wind (x, y) the
plan was made with), then the knots p (N+1, 3), v (N+1, 3), f (N+1, 2),
df (N+1, 2), the held commands u (N, 3) and the corridor assignment (N),
each row-major.

The statistics vector: STAT_NAMES (solves, failures, routes, re-routes,
resets, last failure time, max / sum of the step times (wall and process
CPU), max route time (wall), plans out of their corridors and the largest
slack), then the histograms of the step's wall and CPU times (HISTOGRAM_BIN
bins to 250 ms, the last bin open). A step is the build and solve of the
horizon problem; on a shared machine its CPU time is what it costs, its
wall time what it waited too.
"""

from __future__ import annotations

import math

import numpy as np

PLAN_HEADER = 9
STAT_NAMES = ("solves", "failures", "routes", "reroutes", "resets",
              "last_failure_time", "max_step_time", "sum_step_time",
              "max_step_cpu", "sum_step_cpu", "max_route_time",
              "slack_steps", "max_slack")
#: [m] a plan with a knot this far out of its corridor is counted.
SLACK_TOLERANCE = 0.01
HISTOGRAM_BIN = 5e-4
HISTOGRAM_BINS = 501
STATS_SIZE = len(STAT_NAMES) + 2 * HISTOGRAM_BINS


def plan_size(N: int) -> int:
    """The plan vector's size for a horizon of ``N`` steps."""
    return PLAN_HEADER + sum(_plan_sizes(N))


def _plan_sizes(N: int) -> tuple:
    return (3 * (N + 1), 3 * (N + 1), 2 * (N + 1), 2 * (N + 1), 3 * N, N)


def split_plan(vec, N: int) -> tuple:
    """(p, v, f, df, u, assignment) of a stored plan vector."""
    shapes = ((-1, 3), (-1, 3), (-1, 2), (-1, 2), (-1, 3), (-1,))
    out, o = [], PLAN_HEADER
    for size, shape in zip(_plan_sizes(N), shapes):
        out.append(np.asarray(vec[o:o + size]).reshape(shape))
        o += size
    return tuple(out)


def pack_plan(header, p, v, f, df, u, assignment) -> np.ndarray:
    """The plan vector of a header and knots (the inverse of
    :func:`split_plan`)."""
    return np.concatenate([header, *(np.ravel(x) for x in (
        p, v, f, df, u, np.asarray(assignment, float)))])


def hold_plan(header, p0, N: int) -> np.ndarray:
    """A plan at rest at ``p0`` (no wind in its model: the flight
    controller's feedback holds the point)."""
    header = np.array(header, float)
    header[7:9] = 0.0
    return pack_plan(header, np.tile(p0, (N + 1, 1)),
                     np.zeros((N + 1, 3)), np.zeros((N + 1, 2)),
                     np.zeros((N + 1, 2)), np.zeros((N, 3)), np.zeros(N))


def histogram_percentile(hist, q: float) -> float:
    """[s] The ``q`` percentile (0..100) of the step times in ``hist``
    (bin upper edges; the last bin is open and reported at its lower
    edge)."""
    hist = np.asarray(hist, float)
    total = hist.sum()
    if total <= 0:
        return math.nan
    k = int(np.searchsorted(np.cumsum(hist), q / 100.0 * total))
    return (min(k, len(hist) - 1) + (1 if k < len(hist) - 1 else 0)) \
        * HISTOGRAM_BIN


def count_step(stats, step_time: float, cpu_time: float) -> None:
    """Counts one solve of ``step_time`` [s] wall and ``cpu_time`` [s] CPU
    in the statistics vector ``stats`` (in place): the count, the max and
    sum of each, one entry in each histogram."""
    stats[0] += 1
    stats[6] = max(stats[6], step_time)
    stats[7] += step_time
    stats[8] = max(stats[8], cpu_time)
    stats[9] += cpu_time
    n = len(STAT_NAMES)
    for offset, value in ((n, step_time), (n + HISTOGRAM_BINS, cpu_time)):
        stats[offset + min(int(value / HISTOGRAM_BIN),
                           HISTOGRAM_BINS - 1)] += 1


def count_failure(stats, t: float) -> None:
    """Counts a failed tick (no route, or a failed solve) at time ``t``
    [s] in ``stats`` (in place)."""
    stats[1] += 1
    stats[5] = t


def statistics_of(stats) -> dict:
    """The statistics vector as a dict: each of STAT_NAMES, the median and
    P95 of the step's wall (``*_step_time``) and CPU (``*_step_cpu``)
    times [s], and both histograms (``histogram``, ``histogram_cpu``)."""
    st = np.asarray(stats)
    out = {name: float(st[i]) for i, name in enumerate(STAT_NAMES)}
    n = len(STAT_NAMES)
    wall, cpu = st[n:n + HISTOGRAM_BINS], st[n + HISTOGRAM_BINS:]
    out["median_step_time"] = histogram_percentile(wall, 50.0)
    out["p95_step_time"] = histogram_percentile(wall, 95.0)
    out["median_step_cpu"] = histogram_percentile(cpu, 50.0)
    out["p95_step_cpu"] = histogram_percentile(cpu, 95.0)
    out["histogram"] = wall.tolist()
    out["histogram_cpu"] = cpu.tolist()
    return out


__all__ = ["HISTOGRAM_BIN", "HISTOGRAM_BINS", "PLAN_HEADER", "SLACK_TOLERANCE",
           "STATS_SIZE", "STAT_NAMES", "count_failure", "count_step",
           "histogram_percentile", "hold_plan", "pack_plan", "plan_size",
           "split_plan", "statistics_of"]

"""The batched controller selector of the mission against its single
system: BatchControllerSelector against N ControllerSelectors, with the
configuration the product flies (the resolved short mission's plant).

The selector does the same float operations per sample: its outputs are
compared for equality, tick by tick over inputs that differ per sample and
per tick.
"""

import math

import numpy as np
import pytest

from drake_quad.mission.batch_selector import BatchControllerSelector
from drake_quad.mission.diagram import ControllerSelector
from drake_quad.mission.modes import ControllerMode
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario

TICKS = 6


@pytest.fixture(scope="module")
def mission():
    return resolve_mission(short_scenario())


def _flat(per_sample):
    """(N, size) per-sample rows -> the component-major batch vector."""
    return np.asarray(per_sample, float).T.ravel()


def _selector_ticks(rng, n, transit):
    """Five samples over six ticks: every mode, switches between ticks,
    thrust limits finite (above and below U1, small enough to scale the
    moments) and infinite."""
    F, L = ControllerMode.FLIGHT, ControllerMode.LANDING_ADRC
    M, T = ControllerMode.MOTORS_OFF, ControllerMode.TRANSIT_LQR
    modes = [[F, F, L, M, T], [F, L, L, T, T], [L, L, M, F, L],
             [T, L, F, L, M], [M, L, L, L, F], [L, T, L, L, L]]
    inf = math.inf
    limits = [[inf, inf, 7.0, inf, inf], [inf, 25.0, 4.0, inf, inf],
              [3.0, inf, inf, inf, 30.0], [inf, 2.0, inf, 12.0, inf],
              [inf, 0.5, 16.0, inf, inf], [1.0, inf, inf, 100.0, 6.0]]
    ticks = []
    for k in range(TICKS):
        t = {"controller_mode": np.array(modes[k], float)[:, None],
             "thrust_limit": np.array(limits[k])[:, None]}
        for name in ("U_flight", "U_landing") + (
                ("U_transit",) if transit else ()):
            t[name] = np.column_stack([rng.uniform(10.0, 24.0, n),
                                       rng.normal(0.0, 2.0, (n, 3))])
        ticks.append(t)
    return ticks


@pytest.mark.parametrize("transit", [True, False],
                         ids=["with_transit", "no_transit"])
def test_batch_selector_is_the_controller_selector_per_sample(
        mission, transit):
    r, n = mission, 5
    rng = np.random.default_rng(2028)
    ticks = _selector_ticks(rng, n, transit)
    batch = BatchControllerSelector(params=r.plant.quad, n=n)
    singles = [ControllerSelector(params=r.plant.quad) for _ in range(n)]
    bctx = batch.CreateDefaultContext()
    sctx = [s.CreateDefaultContext() for s in singles]
    scaled = 0
    for k, t in enumerate(ticks):
        for name, v in t.items():
            batch.GetInputPort(name).FixValue(bctx, _flat(v))
            for j, s in enumerate(singles):
                s.GetInputPort(name).FixValue(sctx[j], v[j])
        got = batch.GetOutputPort("U_command").Eval(bctx).reshape(4, n)
        for j, s in enumerate(singles):
            want = s.GetOutputPort("U_command").Eval(sctx[j])
            assert np.array_equal(got[:, j], want), (k, j, got[:, j], want)
            picked = t["U_landing"][j]
            scaled += bool(t["controller_mode"][j, 0] == 1
                           and want[0] < picked[0]
                           and not np.array_equal(want[1:], picked[1:]))
    assert scaled >= 2   # the spool-down's moment scaling was exercised
    # Without a thrust limit the landing U passes unchanged.
    free = BatchControllerSelector(params=r.plant.quad, n=n)
    ctx = free.CreateDefaultContext()
    for name, v in ticks[0].items():
        if name != "thrust_limit":
            free.GetInputPort(name).FixValue(ctx, _flat(v))
    got = free.GetOutputPort("U_command").Eval(ctx).reshape(4, n)
    assert np.array_equal(got[:, 2], ticks[0]["U_landing"][2])


def test_batch_selector_names_bad_sizes():
    with pytest.raises(ValueError, match="n"):
        BatchControllerSelector(n=0)

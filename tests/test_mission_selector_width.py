"""The controller selector at a batch width k: each sample of a width-k
ControllerSelector gets exactly (bit for bit) what the width-1 selector
gives it alone (tests/width.py: assert_width_matches), and every sample's
U_command follows the selection rule (selection.py: the selected input,
limited by the thrust ceiling) over every mode, with and without the
transit input and the thrust limit.
"""

import math

import numpy as np
import pytest

from drake_quad.mission.supervisor.controller_selector import ControllerSelector
from drake_quad.mission.supervisor.modes import ControllerMode
from drake_quad.mission.supervisor.selection import limited_U, selected_input
from drake_quad.plants.parameters import QuadrotorParams
from width import assert_width_matches

_F, _L = ControllerMode.FLIGHT, ControllerMode.LANDING_ADRC
_M, _T = ControllerMode.MOTORS_OFF, ControllerMode.TRANSIT_LQR
# Five samples over six ticks: every mode, thrust limits finite (above and
# below U1, small enough to scale the moments) and infinite.
_MODES = [[_F, _F, _L, _M, _T], [_F, _L, _L, _T, _T], [_L, _L, _M, _F, _L],
          [_T, _L, _F, _L, _M], [_M, _L, _L, _L, _F], [_L, _T, _L, _L, _L]]
_INF = math.inf
_LIMITS = [[_INF, _INF, 7.0, _INF, _INF], [_INF, 25.0, 4.0, _INF, _INF],
           [3.0, _INF, _INF, _INF, 30.0], [_INF, 2.0, _INF, 12.0, _INF],
           [_INF, 0.5, 16.0, _INF, _INF], [1.0, _INF, _INF, 100.0, 6.0]]
_KF_OVER_KM = QuadrotorParams().k_f / QuadrotorParams().k_m


def _selector_inputs(tick, transit, limited):
    rng = np.random.default_rng(2028 + tick)
    n = len(_MODES[tick])
    inputs = {"controller_mode": np.array(_MODES[tick], float)[:, None]}
    if limited:
        inputs["thrust_limit"] = np.array(_LIMITS[tick])[:, None]
    for name in ("U_flight", "U_landing") + (("U_transit",) if transit
                                             else ()):
        inputs[name] = np.column_stack([rng.uniform(10.0, 24.0, n),
                                        rng.normal(0.0, 2.0, (n, 3))])
    return inputs


@pytest.mark.parametrize("transit", [True, False], ids=["transit", "none"])
@pytest.mark.parametrize("limited", [True, False], ids=["limit", "no_limit"])
@pytest.mark.parametrize("tick", range(len(_MODES)))
def test_controller_selector_width_matches_and_follows_its_rule(
        tick, transit, limited):
    inputs = _selector_inputs(tick, transit, limited)

    def rule(j):
        """Sample j's U_command by the selection rule (selection.py)."""
        mode = int(_MODES[tick][j])
        source = selected_input(mode, transit_connected=transit)
        U = np.zeros(4) if source is None else inputs[source][j]
        limit = _LIMITS[tick][j] if limited else None
        return limited_U(mode, U, limit, _KF_OVER_KM)

    def compare(batch, bctx, single, sctx, j):
        np.testing.assert_array_equal(
            single.GetOutputPort("U_command").Eval(sctx), rule(j))

    assert_width_matches(lambda s: ControllerSelector(n=len(s)),
                         len(_MODES[tick]), inputs=inputs,
                         compare_extra=compare)


def test_the_selector_cases_scale_the_moments():
    """The spool-down's moment scaling is among the cases above."""
    scaled = 0
    for tick in range(len(_MODES)):
        inputs = _selector_inputs(tick, True, True)
        for j, mode in enumerate(_MODES[tick]):
            U = inputs["U_landing"][j]
            out = limited_U(int(mode), U, _LIMITS[tick][j], _KF_OVER_KM)
            scaled += mode == _L and not np.array_equal(out[1:], U[1:])
    assert scaled >= 2
    with pytest.raises(ValueError, match="ControllerSelector.n"):
        ControllerSelector(n=0)


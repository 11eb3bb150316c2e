"""The fast benchmark configurations fly the same physics as the faithful one.

Faithful: Python Plant B + Python ADRC discrete at 1 kHz, fixed-step RK3 at
1 ms. Fast: the same plant with (a) the same law continuous and an
error-controlled RK3, (b) the linear C++ ADRC (constant b0). No timing here
(speed is measured by `drake-quad bench`).
"""

import numpy as np
import pytest
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_quad.control.adrc import AdrcController
from drake_quad.control.benchmarks import (
    EC_BS3, EC_RK3, FIXED_RK3, FIXED_RK3_10MS, MakeAdrcClosedLoop,
    set_closed_loop_state)
from drake_quad.control.fast import (
    LinearAdrcController, linear_adrc_matrices)
from drake_quad.control.gains import LandingAdrcGains
from drake_quad.control.reference import make_reference
from drake_quad.plants import PlantConfig, hover_state
from drake_quad.plants.disturbances import WindParams

T = 2.0


def _trajectory(controller, period, config, wind=WindParams()):
    b = DiagramBuilder()
    loop = b.AddSystem(MakeAdrcClosedLoop(
        plant_config=PlantConfig(model="B"), plant="python",
        controller=controller, landing=LandingAdrcGains(), period=period,
        wind=wind))
    log = LogVectorOutput(loop.GetOutputPort("state"), b,
                          publish_period=0.01)
    d = b.Build()
    ctx = d.CreateDefaultContext()
    set_closed_loop_state(loop, ctx, hover_state(5.0), seed=3)
    sim = Simulator(d, ctx)
    ApplySimulatorConfig(config, sim)
    sim.Initialize()
    sim.AdvanceTo(T)
    data = log.FindLog(ctx).data()
    return data


@pytest.fixture(scope="module")
def faithful():
    return _trajectory("python", 0.001, FIXED_RK3)


def _max_error(a, b):
    n = min(a.shape[1], b.shape[1])
    return np.max(np.abs(a[:, :n] - b[:, :n]), axis=1)


# Per state (thesis order): angles [rad], rates [rad/s], positions [m],
# velocities [m/s]. The 1 kHz hold delays the law by up to 1 ms; on the
# attitude rates (accelerations up to ~20 rad/s^2 in the 5 m step) that is
# ~2e-2 rad/s; the integrators' own error (accuracy 1e-3) is smaller.
SAME_LAW = np.array([5e-3, 4e-2, 5e-3, 4e-2, 2e-3, 1e-2,
                     1e-2, 2e-2, 5e-3, 1e-2, 5e-3, 1e-2])


def test_error_controlled_thesis_law_matches_faithful(faithful):
    for config in (EC_RK3, EC_BS3, FIXED_RK3_10MS):
        err = _max_error(_trajectory("python", None, config), faithful)
        assert np.all(err < SAME_LAW), err


def test_bounds_would_catch_wrong_physics(faithful):
    # Leaving out the wind (Eq 3.26) moves the trajectory beyond the
    # bounds above: the comparison can fail.
    err = _max_error(_trajectory("python", 0.001, FIXED_RK3, wind=None),
                     faithful)
    assert np.sum(err > SAME_LAW) >= 6, err


def test_linear_adrc_stays_near_faithful(faithful):
    # Constant b0 and a_T = g in the position loop change the law during
    # the 5 m step (tilt saturated at 20 degrees), not the physics: the
    # trajectories stay within a few percent of each state's excursion.
    for config in (EC_RK3, EC_BS3, FIXED_RK3_10MS):
        err = _max_error(_trajectory("linear", None, config), faithful)
        bound = np.array([0.03, 0.3, 0.1, 0.7, 2e-3, 1e-2,
                          0.2, 0.5, 0.1, 0.2, 0.05, 0.1])
        assert np.all(err < bound), err
        span = np.ptp(faithful, axis=1)
        big = span > 0.1
        assert np.all(err[big] < 0.25 * span[big]), (err, span)


def test_linear_law_is_the_thesis_law_linearised_at_hover():
    """Same U as AdrcController to first order near hover (error ~ eps^2).

    Without the landing b0 = G(z) (Section 4.3.3): the linear law takes
    G = 1, which at 5 m differs from Eq 3.25 by a constant ~1e-3.
    """
    cfg = PlantConfig(model="B")
    yaw = 0.1
    ref = make_reference(z=5.0, psi=yaw)
    lin = LinearAdrcController(plant_config=cfg, nominal_yaw=yaw)
    nl = AdrcController(plant_config=cfg, period=None)
    g = cfg.quad.gravity
    rng = np.random.default_rng(0)
    direction = rng.normal(size=12)
    diffs = []
    for eps in (1e-2, 1e-3):
        x = hover_state(5.0, yaw=yaw) + eps * direction
        dist = [0.0, 0.0, 0.0, -g]  # F_z = -g at hover (Eq 4.63)
        out = []
        for sys in (lin, nl):
            ctx = sys.CreateDefaultContext()
            sys.GetInputPort("state").FixValue(ctx, x)
            sys.GetInputPort("reference").FixValue(ctx, ref)
            sys.SetInitialEstimate(ctx, x, dist)
            out.append(sys.GetOutputPort("U_command").Eval(ctx).copy())
        assert out[1][0] == pytest.approx(cfg.hover_thrust(), rel=0.05)
        diffs.append(np.max(np.abs(out[0] - out[1])))
    # Second order: a 10x smaller perturbation, a ~100x smaller difference.
    assert diffs[1] < diffs[0] / 30.0, diffs
    assert diffs[0] < 1e-2, diffs


def test_linear_matrices_reject_bad_yaw():
    with pytest.raises(ValueError, match="nominal_yaw"):
        linear_adrc_matrices(nominal_yaw=4.0)
    with pytest.raises(ValueError, match="controller"):
        MakeAdrcClosedLoop(controller="fastest")

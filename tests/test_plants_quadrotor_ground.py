"""Plant B on the ground with the rotors off: the skids' contact keeps the
vehicle above z = 0 and brings it to rest at the skid height less the
static sag, stays integrable under the mission's 10 ms explicit steps, and
the skid friction settles under a side force at the regularised Coulomb
law's speed."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_quad.plants import PlantConfig, QuadrotorPlant, hover_state


def _rotors_off_simulator(cfg, wind=None):
    """A Simulator of the plant alone with U = 0 (and a constant ``wind``
    input, 6 entries, if given)."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(QuadrotorPlant(cfg))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(4)))
    builder.Connect(zero.get_output_port(), plant.get_input_port(0))
    if wind is not None:
        w = builder.AddSystem(ConstantVectorSource(np.asarray(wind, float)))
        builder.Connect(w.get_output_port(), plant.GetInputPort("wind"))
    return Simulator(builder.Build())


def test_vehicle_cannot_pass_through_ground():
    """Dropped from 2 m with the rotors off: lands on its skids, bounces at
    most a little, never goes below z = 0, and comes to rest at the skid
    height (within the contact's static sag)."""
    cfg = PlantConfig(model="B")
    simulator = _rotors_off_simulator(cfg)
    context = simulator.get_mutable_context()
    x0 = hover_state(2.0)
    x0[9] = 1.0  # sliding sideways on arrival
    context.SetContinuousState(x0)
    z_min = math.inf
    t = 0.0
    while t < 3.0:
        t += 0.005
        simulator.AdvanceTo(t)
        z_min = min(z_min, context.get_continuous_state_vector().GetAtIndex(6))
    x = context.get_continuous_state_vector().CopyToVector()
    assert z_min > 0.05
    w = cfg.ground.vertical_frequency
    sag = 9.81 / w**2
    assert x[6] == pytest.approx(0.15 - sag, abs=1e-3)
    assert abs(x[7]) < 1e-3 and abs(x[9]) < 1e-2


def test_hard_touchdown_is_stable_with_10ms_explicit_steps():
    """A 4 m drop with the rotors off under fixed-step RK2 at 10 ms (the
    mission's integrator): the capped skid friction/levelling keeps the
    contact integrable; the vehicle ends at rest on its skids, level."""
    from pydrake.systems.analysis import ApplySimulatorConfig, SimulatorConfig
    cfg = PlantConfig(model="B")
    simulator = _rotors_off_simulator(cfg)
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme="runge_kutta2", max_step_size=0.01,
        use_error_control=False), simulator)
    context = simulator.get_mutable_context()
    x0 = hover_state(4.0)
    x0[[0, 2, 9, 11]] = 0.15, -0.1, 1.5, -1.0  # tilted, sliding
    context.SetContinuousState(x0)
    simulator.AdvanceTo(4.0)
    x = context.get_continuous_state_vector().CopyToVector()
    assert np.all(np.isfinite(x))
    assert x[6] == pytest.approx(0.15 - 9.81 / 60.0 ** 2, abs=2e-3)
    assert np.abs(x[[0, 2]]).max() < 1e-3
    assert np.abs(x[[1, 3, 7, 9, 11]]).max() < 1e-2


def _rest_under_side_force(a_side, T=4.0):
    """Plant B resting on its skids, rotors off, a constant side
    acceleration a_side along x through the wind input; final state."""
    cfg = PlantConfig(model="B")
    simulator = _rotors_off_simulator(
        cfg, wind=[0.0, 0.0, 0.0, 0.0, a_side, 0.0])
    context = simulator.get_mutable_context()
    x0 = np.zeros(12)
    x0[6] = 0.15 - 9.81 / 60.0 ** 2
    context.SetContinuousState(x0)
    simulator.AdvanceTo(T)
    return context.get_continuous_state_vector().CopyToVector(), cfg.ground


@pytest.mark.parametrize("a_side", [0.5, 3.0, 7.0])
def test_skid_friction_against_the_regularised_coulomb_closed_form(a_side):
    """Resting (load 1), a steady side force settles at the speed v that
    solves a = c v + mu g v / sqrt(v^2 + v_s^2): creep far below v_s under
    mu g = 4.9 m/s^2, sliding beyond it."""
    import scipy.optimize
    x, ground = _rest_under_side_force(a_side)
    c, mu, vs = (ground.lateral_damping, ground.friction_coefficient,
                 ground.stiction_speed)
    g = 9.81
    v = scipy.optimize.brentq(
        lambda v: c * v + mu * g * v / math.sqrt(v * v + vs * vs) - a_side,
        0.0, 10.0)
    assert x[9] == pytest.approx(v, rel=0.02)
    if a_side < mu * g:
        # Held: the viscous term alone (a / c) would slide 3-8x faster.
        assert x[9] < 0.35 * a_side / c
    assert x[6] == pytest.approx(0.15 - g / 60.0 ** 2, abs=1e-3)


def test_ground_friction_parameters_validate():
    from drake_quad.plants.quadrotor import GroundParams
    with pytest.raises(ValueError, match="GroundParams.friction_coefficient"):
        GroundParams(friction_coefficient=-0.1)
    with pytest.raises(ValueError, match="GroundParams.stiction_speed"):
        GroundParams(stiction_speed=0.0)

"""Section 3.5.3's ground effect: ``ground_effect`` against Eq 3.25 (its
singular height, the cap G_max, monotone towards 1 with height), the
ground-effect laws as PlantConfig options (Eq 3.22 and Eq 3.25), each
against its formula through the plant's own derivatives, and the Table 3.1
validity ranges."""

import math

import numpy as np
import pytest

from drake_quad.plants import (
    PlantConfig, QuadrotorParams, QuadrotorPlant, ground_effect)
from drake_quad.plants.quadrotor import GROUND_EFFECT_LAWS


def _a_z(config, z, U1):
    plant = QuadrotorPlant(config)
    ctx = plant.CreateDefaultContext()
    x = np.zeros(12)
    x[6] = z
    ctx.SetContinuousState(x)
    plant.get_input_port(0).FixValue(ctx, [U1, 0.0, 0.0, 0.0])
    return plant.EvalTimeDerivatives(ctx).CopyToVector()[7]


def test_ground_effect_against_formula():
    q = QuadrotorParams()
    rho, r = q.ground_effect_rho, q.rotor_radius
    for z in (0.25, 0.3, 0.5, 1.0, 2.0, 5.0):
        expected = 1.0 / (1.0 - rho * (r / (4 * z)) ** 2)
        assert ground_effect(z, rho, r, q.ground_effect_max) == \
            pytest.approx(expected, rel=1e-14)
    # Values from the formula by hand: z = 0.5 m -> 1/(1 - 8.6*0.09525^2).
    assert ground_effect(0.5, rho, r, 2.0) == pytest.approx(
        1 / (1 - 8.6 * 0.09525 ** 2))
    # Singular at (r/4) sqrt(rho) = 0.1397 m; capped at G_max below 0.1976 m.
    assert q.ground_effect_singular_height() == pytest.approx(0.139667, 1e-4)
    z_cap = r / 4 * math.sqrt(rho / (1 - 1 / 2.0))
    assert z_cap == pytest.approx(0.19751, rel=1e-4)
    for z in (0.0, 0.1, 0.1397, 0.15, z_cap):
        assert ground_effect(z, rho, r, 2.0) == pytest.approx(2.0)
    assert 1.0 < ground_effect(0.2, rho, r, 2.0) < 2.0
    # Monotone decreasing towards 1 with height.
    zs = np.linspace(0.2, 5, 50)
    G = [ground_effect(z, rho, r, 2.0) for z in zs]
    assert all(a > b for a, b in zip(G, G[1:]))



@pytest.mark.parametrize("law, rho", [("quadrotor", 8.6),
                                      ("cheeseman_bennett", 1.0)])
def test_law_enters_the_thrust_as_its_formula(law, rho):
    cfg = PlantConfig(model="B", ground_contact=False, ground_effect_law=law)
    m, g, r = cfg.mass(), cfg.quad.gravity, cfg.quad.rotor_radius
    U1 = 15.0
    for z in (0.25, 0.3, 0.5, 1.0, 3.0):
        # Eq 3.22 (rho = 1) or Eq 3.25: G = 1/(1 - rho (r/(4 z))^2).
        G = 1.0 / (1.0 - rho * (r / (4.0 * z)) ** 2)
        assert _a_z(cfg, z, U1) == pytest.approx(G * U1 / m - g, rel=1e-12)


def test_default_law_unchanged_and_eq_3_22_is_weaker():
    assert PlantConfig().ground_effect_law == "quadrotor"
    assert PlantConfig().ground_effect_rho() == 8.6
    a = PlantConfig(ground_contact=False)
    b = PlantConfig(ground_contact=False, ground_effect_law="cheeseman_bennett")
    # At the skid height Eq 3.25 sits at its cap 2.0, Eq 3.22 adds ~11 %.
    g, m = a.quad.gravity, a.mass()
    assert _a_z(a, 0.15, 10.0) + g == pytest.approx(2.0 * 10.0 / m)
    G22 = 1.0 / (1.0 - (a.quad.rotor_radius / 0.6) ** 2)
    assert G22 == pytest.approx(1.112, abs=1e-3)
    assert _a_z(b, 0.15, 10.0) + g == pytest.approx(G22 * 10.0 / m)


def test_validity_ranges_of_table_3_1():
    q = PlantConfig()
    r = q.quad.rotor_radius
    # Row 1, quadrotor [78]: 0.43 < z < 4 m.
    assert not q.ground_effect_valid(0.42) and q.ground_effect_valid(0.44)
    assert q.ground_effect_valid(3.99) and not q.ground_effect_valid(4.01)
    # Row 2, helicopter [79]: 0.5 < z_r/r < 2.
    cb = PlantConfig(ground_effect_law="cheeseman_bennett")
    assert not cb.ground_effect_valid(0.49 * r)
    assert cb.ground_effect_valid(0.51 * r) and cb.ground_effect_valid(1.99 * r)
    assert not cb.ground_effect_valid(2.01 * r)
    assert GROUND_EFFECT_LAWS["cheeseman_bennett"].equation == "Eq 3.22"


def test_unknown_law_is_rejected_naming_the_field():
    with pytest.raises(ValueError, match=r"PlantConfig.ground_effect_law = "
                       r"'dragon_x8'; allowed values: 'cheeseman_bennett', "
                       r"'quadrotor'$"):
        PlantConfig(ground_effect_law="dragon_x8")

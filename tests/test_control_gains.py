"""Gains of Tables 6.2-6.5: values, validation, the ESO Hurwitz check."""

import math

import numpy as np
import pytest

from drake_quad.control.gains import (
    AdrcGains, ArmPdGains, BacksteppingGains, LandingAdrcGains,
    backstepping_channel_poles, check_hurwitz)


def test_defaults_are_the_thesis_tables():
    b = BacksteppingGains()
    assert (b.p1, b.p2, b.p3, b.p4, b.p5, b.p6, b.p7, b.p8) == (
        11.52, 8.40, 8.00, 7.50, 13.6263, 13.5392, 2.54, 5.49)  # Table 6.2
    assert (b.kpx, b.kpy, b.kdx, b.kdy) == (4.9, 4.9, 7.3, 8.3)
    assert math.isclose(b.max_tilt, math.radians(20.0))
    a = AdrcGains()
    assert (a.p1, a.p2, a.p3) == (29.5659, 2907.0, 3000.0)  # Table 6.3
    assert a.pd_gains("phi") == (100.0, 80.4975)
    assert a.pd_gains("z") == (10.5246, 9.5557)
    assert a.pd_gains("y") == (3.9, 8.3)
    la = LandingAdrcGains()  # Table 6.4
    assert la.eso_gains() == (32.3993, 239.0597, 817.1598, 2346.6)
    assert (la.k1, la.k2) == (1.9628, 2.8522)
    assert (ArmPdGains().kp, ArmPdGains().kd) == (1.3, 1.1)  # Table 6.5


@pytest.mark.parametrize("cls, field, value", [
    (BacksteppingGains, "p1", -1.0), (BacksteppingGains, "kdy", math.nan),
    (BacksteppingGains, "max_tilt", 2.0), (AdrcGains, "k2_psi", 0.0),
    (AdrcGains, "p2", math.inf), (LandingAdrcGains, "k1", -2.0),
    (ArmPdGains, "kd", "1.1"),
])
def test_bad_values_name_the_field(cls, field, value):
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{field}"):
        cls(**{field: value})


def test_non_hurwitz_eso_is_rejected_naming_the_field():
    # s^3 + 29.57 s^2 + 2907 s + p3 is Hurwitz iff p3 < 29.57*2907.
    with pytest.raises(ValueError, match=r"AdrcGains\.p3 .*not Hurwitz"):
        AdrcGains(p3=29.5659 * 2907.0 * 1.01)
    AdrcGains(p3=29.5659 * 2907.0 * 0.99)
    with pytest.raises(ValueError, match=r"LandingAdrcGains\.p4 .*not Hurwitz"):
        LandingAdrcGains(p4=1e5)
    with pytest.raises(ValueError, match=r"LandingAdrcGains\.p3 .*not Hurwitz"):
        LandingAdrcGains(p3=1e5)


def test_routh_hurwitz_agrees_with_the_roots():
    rng = np.random.default_rng(3)
    for _ in range(400):
        n = rng.choice([3, 4])
        c = 10.0 ** rng.uniform(-1, 3, size=n)
        stable = np.all(np.real(np.roots(np.r_[1.0, c])) < 0)
        names = tuple(f"p{i + 1}" for i in range(n))
        try:
            check_hurwitz("G", names, c)
            ok = True
        except ValueError:
            ok = False
        assert ok == stable, c


def test_backstepping_design_poles_are_stable():
    b = BacksteppingGains()
    for ch in ("phi", "theta", "psi", "z"):
        assert np.all(np.real(backstepping_channel_poles(
            *b.channel_gains(ch))) < 0)

"""The shared range checks and scenario sections: every error names the full
field path and the allowed values; the sections build the plant parameters
the equations use."""

import math

import numpy as np
import pytest

from drake_quad.plants.quadrotor import STATE_NAMES
from drake_quad.checks.ranges import (check_choice, check_int,
                                        check_interval, check_range,
                                        check_vector, check_xy)
from drake_quad.scenario.loading import load_typed
from drake_quad.scenario.sections import (DrydenSection, ImuSection,
                                          NoiseSection, WindSection)


def test_check_range_names_the_path_and_the_interval():
    check_range("a.b", 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"^a\.b = 1\.5 is outside the "
                       r"allowed range \[0\.0, 1\.0\]$"):
        check_range("a.b", 1.5, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"a\.b = 0\.0 .* \(0\.0, 1\.0\]"):
        check_range("a.b", 0.0, 0.0, 1.0, lo_open=True)
    with pytest.raises(ValueError, match=r"\[0\.0, 1\.0\)"):
        check_range("a.b", 1.0, 0.0, 1.0, hi_open=True)
    for bad in (math.nan, math.inf, True, "1", None):
        with pytest.raises(ValueError, match=r"^a\.b must be a finite"):
            check_range("a.b", bad, 0.0, 1.0)


def test_check_int_choice_vector_interval():
    check_int("n", 3, 1, 3)
    with pytest.raises(ValueError, match=r"^n must be an integer"):
        check_int("n", 2.0, 1, 3)
    with pytest.raises(ValueError, match=r"^n must be an integer"):
        check_int("n", True, 0, 3)
    with pytest.raises(ValueError, match=r"^n = 4 is outside .* \[1, 3\]"):
        check_int("n", 4, 1, 3)
    with pytest.raises(ValueError, match=r"^m\.kind = 'x'; allowed values: "
                       r"'a', 'b'$"):
        check_choice("m.kind", "x", ("a", "b"))
    with pytest.raises(ValueError, match=r"^w\.alpha has 2 entries; need 3 "
                       r"\(p, q, r\)$"):
        check_vector("w.alpha", [0, 0], 3, -1, 1, names=("p", "q", "r"))
    with pytest.raises(ValueError, match=r"^w\.alpha\[1\] = 2 is outside"):
        check_vector("w.alpha", [0, 2, 0], 3, -1, 1)
    with pytest.raises(ValueError, match=r"^p\[0\] = 1001"):
        check_xy("p", [1001, 0])
    with pytest.raises(ValueError, match=r"^r = \[2, 1\]: high must be"):
        check_interval("r", [2, 1], 0, 5)


def test_wind_section_is_eq_3_26():
    w = WindSection(alpha=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6], beta=[0.25] * 6,
                    frequency=2.0)
    p = w.params("mission.wind")
    t = 0.7
    np.testing.assert_allclose(
        p.value(t), np.array(w.alpha) + 0.25 * math.sin(2.0 * t))
    with pytest.raises(ValueError, match=r"^mission\.wind\.beta has 5 "
                       r"entries; need 6 \(phi, theta, psi, z, x, y\)"):
        WindSection(beta=[0.0] * 5).params("mission.wind")
    with pytest.raises(ValueError, match=r"^scenario\.wind\.frequency = -1"):
        WindSection(frequency=-1.0).check("scenario.wind")


def test_noise_section_by_state_name_in_thesis_order():
    n = NoiseSection(sigma={"z": 0.14, "psidot": 0.01})
    sigma = n.params().sigma
    assert sigma[6] == 0.14 and sigma[5] == 0.01  # x7 = z, x6 = psi'
    assert sum(sigma) == pytest.approx(0.15)
    assert len(sigma) == len(STATE_NAMES) == 12
    with pytest.raises(ValueError, match=r"^m\.noise\.sigma\.height: "
                       r"unknown name; allowed names: phi, phidot"):
        NoiseSection(sigma={"height": 1.0}).check("m.noise")
    with pytest.raises(ValueError, match=r"^m\.noise\.sigma\.z = -0\.1"):
        NoiseSection(sigma={"z": -0.1}).check("m.noise")


def test_imu_and_dryden_sections():
    p = ImuSection(sigma=[0.1, 0.2, 0.3], bias=[0.0, 0.0, 0.05]).params(0.01)
    assert p.sigma == (0.1, 0.2, 0.3) and p.bias[2] == 0.05
    assert p.period == 0.01
    with pytest.raises(ValueError, match=r"^imu\.bias\[0\] = 6"):
        ImuSection(bias=[6.0, 0.0, 0.0]).check()
    DrydenSection(enabled=True).check("montecarlo.wind.dryden")
    with pytest.raises(ValueError, match=r"^mc\.dryden\.altitude = 0\.0"):
        DrydenSection(altitude=0.0).check("mc.dryden")


def test_sections_load_from_yaml_with_defaults_merged():
    n = load_typed(NoiseSection, overrides="{sigma: {x: 0.05}}",
                   root="noise")
    # The map merges with the default (Table 6.1's sigma_z stays).
    assert n.sigma == {"z": 0.14, "x": 0.05}
    with pytest.raises(ValueError, match=r"wind\.alpah: unknown field"):
        load_typed(WindSection, overrides="{alpah: [0]}", root="wind")

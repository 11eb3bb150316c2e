"""The one range-check module and the shared scenario sections: every error
names the full field path in one style (``<path> = <value> is outside
<range> [unit]``); the sections build the plant parameters the equations
use."""

import math

import numpy as np
import pytest

from drake_quad.control.gains import AdrcGains, check_period
from drake_quad.mission.supervisor.params import SupervisorParams
from drake_quad.planning.transit_settings import TransitPlanSettings
from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.quadrotor import STATE_NAMES
from drake_quad.plants.turbulence import DrydenParams
from drake_quad.checks.ranges import (check_choice, check_fields, check_int,
                                     check_interval, check_range,
                                     check_vector, check_xy, outside, reroot)
from drake_quad.scenario.loading import load_typed
from drake_quad.scenario.sections import (DrydenSection, ImuSection,
                                          NoiseSection, WindSection)


def test_check_range_names_the_path_and_the_interval():
    check_range("a.b", 1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"^a\.b = 1\.5 is outside "
                       r"\[0\.0, 1\.0\]$"):
        check_range("a.b", 1.5, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"^a\.b = 1\.5 is outside "
                       r"\[0\.0, 1\.0\] m/s$"):
        check_range("a.b", 1.5, 0.0, 1.0, unit="m/s")
    # An infinite end is open; a note says why after a semicolon.
    with pytest.raises(ValueError, match=r"^a\.b = -1 is outside \(0, inf\) "
                       r"s; a period$"):
        check_range("a.b", -1, 0, math.inf, lo_open=True, unit="s",
                    note="a period")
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
    with pytest.raises(ValueError, match=r"^n = 4 is outside \[1, 3\]$"):
        check_int("n", 4, 1, 3)
    with pytest.raises(ValueError, match=r"^m\.kind = 'x'; allowed values: "
                       r"'a', 'b'$"):
        check_choice("m.kind", "x", ("a", "b"))
    with pytest.raises(ValueError, match=r"^w\.alpha has 2 entries; need 3 "
                       r"\(p, q, r\)$"):
        check_vector("w.alpha", [0, 0], 3, -1, 1, names=("p", "q", "r"))
    with pytest.raises(ValueError, match=r"^w\.alpha\[1\] = 2 is outside"):
        check_vector("w.alpha", [0, 2, 0], 3, -1, 1)
    with pytest.raises(ValueError, match=r"^p\[0\] = 1001 is outside "
                       r"\[-1000\.0, 1000\.0\] m$"):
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
    DrydenSection().check("mission.faults.turbulence")
    with pytest.raises(ValueError, match=r"^mc\.dryden\.altitude = 0\.0 is "
                       r"outside \(0\.0, 300\.0\] m$"):
        DrydenSection(altitude=0.0).check("mc.dryden")
    with pytest.raises(ValueError, match=r"^t\.state_seed = -1 is outside"):
        DrydenSection(state_seed=-1).check("t")


def test_sections_load_from_yaml_with_defaults_merged():
    n = load_typed(NoiseSection, overrides="{sigma: {x: 0.05}}",
                   root="noise")
    # The map merges with the default (Table 6.1's sigma_z stays).
    assert n.sigma == {"z": 0.14, "x": 0.05}
    with pytest.raises(ValueError, match=r"wind\.alpah: unknown field"):
        load_typed(WindSection, overrides="{alpah: [0]}", root="wind")


def test_dataclass_checks_and_the_path_they_are_read_from():
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class Gains:
        kp: float = 1.0
        kd: float = 2.0

        def __post_init__(self):
            check_fields(self, {"kd": (0.0, True, 10.0)})

    with pytest.raises(ValueError, match=r"^Gains\.kd = 20\.0 is outside "
                       r"\(0\.0, 10\.0\]$") as e:
        Gains(kd=20.0)
    # Read from a scenario, the error names the scenario's path.
    assert str(reroot(e.value, "Gains", "scenario.controller.gains")) == \
        "scenario.controller.gains.kd = 20.0 is outside (0.0, 10.0]"
    assert str(reroot(ValueError("bad"), "Gains", "x.y")) == "x.y: bad"
    assert str(outside("x", 3, 0, 2, hi_open=True, note="why")) == \
        "x = 3 is outside [0, 2); why"


@pytest.mark.parametrize("make, message", [
    # One family per floor: the plants' parameters, the Dryden model, the
    # gains (with the Routh-Hurwitz bound, p1 p2 = 85948.1 for Table 6.3's
    # p1, p2), the mission's supervisor, the transit plan settings.
    (lambda: QuadrotorParams(mass=-1.0),
     "QuadrotorParams.mass = -1.0 is outside (0.0, 100.0]"),
    (lambda: DrydenParams(heading=11.0),
     "DrydenParams.heading = 11.0 is outside [-10.0, 10.0] rad"),
    (lambda: AdrcGains(p3=9e4),
     "AdrcGains.p3 = 90000.0 is outside (0.0, 85948.1); outside it the ESO"),
    (lambda: check_period(0.5),
     "period = 0.5 is outside [1e-05, 0.1] s; or None"),
    (lambda: SupervisorParams(max_retries=40),
     "SupervisorParams.max_retries = 40 is outside [0, 32]"),
    (lambda: TransitPlanSettings(max_tilt=2.0).check("transit"),
     "transit.max_tilt = 2.0 is outside (0.0, 1.5707963267948966) rad"),
])
def test_every_family_speaks_the_one_style(make, message):
    with pytest.raises(ValueError) as e:
        make()
    assert str(e.value).startswith(message)

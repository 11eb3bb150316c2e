"""The one rotor mixer with per-rotor speed limits (a degraded motor, the
campaigns' rotor-limit factor) against the closed forms of Eq 3.7/3.8."""

import numpy as np
import pytest

from drake_quad.plants.mixer import (
    RotorMixer, U_from_rotor_speeds, rotor_speeds_from_U)
from drake_quad.plants.parameters import QuadrotorParams

Q = QuadrotorParams()
KF, KM = Q.k_f, Q.k_m


def _mix(mixer, U):
    ctx = mixer.CreateDefaultContext()
    mixer.GetInputPort("U_command").FixValue(ctx, U)
    return (mixer.GetOutputPort("U").Eval(ctx),
            mixer.GetOutputPort("rotor_speeds").Eval(ctx),
            mixer.GetOutputPort("Omega_r").Eval(ctx)[0],
            mixer.GetOutputPort("saturated").Eval(ctx)[0])


def _eq_3_8(U):
    """Squared rotor speeds of Eq 3.8, written out."""
    U1, U2, U3, U4 = U
    a, c = U1 / (4 * KF), U4 / (4 * KM)
    return np.array([a + U3 / (2 * KF) + c, a - U2 / (2 * KF) - c,
                     a - U3 / (2 * KF) + c, a + U2 / (2 * KF) - c])


def test_below_every_limit_the_mixer_is_eq_3_8_exactly():
    U = [2.0 * 9.81, 0.3, -0.2, 0.01]
    limits = (0.75 * 700, 700, 700, 700)
    Ua, w, Om, sat = _mix(RotorMixer(params=Q, limits=limits), U)
    np.testing.assert_allclose(w ** 2, _eq_3_8(U), rtol=1e-12)
    np.testing.assert_allclose(Ua, U, rtol=1e-9, atol=1e-12)
    assert Om == pytest.approx(-w[0] + w[1] - w[2] + w[3]) and sat == 0.0


def test_one_rotor_at_75_percent_keeps_attitude_and_gives_up_thrust():
    # Rotor 1 limited to 75 % (525 rad/s). A pitch moment that asks rotor 1
    # for more than 525 rad/s: attitude priority keeps U2, U3, U4 and lowers
    # the collective until rotor 1 sits exactly at its limit, so
    # U1 = 4 k_f (525^2 - U3 / (2 k_f) - U4 / (4 k_m))  (Eq 3.7 of that).
    w1 = 0.75 * Q.max_rotor_speed
    U = [2.0 * 9.81, 0.0, 7.5, 0.01]
    assert np.sqrt(_eq_3_8(U)[0]) > w1          # rotor 1 over its limit
    limits = (w1, 700.0, 700.0, 700.0)
    Ua, w, Om, sat = _mix(RotorMixer(params=Q, limits=limits), U)
    assert sat == 1.0
    assert w[0] == pytest.approx(w1, rel=1e-12)
    assert np.all(w <= np.array(limits) + 1e-9)
    np.testing.assert_allclose(Ua[1:], U[1:], rtol=1e-9)
    U1 = 4 * KF * (w1 ** 2 - U[2] / (2 * KF) - U[3] / (4 * KM))
    assert Ua[0] == pytest.approx(U1, rel=1e-12)
    np.testing.assert_allclose(Ua, U_from_rotor_speeds(w, Q), rtol=1e-12)
    # Plain clipping (the literal Eq 3.8 with a saturation) would cut rotor
    # 1 alone and lose part of the pitch moment.
    w_c, U_c, _ = rotor_speeds_from_U(U, Q, "clip", limits)
    assert w_c[0] == pytest.approx(w1)
    assert U_c[2] == pytest.approx(KF * (w1 ** 2 - _eq_3_8(U)[2]), rel=1e-12)
    assert U_c[2] < U[2] - 0.5
    # The same command with four healthy rotors is not saturated.
    _, _, _, sat_healthy = _mix(RotorMixer(params=Q), U)
    assert sat_healthy == 0.0


def test_roll_pitch_scaled_by_the_pairwise_closed_form_when_they_cannot_fit():
    # rp = (b U3, -b U2, -b U3, b U2) with U2 = 0: rotors 1 and 3 differ by
    # 2 b U3; with limits w1 on rotor 1 the largest fitting fraction is
    # k = w1^2 / (2 b U3) (pair 1-3), and yaw is given up.
    w1 = 0.75 * Q.max_rotor_speed
    U = [2.0 * 9.81, 0.0, 12.0, 0.02]
    limits = (w1, 700.0, 700.0, 700.0)
    w, Ua, sat = rotor_speeds_from_U(U, Q, limits=limits)
    k = w1 ** 2 / (2 * U[2] / (2 * KF))
    assert sat and Ua[2] == pytest.approx(k * U[2], rel=1e-12)
    assert Ua[3] == pytest.approx(0.0, abs=1e-12) and Ua[1] == 0.0
    assert w[0] == pytest.approx(w1) and w[2] == pytest.approx(0.0, abs=1e-6)


def test_random_commands_respect_each_rotors_limit_and_eq_3_7():
    rng = np.random.default_rng(3)
    for _ in range(300):
        limits = tuple(700.0 * rng.uniform(0.7, 1.0, 4))
        U = [rng.uniform(0.0, 60.0), rng.normal(0, 3), rng.normal(0, 3),
             rng.normal(0, 0.2)]
        w, Ua, sat = rotor_speeds_from_U(U, Q, limits=limits)
        assert np.all(np.array(w) <= np.array(limits) * (1 + 1e-12))
        assert np.all(np.array(w) >= 0.0)
        np.testing.assert_allclose(Ua, U_from_rotor_speeds(w, Q),
                                   rtol=1e-9, atol=1e-9)
        # Roll/pitch fit (pairwise condition): they are kept exactly.
        sq = _eq_3_8([0.0, U[1], U[2], 0.0])
        hi = np.array(limits) ** 2
        if all(sq[i] - sq[j] <= hi[i] for i in range(4) for j in range(4)):
            np.testing.assert_allclose(Ua[1:3], U[1:3], rtol=1e-9,
                                       atol=1e-9)
        if not sat:
            np.testing.assert_allclose(Ua, U, rtol=1e-9, atol=1e-9)


def test_bad_limits_are_rejected():
    for bad in ((700, 700, 700), (700, 0, 700, 700),
                (700, float("nan"), 700, 700)):
        with pytest.raises(ValueError, match="rotor limits"):
            RotorMixer(params=Q, limits=bad)

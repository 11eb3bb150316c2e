"""The plant-side blocks at batch width k against width 1 (tests/width.py):
every sample of a width-k block gets exactly (bit for bit) the outputs,
derivatives and states the width-1 block gives it alone, at t = 0 and
after a fixed-step simulation in which every event of the block fires.

Blocks: QuadrotorPlant (Plant A and B, all ports connected or the
optional ones disconnected, one sample on its skids), RotorMixer (per-
sample limits, saturated samples, both desaturation modes),
SinusoidalWind, DrydenTurbulence (per-sample heading, noise stream and
stationary state), SensorNoise and Accelerometer (per-sample seeds and
biases), PrismaticArm (per-sample parameters, one sample on its end stop)
and the mode-keyed faults ModeTriggeredGust and CameraBlackout (a trigger
per sample, one sample without). Plus: frozen samples, a diverged sample
staying in its own column, and the n = 1 scalar conversion.
"""

import math
import warnings

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression

from drake_quad.mission.faults import CameraBlackout, ModeTriggeredGust
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.scenario import CameraBlackoutSection, GustSection
from drake_quad.plants.arm import PrismaticArm, PrismaticArm_
from drake_quad.plants.disturbances import (
    NoiseParams, SensorNoise, SinusoidalWind, WindParams)
from drake_quad.plants.imu import Accelerometer, ImuParams
from drake_quad.plants.mixer import RotorMixer
from drake_quad.plants.parameters import ArmParams
from drake_quad.plants.quadrotor import (
    P, PlantConfig, QuadrotorPlant, QuadrotorPlant_)
from drake_quad.plants.turbulence import DrydenParams, DrydenTurbulence
from width import assert_width_matches, column, stack

WIDTHS = (1, 3)
K = 3  # samples drawn per test; a width-k test uses the first k


def _take(values, samples):
    return [values[j] for j in samples]


def _one_or_many(values, samples):
    """Per-sample constructor arguments: the sample's own at width 1, the
    sequence at width k."""
    v = _take(values, samples)
    return v[0] if len(v) == 1 else v


# ----------------------------------------------------------------- plant
_CFG_B = PlantConfig(model="B", payload_attached=True)
_CFG_A = PlantConfig(model="A")


def _plant_states(cfg):
    """On the skids; hovering at 1 m; at 0.5 m, tilted and moving."""
    X = np.zeros((K, 12))
    X[:, 6] = (cfg.quad.skid_height, 1.0, 0.5)
    X[2, [0, 2, 9, 11]] = 0.05, -0.03, 0.4, -0.2
    return X


def _plant_parameters(cfg):
    p0 = cfg.parameter_vector()
    out = []
    for j in range(K):
        p = p0.copy()
        for name in ("m0", "m1", "Ixx0", "Ixx1", "Izz0"):
            p[P[name]] *= 1.0 + 0.1 * (j - 1)
        out.append(p)
    return np.array(out)


def _plant_inputs(cfg, ports):
    m1g = cfg.parameter_vector()[P["m1"]] * cfg.quad.gravity
    every = {
        "U": [[m1g * (1.0 + 0.05 * j), 0.02 * j, -0.01, 0.005 * (j - 1)]
              for j in range(K)],
        "Omega_r": [[20.0 * (j - 1)] for j in range(K)],
        "wind": [0.1 * (j + 1) * np.array([0.1, -0.1, 0.05, 0.2, 0.3, -0.3])
                 for j in range(K)],
        "payload_attached": [[1.0], [0.0], [1.0]],
        "external_force": [[0.4, 0.0, 0.0], [0.0, -0.2, 0.1],
                           [0.0, 0.0, -0.98]],
    }
    return {name: every[name] for name in ports}


def _make_plant(cfg):
    return lambda s: QuadrotorPlant(cfg, n=len(s))


def _set_plant(cfg):
    X, Ps = _plant_states(cfg), _plant_parameters(cfg)

    def set_state(plant, ctx, samples):
        ctx.SetContinuousState(stack(X[samples]))
        plant.SetParameters(ctx, Ps[samples].T if len(samples) > 1
                            else Ps[samples[0]])
    return set_state


@pytest.mark.parametrize("k", WIDTHS)
@pytest.mark.parametrize("cfg,ports", [
    (_CFG_B, ("U", "Omega_r", "wind", "payload_attached", "external_force")),
    (_CFG_B, ("U",)),
    (_CFG_A, ("U", "Omega_r"))], ids=["B-all-ports", "B-only-U", "A"])
def test_plant_width(k, cfg, ports):
    assert_width_matches(_make_plant(cfg), k,
                         inputs=_plant_inputs(cfg, ports),
                         set_state=_set_plant(cfg), advance=0.2)


def test_plant_width_ports_and_parameters():
    plant = QuadrotorPlant(_CFG_B, n=4)
    sizes = {plant.get_input_port(i).get_name(): plant.get_input_port(i)
             .size() for i in range(plant.num_input_ports())}
    assert sizes == {"U": 16, "Omega_r": 4, "wind": 24,
                     "payload_attached": 4, "external_force": 12,
                     "frozen": 4}
    assert plant.GetOutputPort("state").size() == 48
    ctx = plant.CreateDefaultContext()
    # Every sample starts on its skids with the config's parameters.
    x = ctx.get_continuous_state_vector().CopyToVector()
    np.testing.assert_array_equal(column(x, 2, 4)[6],
                                  _CFG_B.quad.skid_height)
    p = ctx.get_numeric_parameter(0).CopyToVector()
    np.testing.assert_array_equal(column(p, 3, 4), _CFG_B.parameter_vector())
    with pytest.raises(ValueError, match=r"SetParameters.*\(31, 4\)"):
        plant.SetParameters(ctx, np.zeros((31, 3)))
    with pytest.raises(ValueError, match=r"QuadrotorPlant\.n = 0"):
        QuadrotorPlant(_CFG_B, n=0)


def _fixed_plant(n):
    cfg = _CFG_B
    plant = QuadrotorPlant(cfg, n=n)
    ctx = plant.CreateDefaultContext()
    _set_plant(cfg)(plant, ctx, list(range(n)))
    for name, values in _plant_inputs(cfg, ("U", "Omega_r", "wind")).items():
        plant.GetInputPort(name).FixValue(ctx, stack(values[:n]))
    return plant, ctx


@pytest.mark.parametrize("k", WIDTHS)
def test_a_frozen_sample_holds_and_the_others_are_unchanged(k):
    plant, ctx = _fixed_plant(k)
    free = plant.EvalTimeDerivatives(ctx).CopyToVector().reshape(12, k)
    mask = np.arange(k) == k // 2
    plant.GetInputPort("frozen").FixValue(ctx, mask.astype(float))
    held = plant.EvalTimeDerivatives(ctx).CopyToVector().reshape(12, k)
    assert np.all(held[:, mask] == 0.0) and np.any(free[:, mask] != 0.0)
    np.testing.assert_array_equal(held[:, ~mask], free[:, ~mask])
    plant.GetInputPort("frozen").FixValue(ctx, np.zeros(k))
    np.testing.assert_array_equal(
        plant.EvalTimeDerivatives(ctx).CopyToVector().reshape(12, k), free)


def test_a_diverged_sample_stays_in_its_own_column():
    plant, ctx = _fixed_plant(K)
    want = plant.EvalTimeDerivatives(ctx).CopyToVector().reshape(12, K)
    x = ctx.get_continuous_state_vector().CopyToVector().reshape(12, K)
    x[[0, 7], 1] = np.nan, np.inf
    ctx.SetContinuousState(x.ravel())
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # no numpy warning escapes
        got = plant.EvalTimeDerivatives(ctx).CopyToVector().reshape(12, K)
    assert not np.all(np.isfinite(got[:, 1]))
    np.testing.assert_array_equal(got[:, [0, 2]], want[:, [0, 2]])


@pytest.mark.parametrize("T", [AutoDiffXd, Expression])
def test_the_width_one_plant_and_arm_still_convert(T):
    """n = 1 keeps scalar conversion (trajopt, linearisation): the
    converted plant's derivatives are the float plant's; n > 1 is float
    only and says so."""
    plant, ctx = _fixed_plant(1)
    want = plant.EvalTimeDerivatives(ctx).CopyToVector()
    converted = (plant.ToAutoDiffXd() if T is AutoDiffXd
                 else plant.ToSymbolic())
    assert isinstance(converted, QuadrotorPlant_[T])
    cctx = converted.CreateDefaultContext()
    cctx.SetTimeStateAndParametersFrom(ctx)
    for name in ("U", "Omega_r", "wind"):
        converted.GetInputPort(name).FixValue(
            cctx, plant.GetInputPort(name).Eval(ctx).astype(T))
    got = converted.EvalTimeDerivatives(cctx).CopyToVector()
    value = (lambda v: v.value()) if T is AutoDiffXd else \
        (lambda v: v.Evaluate())
    np.testing.assert_allclose([value(v) for v in got], want, rtol=1e-14,
                               atol=1e-14)
    arm = PrismaticArm(ArmParams())
    assert isinstance(arm.ToAutoDiffXd() if T is AutoDiffXd
                      else arm.ToSymbolic(), PrismaticArm_[T])
    for wide in (QuadrotorPlant(_CFG_B, n=2), PrismaticArm(n=2)):
        with pytest.raises(RuntimeError, match="scalar conversion"):
            wide.ToAutoDiffXd()


# ----------------------------------------------------------------- mixer
def _mixer_case():
    from drake_quad.plants.parameters import QuadrotorParams
    q = QuadrotorParams()
    w = q.max_rotor_speed
    limits = [[w] * 4, [0.9 * w] * 4, [w, 0.8 * w, w, w]]
    # Hover; beyond max thrust with a roll moment; a big yaw.
    U = [[18.0, 0.1, -0.05, 0.01], [1.5 * q.max_thrust(), 3.0, -2.0, 0.05],
         [18.0, 0.0, 0.0, 2.0]]
    return q, limits, U


@pytest.mark.parametrize("k", WIDTHS)
@pytest.mark.parametrize("desaturation", ["attitude_priority", "clip"])
def test_mixer_width(k, desaturation):
    q, limits, U = _mixer_case()

    def make(s):
        return RotorMixer(params=q, desaturation=desaturation, n=len(s),
                          limits=_one_or_many(limits, s))
    assert_width_matches(make, k, inputs={"U_command": U})
    # Samples 1 and 2 saturate: the scalar fallback ran.
    m = make(list(range(K)))
    c = m.CreateDefaultContext()
    m.GetInputPort("U_command").FixValue(c, stack(U))
    np.testing.assert_array_equal(m.GetOutputPort("saturated").Eval(c),
                                  [0.0, 1.0, 1.0])


@pytest.mark.parametrize("k", WIDTHS)
def test_mixer_frozen_sample_skips_its_fallback_alone(k):
    q, limits, U = _mixer_case()
    # Sample 1 (saturated) is the frozen one, also alone at width 1.
    s = [1] if k == 1 else list(range(k))
    m = RotorMixer(params=q, limits=_one_or_many(limits, s), n=k)
    c = m.CreateDefaultContext()
    m.GetInputPort("U_command").FixValue(c, stack(_take(U, s)))
    free = m.GetOutputPort("U").Eval(c).reshape(4, k)
    mask = np.array(s) == 1
    m.GetInputPort("frozen").FixValue(c, mask.astype(float))
    held = m.GetOutputPort("U").Eval(c).reshape(4, k)
    np.testing.assert_array_equal(held[:, ~mask], free[:, ~mask])
    # The frozen sample's U is Eq 3.7 of its unsaturated Eq 3.8 speeds.
    assert held[0, mask][0] == pytest.approx(U[1][0], rel=1e-12)
    assert free[0, mask][0] < 0.9 * U[1][0]


def test_the_sample_mask_is_a_parameter_not_a_function_of_time():
    # The mask feeds the mixer's one cache entry: a new time (an integrator
    # stage) leaves the mix valid, a frozen sample invalidates it.
    from pydrake.systems.framework import DiagramBuilder

    from drake_quad.plants.width import (
        SAMPLE_MASK, AddSampleMask, FreezeSamples, frozen_samples)
    q, limits, U = _mixer_case()
    b = DiagramBuilder()
    mask = AddSampleMask(b, 3)
    m = b.AddNamedSystem("mixer", RotorMixer(params=q, limits=limits, n=3))
    b.Connect(mask.get_output_port(), m.GetInputPort("frozen"))
    b.ExportInput(m.GetInputPort("U_command"), "U_command")
    d = b.Build()
    root = d.CreateDefaultContext()
    d.get_input_port().FixValue(root, stack(U))
    c = m.GetMyContextFromRoot(root)
    free = m.GetOutputPort("U").Eval(c).copy()
    mix = m.GetOutputPort("U").cache_entry()
    root.SetTime(0.01)
    assert not mix.is_out_of_date(c)
    FreezeSamples(d, root, [1])
    assert mix.is_out_of_date(c)
    assert frozen_samples(d, root).tolist() == [False, True, False]
    assert d.GetSubsystemByName(SAMPLE_MASK).get_output_port().Eval(
        mask.GetMyContextFromRoot(root)).tolist() == [0.0, 1.0, 0.0]
    held = m.GetOutputPort("U").Eval(c).reshape(4, 3)
    np.testing.assert_array_equal(held[:, [0, 2]], free.reshape(4, 3)[:, [0, 2]])
    # two contexts of one diagram: the other still flies all three
    assert not frozen_samples(d, d.CreateDefaultContext()).any()


def test_frozen_indices_are_none_unless_a_sample_is_frozen():
    from drake_quad.plants.width import frozen_indices, frozen_mask
    m = RotorMixer(n=3)
    c = m.CreateDefaultContext()
    port = m.GetInputPort("frozen")
    assert frozen_indices(port, c) is None  # disconnected
    for flags, expected in (([0.0, 0.0, 0.0], None), ([0.0, 1.0, 0.7], [1, 2])):
        port.FixValue(c, flags)
        got = frozen_indices(port, c)
        assert (got is None) if expected is None else got.tolist() == expected
        assert np.flatnonzero(frozen_mask(port, c, 3)).tolist() == (expected or [])


def test_mixer_limits_are_shared_or_per_sample():
    q, limits, _ = _mixer_case()
    # Limits: one row shared or one per sample, else named.
    assert RotorMixer(params=q, limits=limits[1], n=2).limits == (
        tuple(limits[1]),) * 2
    with pytest.raises(ValueError, match=r"RotorMixer\.limits"):
        RotorMixer(params=q, limits=np.ones((2, 2, 4)), n=2)
    with pytest.raises(ValueError, match="rotor limits"):
        RotorMixer(params=q, limits=[[700.0] * 3] * 2, n=2)


# ----------------------------------------------------------------- wind
@pytest.mark.parametrize("k", WIDTHS)
def test_sinusoidal_wind_width(k):
    params = WindParams(alpha=(0.1, 0, 0, 0.2, -0.1, 0),
                        beta=(0.25, 0, 0.1, 0.5, 0, 0.3), frequency=2.0)
    assert_width_matches(lambda s: SinusoidalWind(params=params, n=len(s)),
                         k, advance=0.37)


_HEADINGS = [0.0, 0.7, -2.0]
_SEEDS = [5, 9, 2**40 + 11]


@pytest.mark.parametrize("k", WIDTHS)
def test_dryden_width(k):
    """Per-sample heading, white-noise stream and stationary initial
    state; at n > 1 the filters are sparse C++ products, at n = 1 Drake's
    LinearSystem: the same sums of the same products, bit for bit."""
    def make(s):
        return DrydenTurbulence(params=DrydenParams(), n=len(s),
                                seed=_one_or_many(_SEEDS, s),
                                headings=_take(_HEADINGS, s))

    def set_state(system, ctx, s):
        system.SetStationaryState(ctx, _one_or_many(
            [np.random.default_rng(100 + j) for j in range(K)], s))
    assert_width_matches(make, k, set_state=set_state, advance=0.35)


# ----------------------------------------------------------------- noise
@pytest.mark.parametrize("k", WIDTHS)
def test_sensor_noise_width(k):
    params = NoiseParams(sigma=(0.01,) * 6 + (0.14,) + (0.02,) * 5)
    assert_width_matches(
        lambda s: SensorNoise(params=params, seed=_one_or_many(_SEEDS, s),
                              n=len(s)),
        k, inputs={"state": _plant_states(_CFG_B)}, advance=0.055)


@pytest.mark.parametrize("k", WIDTHS)
def test_accelerometer_width(k):
    params = ImuParams(sigma=(0.1, 0.2, 0.05), period=0.01)
    biases = [(0.0, 0.0, 0.0), (0.1, -0.2, 0.05), (-0.3, 0.0, 0.2)]
    assert_width_matches(
        lambda s: Accelerometer(params=params, n=len(s),
                                seed=_one_or_many(_SEEDS, s),
                                biases=_take(biases, s)),
        k, inputs={"state": _plant_states(_CFG_B)}, advance=0.035)


def test_seeds_and_biases_are_checked_by_name():
    with pytest.raises(ValueError, match=r"SensorNoise\.seed"):
        SensorNoise(seed=[1, 2], n=3)
    with pytest.raises(ValueError, match=r"SensorNoise\.seed"):
        SensorNoise(seed=None)
    with pytest.raises(ValueError, match=r"Accelerometer\.biases"):
        Accelerometer(seed=[1, 2], n=2, biases=[(0.0, 0.0, 9.0)] * 2)
    with pytest.raises(ValueError, match=r"DrydenTurbulence\.headings"):
        DrydenTurbulence(seed=[1, 2], n=2, headings=[0.0])


# ----------------------------------------------------------------- arm
_ARMS = [ArmParams(), ArmParams(mass=0.3, stroke_max=0.12),
         ArmParams(mass=0.15, stroke_min=0.01, stroke_max=0.2)]


@pytest.mark.parametrize("k", WIDTHS)
def test_arm_width(k):
    """Sample 0 pushed past its stroke_max onto the end stop, sample 1
    held, sample 2 let fall back onto its stroke_min stop."""
    U = [[_ARMS[0].mass * 9.81 + 0.5], [_ARMS[1].mass * 9.81], [0.0]]
    x0 = [(0.14, 0.0), (0.05, 0.01), (0.1, 0.0)]

    def set_state(arm, ctx, s):
        ctx.SetContinuousState(stack(_take(x0, s)))
    assert_width_matches(
        lambda s: PrismaticArm(_one_or_many(_ARMS, s), 9.81, n=len(s)), k,
        inputs={"U_tau": U}, set_state=set_state, advance=0.3)
    with pytest.raises(ValueError, match=r"PrismaticArm\.params"):
        PrismaticArm(_ARMS[:2], n=3)


# ----------------------------------------------------------------- faults
_DESCEND = float(int(Mode.DESCEND))
_GUSTS = [GustSection(start_mode="DESCEND", delay=0.1, length=0.6,
                      peak_speed=3.0, direction=[0.0, 1.0, 0.0]),
          None,
          GustSection(start_mode="DESCEND", delay=0.0, length=1.0,
                      peak_speed=2.0, direction=[1.0, 0.0, 1.0])]
_BLACKOUTS = [CameraBlackoutSection(start_mode="DESCEND", delay=0.05,
                                    length=0.1),
              CameraBlackoutSection(start_mode="DESCEND", delay=0.02,
                                    length=None),
              None]
# The camera's sample 2 is in another mode: its fault never starts.
_MODES = [[_DESCEND], [_DESCEND], [_DESCEND - 1.0]]


@pytest.mark.parametrize("k", WIDTHS)
def test_mode_triggered_gust_width(k):
    def make(s):
        return ModeTriggeredGust(_one_or_many(_GUSTS, s), 0.01, drag=0.3729,
                                 n=len(s))
    for t in (0.2, 0.45):   # rising, then falling in sample 0's gust
        assert_width_matches(make, k, inputs={"mode": [[_DESCEND]] * K},
                             advance=t)


@pytest.mark.parametrize("k", WIDTHS)
def test_camera_blackout_width(k):
    def make(s):
        return CameraBlackout(_one_or_many(_BLACKOUTS, s), 0.01, n=len(s))
    for t in (0.1, 0.2):   # sample 0 blind, then seeing again
        assert_width_matches(make, k, inputs={
            "mode": _MODES, "enabled_in": [[1.0]] * K}, advance=t)


def test_gust_speed_is_the_one_cosine_per_sample():
    gust = ModeTriggeredGust(_GUSTS, 0.01, drag=0.5, n=K)
    tau = np.array([0.3, 0.3, 0.25])
    want = [0.5 * 3.0 * (1 - math.cos(2 * math.pi * 0.3 / 0.6)), 0.0,
            0.5 * 2.0 * (1 - math.cos(2 * math.pi * 0.25))]
    np.testing.assert_allclose(gust.speed(tau), want, rtol=1e-15)
    assert gust.speed(np.array([-1.0, 0.1, 2.0]))[[0, 2]].tolist() == [0, 0]


def test_a_sample_index_is_an_integer_below_the_width():
    from drake_quad.plants.width import check_sample
    assert [check_sample(j, 3, "X") for j in (0, np.int64(2))] == [0, 2]
    for bad in (-1, 3, True, 1.0, "1"):
        with pytest.raises(ValueError, match=r"X: sample j = .* \[0, 3\)"):
            check_sample(bad, 3, "X")

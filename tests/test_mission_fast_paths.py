"""The mission's per-tick shortcuts give what the plain
computation gives: the plant's held-input cache follows every input change,
the capsules' fall cache follows the records, the guard's one-sum finite
test names the same cause as the entry-wise test, the logic's ``replace``
is ``dataclasses.replace``, the float quintic is the minimum-jerk closed
form, the ESO layout's stored indices follow its rule; and a whole short
mission of the campaign (mc_mission_dryden_light_imu_aided, flat field) still ends DONE
with the capsule deployed and retrieved inside the zone of reach."""

import dataclasses
import math

import numpy as np
import pytest

from drake_quad.analysis.guard import SimulationGuard
from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.mc_schema import with_scenario
from drake_quad.campaigns.sampling import draw_sample, mission_scenario_for
from drake_quad.control.eso import EsoLayout
from drake_quad.mission.capsules.sensor_capsules import SensorCapsules
from drake_quad.mission.capsules.physics import (
    _NREC, _STATUS, CapsuleLayout, CapsuleStatus, capsule_fall_derivatives)
from drake_quad.mission.supervisor.logic_state import LogicInputs, MissionState, replace
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.supervisor.params import quintic, quintic_lists
from drake_quad.mission.run import mission_report, simulate_mission
from drake_quad.plants.quadrotor import (
    PlantConfig, QuadrotorPlant, quadrotor_dynamics)
from drake_quad.scenario.catalog import scenario_file
from drake_quad.vision.field import FieldConfig

_YAML = scenario_file("mc_mission_dryden_light_imu_aided")


def test_plant_held_inputs_follow_every_input_change():
    cfg = PlantConfig()
    plant = QuadrotorPlant(cfg)
    ctx = plant.CreateDefaultContext()
    x = np.array([0.05, 0.1, -0.02, 0.3, 0.4, -0.1, 0.12, -0.5, 1.0, 0.2,
                  2.0, -0.3])
    ctx.SetContinuousState(x)
    p = cfg.parameter_vector().tolist()
    wind = [0.01, -0.02, 0.0, 0.3, -0.1, 0.2]
    plant.GetInputPort("wind").FixValue(ctx, wind)
    inputs = {"U": [19.0, 0.1, -0.2, 0.01], "Omega_r": [30.0],
              "payload_attached": [1.0], "external_force": [0.0, 0.0, 0.0]}
    for name, v in inputs.items():
        plant.GetInputPort(name).FixValue(ctx, v)
    # Each step re-fixes one input only: the held entry must follow it.
    steps = [(None, None), ("U", [21.0, -0.3, 0.1, 0.0]),
             ("Omega_r", [-12.0]), ("payload_attached", [0.0]),
             ("external_force", [0.0, 0.0, -0.98])]
    for name, v in steps:
        if name is not None:
            inputs[name] = v
            plant.GetInputPort(name).FixValue(ctx, v)
        got = plant.EvalTimeDerivatives(ctx).CopyToVector()
        want = quadrotor_dynamics(
            x.tolist(), inputs["U"], p, model_b=True, ground_contact=True,
            Omega_r=inputs["Omega_r"][0], wind=wind,
            payload=inputs["payload_attached"][0],
            f_ext=inputs["external_force"])
        np.testing.assert_array_equal(got, want)
    # Parameters changed in the context reach the derivative too.
    ctx.get_mutable_numeric_parameter(0).SetAtIndex(QuadrotorPlant.P["m0"],
                                                    3.0)
    p[QuadrotorPlant.P["m0"]] = 3.0
    got = plant.EvalTimeDerivatives(ctx).CopyToVector()
    want = quadrotor_dynamics(x.tolist(), inputs["U"], p, model_b=True,
                              ground_contact=True, Omega_r=-12.0, wind=wind,
                              payload=0.0, f_ext=[0.0, 0.0, -0.98])
    np.testing.assert_array_equal(got, want)


def test_capsule_derivatives_follow_the_records():
    caps = SensorCapsules(layout=CapsuleLayout(
        count=2, initial_positions=((1.0, 2.0), None)))
    ctx = caps.CreateDefaultContext()
    xc = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.0,
                   0.5, 0.5, 3.0, 0.4, -0.2, -2.0])
    ctx.SetContinuousState(xc)
    np.testing.assert_array_equal(
        caps.EvalTimeDerivatives(ctx).CopyToVector(), np.zeros(12))
    rec = ctx.get_discrete_state(0).CopyToVector()
    rec[_NREC * 1 + _STATUS] = CapsuleStatus.FALLING
    ctx.SetDiscreteState(0, rec)
    (params,), (world,) = caps.params, caps.worlds
    want = np.zeros(12)
    want[6:] = capsule_fall_derivatives(
        xc[9:12], mass=params.mass, gravity=world.gravity,
        drag_k=0.5 * world.air_density * params.drag_coefficient
        * math.pi * params.body_radius ** 2)
    got = caps.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose(got, want, rtol=1e-15)
    assert got[11] < -9.0  # it falls


@pytest.mark.parametrize("vector, cause", [
    ([0.0] * 12, None),
    ([0.0] * 6 + [math.nan] + [0.0] * 5, "non_finite_state"),
    ([math.inf] + [0.0] * 11, "non_finite_state"),
    ([0.0] * 11 + [-math.inf], "non_finite_state"),
    # Finite entries whose sum overflows: not a non-finite state.
    ([0.0] * 8 + [1e308, 0.0, 1e308, 0.0], "diverged_position"),
    ([0.0] * 7 + [1e308, 0.0, 1e308, 0.0, 1e308], "diverged_velocity"),
    ([2.0] + [0.0] * 11, "diverged_attitude"),
    ([0.0] * 6 + [-0.6] + [0.0] * 5, "below_ground"),
])
def test_guard_one_sum_test_names_the_entrywise_cause(vector, cause):
    # The causes in the guard's documented order (non-finite first).
    guard = SimulationGuard(state_of=lambda c: vector)
    assert guard.check(vector) == cause


def test_logic_replace_is_dataclasses_replace():
    s = MissionState(mode=Mode.TAKEOFF, p0=(1.0, 2.0, 3.0))
    for kw in ({"mode": 3}, {"mode": Mode.LAND, "t0": 2.5},
               {"events": ((1.0, "x", {}),), "index": 2}, {}):
        a, b = replace(s, **kw), dataclasses.replace(s, **kw)
        assert a == b and type(a.mode) is Mode and a is not s
    assert s == MissionState(mode=Mode.TAKEOFF, p0=(1.0, 2.0, 3.0))
    inp = LogicInputs(xf=tuple(range(12)))
    assert replace(inp, cap_valid=True) == dataclasses.replace(
        inp, cap_valid=True)
    with pytest.raises(TypeError):
        replace(s, no_such_field=1)


def test_float_quintic_is_the_minimum_jerk_closed_form():
    p0, p1, T = (1.0, -2.0, 0.15), (4.0, 2.0, 3.15), 4.0
    d = np.subtract(p1, p0)
    val, rate, acc = quintic_lists(p0, p1, T / 2, T)
    np.testing.assert_allclose(val, np.add(p0, p1) / 2, rtol=1e-15)
    np.testing.assert_allclose(rate, 1.875 * d / T, rtol=1e-15)
    np.testing.assert_allclose(acc, 0.0, atol=1e-15)
    # Peak acceleration 5.77 d / T^2 at s = 0.2113 (1/2 - sqrt(3)/6).
    _, _, acc = quintic_lists(p0, p1, (0.5 - math.sqrt(3) / 6) * T, T)
    np.testing.assert_allclose(acc, 10 / math.sqrt(3) * d / T ** 2,
                               rtol=1e-12)
    for t in (-1.0, 0.0):
        np.testing.assert_array_equal(quintic_lists(p0, p1, t, T)[0], p0)
    for t in (T, T + 1.0):
        v, r, a = quintic(p0, p1, t, T)
        np.testing.assert_array_equal(v, p1)
        assert not r.any() and not a.any() and v.dtype == float


@pytest.mark.parametrize("kw", [
    dict(noise_modified_altitude=True),
    dict(noise_modified_altitude=False, position=True),
    dict(noise_modified_altitude=False, position=True, imu_altitude=True),
    dict(noise_modified_altitude=True, noise_modified_roll=True)])
def test_eso_layout_indices_follow_the_rule(kw):
    lay = EsoLayout(**kw)
    for ch in lay.channels:
        s = lay.start[ch]
        v = s + 1 if lay.noise_modified(ch) else s
        assert lay.value(ch) == v and lay.rate(ch) == v + 1
        assert lay.disturbance(ch) == (
            s + 3 if ch == "z" and lay.imu_altitude else v + 2)
    assert len({i for ch in lay.channels for i in
                (lay.value(ch), lay.rate(ch), lay.disturbance(ch))}) == \
        3 * len(lay.channels)


@pytest.mark.slow
def test_campaign_mission_on_the_flat_field_ends_done_inside_the_zone():
    config = with_scenario(mc.load_montecarlo(_YAML),
                           field=FieldConfig(realistic=False))
    run = simulate_mission(mission_scenario_for(config, draw_sample(
        config, mc.sample_seed(config.seed, 1))))
    rep = mission_report(run)
    assert run.fault is None
    assert rep["final_mode"] == "DONE" and rep["success"], rep["reason"]
    zeta = rep["zone_of_reach_radius"]
    assert zeta == 0.12                                   # Eq 5.1
    (c,) = rep["capsules"]
    assert c["retrieved"] and c["in_zone_of_reach"]
    assert c["landing_error"] < zeta
    assert c["grasp_offset_true"] < zeta
    # Released at the release height over the point: lands near it.
    assert c["impact_error"] < zeta

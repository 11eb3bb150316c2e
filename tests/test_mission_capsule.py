"""The capsule as a physical object: fall (closed forms), release/grasp
rules with Eq 5.1, ground coupling of Eq 6.1 until breakout; visiting order."""

import itertools
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_quad.mission.capsules.sensor_capsules import SensorCapsules
from drake_quad.mission.capsules.physics import (
    CapsuleLayout, CapsuleStatus, CapsuleWorld, in_zone_of_reach)
from drake_quad.mission.visiting_order import plan_order, tour_length
from drake_quad.plants.parameters import CapsuleParams

G = 9.81


def vehicle(x=0.0, y=0.0, z=3.0, vx=0.0):
    s = np.zeros(12)
    s[6], s[8], s[9], s[10] = z, x, vx, y
    return s


def make(n=1, initial=None, params=CapsuleParams(), *, x, release=0.0,
         gripper=1.0, arm=None):
    caps = SensorCapsules(
        layout=CapsuleLayout(count=n, initial_positions=initial),
        params=params, world=CapsuleWorld(rate_hz=1000.0))
    ctx = caps.CreateDefaultContext()
    caps.GetInputPort("state").FixValue(ctx, x)
    caps.GetInputPort("release").FixValue(ctx, [release])
    caps.GetInputPort("gripper_command").FixValue(ctx, [gripper])
    if arm is not None:
        caps.GetInputPort("arm_state").FixValue(ctx, arm)
    return caps, ctx


def test_drop_without_drag_matches_free_fall():
    params = CapsuleParams(drag_coefficient=0.0)
    h = 3.0
    caps, ctx = make(params=params, x=vehicle(1.0, 2.0, h + params.attach_depth,
                                              vx=0.5), release=1.0)
    assert caps.GetOutputPort("payload_attached").Eval(ctx)[0] == 1.0
    sim = Simulator(caps, ctx)
    sim.AdvanceTo(1.5)
    rec = caps.records(sim.get_context())[0]
    t_fall = math.sqrt(2 * h / G)
    assert rec["status"] == "ON_GROUND"
    assert rec["impact_time"] == pytest.approx(t_fall, abs=2e-3)
    assert rec["impact_speed"] == pytest.approx(
        math.hypot(0.5, G * t_fall), rel=2e-3)
    # Released with the vehicle's velocity: drifts 0.5 m/s * t_fall.
    assert rec["impact_point"][0] == pytest.approx(1.0 + 0.5 * t_fall,
                                                   abs=2e-3)
    assert rec["impact_point"][1] == pytest.approx(2.0, abs=1e-9)
    assert caps.GetOutputPort("payload_attached").Eval(sim.get_context())[0] \
        == 0.0
    p = caps.GetOutputPort("capsule_0_position").Eval(sim.get_context())
    assert p[2] == 0.0


def test_long_drop_reaches_terminal_velocity():
    params = CapsuleParams()
    caps, ctx = make(params=params, x=vehicle(z=3000.0), release=1.0)
    sim = Simulator(caps, ctx)
    sim.AdvanceTo(30.0)  # 5 time constants v_t/g; still airborne
    v = sim.get_context().get_continuous_state_vector().CopyToVector()[5]
    k = 0.5 * 1.225 * params.drag_coefficient * math.pi * \
        params.body_radius ** 2
    assert -v == pytest.approx(math.sqrt(params.mass * G / k), rel=1e-3)


def test_grasp_inside_zone_couples_then_breaks_out():
    caps, ctx = make(initial=[(0.05, 0.0)], x=vehicle(0, 0, 0.15),
                     gripper=0.0, arm=[0.10, 0.0])
    sim = Simulator(caps, ctx)
    sim.AdvanceTo(0.01)
    caps.GetInputPort("gripper_command").FixValue(sim.get_mutable_context(),
                                                  [1.0])
    sim.AdvanceTo(0.02)
    c = sim.get_context()
    assert caps.GetOutputPort("status").Eval(c)[0] == CapsuleStatus.COUPLED
    # Eq 6.1: 0.98 N down while the capsule is still in the soil.
    assert caps.GetOutputPort("external_force").Eval(c) == pytest.approx(
        [0, 0, -0.98])
    assert caps.GetOutputPort("payload_attached").Eval(c)[0] == 1.0
    assert caps.GetOutputPort("holding").Eval(c)[0] == 1.0
    # Lifting by less than the breakout height keeps the coupling.
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(0, 0, 0.16))
    sim.AdvanceTo(0.03)
    assert caps.GetOutputPort("status").Eval(sim.get_context())[0] == \
        CapsuleStatus.COUPLED
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(0, 0, 0.18))
    sim.AdvanceTo(0.04)
    c = sim.get_context()
    assert caps.GetOutputPort("status").Eval(c)[0] == CapsuleStatus.IN_HAND
    assert caps.GetOutputPort("external_force").Eval(c) == pytest.approx(
        [0, 0, 0])
    assert caps.records(c)[0]["grasp_offset"] == pytest.approx(0.05)


@pytest.mark.parametrize("offset,arm_q,z,ok", [
    (0.119, 0.10, 0.15, True),
    (0.121, 0.10, 0.15, False),   # outside the zone of reach (Eq 5.1)
    (0.05, 0.02, 0.15, False),    # arm not extended
    (0.05, 0.10, 1.00, False),    # not landed
])
def test_grasp_rules(offset, arm_q, z, ok):
    caps, ctx = make(initial=[(offset, 0.0)], x=vehicle(0, 0, z),
                     gripper=0.0, arm=[arm_q, 0.0])
    sim = Simulator(caps, ctx)
    sim.AdvanceTo(0.01)
    caps.GetInputPort("gripper_command").FixValue(sim.get_mutable_context(),
                                                  [1.0])
    sim.AdvanceTo(0.02)
    assert caps.GetOutputPort("holding").Eval(sim.get_context())[0] == \
        (1.0 if ok else 0.0)


def test_zone_of_reach_is_a_circle_of_radius_zeta():
    zeta = 0.12
    for ang in np.linspace(0, 2 * np.pi, 13):
        d = np.array([math.cos(ang), math.sin(ang)])
        assert in_zone_of_reach(0.999 * zeta * d, zeta)
        assert not in_zone_of_reach(1.001 * zeta * d, zeta)


def test_release_takes_one_capsule_per_edge():
    caps, ctx = make(n=3, x=vehicle(z=2.0))
    sim = Simulator(caps, ctx)
    for k in range(3):
        caps.GetInputPort("release").FixValue(sim.get_mutable_context(), [1.0])
        sim.AdvanceTo(0.1 + k)
        caps.GetInputPort("release").FixValue(sim.get_mutable_context(), [0.0])
        sim.AdvanceTo(0.5 + k)
        st = caps.GetOutputPort("status").Eval(sim.get_context())
        assert sum(s != CapsuleStatus.IN_HAND for s in st) == k + 1
    assert caps.GetOutputPort("payload_attached").Eval(sim.get_context())[0] \
        == 0.0


def test_exact_order_is_optimal_and_line_tour_is_twice_the_far_end():
    rng = np.random.default_rng(3)
    pts = [tuple(p) for p in rng.uniform(-10, 10, size=(6, 2))]
    order, length = plan_order((0, 0), pts, method="exact")
    best = min(tour_length((0, 0), pts, o)
               for o in itertools.permutations(range(6)))
    assert length == pytest.approx(best)
    line = [(12, 0), (4, 0), (16, 0), (8, 0)]
    order, length = plan_order((0, 0), line)
    assert length == pytest.approx(32.0)
    nn, nn_len = plan_order((0, 0), line, method="nearest")
    assert nn_len == pytest.approx(32.0)
    with pytest.raises(ValueError, match="method"):
        plan_order((0, 0), line, method="greedy")


def _edge(caps, sim, port, t):
    caps.GetInputPort(port).FixValue(sim.get_mutable_context(), [1.0])
    sim.AdvanceTo(t)
    caps.GetInputPort(port).FixValue(sim.get_mutable_context(), [0.0])
    sim.AdvanceTo(t + 0.01)


def test_sortie_cycle_reload_release_grasp_unload():
    # One capsule in the hand, one in the rack: the spread mission's sorties.
    caps = SensorCapsules(
        layout=CapsuleLayout(count=2, in_hand=1, rack_xy=(-1.0, -1.0)),
        world=CapsuleWorld(rate_hz=1000.0))
    ctx = caps.CreateDefaultContext()
    for port, v in (("state", vehicle(0, 0, 2.0)), ("release", [0.0]),
                    ("gripper_command", [1.0]), ("arm_state", [0.1, 0.0]),
                    ("reload", [0.0]), ("unload", [0.0])):
        caps.GetInputPort(port).FixValue(ctx, v)
    sim = Simulator(caps, ctx)
    def status():
        return list(caps.GetOutputPort("status").Eval(sim.get_context()))
    def payload():
        return caps.GetOutputPort("payload_attached").Eval(
            sim.get_context())[0]
    assert status() == [CapsuleStatus.IN_HAND, CapsuleStatus.AT_BASE]
    assert payload() == 1.0
    assert caps.position_port(1).Eval(sim.get_context()) == pytest.approx(
        [-0.85, -1.0, -0.5])              # rack slot 1 (a pit)
    _edge(caps, sim, "reload", 0.01)      # airborne: no reload
    assert status()[1] == CapsuleStatus.AT_BASE
    _edge(caps, sim, "release", 0.02)
    sim.AdvanceTo(1.0)                    # fell 2 m - attach depth
    assert status()[0] == CapsuleStatus.ON_GROUND and payload() == 0.0
    # Landed at base: the next capsule goes into the hand.
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(-1.0, -1.0, 0.15))
    _edge(caps, sim, "reload", 1.1)
    assert status() == [CapsuleStatus.ON_GROUND, CapsuleStatus.IN_HAND]
    assert payload() == 1.0
    _edge(caps, sim, "reload", 1.2)       # hand full: nothing more
    assert payload() == 1.0
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(3, 3, 2.0))
    _edge(caps, sim, "release", 1.3)
    sim.AdvanceTo(2.5)
    # Land beside capsule 0, grasp it, lift it out, fly home and unload.
    x0 = caps.records(sim.get_context())[0]["impact_point"]
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(x0[0] + 0.03, x0[1], 0.15))
    caps.GetInputPort("gripper_command").FixValue(sim.get_mutable_context(),
                                                  [0.0])
    sim.AdvanceTo(2.6)
    caps.GetInputPort("gripper_command").FixValue(sim.get_mutable_context(),
                                                  [1.0])   # closing edge
    sim.AdvanceTo(2.7)
    assert status()[0] == CapsuleStatus.COUPLED
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(x0[0], x0[1], 1.0))
    sim.AdvanceTo(2.8)
    assert status()[0] == CapsuleStatus.IN_HAND and payload() == 1.0
    _edge(caps, sim, "unload", 2.9)       # airborne: no unload
    assert status()[0] == CapsuleStatus.IN_HAND
    caps.GetInputPort("state").FixValue(sim.get_mutable_context(),
                                        vehicle(0, 0, 0.15))
    _edge(caps, sim, "unload", 3.0)
    rec = caps.records(sim.get_context())[0]
    assert status()[0] == CapsuleStatus.AT_BASE and payload() == 0.0
    # The edge came right after landing (t = 2.91), not at the airborne one.
    assert rec["delivered_time"] == pytest.approx(2.91, abs=2e-3)
    assert rec["impact_point"] == x0      # the impact record is kept
    assert caps.position_port(0).Eval(sim.get_context()) == pytest.approx(
        [-1.0, -1.0, -0.5])
    # A delivered capsule is not loaded again.
    _edge(caps, sim, "reload", 3.1)
    assert status()[0] == CapsuleStatus.AT_BASE and payload() == 0.0


def test_payload_is_the_number_carried():
    # The plant blends mass linearly in the payload input (m0 + s (m1 - m0)),
    # so a magazine of three gives s = 3 and m = 1.8 + 3 * 0.2 kg.
    caps, ctx = make(n=3, x=vehicle(z=2.0))
    assert caps.GetOutputPort("payload_attached").Eval(ctx)[0] == 3.0
    from drake_quad.plants import PlantConfig
    from drake_quad.plants.quadrotor import quadrotor_dynamics
    cfg = PlantConfig(model="B")
    p = cfg.parameter_vector()
    x = [0.0] * 12
    x[6] = 8.0                 # ground effect G - 1 < 3e-4 up here
    U1 = 24.0
    zdd = quadrotor_dynamics(x, [U1, 0, 0, 0], p, model_b=True,
                             ground_contact=False, payload=3.0)[7]
    assert zdd == pytest.approx(U1 / (cfg.mass(False) + 3 * 0.2) - G,
                                abs=0.01)

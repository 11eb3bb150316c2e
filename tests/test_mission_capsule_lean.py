"""A capsule leaning in the soil of the realistic field: its cap lies beside
its base point by the lean the camera scene draws it with, the hand closes
on the cap (the zone of reach of Eq 5.1 is measured to it), and the mission
resolves the same lean its scene renders."""

import math

import numpy as np
import pytest
from pydrake.geometry import SceneGraph

from drake_quad.mission.capsules.physics import (
    CapsuleLayout, CapsuleStatus, CapsuleWorld, attachment_step,
    initial_capsule_state, rack_position)
from drake_quad.mission.diagram import camera_scene_spec
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario
from drake_quad.vision.capsule_geometry import (
    CapsuleShape, burial_transform, cap_lean)
from drake_quad.vision.field import Burial, FieldConfig
from drake_quad.vision.mission_field import AddMissionField


@pytest.mark.parametrize("tilt_deg,azimuth", [(0.0, 0.3), (20.0, 0.0),
                                              (30.0, 2.0), (45.0, -1.2)])
def test_the_cap_leans_by_its_height_times_the_sine_of_the_tilt(
        tilt_deg, azimuth):
    b = Burial(depth=0.01, tilt=math.radians(tilt_deg), azimuth=azimuth)
    h = CapsuleShape().cap_top_height
    # R e_z about u = (cos a, sin a, 0): cos t e_z + sin t (u x e_z).
    s = h * math.sin(b.tilt)
    expected = (s * math.sin(azimuth), -s * math.cos(azimuth))
    assert cap_lean(b) == pytest.approx(expected, abs=1e-12)
    # The same point as the geometry's rest pose puts the cap's top centre.
    p = burial_transform(b).multiply(np.array([0.0, 0.0, h]))
    assert p[:2] == pytest.approx(expected, abs=1e-12)
    assert p[2] == pytest.approx(h * math.cos(b.tilt) - b.depth)
    assert cap_lean(None) == (0.0, 0.0)


def _grasp(hand_xy, lean):
    layout = CapsuleLayout(count=1, initial_positions=((1.0, 2.0),),
                           in_hand=0, lean_offsets=(lean,))
    xc, rec = initial_capsule_state(1, layout.initial_positions, 0,
                                    layout.rack_xy)
    x = np.zeros(12)
    x[8], x[10], x[6] = hand_xy[0], hand_xy[1], 0.15
    w = CapsuleWorld()
    # The fingers open (arm out), then close.
    for t, gripper in ((1.0, False), (1.5, True)):
        attachment_step(
            rec, xc, n=1, world=w, x=x, t=t, release=False, gripper=gripper,
            arm_q=1.0, reload=False, unload=False,
            hand=np.array([*hand_xy, 0.0]),
            rack_position=lambda i: rack_position(layout.rack_xy, i),
            lean=layout.lean)
    assert w.reach_radius == 0.12
    return int(rec[0]) == CapsuleStatus.COUPLED


def test_the_hand_closes_on_the_cap_not_on_the_base_point():
    lean = (0.10, 0.0)
    # Over the cap, 0.10 m from the base point: grasped.
    assert _grasp((1.10, 2.0), lean)
    # 0.11 m from the base point on the far side: 0.21 m from the cap, out
    # of the 0.12 m zone of reach.
    assert not _grasp((0.89, 2.0), lean)
    # Upright, the same two hand positions are both within zeta of it.
    assert _grasp((1.10, 2.0), (0.0, 0.0))
    assert _grasp((0.89, 2.0), (0.0, 0.0))


def test_a_layout_refuses_a_lean_per_capsule_it_does_not_have():
    with pytest.raises(ValueError, match="lean_offsets.*count"):
        CapsuleLayout(count=2, lean_offsets=((0.0, 0.0),))
    with pytest.raises(ValueError, match=r"lean_offsets\[0\]"):
        CapsuleLayout(count=1, lean_offsets=((0.6, 0.0),))


def test_the_mission_resolves_the_lean_its_scene_draws():
    for seed in (3, 11):
        resolved = resolve_mission(short_scenario(seed=seed))
        spec = camera_scene_spec(resolved)
        field = AddMissionField(
            SceneGraph(), spec.field, seed=spec.seed, base=spec.base,
            cap_sites=list(spec.cap_sites), n_capsules=spec.n_capsules,
            release_height=spec.release_height,
            capsule_mass=spec.capsule_mass, gravity=spec.gravity,
            body_radius=spec.body_radius, body_length=spec.body_length)
        drawn = [cap_lean(field.burial(i)) for i in range(spec.n_capsules)]
        assert resolved.capsules.lean_offsets == tuple(drawn)
        assert any(math.hypot(*d) > 1e-3 for d in drawn)
    flat = resolve_mission(short_scenario(field=FieldConfig(realistic=False)))
    assert flat.capsules.lean_offsets is None

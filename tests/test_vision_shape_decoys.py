"""The shape decoys of the vision campaign: their areas and extents against closed forms,
the plate meshes, and the poses SceneGraph receives (disconnected: out of view)."""

import math

import numpy as np
import pytest
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_quad.vision.field_meshes import plate_obj
from drake_quad.vision.shape_decoys import HIDDEN_Z, SHAPE_DECOYS, ShapeDecoys

CAP = 0.04  # [m] the cap's diameter


def _polygon_area(p):
    x, y = np.asarray(p).T
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def _polygon_centroid(p):
    x, y = np.asarray(p).T
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    return np.array([np.sum((x + np.roll(x, -1)) * cross),
                     np.sum((y + np.roll(y, -1)) * cross)]) / (3.0 * np.sum(cross))


@pytest.mark.parametrize("decoy", SHAPE_DECOYS, ids=lambda d: d.name)
def test_each_plate_has_its_area_and_fits_its_radius(decoy):
    o = decoy.outline(CAP)
    if decoy.kind == "box":
        area, corners = o[0] * o[1], [(o[0] / 2, o[1] / 2)]
        assert o[0] / o[1] == pytest.approx(decoy.aspect)
    elif decoy.kind == "ring":
        area, corners = _polygon_area(o[0]) - _polygon_area(o[1]), o[0]
    else:
        area, corners = _polygon_area(o[0]), o[0]
        assert np.allclose(_polygon_centroid(o[0]), 0.0, atol=1e-3 * CAP)  # about its centroid
    # 48-gon areas are 0.3 % short of the circle's
    assert area == pytest.approx(decoy.area_ratio * math.pi * CAP**2 / 4, rel=0.01)
    assert decoy.radius(CAP) == pytest.approx(max(math.hypot(*c) for c in corners))


def test_plate_obj_is_a_closed_plate_with_outward_normals():
    ring = [SHAPE_DECOYS[6].outline(CAP)[k] for k in (0, 1)]
    text = plate_obj(*ring, thickness=0.004)
    v = np.array([[float(t) for t in ln.split()[1:]] for ln in text.splitlines()
                  if ln.startswith("v ")])
    n = np.array([[float(t) for t in ln.split()[1:]] for ln in text.splitlines()
                  if ln.startswith("vn ")])
    faces = [ln.split()[1:] for ln in text.splitlines() if ln.startswith("f ")]
    assert np.allclose(np.abs(v[:, 2]), 0.002)
    top = 0.0
    for f in faces:
        idx = [int(t.split("//")[0]) - 1 for t in f]
        normal = n[int(f[0].split("//")[1]) - 1]
        a, b, c = v[idx]
        cross = np.cross(b - a, c - a)  # counter-clockwise about the normal: same direction
        assert cross @ normal >= -1e-12
        if normal[2] > 0.5:
            top += 0.5 * np.linalg.norm(cross)
    assert top == pytest.approx(_polygon_area(ring[0]) - _polygon_area(ring[1]), rel=1e-4)


def test_poses_reach_scene_graph_and_a_disconnected_port_hides_every_plate(tmp_path):
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    decoys = ShapeDecoys.AddToBuilder(b, sg, cache_dir=tmp_path)
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    d_ctx = decoys.GetMyContextFromRoot(ctx)
    out = decoys.get_output_port(0).Eval(d_ctx)
    ids = out.ids()
    assert len(ids) == len(SHAPE_DECOYS)
    assert all(out.value(i).translation()[2] == HIDDEN_Z for i in ids)
    poses = decoys.hidden_poses()
    poses[7:14] = [math.cos(0.3), 0.0, 0.0, math.sin(0.3), 1.0, -2.0, 0.002]
    decoys.get_input_port(0).FixValue(decoys.GetMyMutableContextFromRoot(ctx), poses)
    out = decoys.get_output_port(0).Eval(d_ctx)
    moved = [out.value(i) for i in ids if out.value(i).translation()[2] != HIDDEN_Z]
    assert len(moved) == 1  # the second decoy's frame, the others still hidden
    assert np.allclose(moved[0].translation(), [1.0, -2.0, 0.002])
    assert moved[0].rotation().ToRollPitchYaw().yaw_angle() == pytest.approx(0.6)

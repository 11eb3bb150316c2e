"""Transit obstacles as SceneGraph geometry, and a rendered view of them.

:func:`AddObstacles` registers each :class:`~drake_quad.planning.transit.Obstacle`
as an anchored ``Cylinder`` standing on the ground, with perception
properties (RenderEngineVtk, the camera) and illustration properties
(Meshcat), so a mission scene that holds a SceneGraph can add them next
to its ground and capsule geometry. :func:`RenderObstacleView` renders the
ground and the obstacles from a camera above the transit (Drake's
RgbdSensor, RenderEngineVtk) into a PNG.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pydrake.geometry import (  # noqa: E402
                              Box, ClippingRange, ColorRenderCamera,
                              Cylinder, DepthRange, DepthRenderCamera,
                              GeometryInstance, IllustrationProperties,
                              MakeRenderEngineVtk, PerceptionProperties,
                              RenderCameraCore, RenderEngineVtkParams,
                              RenderLabel, Rgba, SceneGraph)
from pydrake.math import RigidTransform, RotationMatrix  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402
from pydrake.systems.sensors import CameraInfo, RgbdSensor  # noqa: E402

OBSTACLE_RGB = (0.8, 0.1, 0.6)     # magenta: unlike soil, capsule, cap
GROUND_RGB = (0.76, 0.60, 0.42)    # as vision/scene.py's soil
_RENDERER = "obstacle_vtk"


def _roles(scene_graph, source_id, gid, rgb, label):
    rgba = Rgba(*rgb, 1.0)
    perception = PerceptionProperties()
    perception.AddProperty("phong", "diffuse", rgba)
    perception.AddProperty("label", "id", RenderLabel(label))
    scene_graph.AssignRole(source_id, gid, perception)
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", rgba)
    scene_graph.AssignRole(source_id, gid, illustration)


def AddObstacles(scene_graph: SceneGraph, obstacles, *,
                 name: str = "transit_obstacles", first_label: int = 200):
    """Registers the obstacles (anchored cylinders, base on z = 0) under a
    new source ``name``; returns (source id, [geometry ids]). Render labels
    are first_label, first_label + 1, ..."""
    sid = scene_graph.RegisterSource(name)
    ids = []
    for i, o in enumerate(obstacles):
        X_WG = RigidTransform([o.center[0], o.center[1], 0.5 * o.height])
        gid = scene_graph.RegisterAnchoredGeometry(sid, GeometryInstance(
            X_WG, Cylinder(o.radius, o.height), f"{name}_{i}"))
        _roles(scene_graph, sid, gid, OBSTACLE_RGB, first_label + i)
        ids.append(gid)
    return sid, ids


def RenderObstacleView(obstacles, points, out_path: pathlib.Path, *,
                       width: int = 480, height: int = 480,
                       altitude: float = 60.0):
    """Renders ground + obstacles from a camera ``altitude`` above the
    centre of ``points`` (e.g. base and survey point), looking straight
    down; writes the colour image to ``out_path`` and returns the RGB
    array and the label image."""
    pts = np.asarray(points, float)
    c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    b = DiagramBuilder()
    sg = b.AddSystem(SceneGraph())
    sg.AddRenderer(_RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
    gsid = sg.RegisterSource("ground")
    gid = sg.RegisterAnchoredGeometry(gsid, GeometryInstance(
        RigidTransform([c[0], c[1], -0.05]), Box(200.0, 200.0, 0.1),
        "ground"))
    _roles(sg, gsid, gid, GROUND_RGB, 199)
    AddObstacles(sg, obstacles)
    info = CameraInfo(width=width, height=height, fov_y=np.radians(40.0))
    core = RenderCameraCore(_RENDERER, info, ClippingRange(1.0, 66.0),
                            RigidTransform())
    # Camera +Z down the world -z, image up = world +y.
    R_WC = RotationMatrix(np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
                                    [0.0, 0.0, -1.0]]))
    sensor = b.AddSystem(RgbdSensor(
        parent_id=sg.world_frame_id(),
        X_PB=RigidTransform(R_WC, [c[0], c[1], altitude]),
        color_camera=ColorRenderCamera(core, False),
        depth_camera=DepthRenderCamera(core, DepthRange(1.01, 65.0))))
    b.Connect(sg.get_query_output_port(), sensor.query_object_input_port())
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    sctx = sensor.GetMyContextFromRoot(ctx)
    rgb = sensor.color_image_output_port().Eval(sctx).data[:, :, :3].copy()
    labels = sensor.label_image_output_port().Eval(sctx).data[:, :, 0].copy()
    out_path = pathlib.Path(out_path)
    plt.imsave(out_path, rgb)
    return rgb, labels

"""Third-person rendered views of the vision scene (Figs 5.8-5.10, 5.21,
5.22, 6.76-6.79): the VREP screenshots of the thesis, regenerated with the
project's own SceneGraph scene and an extra RgbdSensor beside the vehicle's
eye-in-hand camera.

Two scenes:

- the calibration scene (:func:`MakeSceneViews` without a field): the flat
  ground, the capsule, the vehicle and the checkerboard, the world camera
  fixed at ``eye`` looking at ``target``;
- a mission's own camera scene (``field_spec``: the
  :class:`~drake_quad.vision.camera_scene.CameraSceneSpec` of the mission,
  its realistic field, capsules and burial draws, built by
  ``AddCameraScene`` as the mission builds it), the world camera on a free
  frame (:class:`~drake_quad.vision.scene.PoseFrame`) that
  :func:`frame_on` aims at the vehicle and the capsule.

Every view also gives the world camera's label image, so a check can count
the vehicle's and the capsule's pixels in the render itself
(:meth:`SceneViews.coverage`).

Overlays are drawn with OpenCV by projecting world points through the
world camera's true intrinsics (drake_quad.vision.projection): the eye-in-
hand camera's field-of-view pyramid (Fig 5.21, 6.77) and the hand's zone of
reach, a circle of radius zeta = 0.12 m about its axis (Eq 5.1; Fig 5.22).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Role, SceneGraph
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_quad.vision.camera import (
    AddEyeInHandCamera, AddVtkRenderer, HandCameraConfig, camera_intrinsics)
from drake_quad.vision.calibration import AddCheckerboard
from drake_quad.vision.camera_scene import AddCameraScene
from drake_quad.vision.capsule_geometry import CapsuleGeometry
from drake_quad.vision.scene import AddGround, PoseFrame, VehicleGeometry, X_WB_from_state, look_at

# [px] the third-person views' image size (the thesis's screenshots are
# wider than the 512x512 vision sensor).
VIEW_WIDTH, VIEW_HEIGHT = 800, 600
# [deg] the third-person camera's vertical field of view.
VIEW_FOV_Y = 45.0


@dataclasses.dataclass
class SceneViews:
    diagram: object
    context: object
    state_source: object
    capsule_sources: list
    world_camera: object
    hand_camera: object
    world_config: HandCameraConfig
    hand_config: HandCameraConfig
    X_WV: RigidTransform
    # The world camera's free frame (None: fixed at X_WV).
    camera_frame: object = None
    vehicle_labels: frozenset = frozenset()
    capsule_labels: frozenset = frozenset()

    def set(self, state, capsule_xyz) -> None:
        """Poses the vehicle (12-state) and the first capsule (p_WS)."""
        for src, v in ((self.state_source, state),
                       (self.capsule_sources[0], capsule_xyz)):
            src.get_mutable_source_value(src.GetMyMutableContextFromRoot(
                self.context)).SetFromVector(np.asarray(v, float))

    def aim(self, X_WV: RigidTransform) -> None:
        """Moves the world camera (a scene with a free camera frame)."""
        if self.camera_frame is None:
            raise ValueError("aim: this scene's world camera is fixed")
        self.camera_frame.GetInputPort("X_WF").FixValue(
            self.camera_frame.GetMyMutableContextFromRoot(self.context),
            AbstractValue.Make(RigidTransform(X_WV)))
        self.X_WV = RigidTransform(X_WV)

    def _image(self, sensor) -> np.ndarray:
        img = sensor.color_image_output_port().Eval(
            sensor.GetMyContextFromRoot(self.context))
        return np.array(img.data[:, :, :3], copy=True)

    def world_view(self) -> np.ndarray:
        """RGB uint8 of the world camera."""
        return self._image(self.world_camera)

    def hand_view(self) -> np.ndarray:
        """RGB uint8 of the eye-in-hand camera."""
        return self._image(self.hand_camera)

    def world_labels(self) -> np.ndarray:
        """(H, W) render labels of the world camera's view."""
        s = self.world_camera
        img = s.label_image_output_port().Eval(
            s.GetMyContextFromRoot(self.context))
        return np.array(img.data[:, :, 0], copy=True)

    def world_depth(self) -> np.ndarray:
        """(H, W) depth [m] along the world camera's optical axis (inf where
        nothing is in range)."""
        s = self.world_camera
        img = s.depth_image_32F_output_port().Eval(
            s.GetMyContextFromRoot(self.context))
        return np.array(img.data[:, :, 0], copy=True)

    def vehicle_points_W(self) -> np.ndarray:
        """(N, 3) world points of the vehicle's visible pixels, from the
        label and depth images (each pixel centre unprojected at its
        depth)."""
        lab, depth = self.world_labels(), self.world_depth()
        v, u = np.nonzero(np.isin(lab, list(self.vehicle_labels))
                          & np.isfinite(depth))
        Z = depth[v, u]
        K = camera_intrinsics(self.world_config)
        p_C = np.vstack([(u - K[0, 2]) * Z / K[0, 0],
                         (v - K[1, 2]) * Z / K[1, 1], Z])
        return self.X_WV.multiply(p_C).T

    def coverage(self) -> dict:
        """What of the vehicle and the capsule the world camera sees, from
        its label image: pixel shares of the image and the share of the
        image width the vehicle's pixels span."""
        lab = self.world_labels()
        veh = np.isin(lab, list(self.vehicle_labels))
        cap = np.isin(lab, list(self.capsule_labels))
        cols = np.flatnonzero(veh.any(axis=0))
        span = (cols[-1] - cols[0] + 1) / lab.shape[1] if cols.size else 0.0
        return {"vehicle_pixel_share": float(veh.mean()),
                "vehicle_width_share": float(span),
                "capsule_pixels": int(cap.sum())}

    def project(self, p_W) -> np.ndarray:
        """(N, 2) pixels of world points in the world camera (pinhole)."""
        K = camera_intrinsics(self.world_config)
        p = np.atleast_2d(np.asarray(p_W, float))
        p_C = (self.X_WV.inverse().GetAsMatrix4()
               @ np.vstack([p.T, np.ones(len(p))]))[:3]
        uv = K @ (p_C / p_C[2])
        return uv[:2].T


def _labels(scene_graph, frame_ids) -> frozenset:
    insp = scene_graph.model_inspector()
    out = set()
    for f in frame_ids:
        for g in insp.GetGeometries(f, Role.kPerception):
            out.add(int(insp.GetPerceptionProperties(g).GetProperty(
                "label", "id")))
    return frozenset(out)


def _world_config(hand: HandCameraConfig) -> HandCameraConfig:
    return dataclasses.replace(hand, width=VIEW_WIDTH, height=VIEW_HEIGHT,
                               fov_y_deg=VIEW_FOV_Y, clip_far=60.0)


def MakeSceneViews(*, eye=(3.0, -3.0, 2.0), target=(0.0, 0.0, 0.5),
                   checkerboard_X_WF=None, capsule_xyz=(0.0, 0.0, 0.0),
                   field_spec=None) -> SceneViews:
    """The flat calibration scene (ground, capsule, vehicle, optional
    checkerboard) with a world camera at ``eye`` looking at ``target``; or,
    with ``field_spec`` (a mission's CameraSceneSpec), that mission's
    camera scene with the world camera on a free frame (aim it with
    :meth:`SceneViews.aim`)."""
    builder = DiagramBuilder()
    st_src = builder.AddNamedSystem("vehicle_state",
                                    ConstantVectorSource(np.zeros(12)))
    X_WV = look_at(eye, target, up_W=(0.0, 0.0, 1.0))
    frame = None
    if field_spec is None:
        sg = builder.AddNamedSystem("scene_graph", SceneGraph())
        hand = HandCameraConfig()
        AddVtkRenderer(sg, hand.renderer_name)
        AddGround(sg)
        if checkerboard_X_WF is not None:
            AddCheckerboard(sg, X_WF=checkerboard_X_WF)
        cap_srcs = [builder.AddNamedSystem("capsule_position",
                                           ConstantVectorSource(np.asarray(
                                               capsule_xyz, float)))]
        capsules = [CapsuleGeometry.AddToBuilder(builder, sg,
                                                 position=tuple(capsule_xyz))]
        builder.Connect(cap_srcs[0].get_output_port(),
                        capsules[0].get_input_port(0))
        vehicle = VehicleGeometry.AddToBuilder(builder, sg,
                                               st_src.get_output_port())
        hand_cam = AddEyeInHandCamera(builder, sg, vehicle.body_frame_id,
                                      hand)
        parent, X_PC = sg.world_frame_id(), X_WV
    else:
        hand = field_spec.camera
        cap_srcs = []
        for i, p in enumerate(field_spec.cap_sites[:field_spec.n_capsules]):
            cap_srcs.append(builder.AddNamedSystem(
                f"capsule_{i}_position", ConstantVectorSource(
                    np.array([p[0], p[1], 0.0]))))
        scene = AddCameraScene(builder, field_spec,
                               state_port=st_src.get_output_port(),
                               capsule_pose_ports=[c.get_output_port()
                                                   for c in cap_srcs],
                               vehicle_perception=True)
        sg, vehicle, capsules = scene.scene_graph, scene.vehicle, \
            scene.capsules
        hand_cam = scene.sensor
        frame = builder.AddNamedSystem("third_person_frame", PoseFrame(
            scene_graph=sg, default_X_WF=X_WV, name="third_person_frame"))
        builder.Connect(frame.get_output_port(0),
                        sg.get_source_pose_port(frame.source_id))
        parent, X_PC = frame.frame_id, RigidTransform()
    world = _world_config(hand)
    world_cam = AddEyeInHandCamera(builder, sg, parent, world,
                                   name="third_person_camera", X_PC=X_PC)
    diagram = builder.Build()
    return SceneViews(
        diagram=diagram, context=diagram.CreateDefaultContext(),
        state_source=st_src, capsule_sources=cap_srcs,
        world_camera=world_cam, hand_camera=hand_cam, world_config=world,
        hand_config=hand, X_WV=X_WV, camera_frame=frame,
        vehicle_labels=_labels(sg, [vehicle.body_frame_id]),
        capsule_labels=_labels(sg, [c.frame_id for c in capsules]))


def frame_on(p_vehicle, p_capsule, *, config: HandCameraConfig | None = None,
             azimuth_deg: float = -60.0, elevation_deg: float = 60.0,
             arm_length: float = 0.45, skid_height: float = 0.15,
             fill: float = 0.94) -> RigidTransform:
    """X_WV of a world camera that frames the vehicle (its arm tips and
    skids about p_vehicle, level) and the capsule (p_capsule and 0.2 m
    above it), seen from ``azimuth_deg`` and ``elevation_deg`` towards
    their midpoint: the closest distance at which every one of those points
    projects inside the central ``fill`` of the image (bisection)."""
    config = _world_config(HandCameraConfig()) if config is None else config
    pv, pc = np.asarray(p_vehicle, float), np.asarray(p_capsule, float)
    pts = [pv + d for d in ((arm_length, 0, 0), (-arm_length, 0, 0),
                            (0, arm_length, 0), (0, -arm_length, 0),
                            (0, 0, -skid_height), (0, 0, 0.05))]
    pts = np.array(pts + [pc, pc + (0.0, 0.0, 0.2)])
    target = 0.5 * (pv + pc)
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    u = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a),
                  math.sin(e)])
    K = camera_intrinsics(config)
    w, h = config.width, config.height
    lo_u, hi_u = (1 - fill) / 2 * w, (1 + fill) / 2 * w
    lo_v, hi_v = (1 - fill) / 2 * h, (1 + fill) / 2 * h

    def fits(d):
        X = look_at(target + d * u, target, up_W=(0.0, 0.0, 1.0))
        p_C = X.inverse().multiply(pts.T)
        if np.any(p_C[2] <= config.clip_near):
            return False
        uv = (K @ (p_C / p_C[2]))[:2]
        return bool(np.all((uv[0] >= lo_u) & (uv[0] <= hi_u)
                           & (uv[1] >= lo_v) & (uv[1] <= hi_v)))
    near, far = 0.3, 60.0
    if not fits(far):
        raise ValueError("frame_on: the vehicle and the capsule do not fit "
                         "the view from 60 m")
    for _ in range(60):
        mid = 0.5 * (near + far)
        near, far = (near, mid) if fits(mid) else (mid, far)
    return look_at(target + far * u, target, up_W=(0.0, 0.0, 1.0))


def fov_corners_W(state, config: HandCameraConfig = HandCameraConfig()):
    """(apex, 4 corners) in world: the eye-in-hand camera's view pyramid
    cut at the ground plane z = 0 (the camera looks down)."""
    X_WC = X_WB_from_state(state) @ config.X_BC
    K = camera_intrinsics(config)
    w, h = config.width, config.height
    apex = X_WC.translation()
    corners = []
    for u, v in ((0, 0), (w, 0), (w, h), (0, h)):
        ray_C = np.linalg.solve(K, [u, v, 1.0])
        ray_W = X_WC.rotation().multiply(ray_C)
        s = -apex[2] / ray_W[2]
        corners.append(apex + s * ray_W)
    return apex, np.array(corners)


def draw_fov(views: SceneViews, img, state):
    """The field-of-view pyramid on a world view (yellow lines)."""
    import cv2
    apex, corners = fov_corners_W(state, views.hand_config)
    a = tuple(int(round(c)) for c in views.project(apex)[0])
    pts = [tuple(int(round(c)) for c in p) for p in views.project(corners)]
    out = img.copy()
    for k, p in enumerate(pts):
        cv2.line(out, a, p, (255, 220, 0), 2, cv2.LINE_AA)
        cv2.line(out, p, pts[(k + 1) % 4], (255, 220, 0), 2, cv2.LINE_AA)
    return out


def draw_zone_of_reach(views: SceneViews, img, center_xy, zeta: float,
                       height: float = 0.0):
    """The zone of reach |x - c| <= zeta (Eq 5.1) on the ground (green)."""
    import cv2
    th = np.linspace(0.0, 2.0 * math.pi, 73)
    ring = np.column_stack([center_xy[0] + zeta * np.cos(th),
                            center_xy[1] + zeta * np.sin(th),
                            np.full_like(th, height)])
    pts = np.round(views.project(ring)).astype(np.int32)
    out = img.copy()
    cv2.polylines(out, [pts.reshape(-1, 1, 2)], True, (0, 200, 0), 2,
                  cv2.LINE_AA)
    return out


def inset(img, small, *, scale: float = 0.35):
    """``small`` resized into the top-right corner of ``img``."""
    import cv2
    h = int(img.shape[0] * scale)
    w = int(small.shape[1] * h / small.shape[0])
    out = img.copy()
    out[4:4 + h, -w - 4:-4] = cv2.resize(small, (w, h),
                                         interpolation=cv2.INTER_AREA)
    return out

"""Third-person rendered views of the vision scene (Figs 5.8-5.10, 5.21,
5.22, 6.76-6.79): the VREP screenshots of the thesis, regenerated with the
project's own SceneGraph scene (drake_quad.vision.scene) and an extra
RgbdSensor fixed in the world beside the vehicle's eye-in-hand camera.

Overlays are drawn with OpenCV by projecting world points through the
world camera's true intrinsics (drake_quad.vision.projection): the eye-in-
hand camera's field-of-view pyramid (Fig 5.21, 6.77) and the hand's zone of
reach, a circle of radius zeta = 0.12 m about its axis (Eq 5.1; Fig 5.22).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_quad.vision.camera import (
    AddEyeInHandCamera, AddVtkRenderer, HandCameraConfig, camera_intrinsics)
from drake_quad.vision.scene import (
    AddCheckerboard, AddGround, CapsuleGeometry, VehicleGeometry,
    X_WB_from_state, look_at)

# [px] the third-person views' image size (the thesis's screenshots are
# wider than the 512x512 vision sensor).
VIEW_WIDTH, VIEW_HEIGHT = 800, 600


@dataclasses.dataclass
class SceneViews:
    diagram: object
    context: object
    state_source: object
    capsule_source: object
    world_camera: object
    hand_camera: object
    world_config: HandCameraConfig
    hand_config: HandCameraConfig
    X_WV: RigidTransform

    def set(self, state, capsule_xyz) -> None:
        for src, v in ((self.state_source, state),
                       (self.capsule_source, capsule_xyz)):
            src.get_mutable_source_value(src.GetMyMutableContextFromRoot(
                self.context)).SetFromVector(np.asarray(v, float))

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

    def project(self, p_W) -> np.ndarray:
        """(N, 2) pixels of world points in the world camera (pinhole)."""
        K = camera_intrinsics(self.world_config)
        p = np.atleast_2d(np.asarray(p_W, float))
        p_C = (self.X_WV.inverse().GetAsMatrix4()
               @ np.vstack([p.T, np.ones(len(p))]))[:3]
        uv = K @ (p_C / p_C[2])
        return uv[:2].T


def MakeSceneViews(*, eye, target, checkerboard_X_WF=None,
                   capsule_xyz=(0.0, 0.0, 0.0)) -> SceneViews:
    """The scene (ground, capsule, vehicle, optional checkerboard) with a
    world camera at ``eye`` looking at ``target`` and the eye-in-hand camera
    of HandCameraConfig on the vehicle."""
    builder = DiagramBuilder()
    sg = builder.AddNamedSystem("scene_graph", SceneGraph())
    hand = HandCameraConfig()
    AddVtkRenderer(sg, hand.renderer_name)
    AddGround(sg)
    if checkerboard_X_WF is not None:
        AddCheckerboard(sg, X_WF=checkerboard_X_WF)
    cap_src = builder.AddNamedSystem(
        "capsule_position", ConstantVectorSource(np.asarray(capsule_xyz,
                                                            float)))
    capsule = CapsuleGeometry.AddToBuilder(builder, sg,
                                           position=tuple(capsule_xyz))
    builder.Connect(cap_src.get_output_port(), capsule.get_input_port(0))
    st_src = builder.AddNamedSystem("vehicle_state",
                                    ConstantVectorSource(np.zeros(12)))
    vehicle = VehicleGeometry.AddToBuilder(builder, sg,
                                           st_src.get_output_port())
    hand_cam = AddEyeInHandCamera(builder, sg, vehicle.body_frame_id, hand)
    world = dataclasses.replace(hand, width=VIEW_WIDTH, height=VIEW_HEIGHT,
                                fov_y_deg=45.0, clip_far=60.0)
    X_WV = look_at(eye, target, up_W=(0.0, 0.0, 1.0))
    world_cam = AddEyeInHandCamera(builder, sg, sg.world_frame_id(), world,
                                   name="third_person_camera", X_PC=X_WV)
    diagram = builder.Build()
    return SceneViews(diagram=diagram, context=diagram.CreateDefaultContext(),
                      state_source=st_src, capsule_source=cap_src,
                      world_camera=world_cam, hand_camera=hand_cam,
                      world_config=world, hand_config=hand, X_WV=X_WV)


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

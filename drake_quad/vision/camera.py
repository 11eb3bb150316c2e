"""The eye-in-hand camera of thesis 5.4.2: perspective, 60 deg FOV, 512x512, clip 0.01-10 m.

Drake's ``RgbdSensor`` renders through ``RenderEngineVtk`` (headless EGL here). The
camera rides on the vehicle body frame B at X_BC: on the gripper's central axis, just
below the hand, looking along -z_B (straight down when the vehicle is level).
Camera axes are Drake's: +Z_C optical axis, +X_C image right, +Y_C image down. With
X_BC = Rx(pi), image right is +x_W and image up is +y_W at yaw 0 (a map view).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    LightParameter,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
    Rgba,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.sensors import CameraInfo, RgbdSensor

# Sky colour behind the scene (only seen when the camera looks above the horizon).
SKY_RGB = (0.80, 0.90, 1.00)


@dataclasses.dataclass(frozen=True)
class HandCameraConfig:
    """Intrinsics, rate and mounting of the eye-in-hand camera. Not Drake's
    ``pydrake.systems.sensors.CameraConfig``: its ApplyCameraConfig mounts
    the sensor on a MultibodyPlant frame and publishes over LCM, and this
    camera rides on the vehicle's own SceneGraph frame (no MultibodyPlant),
    read by CapsuleVision at ``rate_hz``."""

    fov_y_deg: float = 60.0  # deg, vertical field of view (thesis 5.4.2, "perspective angle")
    width: int = 512  # px (thesis 5.4.2)
    height: int = 512  # px (thesis 5.4.2)
    clip_near: float = 0.01  # m (thesis 5.4.2)
    clip_far: float = 10.0  # m (thesis 5.4.2)
    rate_hz: float = 10.0  # Hz, image rate used by CapsuleVision (chosen; thesis gives none)
    p_BC: tuple[float, float, float] = (0.0, 0.0, -0.11)  # m, camera in B (below the gripper)
    rpy_BC: tuple[float, float, float] = (math.pi, 0.0, 0.0)  # rad, R_BC = Rx(pi): looks down
    renderer_name: str = "vtk"

    def __post_init__(self):
        if not (1.0 <= self.fov_y_deg <= 170.0):
            raise ValueError(
                f"HandCameraConfig.fov_y_deg must be in [1, 170] deg, got {self.fov_y_deg!r}")
        for f in ("width", "height"):
            v = getattr(self, f)
            if not (isinstance(v, int) and 16 <= v <= 8192):
                raise ValueError(f"HandCameraConfig.{f} must be an int in [16, 8192] px, got {v!r}")
        if not (0.0 < self.clip_near < self.clip_far):
            raise ValueError(
                f"HandCameraConfig.clip_near/clip_far must satisfy 0 < near < far, got "
                f"{self.clip_near!r}, {self.clip_far!r}"
            )
        if not (0.1 <= self.rate_hz <= 1000.0):
            raise ValueError(
                f"HandCameraConfig.rate_hz must be in [0.1, 1000] Hz, got {self.rate_hz!r}")
        if len(self.p_BC) != 3 or len(self.rpy_BC) != 3:
            raise ValueError("HandCameraConfig.p_BC and rpy_BC must have 3 entries each")
        if not self.renderer_name:
            raise ValueError("HandCameraConfig.renderer_name must be a non-empty string")

    @property
    def X_BC(self) -> RigidTransform:
        """Pose of the camera frame C in the body frame B."""
        return RigidTransform(RollPitchYaw(*self.rpy_BC), list(self.p_BC))

    def camera_info(self) -> CameraInfo:
        return CameraInfo(width=self.width, height=self.height, fov_y=math.radians(self.fov_y_deg))


def camera_intrinsics(config: HandCameraConfig = HandCameraConfig()) -> np.ndarray:
    """The true 3x3 intrinsic matrix K of the render camera, as Drake's CameraInfo defines it.

    fy = (height / 2) / tan(fov_y / 2) = 443.4 px for 512 px and 60 deg; fx = fy (square
    pixels); principal point (width/2 - 0.5, height/2 - 0.5) = (255.5, 255.5) in OpenCV's
    pixel-centre convention.
    """
    return np.array(config.camera_info().intrinsic_matrix(), dtype=float)


def vtk_params(*, lights=None, clear_rgb=SKY_RGB) -> RenderEngineVtkParams:
    """RenderEngineVtk parameters. ``lights=None`` gives one white directional headlight
    along the optical axis (intensity 1), so a level camera sees pure-blue (0, 0, 255) on the
    cap's top face and the soil at its diffuse colour."""
    params = RenderEngineVtkParams()
    params.default_clear_color = list(clear_rgb)
    if lights is None:
        lights = [LightParameter(type="directional", frame="camera", intensity=1.0,
                                 direction=[0.0, 0.0, 1.0], color=Rgba(1, 1, 1, 1))]
    params.lights = list(lights)
    return params


def AddVtkRenderer(scene_graph, name: str = "vtk", *, params: RenderEngineVtkParams | None = None):
    """Adds a RenderEngineVtk called ``name`` to SceneGraph unless it is already there."""
    if scene_graph.HasRenderer(name):
        return
    params = params if params is not None else vtk_params()
    scene_graph.AddRenderer(name, MakeRenderEngineVtk(params))


def AddEyeInHandCamera(builder, scene_graph, body_frame_id, config: HandCameraConfig = HandCameraConfig(),
                       *, name: str = "eye_in_hand_camera", X_PC: RigidTransform | None = None
                       ) -> RgbdSensor:
    """Adds an RgbdSensor on ``body_frame_id`` at ``config.X_BC`` (or ``X_PC`` if given).

    The sensor renders only when one of its image ports is evaluated. Connects SceneGraph's
    query port to it; adds the VTK renderer ``config.renderer_name`` if it is missing.
    """
    AddVtkRenderer(scene_graph, config.renderer_name)
    info = config.camera_info()
    core = RenderCameraCore(config.renderer_name, info,
                            ClippingRange(config.clip_near, config.clip_far), RigidTransform())
    color = ColorRenderCamera(core, False)
    depth = DepthRenderCamera(core, DepthRange(config.clip_near * 1.0001, config.clip_far * 0.9999))
    sensor = builder.AddNamedSystem(
        name,
        RgbdSensor(parent_id=body_frame_id, X_PB=X_PC if X_PC is not None else config.X_BC,
                   color_camera=color, depth_camera=depth),
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    return sensor


__all__ = [
    "AddEyeInHandCamera",
    "AddVtkRenderer",
    "HandCameraConfig",
    "camera_intrinsics",
    "vtk_params",
]

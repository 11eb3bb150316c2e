"""The eye-in-hand camera of thesis 5.4.2: perspective, 60 deg FOV, 512x512, clip 0.01-10 m.

Drake's ``RgbdSensor`` renders through ``RenderEngineVtk`` (headless EGL here) or, when the
field chooses ``renderer: gl``, through ``RenderEngineGl`` (GLX: an X server, vision.display;
no shadows, at most 5 lights). The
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
    MakeRenderEngineGl,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineGlParams,
    RenderEngineVtkParams,
    Rgba,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from drake_quad.checks.ranges import check_int, check_range, check_vector
from drake_quad.vision.display import ensure_display

# Sky colour behind the scene (only seen when the camera looks above the horizon).
SKY_RGB = (0.80, 0.90, 1.00)
# The render engines a camera can use: Drake's RenderEngineVtk and RenderEngineGl.
RENDERERS = ("vtk", "gl")
# RenderEngineGl draws at most this many lights.
GL_MAX_LIGHTS = 5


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
    renderer_name: str = "vtk"  # SceneGraph's name of the camera's renderer (any engine)

    def __post_init__(self):
        check_range("HandCameraConfig.fov_y_deg", self.fov_y_deg, 1.0, 170.0, unit="deg")
        for f in ("width", "height"):
            check_int(f"HandCameraConfig.{f}", getattr(self, f), 16, 8192, unit="px")
        check_range("HandCameraConfig.clip_near", self.clip_near, 0.0, math.inf,
                    lo_open=True, unit="m")
        check_range("HandCameraConfig.clip_far", self.clip_far, self.clip_near, math.inf,
                    lo_open=True, unit="m", note="beyond clip_near")
        check_range("HandCameraConfig.rate_hz", self.rate_hz, 0.1, 1000.0, unit="Hz")
        check_vector("HandCameraConfig.p_BC", list(self.p_BC), 3, -10.0, 10.0,
                     names=("x", "y", "z"), unit="m")
        check_vector("HandCameraConfig.rpy_BC", list(self.rpy_BC), 3, -2 * math.pi,
                     2 * math.pi, names=("roll", "pitch", "yaw"), unit="rad")
        if not isinstance(self.renderer_name, str) or not self.renderer_name:
            raise ValueError("HandCameraConfig.renderer_name must be a non-empty string; got "
                             f"{self.renderer_name!r}")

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


def gl_params(*, lights=None, clear_rgb=SKY_RGB) -> RenderEngineGlParams:
    """RenderEngineGl parameters with the lights of :func:`vtk_params` (``lights=None``: the
    camera headlight); ValueError beyond :data:`GL_MAX_LIGHTS` lights."""
    params = RenderEngineGlParams()
    params.default_clear_color = Rgba(*clear_rgb, 1.0)
    params.lights = list(vtk_params(lights=lights).lights)
    if len(params.lights) > GL_MAX_LIGHTS:
        raise ValueError(f"gl_params: RenderEngineGl draws at most {GL_MAX_LIGHTS} lights, "
                         f"got {len(params.lights)}")
    return params


def AddVtkRenderer(scene_graph, name: str = "vtk", *, params: RenderEngineVtkParams | None = None):
    """Adds a RenderEngineVtk called ``name`` to SceneGraph unless it is already there."""
    if scene_graph.HasRenderer(name):
        return
    params = params if params is not None else vtk_params()
    scene_graph.AddRenderer(name, MakeRenderEngineVtk(params))


def AddGlRenderer(scene_graph, name: str = "vtk", *, params: RenderEngineGlParams | None = None):
    """Adds a RenderEngineGl called ``name`` to SceneGraph unless it is already there,
    first starting an X server for the process if none is set (vision.display)."""
    if scene_graph.HasRenderer(name):
        return
    ensure_display()
    scene_graph.AddRenderer(name, MakeRenderEngineGl(params if params is not None
                                                     else gl_params()))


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
    "AddGlRenderer",
    "AddVtkRenderer",
    "GL_MAX_LIGHTS",
    "HandCameraConfig",
    "RENDERERS",
    "camera_intrinsics",
    "gl_params",
    "vtk_params",
]

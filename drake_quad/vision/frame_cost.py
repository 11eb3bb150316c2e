"""What one camera frame of a mission costs in CPU time: the render, the image effects and
the detection, measured on the survey field a mission flies (realistic or flat).

A mission renders only while its camera is on (the supervisor's camera modes), at the
camera's rate; every frame then runs the same three steps as ``CapsuleVision._step``:
``RgbdSensor`` colour render (RenderEngineVtk on Mesa's software EGL here: the render's CPU
time is spread over Mesa's llvmpipe threads, so it is measured with ``time.process_time``,
all threads of the process, not the wall clock), ``apply_image_effects`` (realistic field
only) and ``detect_capsule`` with the size gate. Multiplied by the frames a mission
renders, this is the part of a mission's cost that a batched simulation cannot remove
(rendering stays per sample).

The scene is a mission's: the field around a base at the origin and one survey site with
its capsule on the ground; the vehicle is held over the site at the heights and small
attitudes of the camera modes (the 3 m hover down to 0.5 m). ``fixed_scene`` (the camera
scene of vision.camera_scene): the vehicle's solids out of the renderer and its shadow an
image effect (vision.vehicle_shadow), the resting capsule anchored
(CapsuleGeometry.AnchorAtRest), so the sun's shadow map is baked once; otherwise the
renderer draws the vehicle and the capsule on their frames and bakes the map every frame.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_quad.checks.ranges import check_int
from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import detect_capsule, expected_cap_diameter_px
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.capsule_geometry import CapsuleGeometry, CapsuleShape
from drake_quad.vision.scene import RegisterVehicle, VehicleGeometry, X_WB_from_state, state_from_pose
from drake_quad.vision.terrain import AddField
from drake_quad.vision.vehicle_shadow import VehicleShadow

# [m] the survey site of the scene (a short mission's is 2-3 m from the base).
SITE_XY = (2.0, 1.5)


@dataclasses.dataclass(frozen=True)
class FrameCost:
    """Median CPU time per frame [ms] of each step, over ``frames`` frames, and in how many
    of them the detector reported a cap (the capsule is in view in every frame)."""

    render_ms: float
    effects_ms: float
    detect_ms: float
    frames: int
    detected: int

    @property
    def total_ms(self) -> float:
        return self.render_ms + self.effects_ms + self.detect_ms


def camera_frame_cost(field: FieldConfig, *, frames: int = 30, seed: int = 0,
                      camera: HandCameraConfig = HandCameraConfig(),
                      fixed_scene: bool = True) -> FrameCost:
    """Renders, degrades and searches ``frames`` frames of ``field`` (after 3 warm-up
    frames) over a capsule at :data:`SITE_XY`, the vehicle at 0.5-3 m, within 0.2 z of the
    site horizontally (the cap stays in view), roll and pitch within 3 deg and up to
    0.5 m/s; returns the median CPU time of each step."""
    check_int("frames", frames, 1, 10000)
    check_int("seed", seed, 0, 2**63 - 1)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    layout = AddField(sg, field, sites=[(0.0, 0.0), SITE_XY], cap_sites=[SITE_XY],
                      layout_seed=seed)
    shape = CapsuleShape()
    vehicle = VehicleGeometry.AddToBuilder(
        b, sg, None, registered=[RegisterVehicle(sg, perception=not fixed_scene)])
    capsule = CapsuleGeometry.AddToBuilder(b, sg, position=(*SITE_XY, 0.0), shape=shape)
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, camera)
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    if fixed_scene:  # the resting pose seen twice: anchored
        capsule.AnchorAtRest(ctx)
        capsule.AnchorAtRest(ctx)
    v_ctx = vehicle.GetMyMutableContextFromRoot(ctx)
    s_ctx = sensor.GetMyContextFromRoot(ctx)
    K = camera_intrinsics(camera)
    effects = ImageEffects.from_field(field)
    if effects is not None and fixed_scene:
        effects = dataclasses.replace(effects, vehicle_shadow=VehicleShadow.from_field(
            field, layout.sun))
    dist = None if effects is None else effects.dist_array
    rng = np.random.default_rng([seed, 13])
    cost = {"render": [], "effects": [], "detect": []}
    detected = 0
    for i in range(-3, frames):
        att = math.radians(3.0)
        z = rng.uniform(0.5, 3.0)
        s = state_from_pose(x=SITE_XY[0] + rng.uniform(-0.2, 0.2) * z,
                            y=SITE_XY[1] + rng.uniform(-0.2, 0.2) * z, z=z,
                            roll=rng.uniform(-att, att), pitch=rng.uniform(-att, att),
                            yaw=rng.uniform(-math.pi, math.pi))
        s[9], s[11] = rng.uniform(-0.35, 0.35, 2)
        vehicle.get_input_port(0).FixValue(v_ctx, s)
        c0 = time.process_time()
        image = sensor.color_image_output_port().Eval(s_ctx)  # a new pose: a new render
        c1 = time.process_time()
        rgb = image.data
        if effects is not None:
            blur = image_motion_px(s, camera.X_BC, K, effects.exposure_time)
            shadow = None
            if effects.vehicle_shadow is not None:
                X_WB = X_WB_from_state(s)
                shadow = effects.vehicle_shadow.mask(X_WB, X_WB @ camera.X_BC, K,
                                                     camera.width, camera.height)
            rgb = apply_image_effects(rgb, effects, np.random.default_rng([seed, i + 3]),
                                      K=K, blur_px=blur, shadow=shadow)
        c2 = time.process_time()
        depth = s[6] + camera.p_BC[2] - shape.cap_top_height
        det = detect_capsule(rgb, K, dist, expected_diameter_px=expected_cap_diameter_px(
            K, depth, shape.cap_diameter))
        c3 = time.process_time()
        if i >= 0:
            detected += det is not None
            for key, dt in (("render", c1 - c0), ("effects", c2 - c1), ("detect", c3 - c2)):
                cost[key].append(1e3 * dt)
    return FrameCost(render_ms=float(np.median(cost["render"])),
                     effects_ms=float(np.median(cost["effects"])),
                     detect_ms=float(np.median(cost["detect"])), frames=frames,
                     detected=detected)


__all__ = ["FrameCost", "SITE_XY", "camera_frame_cost"]

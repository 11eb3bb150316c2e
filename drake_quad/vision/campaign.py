"""Detection measured as a campaign: many random rendered field scenes per altitude.

Each *scene* is one realistic field (``FieldConfig`` with its own seed: textures, clutter,
decoys, sun) built once as a Drake diagram (SceneGraph + RenderEngineVtk + the vehicle and
its RgbdSensor + a capsule whose 7-vector pose is an input). Each *frame* then draws, from
the frame's own seed: the vehicle's position over the field, yaw, a small roll and pitch,
a horizontal velocity (motion blur), the capsule's position in view (clear of clutter), its
impact energy and hence its burial depth and tilt (``field.draw_burial``), or no capsule
in view at all (``absent_fraction``: the false-positive trials), and the image effects.
The rendered frame (a copy) is degraded (``optics.apply_image_effects``) and given to
``detect_capsule`` with the expected cap size at the current height.

Per frame the record holds: whether the cap was in view, whether the detector reported a
cap, whether that report is the cap (within ``match_radius_px`` of the true pixel),
the centroid error [px] against the ideal-pinhole pixel of the cap's top-face centre, and
the ground-position error [m] of the projected centroid against that centre's (x, y), with
the projection plane at the cap's true height (``ground_error``) and at the height the
burial model expects from the impact energy alone (``ground_error_model``).

Statistics (Clopper-Pearson, percentiles) are the CLI's (drake_quad.cli.vision_campaign).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import detect_capsule, expected_cap_diameter_px
from drake_quad.vision.field import FieldConfig, burial_depth, draw_burial, validate_field
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.projection import pixel_to_ground, world_to_pixel
from drake_quad.vision.scene import CapsuleGeometry, CapsuleShape, VehicleGeometry, X_WB_from_state
from drake_quad.vision.terrain import AddField


@dataclasses.dataclass(frozen=True)
class VisionCampaignConfig:
    """Sizes and ranges of a detection campaign (units per field)."""

    altitudes: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0, 5.0, 7.5, 10.0)  # [m] body height
    frames_per_altitude: int = 200  # rendered frames per altitude (over all scenes)
    scenes: int = 10  # distinct fields (seeds, suns) per campaign
    absent_fraction: float = 0.25  # frames with no capsule in view
    seed: int = 0
    max_attitude_deg: float = 5.0  # [deg] roll and pitch limit (normal, sigma = limit / 2)
    max_speed: float = 1.0  # [m/s] horizontal speed at capture (motion blur)
    impact_energy: tuple[float, float] = (2.0, 10.0)  # [J] (drops from ~1 to ~5 m)
    view_fraction: float = 0.8  # cap centre within this fraction of the half-image
    match_radius_px: float = 4.0  # [px] a report within this (or half the cap) is the cap
    field: FieldConfig = dataclasses.field(default_factory=lambda: FieldConfig(
        clutter_radius=6.0, keep_out_radius=0.05, decoys_per_site=14, textured_margin=8.0))

    def __post_init__(self):
        if not self.altitudes or any(not (0.3 <= a <= 10.0) for a in self.altitudes):
            raise ValueError(f"vision_campaign.altitudes = {self.altitudes!r}; each must be in "
                             "[0.3, 10] m (camera clip range 0.01-10 m)")
        if not (1 <= self.frames_per_altitude <= 100000):
            raise ValueError("vision_campaign.frames_per_altitude = "
                             f"{self.frames_per_altitude!r}; allowed [1, 100000]")
        if not (1 <= self.scenes <= self.frames_per_altitude):
            raise ValueError(f"vision_campaign.scenes = {self.scenes!r}; allowed [1, "
                             f"frames_per_altitude = {self.frames_per_altitude}]")
        if not (0.0 <= self.absent_fraction < 1.0):
            raise ValueError(f"vision_campaign.absent_fraction = {self.absent_fraction!r}; "
                             "allowed [0, 1)")
        if not (0.0 <= self.max_attitude_deg <= 30.0):
            raise ValueError("vision_campaign.max_attitude_deg = "
                             f"{self.max_attitude_deg!r}; allowed [0, 30] deg")
        if not (0.0 <= self.max_speed <= 10.0):
            raise ValueError(f"vision_campaign.max_speed = {self.max_speed!r}; allowed "
                             "[0, 10] m/s")
        lo, hi = self.impact_energy
        if not (0.0 <= lo <= hi <= 200.0):
            raise ValueError(f"vision_campaign.impact_energy = {self.impact_energy!r}; "
                             "allowed 0 <= min <= max <= 200 J")
        if not (0.1 <= self.view_fraction <= 0.95):
            raise ValueError(f"vision_campaign.view_fraction = {self.view_fraction!r}; "
                             "allowed [0.1, 0.95]")
        if not (0.5 <= self.match_radius_px <= 50.0):
            raise ValueError(f"vision_campaign.match_radius_px = {self.match_radius_px!r}; "
                             "allowed [0.5, 50] px")
        validate_field(self.field, "vision_campaign.field")
        if not self.field.realistic:
            raise ValueError("vision_campaign.field.realistic must be true (the campaign "
                             "measures the realistic field)")


def _build_scene(cfg: VisionCampaignConfig, scene: int, cache_dir):
    f = dataclasses.replace(cfg.field, seed=cfg.field.seed + 7919 * (cfg.seed + 1) + scene)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    layout = AddField(sg, f, sites=[(0.0, 0.0)], cache_dir=cache_dir)
    vehicle = VehicleGeometry.AddToBuilder(b, sg, None)
    capsule = CapsuleGeometry.AddToBuilder(b, sg, pose_size=7)
    camera_cfg = HandCameraConfig()
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, camera_cfg)
    diagram = b.Build()
    return f, layout, diagram, vehicle, capsule, sensor, camera_cfg


def run_scene(cfg: VisionCampaignConfig, scene: int, cache_dir=None, on_frame=None
              ) -> list[dict]:
    """Renders and detects this scene's share of frames at every altitude; one dict each.

    ``on_frame(record, rgb)``, if given, sees every degraded frame (e.g. to save misses)."""
    f, layout, diagram, vehicle, capsule, sensor, cam = _build_scene(cfg, scene, cache_dir)
    context = diagram.CreateDefaultContext()
    v_ctx = vehicle.GetMyMutableContextFromRoot(context)
    c_ctx = capsule.GetMyMutableContextFromRoot(context)
    s_ctx = sensor.GetMyContextFromRoot(context)
    K = camera_intrinsics(cam)
    effects = ImageEffects.from_field(f)
    shape = CapsuleShape()
    W, H = cam.width, cam.height
    frames = range(scene, cfg.frames_per_altitude, cfg.scenes)
    records = []
    q_mid = math.sqrt(f.soil_resistance[0] * f.soil_resistance[1])
    for ia, alt in enumerate(cfg.altitudes):
        for frame in frames:
            rng = np.random.default_rng([cfg.seed, ia, frame])
            att = math.radians(cfg.max_attitude_deg)
            roll, pitch = (float(np.clip(rng.normal(0, att / 2), -att, att)) for _ in range(2))
            speed, heading = rng.uniform(0, cfg.max_speed), rng.uniform(-math.pi, math.pi)
            s = np.zeros(12)
            s[0], s[2], s[4] = roll, pitch, rng.uniform(-math.pi, math.pi)
            s[1], s[3], s[5] = rng.normal(0.0, 0.1, 3)
            s[6], s[8], s[10] = alt, *rng.uniform(-3.0, 3.0, 2)
            s[9], s[11] = speed * math.cos(heading), speed * math.sin(heading)
            vehicle.get_input_port(0).FixValue(v_ctx, s)
            X_WC = X_WB_from_state(s) @ cam.X_BC
            present = rng.random() >= cfg.absent_fraction
            truth_uv = truth_xy = None
            plane_true = plane_model = None
            pose = [1.0, 0, 0, 0, 0.0, 0.0, -5.0]  # below the ground: out of view
            if present:
                energy = rng.uniform(*cfg.impact_energy)
                bur = draw_burial(f, rng, impact_energy=energy, body_radius=shape.body_radius,
                                  body_length=shape.cap_top_height)
                d_px = expected_cap_diameter_px(
                    K, max(alt + cam.p_BC[2] - shape.cap_top_height, 0.05), shape.cap_diameter)
                half = cfg.view_fraction * (np.array([W, H]) / 2.0 - d_px)  # cap fully in view
                for _ in range(100):
                    uv = np.array([W - 1, H - 1]) / 2.0 + rng.uniform(-1, 1, 2) * half
                    xy = pixel_to_ground(uv, X_WC, K, plane_height=shape.cap_top_height)[:2]
                    if layout.clear_of_clutter(xy, shape.cap_diameter):
                        break
                else:
                    present = False
            if present:
                axis = np.array([math.cos(bur.azimuth), math.sin(bur.azimuth), 0.0])
                X_WS = RigidTransform([xy[0], xy[1], 0.0]) @ RigidTransform(
                    RotationMatrix(AngleAxis(bur.tilt, axis)), [0.0, 0.0, -bur.depth])
                q = X_WS.rotation().ToQuaternion()
                pose = [q.w(), q.x(), q.y(), q.z(), *X_WS.translation()]
                top = X_WS @ np.array([0.0, 0.0, shape.cap_top_height])
                truth_uv = world_to_pixel(top, X_WC, K)
                truth_xy = top[:2]
                plane_true = float(top[2])
                plane_model = shape.cap_top_height - burial_depth(energy, q_mid,
                                                                  shape.body_radius)
            capsule.get_input_port(0).FixValue(c_ctx, pose)
            image = sensor.color_image_output_port().Eval(s_ctx)
            rng_fx = np.random.default_rng([cfg.seed, ia, frame, 1])
            blur = image_motion_px(s, cam.X_BC, K, effects.exposure_time)
            rgb = apply_image_effects(image.data, effects, rng_fx, K=K, blur_px=blur)
            depth = (X_WC.translation()[2] - shape.cap_top_height) / max(
                -X_WC.rotation().matrix()[2, 2], 1e-3)
            expected = expected_cap_diameter_px(K, depth, shape.cap_diameter)
            t0 = time.perf_counter()
            det = detect_capsule(rgb, K, effects.dist_array, expected_diameter_px=expected)
            dt = time.perf_counter() - t0
            rec = dict(scene=scene, frame=frame, altitude=float(alt), present=bool(present),
                       detected=det is not None, correct=False, centroid_error_px=None,
                       ground_error=None, ground_error_model=None,
                       expected_diameter_px=expected, blur_px=float(math.hypot(*blur)),
                       sun_elevation_deg=layout.sun.elevation_deg, detect_s=dt,
                       confidence=None if det is None else det.confidence)
            if det is not None and present:
                e_px = float(np.hypot(*(np.asarray(det.centroid_px) - truth_uv)))
                rec["centroid_error_px"] = e_px
                rec["correct"] = e_px <= max(cfg.match_radius_px, 0.5 * expected)
                if rec["correct"]:
                    for key, plane in (("ground_error", plane_true),
                                       ("ground_error_model", plane_model)):
                        p = pixel_to_ground(det.centroid_px, X_WC, K, plane_height=plane)
                        rec[key] = float(np.hypot(*(p[:2] - truth_xy)))
            rec["false_positive"] = bool(det is not None and not rec["correct"])
            if present:
                rec["truth_px"] = [float(truth_uv[0]), float(truth_uv[1])]
            records.append(rec)
            if on_frame is not None:
                on_frame(rec, rgb)
    return records


__all__ = ["VisionCampaignConfig", "run_scene"]

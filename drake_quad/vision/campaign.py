"""Detection measured as a campaign: many random rendered field scenes per altitude.

Each *scene* is one realistic field (``FieldConfig`` with its own seed: textures, clutter,
decoys, sun) built once as a Drake diagram (SceneGraph + RenderEngineVtk + the vehicle and
its RgbdSensor + a capsule whose 7-vector pose is an input). Each *frame* then draws, from
the frame's own seed: the vehicle's position over the field, yaw, a small roll and pitch,
a horizontal velocity (motion blur), the capsule's position in view (clear of clutter), its
impact energy and hence its burial depth and tilt (``field.draw_burial``), or no capsule
in view at all (``absent_fraction``: the false-positive trials), ``shape_decoys_per_frame``
plates of the cap's blue that differ from it in shape only (drake_quad.vision.shape_decoys:
rectangles, a square, strips, rings, half-discs, once to 2.5 times the cap's area) lying
in view clear of the cap, and the image effects (with the vehicle's shadow: the renderer
leaves the vehicle out, as the mission's camera scene does).
The rendered frame (a copy) is degraded (``optics.apply_image_effects``) and given to
``detect_capsule`` with the expected cap size at the current height and the ground's normal
in the camera frame (the vehicle's attitude: the perspective of a tilted camera).

Per frame the record holds: whether the cap was in view, whether the detector reported a
cap, whether that report is the cap (within ``match_radius_px`` of the true pixel), the
shape decoys in view (``decoys``) and the one a false report lies on (``taken_decoy``),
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

from drake_quad.checks.ranges import check_int, check_interval, check_range
from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import detect_capsule, expected_cap_diameter_px
from drake_quad.vision.field import FieldConfig, burial_depth, draw_burial, validate_field
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.projection import ground_gate_view, pixel_to_ground, world_to_pixel
from drake_quad.vision.capsule_geometry import CapsuleGeometry, CapsuleShape
from drake_quad.vision.scene import RegisterVehicle, VehicleGeometry, X_WB_from_state
from drake_quad.vision.shape_decoys import (HIDDEN_Z, PLATE_THICKNESS, SHAPE_DECOYS,
                                            ShapeDecoys)
from drake_quad.vision.terrain import AddField
from drake_quad.vision.vehicle_shadow import VehicleShadow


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
    shape_decoys_per_frame: int = 2  # plates of SHAPE_DECOYS in view per frame (0: none)
    field: FieldConfig = dataclasses.field(default_factory=lambda: FieldConfig(
        clutter_radius=6.0, keep_out_radius=0.05, decoys_per_site=14, textured_margin=8.0))

    def __post_init__(self):
        path = "vision_campaign"
        if not self.altitudes:
            raise ValueError(f"{path}.altitudes is empty; give at least one altitude [m]")
        for i, a in enumerate(self.altitudes):
            check_range(f"{path}.altitudes[{i}]", a, 0.3, 10.0, unit="m",
                        note="camera clip range 0.01-10 m")
        check_int(f"{path}.frames_per_altitude", self.frames_per_altitude, 1, 100000)
        check_int(f"{path}.scenes", self.scenes, 1, max(self.frames_per_altitude, 1))
        check_range(f"{path}.absent_fraction", self.absent_fraction, 0.0, 1.0, hi_open=True)
        check_range(f"{path}.max_attitude_deg", self.max_attitude_deg, 0.0, 30.0, unit="deg")
        check_range(f"{path}.max_speed", self.max_speed, 0.0, 10.0, unit="m/s")
        check_interval(f"{path}.impact_energy", list(self.impact_energy), 0.0, 200.0, unit="J")
        check_range(f"{path}.view_fraction", self.view_fraction, 0.1, 0.95)
        check_range(f"{path}.match_radius_px", self.match_radius_px, 0.5, 50.0, unit="px")
        check_int(f"{path}.shape_decoys_per_frame", self.shape_decoys_per_frame, 0,
                  len(SHAPE_DECOYS))
        validate_field(self.field, "vision_campaign.field")
        if not self.field.realistic:
            raise ValueError("vision_campaign.field.realistic must be true (the campaign "
                             "measures the realistic field)")


def _build_scene(cfg: VisionCampaignConfig, scene: int, cache_dir):
    f = dataclasses.replace(cfg.field, seed=cfg.field.seed + 7919 * (cfg.seed + 1) + scene)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    layout = AddField(sg, f, sites=[(0.0, 0.0)], cache_dir=cache_dir)
    # the camera never sees the vehicle: its shadow is an image effect (vision.vehicle_shadow)
    vehicle = VehicleGeometry.AddToBuilder(
        b, sg, None, registered=[RegisterVehicle(sg, perception=False)])
    capsule = CapsuleGeometry.AddToBuilder(b, sg, pose_size=7)
    decoys = ShapeDecoys.AddToBuilder(b, sg, cache_dir=cache_dir)
    camera_cfg = HandCameraConfig()
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, camera_cfg)
    diagram = b.Build()
    return f, layout, diagram, vehicle, capsule, decoys, sensor, camera_cfg


def _place_decoys(cfg, rng, layout, X_WC, K, size, cap_uv, cap_radius_px):
    """``decoy_poses`` with ``cfg.shape_decoys_per_frame`` plates in view (clear of the
    clutter, and in the image of the cap and of each other by 4 px; a plate that finds no
    clear place stays hidden) and the list of (name, pixel) of those in view."""
    poses = np.tile([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, HIDDEN_Z], len(SHAPE_DECOYS))
    placed = [] if cap_uv is None else [(np.asarray(cap_uv, float), cap_radius_px)]
    shown = []
    X_CW = X_WC.inverse()
    half = cfg.view_fraction * (np.asarray(size) / 2.0 - 12.0)
    for j in rng.choice(len(SHAPE_DECOYS), cfg.shape_decoys_per_frame, replace=False):
        d = SHAPE_DECOYS[int(j)]
        r = d.radius(0.04)
        for _ in range(50):
            uv = (np.asarray(size) - 1) / 2.0 + rng.uniform(-1, 1, 2) * half
            p_W = pixel_to_ground(uv, X_WC, K, plane_height=PLATE_THICKNESS)
            r_px = K[0, 0] * r / (X_CW @ p_W)[2]
            if layout.clear_of_clutter(p_W[:2], r) and all(
                    np.hypot(*(uv - c)) > r_px + rc + 4.0 for c, rc in placed):
                break
        else:
            continue
        yaw = rng.uniform(-math.pi, math.pi)
        poses[7 * j:7 * j + 7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2), p_W[0],
                                  p_W[1], PLATE_THICKNESS / 2]
        placed.append((uv, r_px))
        shown.append((d.name, [float(uv[0]), float(uv[1])]))
    return poses, shown


def run_scene(cfg: VisionCampaignConfig, scene: int, cache_dir=None, on_frame=None
              ) -> list[dict]:
    """Renders and detects this scene's share of frames at every altitude; one dict each.

    ``on_frame(record, rgb)``, if given, sees every degraded frame (e.g. to save misses)."""
    f, layout, diagram, vehicle, capsule, decoys, sensor, cam = _build_scene(cfg, scene,
                                                                              cache_dir)
    context = diagram.CreateDefaultContext()
    v_ctx = vehicle.GetMyMutableContextFromRoot(context)
    c_ctx = capsule.GetMyMutableContextFromRoot(context)
    d_ctx = decoys.GetMyMutableContextFromRoot(context)
    s_ctx = sensor.GetMyContextFromRoot(context)
    K = camera_intrinsics(cam)
    effects = ImageEffects.from_field(f)
    effects = dataclasses.replace(effects, vehicle_shadow=VehicleShadow.from_field(
        f, layout.sun))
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
            decoy_poses, shown = _place_decoys(
                cfg, np.random.default_rng([cfg.seed, ia, frame, 2]), layout, X_WC, K, (W, H),
                truth_uv, 0.5 * d_px if present else 0.0)
            decoys.get_input_port(0).FixValue(d_ctx, decoy_poses)
            image = sensor.color_image_output_port().Eval(s_ctx)
            rng_fx = np.random.default_rng([cfg.seed, ia, frame, 1])
            blur = image_motion_px(s, cam.X_BC, K, effects.exposure_time)
            shadow = None if effects.vehicle_shadow is None else effects.vehicle_shadow.mask(
                X_WB_from_state(s), X_WC, K, W, H)
            rgb = apply_image_effects(image.data, effects, rng_fx, K=K, blur_px=blur,
                                      shadow=shadow)
            _, expected, normal = ground_gate_view(K, X_WC, shape.cap_top_height,
                                                   shape.cap_diameter)
            t0 = time.perf_counter()
            det = detect_capsule(rgb, K, effects.dist_array, expected_diameter_px=expected,
                                 ground_normal_camera=normal)
            dt = time.perf_counter() - t0
            rec = dict(scene=scene, frame=frame, altitude=float(alt), present=bool(present),
                       detected=det is not None, correct=False, centroid_error_px=None,
                       ground_error=None, ground_error_model=None,
                       expected_diameter_px=expected, blur_px=float(math.hypot(*blur)),
                       sun_elevation_deg=layout.sun.elevation_deg, detect_s=dt,
                       confidence=None if det is None else det.confidence,
                       decoys=[name for name, _ in shown], taken_decoy=None)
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
            if rec["false_positive"] and shown:
                gap, name = min((math.hypot(det.centroid_px[0] - p[0], det.centroid_px[1] - p[1]),
                                 name) for name, p in shown)
                if gap <= max(cfg.match_radius_px, 0.5 * expected):
                    rec["taken_decoy"] = name
            if present:
                rec["truth_px"] = [float(truth_uv[0]), float(truth_uv[1])]
            records.append(rec)
            if on_frame is not None:
                on_frame(rec, rgb)
    return records


__all__ = ["VisionCampaignConfig", "run_scene"]

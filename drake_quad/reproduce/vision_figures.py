"""Figs 5.11 and 5.15-5.20 (Section 5.4): the calibration and the cap's
detection on the rendered scene, each judged from typed numbers (the
detector's result, the true projection) by a rule of its own.

The scene and the drawings are drake_quad.vision's (its reproduce module
draws these figures for the vision notebook too); this module recomputes
the numbers on the same scene and keeps them as numbers.
"""

from __future__ import annotations

import pathlib

import numpy as np

from drake_quad.reproduce.figure_catalog import figure_phrase
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase
from drake_quad.reproduce.claim import register
from drake_quad.vision import reproduce as vr

# [px] the thesis's printed focal length (Section 5.4.2.1).
THESIS_FX = 1315.9
_S542, _S544 = "5.4.2", "5.4.4"

CALIBRATION = register("vision_calibration", Rule(
    ThesisPhrase("Intrinsic 3×3 Camera Matrix", _S542, 1854),
    agree=(Bound("max_intrinsic_error_percent", "<=", 1.0, "%"),
           Bound("thesis_fx_error_percent", "<=", 1.0, "%")),
    partly=((Bound("max_intrinsic_error_percent", "<=", 1.0, "%"),),),
    interval="fx, fy, cx, cy of the 20 rendered views' calibration against "
             "the camera's true K",
    why="1 %; partly: the thesis's fx = 1315.9 px cannot belong to a "
        "512x512, 60 deg camera (true fx 443.4 px)"))
VISIBLE = register("vision_cap_visible", Rule(
    figure_phrase("5.15"),
    agree=(Bound("cap_inside_image", "==", True),
           Bound("cap_diameter_px", ">=", 5.0, "px")),
    interval="the cap's true projection in the 512x512 image",
    why="5 px: the smallest blob the detector accepts as round"))
COLOUR = register("vision_cap_colour", Rule(
    ThesisPhrase("would not perfectly retain these values due to lighting "
                 "and other disturbances", _S544, 1929),
    agree=(Bound("blue_margin", ">", 150.0),
           Bound("exact_pure_blue", "==", False)),
    partly=((Bound("blue_margin", ">", 150.0),),),
    interval="the cap centre's pixel",
    why="blue-dominant: B - max(R, G) > 150; partly if the render keeps "
        "exactly (0, 0, 255), the colour the thesis says the sensor loses"))
CHANNELS = register("vision_blue_channel", Rule(
    ThesisPhrase("blue is the remaining primary color", _S544, 1929),
    agree=(Bound("blue_over_red_green", ">", 2.0),),
    interval="the blurred image's mean R, G, B over the cap's mask",
    why="the blue channel more than twice the red and the green"))
WORLD = register("vision_world_error", Rule(
    ThesisPhrase("is used to map the image features from pixels to "
                 "equivalent world coordinates", _S544, 1979),
    agree=(Bound("world_error_mm", "<", 10.0, "mm"),),
    interval="the detected centroid mapped to the cap plane (Eq 5.3-5.7) "
             "against the cap's true centre",
    why="10 mm: a quarter of the 0.04 m cap"))
POSITION = register("vision_capsule_position", Rule(
    ThesisPhrase("Calculate the vector displacement from the center of the "
                 "image plane", _S544, 1942),
    agree=(Bound("max_axis_error_m", "<", 0.01, "m"),),
    interval="x and y of the mapped capsule against the true",
    why="1 cm per axis"))


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes the figures under ``out_dir``/vision; returns their entries."""
    from drake_quad.vision.calibration import CalibrationConfig, calibrate
    from drake_quad.vision.camera import camera_intrinsics
    from drake_quad.vision.detection import detect_capsule
    from drake_quad.vision.projection import pixel_to_ground, world_to_pixel
    from drake_quad.vision.scene import state_from_pose
    from drake_quad.vision.testbed import MakeVisionTestbed

    drawn = {e["figure"]: e["file"] for e in vr.reproduce(out_dir, quick)}

    def entry(fig, rule, values, claim, check):
        return {"figure": f"Fig {fig}", "file": drawn.get(f"Fig {fig}", ""),
                "rule": rule, "values": values, "claim": claim,
                "check": check, "phrase": figure_phrase(fig)}

    rows = []
    cfg = CalibrationConfig()
    result, images = calibrate(cfg)
    K_true = camera_intrinsics(cfg.camera)
    errs = {n: 100 * (result.K[i, j] / K_true[i, j] - 1)
            for n, (i, j) in (("fx", (0, 0)), ("fy", (1, 1)),
                              ("cx", (0, 2)), ("cy", (1, 2)))}
    rows.append(entry(
        "5.11", CALIBRATION,
        {"max_intrinsic_error_percent": max(abs(v) for v in errs.values()),
         "thesis_fx_error_percent": abs(THESIS_FX / K_true[0, 0] - 1) * 100},
        "20 checkerboard views give the camera's intrinsics (thesis: 11 of "
        "20 accepted, fx = 1315.9 px)",
        f"{len(result.accepted)}/{len(images)} views accepted; fx "
        f"{result.K[0, 0]:.2f} px (true {K_true[0, 0]:.2f}); errors "
        + ", ".join(f"{k} {v:+.3f} %" for k, v in errs.items())))

    bed = MakeVisionTestbed(capsule_xy=vr.FIG_CAPSULE_XY, red_xy=vr.FIG_RED_XY,
                            green_xy=vr.FIG_GREEN_XY)
    K = camera_intrinsics(bed.camera_config)
    level = state_from_pose(z=vr.FIG_ALTITUDE)
    tilted = state_from_pose(z=vr.FIG_ALTITUDE, roll=vr.FIG_TILT[0],
                             pitch=vr.FIG_TILT[1])
    rgb, rgb_t = bed.render(level), bed.render(tilted)
    plane = bed.capsule_shape.cap_top_height
    p_cap = np.array([*vr.FIG_CAPSULE_XY, plane])
    uv = world_to_pixel(p_cap, bed.X_WC(level), K)
    h, w = rgb.shape[:2]
    diameter = K[0, 0] * 0.04 / (vr.FIG_ALTITUDE + bed.camera_config.p_BC[2]
                                 - plane)
    rows.append(entry(
        "5.15", VISIBLE,
        {"cap_inside_image": bool(0 <= uv[0] < w and 0 <= uv[1] < h),
         "cap_diameter_px": float(diameter)},
        "the downward camera sees the capsule's blue cap on the field",
        f"cap projected at ({uv[0]:.1f}, {uv[1]:.1f}) px, {diameter:.1f} px "
        f"across"))
    u0, v0 = int(round(uv[0])), int(round(uv[1]))
    r, g, b = (int(c) for c in rgb[v0, u0])
    rows.append(entry(
        "5.16", COLOUR,
        {"blue_margin": float(b - max(r, g)),
         "exact_pure_blue": (r, g, b) == (0, 0, 255)},
        "cap colour R = 0, G = 0, B = 255, not perfectly retained by the "
        "sensor", f"cap centre pixel RGB = ({r}, {g}, {b})"))
    det = detect_capsule(rgb, K, debug=True)
    det_t = detect_capsule(rgb_t, K, debug=True)
    if det is None or det_t is None:
        raise RuntimeError("reproduce: the cap was not detected in the "
                           "figure scene")
    st = det.stages
    m = st["binary"] > 0
    means = [float(st["blurred"][m, k].mean()) for k in range(3)]
    rows.append(entry(
        "5.17", CHANNELS,
        {"blue_over_red_green": means[2] / max(means[0], means[1], 1e-9)},
        "only the blue channel is high on the cap (R, G, B after the blur, "
        "left to right)",
        "mean R, G, B over the cap mask = " + ", ".join(f"{x:.0f}"
                                                        for x in means)))
    for fig, d, X, title in (
            ("5.18", det_t, bed.X_WC(tilted), "with perspective distortion "
             "(roll 7 deg, pitch -6 deg)"),
            ("5.19", det, bed.X_WC(level), "level hover")):
        p = pixel_to_ground(d.centroid_px, X, K, plane_height=plane)
        err = 1e3 * float(np.linalg.norm(p[:2] - p_cap[:2]))
        rows.append(entry(
            fig, WORLD, {"world_error_mm": err},
            f"segmentation, binarisation and centroid of the cap, {title}",
            f"one blob ({d.area_px:.0f} px, roundness {d.roundness:.2f}); "
            f"world error {err:.1f} mm"))
    p_l = pixel_to_ground(det.centroid_px, bed.X_WC(level), K,
                          plane_height=plane)
    du, dv = det.vector_from_centre_px
    rows.append(entry(
        "5.20", POSITION,
        {"max_axis_error_m": float(np.max(np.abs(p_l[:2] - p_cap[:2])))},
        "the vector from the image centre to the centroid, mapped to the "
        "world by 5.4.3",
        f"vector ({du:+.1f}, {dv:+.1f}) px -> capsule at ({p_l[0]:+.3f}, "
        f"{p_l[1]:+.3f}) m, true ({p_cap[0]:+.3f}, {p_cap[1]:+.3f}) m"))
    return rows

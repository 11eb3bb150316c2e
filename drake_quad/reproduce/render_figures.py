"""The rendered figures: the capsule's cap and the calibration scene (Figs
5.8-5.10) and the third-person VREP scenes of the mission (Figs 5.21, 5.22,
6.76-6.79), regenerated in the short mission's own realistic field (its
survey field, sun, clutter and the capsule's burial draw).

Each mission view is framed on the vehicle and the capsule
(:func:`~drake_quad.reproduce.scene_views.frame_on`) and judged in the
render itself: the world camera's label image must show the vehicle
spanning at least :data:`VEHICLE_WIDTH_SHARE` of the image width and at
least :data:`CAPSULE_PIXELS` pixels of the capsule.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from drake_quad.mission.supervisor.modes import Mode
from drake_quad.reproduce import mission_views as mv
from drake_quad.reproduce import scene_views as sv
from drake_quad.reproduce.claim import register
from drake_quad.reproduce.figure_catalog import figure_phrase
from drake_quad.reproduce.rules import Bound, Rule

# [m] the hand's reach radius zeta (Section 5.3, Eq 5.1).
ZETA = 0.12
# [-] the vehicle fills this share of the image width at least, [px] the
# capsule shows with this many pixels at least (label image).
VEHICLE_WIDTH_SHARE = 0.2
CAPSULE_PIXELS = 20
_SEEN = (Bound("vehicle_width_share", ">=", VEHICLE_WIDTH_SHARE),
         Bound("capsule_pixels", ">=", CAPSULE_PIXELS, "px"))
_SEEN_WHY = ("the vehicle spans a fifth of the 800 px width and the "
             "capsule shows, counted in the render's label image")


def _rule(key, number, extra=(), why=""):
    return register(key, Rule(
        figure_phrase(number), agree=_SEEN + tuple(extra),
        interval="the third-person render (800x600, 45 deg)",
        why=_SEEN_WHY + (f"; {why}" if why else "")))


def _in_hand(number):
    return _rule(f"render_{number}", number,
                 (Bound("cap_pixels_in_hand_image", ">=", 1, "px"),),
                 "the cap is blue in the eye-in-hand image")


def _in_zone(number):
    return _rule(f"render_{number}", number,
                 (Bound("offset_to_capsule", "<=", ZETA, "m"),),
                 "the capsule inside the zone of reach (Eq 5.1, zeta "
                 "0.12 m)")


MISSION_RULES = {
    "6.76": _in_hand("6.76"), "6.77": _in_hand("6.77"),
    "5.21": _in_hand("5.21"), "5.22": _in_zone("5.22"),
    "6.78": _in_zone("6.78"), "6.79": _rule("render_6.79", "6.79"),
}
CAP = register("render_5.8", Rule(
    figure_phrase("5.8"),
    agree=(Bound("cap_share_in_hand_image", ">", 0.0),),
    interval="the eye-in-hand image from 0.35 m", why="the cap is seen"))
BOARD = register("render_5.9", Rule(
    figure_phrase("5.9"),
    agree=(Bound("board_pixels", ">=", 1000, "px"),),
    interval="the third-person render", why="the board shows in the render"))
SENSOR = register("render_5.10", Rule(
    figure_phrase("5.10"),
    agree=(Bound("dark_share_in_hand_image", ">", 0.05),),
    interval="the eye-in-hand image over the board",
    why="the board's black squares fill > 5 % of the sensor's image"))


def blue_share(rgb) -> float:
    r, g, b = (rgb[..., k].astype(int) for k in range(3))
    return float(np.mean((b > 150) & (r < 80) & (g < 80)))


def _save_rgb(path, rgb):
    import cv2
    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


def _entry(fig, name, rule, values, claim, check):
    return dict(figure=f"Fig {fig}", file=f"renders/{name}", rule=rule,
                values=values, claim=claim, check=check,
                phrase=figure_phrase(fig))


def calibration_scene(sub: pathlib.Path) -> list[dict]:
    from pydrake.math import RigidTransform

    from drake_quad.vision.scene import state_from_pose
    out = []
    v = sv.MakeSceneViews(eye=(2.5, -2.5, 2.0), target=(0, 0, 0.5))
    v.set(state_from_pose(z=0.35 + 0.11), (0.0, 0.0, 0.0))
    hand = v.hand_view()
    _save_rgb(sub / "fig5_8_cap.png", hand)
    share = blue_share(hand)
    out.append(_entry("5.8", "fig5_8_cap.png", CAP,
                      {"cap_share_in_hand_image": share},
                      "the capsule's blue cap (d = 0.04 m)",
                      f"blue pixels {100 * share:.1f} % of the eye-in-hand "
                      "image from 0.35 m"))
    v = sv.MakeSceneViews(eye=(5.2, -1.8, 1.6), target=(3.0, 0.0, 0.3),
                          checkerboard_X_WF=RigidTransform([3.0, 0.0, 0.0]))
    st = state_from_pose(x=3.0, y=0.0, z=0.9)
    v.set(st, (0.0, 0.0, 0.0))
    world = v.world_view()
    dark_world = int(np.sum(world.mean(axis=2) < 60))
    _save_rgb(sub / "fig5_9_calibration_scene.png", world)
    out.append(_entry("5.9", "fig5_9_calibration_scene.png", BOARD,
                      {"board_pixels": dark_world},
                      "the 50x50 cm, 10x10 checkerboard scene (5.4.2)",
                      f"{dark_world} dark (board) pixels in the render"))
    hand = v.hand_view()
    dark = float(np.mean(hand.mean(axis=2) < 60))
    _save_rgb(sub / "fig5_10_calibration_camera.png",
              sv.inset(sv.draw_fov(v, world, st), hand))
    out.append(_entry("5.10", "fig5_10_calibration_camera.png", SENSOR,
                      {"dark_share_in_hand_image": dark},
                      "the perspective vision sensor (60 deg, 512x512) over "
                      "the board",
                      f"field-of-view pyramid from the true intrinsics; "
                      f"inset: the sensor's image, {100 * dark:.0f} % dark"))
    return out


# (figure, mode, file, claim, draw the field of view, draw the zone).
MISSION_VIEWS = (
    ("6.76", Mode.HOVER_CAMERA, "fig6_76_hover_above_capsule.png",
     "the quadrotor hovering above the sensor capsule", False, False),
    ("6.77", Mode.HOVER_CAMERA, "fig6_77_camera_fov.png",
     "the camera's field of view over the capsule", True, False),
    ("5.21", Mode.ALIGN, "fig5_21_detecting_capsule.png",
     "the vision sensor detecting the capsule", True, False),
    ("5.22", Mode.ATTITUDE_LOCK, "fig5_22_zone_of_reach.png",
     "stabilised with the zone of reach coincident with the capsule",
     False, True),
    ("6.78", Mode.GRASP, "fig6_78_capture.png",
     "the sensor capture on the ground", False, True),
    ("6.79", Mode.LIFT_OFF, "fig6_79_pickup.png", "the sensor pick-up",
     False, False),
)
# [m] the altitude of a mode's synthetic pose (a mode the quick mission
# does not reach).
FALLBACK_ALTITUDE = {Mode.HOVER_CAMERA: 2.0, Mode.ALIGN: 2.0,
                     Mode.ATTITUDE_LOCK: 1.0, Mode.GRASP: 0.15,
                     Mode.LIFT_OFF: 0.6}


def mission_scenes(sub: pathlib.Path, quick: bool) -> list[dict]:
    from drake_quad.mission.diagram import camera_scene_spec
    from drake_quad.vision.scene import state_from_pose
    run = mv.mission_run(quick)
    spec = camera_scene_spec(run.scenario)
    cap = capsule_xy(run)
    v = sv.MakeSceneViews(field_spec=spec)
    out = []
    for fig, mode, name, claim, fov, zor in MISSION_VIEWS:
        x = mv.state_in_mode(run, mode)
        origin = "from the mission log"
        if x is None:
            x = state_from_pose(x=cap[0], y=cap[1],
                                z=FALLBACK_ALTITUDE[mode])
            origin = "synthetic pose (mode not reached in this run)"
        held = mode == Mode.LIFT_OFF
        cap_xyz = (x[8], x[10], x[6] - 0.25) if held else (*cap, 0.0)
        v.set(x, cap_xyz)
        v.aim(sv.frame_on((x[8], x[10], x[6]), cap_xyz))
        img, hand = v.world_view(), v.hand_view()
        seen = v.coverage()
        if fov:
            img = sv.inset(sv.draw_fov(v, img, x), hand)
        d = math.hypot(x[8] - cap[0], x[10] - cap[1])
        if zor:
            img = sv.draw_zone_of_reach(v, img, (x[8], x[10]), ZETA)
        _save_rgb(sub / name, img)
        values = {"vehicle_width_share": seen["vehicle_width_share"],
                  "capsule_pixels": seen["capsule_pixels"],
                  "cap_pixels_in_hand_image": int(round(
                      blue_share(hand) * hand.shape[0] * hand.shape[1])),
                  "offset_to_capsule": d}
        out.append(_entry(
            fig, name, MISSION_RULES[fig], values, claim,
            f"{origin} ({mode.name.lower()}, z = {x[6]:.2f} m) in the "
            f"mission's field (seed {spec.seed}); the vehicle spans "
            f"{100 * seen['vehicle_width_share']:.0f} % of the width "
            f"({100 * seen['vehicle_pixel_share']:.1f} % of the pixels), "
            f"capsule {seen['capsule_pixels']} px; horizontal offset "
            f"{d:.3f} m; blue pixels in the hand image "
            f"{values['cap_pixels_in_hand_image']}"))
    return out


def capsule_xy(run):
    """Where the capsule landed (the first survey point if not known)."""
    for r in run.outcome.capsule_records:
        if r.get("impact_point") is not None:
            return tuple(r["impact_point"][:2])
    return tuple(run.scenario.survey_points[0])


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    sub = pathlib.Path(out_dir) / "renders"
    sub.mkdir(parents=True, exist_ok=True)
    return calibration_scene(sub) + mission_scenes(sub, quick)

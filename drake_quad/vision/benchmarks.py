"""Vision benchmarks for ``drake-quad bench``: render, image-effects and detection time per
frame."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np


def _timed(call, cpu: list, wall: list):
    """``call()``; appends its process CPU time and wall time [s]."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = call()
    cpu.append(time.process_time() - c0)
    wall.append(time.perf_counter() - t0)
    return out


def bench_rows(quick: bool) -> list[dict]:
    from drake_quad.vision.camera import camera_intrinsics
    from drake_quad.vision.detection import detect_capsule
    from drake_quad.vision.scene import state_from_pose
    from drake_quad.vision.testbed import MakeVisionTestbed

    n = 10 if quick else 60
    bed = MakeVisionTestbed(capsule_xy=(0.2, -0.1), red_xy=(-0.3, 0.2), green_xy=(0.3, 0.3))
    K = camera_intrinsics(bed.camera_config)
    rng = np.random.default_rng(0)

    def state(i):
        return state_from_pose(x=0.01 * i, y=-0.005 * i, z=2.0 + 0.01 * i,
                               roll=0.02 * np.sin(i), pitch=0.02 * np.cos(i))

    t0 = time.perf_counter()
    bed.render(state(-1))
    first = time.perf_counter() - t0
    for i in range(3):  # warm-up
        bed.render(state(-2 - i))
    frames, render_s = [], []
    for i in range(n):
        t0 = time.perf_counter()
        frames.append(bed.render(state(i)))  # a new pose each frame: no cached image
        render_s.append(time.perf_counter() - t0)
    for f in frames[:3]:  # warm-up of OpenCV
        detect_capsule(f, K)
    detect_s, found = [], 0
    for _ in range(3 if quick else 5):
        for j in rng.permutation(len(frames)):
            f = frames[j]
            t0 = time.perf_counter()
            d = detect_capsule(f, K)
            detect_s.append(time.perf_counter() - t0)
            found += d is not None
    w, h = bed.camera_config.width, bed.camera_config.height
    field_row = _field_detection_row(quick, K)
    field_render, field_frames, field_camera = _field_render_row(n)
    field_effects = _field_effects_row(quick, field_frames, field_camera)
    return [
        {"name": "vision: render colour frame", "value": 1e3 * float(np.median(render_s)),
         "unit": "ms/frame", "target": None,
         "note": f"{w}x{h} RgbdSensor + RenderEngineVtk (EGL, CPU), median of {n}, after "
                 f"warm-up; first frame {1e3 * first:.0f} ms"},
        {"name": "vision: detect_capsule", "value": 1e3 * float(np.median(detect_s)),
         "unit": "ms/frame", "target": "<= 3 ms",
         "note": f"{w}x{h} RGBA, median of {len(detect_s)} (p95 "
                 f"{1e3 * float(np.percentile(detect_s, 95)):.2f} ms); cap found in "
                 f"{found}/{len(detect_s)}"},
        field_render,
        field_effects,
        field_row,
    ] + frame_cost_rows(quick) + renderer_rows(quick) + llvmpipe_thread_rows(quick)


# The knobs of the realistic frame's cost beside the defaults (shadow map 1024 px, ground
# texture 1024 px, 512 x 512 image): each alone, on the fixed scene.
FRAME_COST_KNOBS = (("shadow map 512 px", dict(shadow_map_size=512), None),
                    ("shadow map 256 px", dict(shadow_map_size=256), None),
                    ("ground texture 512 px", dict(texture_px=512), None),
                    ("image 384 x 384", {}, 384),
                    ("shadow map 256 px, texture 512 px, image 384 x 384",
                     dict(shadow_map_size=256, texture_px=512), 384))


def _cost_row(name, cost, target, extra=""):
    return {"name": name, "value": cost.total_ms, "unit": "ms/frame (CPU)", "target": target,
            "note": f"render {cost.render_ms:.1f} + effects {cost.effects_ms:.1f} + "
                    f"detection {cost.detect_ms:.1f} ms (process_time, medians of "
                    f"{cost.frames} frames at 0.5-3 m over a resting capsule); cap found "
                    f"in {cost.detected}/{cost.frames}{extra}"}


def frame_cost_rows(quick: bool, knobs: bool = True) -> list[dict]:
    """The realistic frame's CPU cost (render + image effects + detection,
    vision.frame_cost) with the renderer drawing the vehicle and the capsule on their
    moving frames (the shadow map baked every frame) and with the fixed scene (the vehicle
    out of the renderer, its shadow an image effect, the resting capsule anchored: the map
    baked once), measured in turn in one run; then each knob of FRAME_COST_KNOBS on the
    fixed scene, with the frames where the cap was found."""
    import dataclasses

    from drake_quad.vision.camera import HandCameraConfig
    from drake_quad.vision.field import FieldConfig
    from drake_quad.vision.frame_cost import camera_frame_cost

    frames = 8 if quick else 30
    runs = {True: [], False: []}
    for _ in range(1 if quick else 2):  # in turn: the machine's load falls on both
        for fixed in (False, True):
            runs[fixed].append(camera_frame_cost(FieldConfig(), frames=frames,
                                                 fixed_scene=fixed))

    row = _cost_row
    best = {k: min(v, key=lambda c: c.total_ms) for k, v in runs.items()}
    rows = [row("vision: realistic frame, vehicle and capsule on moving frames",
                best[False], None, "; the renderer bakes the sun's shadow map every frame"),
            row("vision: realistic frame, fixed scene", best[True], "<= 15 ms",
                f"; the shadow map baked once (vehicle shadow drawn as an image effect); "
                f"{best[False].total_ms / best[True].total_ms:.2f}x faster than the "
                f"moving row, same run")]
    if not knobs:
        return rows
    for label, field_kw, size in FRAME_COST_KNOBS:
        camera = HandCameraConfig() if size is None else dataclasses.replace(
            HandCameraConfig(), width=size, height=size)
        cost = camera_frame_cost(FieldConfig(**field_kw), frames=frames, camera=camera)
        rows.append(row(f"vision: realistic frame, fixed scene, {label}", cost, None))
    return rows


# The realistic frame on the fixed scene per renderer (field.renderer), then what is left
# of RenderEngineGl's cost without the blended ground (3 textures instead of one per corner
# pattern) and on the flat field (one box, the headlight, no effects): its floor.
RENDERER_CASES = (("vtk", dict(renderer="vtk")), ("gl", dict(renderer="gl")),
                  ("gl, ground_blend false", dict(renderer="gl", ground_blend=False)),
                  ("gl, flat field", dict(renderer="gl", realistic=False)))


def renderer_rows(quick: bool) -> list[dict]:
    """The realistic frame's CPU cost (vision.frame_cost, fixed scene) with each engine of
    ``field.renderer`` and the cases of RENDERER_CASES, measured in turn in one run (the
    machine's load falls on all); best of the turns per case."""
    from drake_quad.vision.field import FieldConfig
    from drake_quad.vision.frame_cost import camera_frame_cost

    frames = 8 if quick else 30
    runs = {label: [] for label, _ in RENDERER_CASES}
    for _ in range(1 if quick else 2):
        for label, kw in RENDERER_CASES:
            runs[label].append(camera_frame_cost(FieldConfig(**kw), frames=frames))
    best = {k: min(v, key=lambda c: c.total_ms) for k, v in runs.items()}
    vtk = best["vtk"].total_ms
    notes = {"vtk": "; RenderEngineVtk (EGL), the sun's shadow map baked once",
             "gl": "; RenderEngineGl (GLX on Xvfb), the same lights, no shadows of the "
                   "scene (the vehicle's drawn as an image effect)"}
    return [_cost_row(f"vision: realistic frame, fixed scene, renderer {label}", cost,
                      "<= 15 ms" if label in ("vtk", "gl") else None,
                      notes.get(label, "") + ("" if label == "vtk" else
                                              f"; {vtk / cost.total_ms:.2f}x faster than "
                                              f"vtk, same run"))
            for label, cost in best.items()]


# A child process measures one realistic frame cost (vision.frame_cost, fixed scene) and
# prints it as JSON: Mesa reads LP_NUM_THREADS when the render engine loads, so each
# setting needs its own process.
_CHILD = ("import dataclasses, json, sys; from drake_quad.vision.field import FieldConfig; "
          "from drake_quad.vision.frame_cost import camera_frame_cost; "
          "c = camera_frame_cost(FieldConfig(renderer=sys.argv[1]), frames=int(sys.argv[2])); "
          "print(json.dumps(dataclasses.asdict(c)))")


def _child_frame_cost(renderer: str, frames: int, lp_threads: str | None):
    from drake_quad.vision.frame_cost import FrameCost

    env = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"}
    if lp_threads is not None:
        env["LP_NUM_THREADS"] = lp_threads
    out = subprocess.run([sys.executable, "-c", _CHILD, renderer, str(frames)], env=env,
                         capture_output=True, text=True, check=True, timeout=600)
    return FrameCost(**json.loads(out.stdout.strip().splitlines()[-1]))


def llvmpipe_thread_rows(quick: bool) -> list[dict]:
    """The realistic frame's CPU cost with RenderEngineVtk in a child process with Mesa's
    llvmpipe on one render thread (LP_NUM_THREADS=1) and with it unset (one thread per
    core), in turn; best of the turns."""
    frames = 8 if quick else 30
    cases = (("1", "1"), ("unset", None))
    runs = {label: [] for label, _ in cases}
    for _ in range(1 if quick else 2):
        for label, value in cases:
            runs[label].append(_child_frame_cost("vtk", frames, value))
    best = {k: min(v, key=lambda c: c.total_ms) for k, v in runs.items()}
    ratio = best["unset"].total_ms / best["1"].total_ms
    return [_cost_row(f"vision: realistic frame, fixed scene, vtk, LP_NUM_THREADS={label}",
                      cost, None, f"; a child process ({os.cpu_count()} cores)" + (
                          f"; unset / 1 = {ratio:.2f}, same run" if label == "1" else ""))
            for label, cost in best.items()]


def _field_detection_row(quick: bool, K) -> dict:
    """detect_capsule alone (size gate on) on degraded realistic-field frames: the CPU time
    of the call (time.process_time, all threads of the process) and its wall time, medians
    over every frame x repetition; the frames (rendered and degraded beforehand) include
    ones with no cap in view."""
    from drake_quad.vision.campaign import VisionCampaignConfig, run_scene
    from drake_quad.vision.detection import detect_capsule
    from drake_quad.vision.field import FieldConfig

    cfg = VisionCampaignConfig(altitudes=(0.5, 1.0, 2.0, 5.0),
                               frames_per_altitude=4 if quick else 12, scenes=2,
                               absent_fraction=0.25)
    dist = np.asarray(FieldConfig().lens_distortion, float)
    frames, recs = [], []
    for scene in range(cfg.scenes):
        recs += run_scene(cfg, scene, on_frame=lambda rec, rgb: frames.append(
            (rgb.copy(), rec["expected_diameter_px"])))
    for rgb, d in frames[:3]:  # warm-up
        detect_capsule(rgb, K, dist, expected_diameter_px=d)
    wall, cpu, found = [], [], 0
    for _ in range(3 if quick else 10):
        for rgb, d in frames:
            det = _timed(lambda: detect_capsule(rgb, K, dist, expected_diameter_px=d),
                         cpu, wall)
            found += det is not None
    ms = 1e3 * np.asarray(cpu)
    return {"name": "vision: detect_capsule, realistic field", "value":
            float(np.median(ms)), "unit": "ms/frame (CPU)", "target": "<= 3 ms",
            "note": f"process_time of the call alone, median of {len(ms)} = {len(frames)} "
                    f"512x512 degraded field frames at 0.5-5 m (texture, decoys, shadow, "
                    f"noise, blur, distortion; {sum(not r['present'] for r in recs)} without "
                    f"the cap) x {len(ms) // len(frames)}, size gate on; CPU p95 "
                    f"{float(np.percentile(ms, 95)):.2f} ms, max {float(ms.max()):.2f} ms; "
                    f"wall median {1e3 * float(np.median(wall)):.2f} ms, p95 "
                    f"{1e3 * float(np.percentile(wall, 95)):.2f} ms (wall grows with the "
                    f"machine's load, CPU time does not); a cap reported in "
                    f"{found}/{len(ms)}; {sum(r['correct'] for r in recs)}/"
                    f"{sum(r['present'] for r in recs)} caps found, "
                    f"{sum(r['false_positive'] for r in recs)} false positives"}


def _field_render_row(n: int):
    """Colour render of a realistic field frame (textures, clutter, the sun's shadow map);
    also returns the n rendered (RGBA frame, 12-state) pairs and the camera's config. The
    states carry velocities and rates (they do not change the render) for the effects row."""
    from drake_quad.vision.campaign import VisionCampaignConfig, _build_scene
    from drake_quad.vision.scene import state_from_pose

    _, _, diagram, vehicle, capsule, _, sensor, camera = _build_scene(
        VisionCampaignConfig(), 0, None)  # the shape decoys disconnected: hidden
    ctx = diagram.CreateDefaultContext()
    v_ctx = vehicle.GetMyMutableContextFromRoot(ctx)
    s_ctx = sensor.GetMyContextFromRoot(ctx)
    capsule.get_input_port(0).FixValue(capsule.GetMyMutableContextFromRoot(ctx),
                                       [1.0, 0, 0, 0, 0.2, -0.1, 0.0])
    times, frames = [], []
    for i in range(-3, n):  # 3 warm-up frames
        s = state_from_pose(x=0.01 * i, z=2.0 + 0.01 * i)
        # a mission's spread of motion blur (median 0.35 px, p90 1.5 px, max 7 px): hover
        # to 3 m/s, slow roll and pitch rates
        speed = (0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.8, 1.2, 3.0)[(7 * i) % 10]  # [m/s]
        s[9], s[11] = speed * np.cos(0.9 * i), speed * np.sin(0.9 * i)
        s[1], s[3] = 0.05 * np.sin(i), 0.05 * np.cos(i)  # [rad/s]
        vehicle.get_input_port(0).FixValue(v_ctx, s)
        t0 = time.perf_counter()
        rgba = np.array(sensor.color_image_output_port().Eval(s_ctx).data, copy=True)
        if i >= 0:
            times.append(time.perf_counter() - t0)
            frames.append((rgba, s))
    row = {"name": "vision: render colour frame, realistic field",
           "value": 1e3 * float(np.median(times)), "unit": "ms/frame", "target": None,
           "note": f"512x512, textured ground, stones, tufts, decoys, the sun's shadow map "
                   f"(1024 px, baked every frame: the capsule is on a moving frame) and an "
                   f"unshadowed sky light, the vehicle out of the renderer, median of {n}; "
                   "compare the flat row above"}
    return row, frames, camera


def _field_effects_row(quick: bool, frames, camera) -> dict:
    """apply_image_effects (the realistic field's blur, distortion, exposure and noise) on
    rendered 512x512 RGBA field frames, each with the motion blur image_motion_px gives its
    state: CPU time of the call (time.process_time, all threads) and wall time, medians over
    every frame x repetition, each call with its own rng."""
    from drake_quad.vision.camera import camera_intrinsics
    from drake_quad.vision.field import FieldConfig
    from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px

    K = camera_intrinsics(camera)
    effects = ImageEffects.from_field(FieldConfig())
    motion_s, blurs = [], []
    for _, s in frames:
        t0 = time.perf_counter()
        blurs.append(image_motion_px(s, camera.X_BC, K, effects.exposure_time))
        motion_s.append(time.perf_counter() - t0)
    for (rgba, _), blur in list(zip(frames, blurs))[:3]:  # warm-up (distortion maps)
        apply_image_effects(rgba, effects, np.random.default_rng(0), K=K, blur_px=blur)
    wall, cpu = [], []
    for rep in range(2 if quick else 5):
        for i, ((rgba, _), blur) in enumerate(zip(frames, blurs)):
            rng = np.random.default_rng([rep, i])
            _timed(lambda: apply_image_effects(rgba, effects, rng, K=K, blur_px=blur),
                   cpu, wall)
    ms = 1e3 * np.asarray(cpu)
    b = np.hypot(*np.asarray(blurs).T)
    return {"name": "vision: apply_image_effects, realistic field", "value":
            float(np.median(ms)), "unit": "ms/frame (CPU)", "target": "<= 6 ms",
            "note": f"process_time of the call, median of {len(ms)} = {len(frames)} rendered "
                    f"512x512 field frames x {len(ms) // len(frames)} (motion blur "
                    f"{b.min():.1f}-{b.max():.1f} px, median {float(np.median(b)):.1f}; "
                    f"{int(np.sum(b >= 0.5))} blurred), lens distortion, exposure gain "
                    f"{effects.exposure_gain[0]}-{effects.exposure_gain[1]}, read "
                    f"{effects.read_noise} DN + shot {effects.shot_noise} DN^0.5 noise; "
                    f"CPU p95 {float(np.percentile(ms, 95)):.2f} ms; wall median "
                    f"{1e3 * float(np.median(wall)):.2f} ms, p95 "
                    f"{1e3 * float(np.percentile(wall, 95)):.2f} ms; image_motion_px "
                    f"{1e3 * float(np.median(motion_s)):.3f} ms/frame (wall)"}

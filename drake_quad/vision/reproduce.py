"""Figures of thesis 5.4 (Figs 5.11, 5.15-5.20) for ``drake-quad reproduce`` and the notebook.

Each figure comes with the thesis's claim and the number that checks it on our render.
"""

from __future__ import annotations

import pathlib

import numpy as np

# Scene of the figures: hover at 1.2 m above the field, the capsule off-centre, a red and a
# green object beside it (thesis 5.4.4: green ~ foliage, red ~ soil, blue is unique).
FIG_ALTITUDE = 1.2  # m, body height
FIG_CAPSULE_XY = (0.18, 0.12)  # m
FIG_RED_XY = (-0.20, 0.15)
FIG_GREEN_XY = (-0.05, -0.22)
FIG_TILT = (0.12, -0.10)  # rad (roll, pitch) of the "with perspective distortion" view


def _save_rgb(path: pathlib.Path, rgb: np.ndarray) -> None:
    import cv2

    cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR))


def _three_panel(path, images, titles, suptitle):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(images), figsize=(4 * len(images), 4.3))
    for ax, im, t in zip(axes, images, titles):
        ax.imshow(im, cmap="gray" if im.ndim == 2 else None, vmin=0, vmax=255)
        ax.set_title(t)
        ax.axis("off")
    fig.suptitle(suptitle)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _seg_bin_centroid(det, rgb, half: int = 48):
    """Segmentation, binary mask and centroid drawing, zoomed on the cap (+-half px)."""
    import cv2

    from drake_quad.vision.detection import draw_detection

    st = det.stages
    drawn = draw_detection(rgb, det)
    u, v = det.centroid_px
    cv2.drawMarker(drawn, (int(round(u)), int(round(v))), (255, 255, 255), cv2.MARKER_CROSS, 9, 1)
    H, W = rgb.shape[:2]
    u0 = int(np.clip(round(u) - half, 0, W - 2 * half - 1))
    v0 = int(np.clip(round(v) - half, 0, H - 2 * half - 1))
    win = (slice(v0, v0 + 2 * half + 1), slice(u0, u0 + 2 * half + 1))
    return [st["segmented"][win], st["binary"][win], drawn[win]]


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes the vision figures under ``out_dir`` / "vision"; returns the report rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_quad.vision.calibration import CalibrationConfig, calibrate, write_calibration
    from drake_quad.vision.camera import camera_intrinsics
    from drake_quad.vision.detection import detect_capsule, draw_detection
    from drake_quad.vision.projection import pixel_to_ground, world_to_pixel
    from drake_quad.vision.scene import state_from_pose
    from drake_quad.vision.testbed import MakeVisionTestbed

    out = pathlib.Path(out_dir) / "vision"
    out.mkdir(parents=True, exist_ok=True)
    rel = lambda p: str(p.relative_to(pathlib.Path(out_dir)))  # noqa: E731
    rows = []

    # Fig 5.11 / 5.12: calibration views and the estimated intrinsics.
    cfg = CalibrationConfig()  # 20 views (thesis 5.4.2); rendering them takes ~1 s
    result, images = calibrate(cfg)
    paths = write_calibration(out / "calibration", result, images, cfg)
    K_true = camera_intrinsics(cfg.camera)
    errs = {n: 100 * (result.K[i, j] / K_true[i, j] - 1)
            for n, (i, j) in (("fx", (0, 0)), ("fy", (1, 1)), ("cx", (0, 2)), ("cy", (1, 2)))}
    rows.append({
        "figure": "Fig 5.11", "file": rel(paths["views"]),
        "claim": "20 checkerboard views (50x50 cm, 10x10 squares) give the camera's intrinsics "
                 "(5.4.2; thesis: 11 of 20 accepted, fx = 1315.9 px, which cannot belong to a "
                 "512x512, 60 deg camera)",
        "check": f"{len(result.accepted)}/{len(images)} views accepted; fx {result.K[0, 0]:.2f} "
                 f"px (true {K_true[0, 0]:.2f}), errors " +
                 ", ".join(f"{k} {v:+.3f} %" for k, v in errs.items()) +
                 f"; |dist| max {np.abs(result.dist).max():.4f}; rms {result.rms_px:.3f} px",
    })

    bed = MakeVisionTestbed(capsule_xy=FIG_CAPSULE_XY, red_xy=FIG_RED_XY, green_xy=FIG_GREEN_XY)
    K = camera_intrinsics(bed.camera_config)
    level = state_from_pose(z=FIG_ALTITUDE)
    tilted = state_from_pose(z=FIG_ALTITUDE, roll=FIG_TILT[0], pitch=FIG_TILT[1])
    rgb = bed.render(level)
    rgb_t = bed.render(tilted)
    plane = bed.capsule_shape.cap_top_height
    p_cap = np.array([*FIG_CAPSULE_XY, plane])

    # Fig 5.15: the camera image.
    f515 = out / "fig_5_15_camera_view.png"
    _save_rgb(f515, rgb)
    uv_true = world_to_pixel(p_cap, bed.X_WC(level), K)
    rows.append({
        "figure": "Fig 5.15", "file": rel(f515),
        "claim": "the downward camera sees the capsule's blue cap on the field",
        "check": f"cap expected at pixel ({uv_true[0]:.1f}, {uv_true[1]:.1f}), "
                 f"{K[0, 0] * 0.04 / (FIG_ALTITUDE + bed.camera_config.p_BC[2] - plane):.1f} px across",
    })

    # Fig 5.16: pixel values on the cap region.
    u0, v0 = int(round(uv_true[0])), int(round(uv_true[1]))
    half = 12
    crop = rgb[v0 - half:v0 + half + 1, u0 - half:u0 + half + 1]
    fig, ax = plt.subplots(figsize=(8, 8))
    ax.imshow(crop, interpolation="nearest")
    for (r, c) in np.ndindex(crop.shape[:2]):
        if (r + c) % 2 == 0:
            ax.text(c, r, f"{crop[r, c, 2]}", ha="center", va="center", fontsize=5,
                    color="white" if crop[r, c].mean() < 128 else "black")
    ax.set_title("Blue channel values around the cap (Fig 5.16)")
    ax.axis("off")
    f516 = out / "fig_5_16_pixel_values.png"
    fig.savefig(f516, dpi=90)
    plt.close(fig)
    centre_px = rgb[v0, u0]
    rows.append({
        "figure": "Fig 5.16", "file": rel(f516),
        "claim": "cap colour R = 0, G = 0, B = 255 (HSV 240 deg, 100 %, 100 %), not perfectly "
                 "retained by the sensor",
        "check": f"rendered cap centre pixel RGB = {tuple(int(c) for c in centre_px)}; "
                 f"soil RGB = {tuple(int(c) for c in rgb[5, 5])}",
    })

    det = detect_capsule(rgb, K, debug=True)
    det_t = detect_capsule(rgb_t, K, debug=True)
    if det is None or det_t is None:
        raise RuntimeError("reproduce: the cap was not detected in the figure scene")
    st = det.stages

    # Fig 5.17: R, G, B components of the blurred scene.
    f517 = out / "fig_5_17_rgb_channels.png"
    _three_panel(f517, [st["blurred"][:, :, k] for k in range(3)], ["R", "G", "B"],
                 f"Red, green and blue components after Gaussian blur (sigma = "
                 f"{det.blur_sigma_px:.1f} px)")
    b = st["blurred"]
    m = st["binary"] > 0
    rows.append({
        "figure": "Fig 5.17", "file": rel(f517),
        "claim": "only the blue channel is high on the cap; the red and green objects show in "
                 "R and G",
        "check": f"mean R, G, B over the cap mask = "
                 f"{b[m, 0].mean():.0f}, {b[m, 1].mean():.0f}, {b[m, 2].mean():.0f}",
    })

    # Fig 5.18: segmentation, binarisation, centroid with perspective (tilted vehicle).
    f518 = out / "fig_5_18_segmentation_tilted.png"
    _three_panel(f518, _seg_bin_centroid(det_t, rgb_t),
                 ["colour segmentation (zoom)", "binarisation (zoom)", "centroid (zoom)"],
                 f"With perspective distortion (roll {np.degrees(FIG_TILT[0]):.0f} deg, "
                 f"pitch {np.degrees(FIG_TILT[1]):.0f} deg)")
    p_t = pixel_to_ground(det_t.centroid_px, bed.X_WC(tilted), K, plane_height=plane)
    err_t = 1e3 * np.linalg.norm(p_t[:2] - p_cap[:2])
    rows.append({
        "figure": "Fig 5.18", "file": rel(f518),
        "claim": "segmentation, binarisation and centroid of the cap with perspective distortion; "
                 "red/green objects are removed",
        "check": f"one blob kept ({det_t.area_px:.0f} px, roundness {det_t.roundness:.2f}); "
                 f"attitude-compensated world error {err_t:.1f} mm",
    })

    # Fig 5.19: the same, level (no perspective distortion).
    f519 = out / "fig_5_19_segmentation_level.png"
    _three_panel(f519, _seg_bin_centroid(det, rgb),
                 ["colour segmentation (zoom)", "binarisation (zoom)", "centroid (zoom)"],
                 "Without perspective distortion (level hover)")
    p_l = pixel_to_ground(det.centroid_px, bed.X_WC(level), K, plane_height=plane)
    err_l = 1e3 * np.linalg.norm(p_l[:2] - p_cap[:2])
    rows.append({
        "figure": "Fig 5.19", "file": rel(f519),
        "claim": "the same steps in the absence of perspective distortion",
        "check": f"centroid ({det.centroid_px[0]:.2f}, {det.centroid_px[1]:.2f}) vs projected "
                 f"cap centre ({uv_true[0]:.2f}, {uv_true[1]:.2f}); world error {err_l:.1f} mm",
    })

    # Fig 5.20: vector from the image centre to the centroid.
    f520 = out / "fig_5_20_vector.png"
    _save_rgb(f520, draw_detection(rgb, det, K))
    du, dv = det.vector_from_centre_px
    rows.append({
        "figure": "Fig 5.20", "file": rel(f520),
        "claim": "vector between the image-plane centre and the object centroid, mapped to world "
                 "coordinates by 5.4.3",
        "check": f"vector ({du:+.1f}, {dv:+.1f}) px -> capsule at ({p_l[0]:+.3f}, {p_l[1]:+.3f}) "
                 f"m, true ({p_cap[0]:+.3f}, {p_cap[1]:+.3f}) m",
    })
    return rows


__all__ = ["reproduce"]

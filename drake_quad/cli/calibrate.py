"""``drake-quad calibrate``: calibrate the rendered eye-in-hand camera (thesis 5.4.2).

Renders the checkerboard views, runs OpenCV's calibration and writes ``intrinsics.json``
(estimated K, distortion, RMS, accepted/rejected views, the true K from Drake's
CameraInfo and the relative errors), ``corners.png`` (detected corners on one view) and
``views.png`` (all views, Fig 5.11).
"""

from __future__ import annotations

import argparse
import pathlib

from drake_quad.cli.grammar import add_out, flag_errors

EXAMPLES = """
drake-quad calibrate --out out/calibrate
drake-quad calibrate --views 40 --seed 1
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out(parser, "out/calibrate")
    parser.add_argument("--views", type=int, default=20,
                        help="checkerboard views to render (thesis 5.4.2: 20; default: 20)")
    parser.add_argument("--seed", type=int, default=5,
                        help="seed of the view poses (default: 5)")


def run(args: argparse.Namespace) -> int:
    from drake_quad.vision.calibration import CalibrationConfig, calibrate, write_calibration
    from drake_quad.vision.camera import camera_intrinsics

    with flag_errors({"CalibrationConfig.n_views": "--views",
                      "CalibrationConfig.seed": "--seed"}):
        config = CalibrationConfig(n_views=args.views, seed=args.seed)  # validates first
    result, images = calibrate(config)
    paths = write_calibration(pathlib.Path(args.out), result, images, config)
    K_true = camera_intrinsics(config.camera)
    print(f"views: {len(result.accepted)} accepted, {len(result.rejected)} rejected "
          f"{list(result.rejected)}")
    for name, (i, j) in (("fx", (0, 0)), ("fy", (1, 1)), ("cx", (0, 2)), ("cy", (1, 2))):
        est, true = result.K[i, j], K_true[i, j]
        print(f"{name} = {est:8.3f} px  (true {true:8.3f}, error {100 * (est / true - 1):+.3f} %)")
    print("dist (k1 k2 p1 p2 k3) =", " ".join(f"{d:+.5f}" for d in result.dist))
    print(f"rms reprojection error = {result.rms_px:.3f} px")
    for p in paths.values():
        print(f"wrote {p}")
    return 0

"""Camera calibration of thesis 5.4.2 on the rendered camera.

A standalone diagram holds only the 50x50 cm checkerboard (10x10 squares of 5 cm) on a
plain grey background and a camera whose pose is an input. Twenty views from varied
distances, tilts and rolls are rendered, then OpenCV finds the 9x9 inner corners
(``findChessboardCorners`` + ``cornerSubPix``) and ``calibrateCamera`` estimates K and
the distortion coefficients (the thesis used Matlab's toolbox on VREP images, 5.4.2.1).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, SceneGraph
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from drake_quad.checks.ranges import check_int, check_range
from drake_quad.vision.camera import AddEyeInHandCamera, AddVtkRenderer, HandCameraConfig, vtk_params
from drake_quad.vision.camera import camera_intrinsics
from drake_quad.vision.projection import world_to_pixel
from drake_quad.vision.scene import AddGround, PoseFrame, _add_anchored, look_at

BACKGROUND_RGB = (0.45, 0.45, 0.45)  # plain grey floor under the board


@dataclasses.dataclass(frozen=True)
class CheckerboardSpec:
    """Calibration board of thesis 5.4.2: 50x50 cm, 10x10 squares of 5 cm."""

    squares: int = 10  # per side (thesis 5.4.2)
    square_size: float = 0.05  # m (thesis 5.4.2)
    margin: float = 0.05  # m of white border around the squares (chosen; helps detection)
    thickness: float = 0.002  # m

    def __post_init__(self):
        check_int("CheckerboardSpec.squares", self.squares, 3, 30)
        check_range("CheckerboardSpec.square_size", self.square_size, 0.005, 0.5, unit="m")
        check_range("CheckerboardSpec.margin", self.margin, 0.0, 0.5, unit="m")
        check_range("CheckerboardSpec.thickness", self.thickness, 0.0, 0.1, lo_open=True,
                    unit="m")

    @property
    def inner_corners(self) -> tuple[int, int]:
        return (self.squares - 1, self.squares - 1)

    def corner_points_F(self) -> np.ndarray:
        """Inner-corner positions in the board frame F (origin at the board centre, z up), (N, 3).

        Order: x fastest, then y. (Calibration uses planar object points with OpenCV's
        own corner order; the board is symmetric, so only spacing matters there.)
        """
        n = self.squares - 1
        half = self.squares * self.square_size / 2
        pts = []
        for j in range(n):
            for i in range(n):
                pts.append([-half + (i + 1) * self.square_size, -half + (j + 1) * self.square_size,
                            self.thickness])
        return np.array(pts)


def AddCheckerboard(scene_graph, *, spec: CheckerboardSpec = CheckerboardSpec(),
                    X_WF: RigidTransform = RigidTransform(), name="checkerboard"):
    """Adds the board as a white backing plate and 50 black squares (anchored).

    Board frame F: origin at the centre of the squares, z normal to the board; the top face
    of the squares is at z_F = thickness. Returns the source id.
    """
    sid = scene_graph.RegisterSource(name)
    s, n = spec.square_size, spec.squares
    half = n * s / 2
    side = n * s + 2 * spec.margin
    t = spec.thickness
    _add_anchored(scene_graph, sid, X_WF @ RigidTransform([0, 0, t / 2 - 0.0005]),
                  Box(side, side, t - 0.001), f"{name}_backing", (1.0, 1.0, 1.0))
    for j in range(n):
        for i in range(n):
            if (i + j) % 2:
                continue
            c = [-half + (i + 0.5) * s, -half + (j + 0.5) * s, t / 2]
            _add_anchored(scene_graph, sid, X_WF @ RigidTransform(c), Box(s, s, t),
                          f"{name}_sq_{i}_{j}", (0.0, 0.0, 0.0))
    return sid



@dataclasses.dataclass(frozen=True)
class CalibrationConfig:
    """How the calibration views are generated."""

    n_views: int = 20  # thesis 5.4.2: 20 checkerboard images
    distance_min: float = 0.60  # m, camera to board-centre distance (chosen)
    distance_max: float = 0.90  # m
    max_tilt_deg: float = 40.0  # deg, angle between the optical axis and the board normal
    max_roll_deg: float = 45.0  # deg, rotation about the optical axis
    max_target_offset: float = 0.06  # m, aim point offset from the board centre
    seed: int = 5  # random seed for the view poses
    camera: HandCameraConfig = HandCameraConfig()
    board: CheckerboardSpec = CheckerboardSpec()

    def __post_init__(self):
        check_int("CalibrationConfig.n_views", self.n_views, 3, 200)
        check_range("CalibrationConfig.distance_min", self.distance_min, 0.05, 9.0, unit="m")
        check_range("CalibrationConfig.distance_max", self.distance_max, self.distance_min, 9.0,
                    unit="m", note="from distance_min")
        check_range("CalibrationConfig.max_tilt_deg", self.max_tilt_deg, 0.0, 70.0, unit="deg")
        check_range("CalibrationConfig.max_roll_deg", self.max_roll_deg, 0.0, 180.0, unit="deg")
        check_range("CalibrationConfig.max_target_offset", self.max_target_offset, 0.0, 0.5,
                    unit="m")


@dataclasses.dataclass(frozen=True)
class CalibrationResult:
    """Outcome of ``calibrate_from_images``; pixel units, OpenCV conventions."""

    K: np.ndarray  # 3x3 estimated intrinsic matrix
    dist: np.ndarray  # (5,) k1, k2, p1, p2, k3
    rms_px: float  # RMS reprojection error over accepted views
    accepted: tuple[int, ...]  # indices of views whose 9x9 corners were found
    rejected: tuple[int, ...]
    image_size: tuple[int, int]  # (width, height)
    per_view_rms_px: tuple[float, ...]
    corners: tuple  # per accepted view: (81, 1, 2) float32 corner positions

    def to_json_dict(self) -> dict:
        return {
            "K": self.K.tolist(),
            "fx": float(self.K[0, 0]),
            "fy": float(self.K[1, 1]),
            "cx": float(self.K[0, 2]),
            "cy": float(self.K[1, 2]),
            "dist_k1_k2_p1_p2_k3": self.dist.reshape(-1).tolist(),
            "rms_px": self.rms_px,
            "accepted_views": list(self.accepted),
            "rejected_views": list(self.rejected),
            "image_size": list(self.image_size),
            "per_view_rms_px": list(self.per_view_rms_px),
        }


def calibration_poses(config: CalibrationConfig = CalibrationConfig()) -> list[RigidTransform]:
    """``n_views`` camera poses X_WC looking at the board (board frame = W), all corners in view.

    Distances, tilts, azimuths, rolls and aim points are drawn from ``config.seed``; a draw
    that would put a board corner outside the image (with a 12 px margin) is redrawn.
    """
    rng = np.random.default_rng(config.seed)
    K = camera_intrinsics(config.camera)
    W, H = config.camera.width, config.camera.height
    half = config.board.squares * config.board.square_size / 2
    outer = np.array([[sx * half, sy * half, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
    poses = []
    attempts = 0
    while len(poses) < config.n_views:
        attempts += 1
        if attempts > 200 * config.n_views:
            raise ValueError("calibration_poses: could not place the views; widen the ranges")
        d = rng.uniform(config.distance_min, config.distance_max)
        tilt = math.radians(rng.uniform(0.0, config.max_tilt_deg))
        az = rng.uniform(-math.pi, math.pi)
        roll = math.radians(rng.uniform(-config.max_roll_deg, config.max_roll_deg))
        target = np.r_[rng.uniform(-1, 1, 2) * config.max_target_offset, 0.0]
        direction = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az),
                              math.cos(tilt)])
        p = target + d * direction
        up = np.array([math.sin(roll), math.cos(roll), 0.0])
        if abs(np.dot(up, direction)) > 0.95:
            continue
        X_WC = look_at(p, target, up)
        try:
            uv = world_to_pixel(outer, X_WC, K)
        except ValueError:
            continue
        m = 12.0
        inside = (uv[:, 0] > m) & (uv[:, 0] < W - 1 - m) & (uv[:, 1] > m) & (uv[:, 1] < H - 1 - m)
        if np.all(inside):
            poses.append(X_WC)
    return poses


def MakeCalibrationDiagram(config: CalibrationConfig = CalibrationConfig()):
    """Diagram: SceneGraph (board + grey floor) and a camera on a PoseFrame.

    Returns (diagram, sensor, pose_frame). Set the camera pose by fixing the pose frame's
    ``X_WF`` input (an abstract RigidTransform) in its context.
    """
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    AddVtkRenderer(scene_graph, config.camera.renderer_name,
                   params=vtk_params(clear_rgb=BACKGROUND_RGB))
    AddGround(scene_graph, size=20.0, rgb=BACKGROUND_RGB, name="floor")
    # the board sits slightly above the floor so the two never z-fight
    AddCheckerboard(scene_graph, spec=config.board, X_WF=RigidTransform([0, 0, 0.001]))
    frame = builder.AddNamedSystem("camera_pose", PoseFrame(scene_graph=scene_graph,
                                                            name="calibration_camera"))
    builder.Connect(frame.get_output_port(0), scene_graph.get_source_pose_port(frame.source_id))
    sensor = AddEyeInHandCamera(builder, scene_graph, frame.frame_id, config.camera,
                                name="calibration_camera_sensor", X_PC=RigidTransform())
    return builder.Build(), sensor, frame


def render_calibration_views(config: CalibrationConfig = CalibrationConfig()) -> list[np.ndarray]:
    """Renders the ``n_views`` checkerboard views; each an (H, W, 3) RGB uint8 copy."""
    diagram, sensor, frame = MakeCalibrationDiagram(config)
    context = diagram.CreateDefaultContext()
    frame_context = frame.GetMyContextFromRoot(context)
    sensor_context = sensor.GetMyContextFromRoot(context)
    images = []
    for X_WC in calibration_poses(config):
        frame.get_input_port(0).FixValue(frame_context, AbstractValue.Make(X_WC))
        image = sensor.color_image_output_port().Eval(sensor_context)
        images.append(np.array(image.data[:, :, :3], copy=True))
    return images


def calibrate_from_images(images, board: CheckerboardSpec = CheckerboardSpec()
                          ) -> CalibrationResult:
    """findChessboardCorners + cornerSubPix on each image, then calibrateCamera."""
    import cv2

    if len(images) < 3:
        raise ValueError(f"calibrate_from_images needs at least 3 images, got {len(images)}")
    pattern = board.inner_corners
    objp = np.zeros((pattern[0] * pattern[1], 3), np.float32)
    objp[:, :2] = np.mgrid[0:pattern[0], 0:pattern[1]].T.reshape(-1, 2) * board.square_size
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4)
    obj_points, img_points, accepted, rejected = [], [], [], []
    size = None
    for i, rgb in enumerate(images):
        gray = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2GRAY)
        size = (gray.shape[1], gray.shape[0])
        found, corners = cv2.findChessboardCorners(
            gray, pattern, flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not found:
            rejected.append(i)
            continue
        corners = cv2.cornerSubPix(gray, corners, (9, 9), (-1, -1), criteria)
        obj_points.append(objp)
        img_points.append(corners)
        accepted.append(i)
    if len(accepted) < 3:
        raise ValueError(f"only {len(accepted)} views had all corners found; need >= 3")
    # k1, k2 (the thesis's 2 radial coefficients, 5.4.2.1) and p1, p2; k3 fixed at 0
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj_points, img_points, size, None, None,
                                                     flags=cv2.CALIB_FIX_K3)
    per_view = []
    for op, ip, rv, tv in zip(obj_points, img_points, rvecs, tvecs):
        proj, _ = cv2.projectPoints(op, rv, tv, K, dist)
        per_view.append(float(np.sqrt(np.mean(np.sum((proj - ip) ** 2, axis=2)))))
    return CalibrationResult(K=np.asarray(K), dist=np.asarray(dist).reshape(-1), rms_px=float(rms),
                             accepted=tuple(accepted), rejected=tuple(rejected), image_size=size,
                             per_view_rms_px=tuple(per_view), corners=tuple(img_points))


def draw_corners(image_rgb, corners, board: CheckerboardSpec = CheckerboardSpec()) -> np.ndarray:
    import cv2

    bgr = cv2.cvtColor(np.ascontiguousarray(image_rgb[:, :, :3]), cv2.COLOR_RGB2BGR)
    cv2.drawChessboardCorners(bgr, board.inner_corners, corners, True)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def write_calibration(out_dir, result: CalibrationResult, images, config: CalibrationConfig,
                      ) -> dict[str, pathlib.Path]:
    """Writes intrinsics.json (with the true K for comparison), corners.png and a contact sheet."""
    import cv2

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    K_true = camera_intrinsics(config.camera)
    data = result.to_json_dict()
    data["true_K_drake_camera_info"] = K_true.tolist()
    data["relative_error"] = {
        "fx": float(result.K[0, 0] / K_true[0, 0] - 1),
        "fy": float(result.K[1, 1] / K_true[1, 1] - 1),
        "cx": float(result.K[0, 2] / K_true[0, 2] - 1),
        "cy": float(result.K[1, 2] / K_true[1, 2] - 1),
    }
    (out / "intrinsics.json").write_text(json.dumps(data, indent=2))
    first = result.accepted[0]
    corners_png = out / "corners.png"
    cv2.imwrite(str(corners_png),
                cv2.cvtColor(draw_corners(images[first], result.corners[0], config.board),
                             cv2.COLOR_RGB2BGR))
    # contact sheet of all views (Fig 5.11), 5 per row, half size
    thumbs = [cv2.resize(im, (im.shape[1] // 2, im.shape[0] // 2), interpolation=cv2.INTER_AREA)
              for im in images]
    while len(thumbs) % 5:
        thumbs.append(np.zeros_like(thumbs[0]))
    rows = [np.hstack(thumbs[i:i + 5]) for i in range(0, len(thumbs), 5)]
    sheet = out / "views.png"
    cv2.imwrite(str(sheet), cv2.cvtColor(np.vstack(rows), cv2.COLOR_RGB2BGR))
    return {"intrinsics": out / "intrinsics.json", "corners": corners_png, "views": sheet}


def calibrate(config: CalibrationConfig = CalibrationConfig()):
    """Renders the views and calibrates. Returns (CalibrationResult, images)."""
    images = render_calibration_views(config)
    return calibrate_from_images(images, config.board), images


__all__ = [
    "AddCheckerboard",
    "CalibrationConfig",
    "CalibrationResult",
    "MakeCalibrationDiagram",
    "calibrate",
    "calibrate_from_images",
    "CheckerboardSpec",
    "calibration_poses",
    "draw_corners",
    "render_calibration_views",
    "write_calibration",
]

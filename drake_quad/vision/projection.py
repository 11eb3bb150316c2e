"""Image <-> world projection of thesis 5.4.3 (Eq 5.2-5.7) for any camera pose.

World -> image (Eq 5.6, 5.7): x = P X with P = C [R | T], where [R | T] = X_CW (Eq 5.5,
the extrinsics: world point to camera frame), the canonical projection of Eq 5.4 drops the
homogeneous row and the intrinsic matrix C = K maps to pixels (Eq 5.3). Eq 5.2 is the
division by depth. OpenCV's K is the transpose of the thesis's printed C (5.4.2.1).

Image -> world: Eq 5.7 has no unique inverse (5.4.3); it becomes unique once the point is
known to lie on a horizontal plane z_W = h (the cap's top face). The pixel is turned into
a ray d_C = K^-1 [u, v, 1]^T, rotated into W with the full attitude R_WC (the thesis
assumes R = I at hover; we do not), and intersected with the plane.

The same plane seen from the camera (``ground_gate_view``) gives the detector's size gates
their expected cap diameter and the ground's normal in the camera frame.
"""

from __future__ import annotations

import typing

import numpy as np
from pydrake.math import RigidTransform

from drake_quad.vision.detection import expected_cap_diameter_px


def _K(K) -> np.ndarray:
    K = np.asarray(K, dtype=float)
    if K.shape != (3, 3) or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError(f"K must be a 3x3 intrinsic matrix with fx, fy > 0, got {K!r}")
    return K


def world_to_pixel(p_W, X_WC: RigidTransform, K) -> np.ndarray:
    """Pixel (u, v) of the world point(s) p_W, shape (3,) or (N, 3) -> (2,) or (N, 2).

    Raises ValueError for a point at or behind the camera (depth <= 0).
    """
    K = _K(K)
    P = np.atleast_2d(np.asarray(p_W, dtype=float))
    if P.shape[1] != 3:
        raise ValueError(f"p_W must have 3 columns, got shape {P.shape}")
    X_CW = X_WC.inverse()
    # Eq 5.5: camera coordinates (X_e, Y_e, Z_e) = R p_W + T.
    p_C = (X_CW.rotation().matrix() @ P.T).T + X_CW.translation()
    if np.any(p_C[:, 2] <= 0.0):
        raise ValueError("world_to_pixel: a point is at or behind the camera (Z_e <= 0)")
    # Eq 5.2 + 5.4: x_c = X_e / Z_e, y_c = Y_e / Z_e (normalised, f folded into K).
    xy1 = p_C / p_C[:, 2:3]
    # Eq 5.3: [u, v, 1] = C [x_c, y_c, 1].
    uv = (K @ xy1.T).T[:, :2]
    return uv[0] if np.ndim(p_W) == 1 else uv


def projection_matrix(X_WC: RigidTransform, K) -> np.ndarray:
    """The 3x4 camera matrix P = C [R | T] of Eq 5.7 (world homogeneous -> image homogeneous)."""
    K = _K(K)
    X_CW = X_WC.inverse()
    RT = np.hstack([X_CW.rotation().matrix(), X_CW.translation().reshape(3, 1)])  # Eq 5.5
    Pi = np.hstack([np.eye(3), np.zeros((3, 1))])  # Eq 5.4
    return K @ Pi @ np.vstack([RT, [0, 0, 0, 1]])  # Eq 5.6


def pixel_to_ground(uv, X_WC: RigidTransform, K, *, plane_height: float = 0.0) -> np.ndarray:
    """World point on the plane z_W = plane_height seen at pixel uv (undistorted), shape (3,).

    Uses the full camera attitude R_WC. Raises ValueError if the ray is parallel to the
    plane or the plane is behind the camera.
    """
    K = _K(K)
    uv = np.asarray(uv, dtype=float).reshape(-1)
    if uv.shape[0] != 2 or not np.all(np.isfinite(uv)):
        raise ValueError(f"uv must be 2 finite numbers, got {uv!r}")
    if not np.isfinite(plane_height):
        raise ValueError(f"plane_height must be finite, got {plane_height!r}")
    # Inverse of Eq 5.3: normalised image coordinates = ray direction in C.
    d_C = np.linalg.solve(K, np.array([uv[0], uv[1], 1.0]))
    # Inverse of Eq 5.5 (rotation only for a direction): d_W = R_WC d_C.
    d_W = X_WC.rotation().matrix() @ d_C
    p_WC = X_WC.translation()
    if abs(d_W[2]) < 1e-12:
        raise ValueError("pixel_to_ground: the viewing ray is parallel to the plane")
    t = (plane_height - p_WC[2]) / d_W[2]
    if t <= 0.0:
        raise ValueError("pixel_to_ground: the plane is behind the camera along this ray")
    return p_WC + t * d_W


class GroundView(typing.NamedTuple):
    """The ground plane as the size gates see it (``ground_gate_view``)."""

    depth: float  # [m] from the camera to the plane along the optical axis
    expected_diameter_px: float | None  # [px] the cap's diameter along the axis, f d_s / depth
    normal_C: np.ndarray | None  # the ground's unit normal in the camera frame


def ground_gate_view(K, X_WC, plane_height: float, cap_diameter: float = 0.04) -> GroundView:
    """What the size gates know of a cap lying on the ground plane z = ``plane_height``
    [m, world] seen from the camera pose ``X_WC``. The depth along the optical axis is the
    camera's height over the plane over cos of its tilt, -R_WC[2, 2]; the normal is the
    world z axis in C, R_WC[2, :] (a row of a rotation, already unit). The expected
    diameter and the normal are None for a camera at or below the plane (no cap to see),
    the normal also for a camera tilted past |n_z| < 0.1 (the ground nearly edge-on)."""
    R_WC = np.asarray(X_WC.rotation().matrix(), float)
    depth = (float(X_WC.translation()[2]) - plane_height) / max(-R_WC[2, 2], 1e-3)
    if depth <= 0.0:
        return GroundView(depth, None, None)
    expected = expected_cap_diameter_px(K, depth, cap_diameter)
    normal = R_WC[2, :].copy() if abs(R_WC[2, 2]) >= 0.1 else None
    return GroundView(depth, expected, normal)


__all__ = ["GroundView", "ground_gate_view", "pixel_to_ground", "projection_matrix",
           "world_to_pixel"]

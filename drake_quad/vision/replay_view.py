"""Where a Meshcat replay opens: framed on the vehicle instead of the default view.

Meshcat's default camera sits near the world origin at ground level; a mission starts at its
base, which may be far from it, and the 1.3 m vehicle is then a speck off to one side.
``FrameReplayOnVehicle`` puts the camera ``distance`` metres from the vehicle at
``elevation_deg`` above its horizon, looking at it (Meshcat.SetCameraPose, recorded into
``StaticHtml``). Call it before ``StaticHtml()``.
"""

from __future__ import annotations

import math

import numpy as np

from drake_quad.checks.ranges import check_range


def replay_camera_pose(p_W_vehicle, *, distance: float = 5.0, elevation_deg: float = 30.0,
                       azimuth_deg: float = -120.0) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) in W for a view of the point ``p_W_vehicle``."""
    p = np.asarray(p_W_vehicle, float).reshape(-1)
    if p.shape[0] != 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"p_W_vehicle must be 3 finite numbers, got {p_W_vehicle!r}")
    check_range("distance", distance, 0.5, 500.0, unit="m")
    check_range("elevation_deg", elevation_deg, 0.0, 89.0, unit="deg")
    check_range("azimuth_deg", azimuth_deg, -360.0, 360.0, unit="deg")
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    offset = distance * np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a),
                                  math.sin(e)])
    return p + offset, p


def FrameReplayOnVehicle(meshcat, p_W_vehicle, **kwargs) -> None:
    """Points Meshcat's camera at the vehicle (see ``replay_camera_pose`` for the view)."""
    camera, target = replay_camera_pose(p_W_vehicle, **kwargs)
    meshcat.SetCameraPose(camera, target)


__all__ = ["FrameReplayOnVehicle", "replay_camera_pose"]

"""CapsuleVision: camera image -> capsule world position, at the camera rate, only when enabled.

Thesis 5.4.5: at hover the camera is switched on, the cap's centroid is found (5.4.4) and
mapped to world coordinates (5.4.3); the result is the set-point of the position loop.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import (DetectionParams, detect_capsule,
                                         expected_cap_diameter_px)
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.projection import pixel_to_ground
from drake_quad.vision.scene import CapsuleShape, X_WB_from_state

# discrete state layout
_P = slice(0, 3)  # capsule position in W [m]
_VALID = 3  # 1 if the last processed frame had a detection
_T_LAST = 4  # time of the last valid detection [s] (NaN: never)
_FRAMES = 5  # number of frames processed (images evaluated)
_HITS = 6  # number of frames with a (confirmed) detection
_CAND = slice(7, 9)  # last raw detection (x, y) [m]
_RUN = 9  # consecutive raw detections consistent with each other
_CONF = 10  # confidence of the last processed frame (0: no cap)
_N = 11
# The layout for the batch (vision.batch_camera), which holds N of these states.
STATE_SIZE, STATE_POSITION, STATE_VALID, STATE_T_LAST, STATE_FRAMES = _N, _P, _VALID, \
    _T_LAST, _FRAMES


def initial_vision_state() -> np.ndarray:
    """CapsuleVision's initial discrete state: no position, never detected, no frames."""
    init = np.zeros(_N)
    init[_P] = np.nan
    init[_T_LAST] = np.nan
    init[_CAND] = np.nan
    return init


def detection_age(t_last, t):
    """Seconds since the last valid detection at time ``t``; +inf where there has been
    none (``t_last`` NaN). Scalars or (N,) arrays."""
    return np.where(np.isnan(t_last), np.inf, t - t_last)


class CapsuleVision(LeafSystem):
    """Finds the capsule's blue cap in the eye-in-hand image and outputs its world position.

    .. pydrake_system::

        name: CapsuleVision
        input_ports:
        - color_image
        - state
        - enabled (optional)
        output_ports:
        - capsule_position_W
        - valid
        - age
        - confidence

    ``color_image`` is the RgbdSensor's ImageRgba8U; ``state`` the vehicle's 12-state
    (thesis 3.4), giving the camera pose X_WC = X_WB(state) X_BC at capture (the image and
    the state are read in the same update, so they belong to the same instant).
    ``enabled`` (1-vector, > 0.5 = on); disconnected means always enabled.

    A periodic discrete update at ``camera.rate_hz`` runs the detector (5.4.4) and the
    attitude-compensated projection (5.4.3) only when enabled; when disabled the image
    port is not evaluated, so nothing is rendered, and the outputs hold.

    ``capsule_position_W``: the capsule's base centre (x, y, ground_height), from the cap
    centroid projected onto the plane z = ground_height + cap top height (an upright
    capsule on the ground). ``valid``: 1 if the last processed frame contained the cap,
    else 0 (the position then keeps the last valid value). ``age``: seconds since the last
    valid detection, +inf if there has been none. ``confidence``: the detector's confidence
    in the last processed frame (0 when it said "no cap" or the frame was not confirmed).

    Field gates (beyond the thesis): the detector gets the cap's expected diameter in
    pixels at the current height (``size_gate``); a detection counts only once
    ``confirm_frames`` consecutive frames agree within ``0.05 m + 0.03 h`` on the ground
    (temporal consistency: one stray blue blob never becomes a set-point). ``effects``
    (ImageEffects) degrades each rendered frame first (exposure, noise, lens distortion,
    motion blur from ``state``'s velocities; the noise is seeded by ``seed`` and the frame
    count); the detector then undistorts with the same coefficients. ``burial_depth`` [m]
    lowers the plane the cap is projected on (the expected depth of the impact model).
    """

    def __init__(self, *, camera: HandCameraConfig = HandCameraConfig(), K=None, dist=None,
                 detection: DetectionParams = DetectionParams(),
                 capsule: CapsuleShape = CapsuleShape(), ground_height: float = 0.0,
                 effects: ImageEffects | None = None, seed: int = 0,
                 size_gate: bool = True, confirm_frames: int = 2,
                 burial_depth: float = 0.0):
        super().__init__()
        if not math.isfinite(ground_height):
            raise ValueError(f"ground_height must be finite, got {ground_height!r}")
        if not (isinstance(confirm_frames, int) and 1 <= confirm_frames <= 10):
            raise ValueError(f"confirm_frames must be an int in [1, 10], got {confirm_frames!r}")
        if not (0.0 <= burial_depth < capsule.cap_top_height):
            raise ValueError(f"burial_depth must be in [0, {capsule.cap_top_height}) m, got "
                             f"{burial_depth!r}")
        self._camera = camera
        self._K = camera_intrinsics(camera) if K is None else np.asarray(K, dtype=float)
        if self._K.shape != (3, 3):
            raise ValueError(f"K must be 3x3, got shape {self._K.shape}")
        self._dist = None if dist is None else np.asarray(dist, dtype=float)
        self._effects = effects
        if effects is not None and effects.dist is not None:
            self._dist = effects.dist_array
        self._seed = int(seed)
        self._size_gate = bool(size_gate)
        self._confirm = int(confirm_frames)
        self._cap_diameter = capsule.cap_diameter
        self._detection_params = detection
        self._ground_height = float(ground_height)
        self._plane_height = float(ground_height) + capsule.cap_top_height - burial_depth
        self._X_BC = camera.X_BC

        self._image_port = self.DeclareAbstractInputPort(
            "color_image", AbstractValue.Make(ImageRgba8U()))
        self._state_port = self.DeclareVectorInputPort("state", 12)
        self._enabled_port = self.DeclareVectorInputPort("enabled", 1)

        self._xd = self.DeclareDiscreteState(initial_vision_state())
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / camera.rate_hz, 0.0, self._update)

        xd = {self.xd_ticket()}
        self.DeclareVectorOutputPort("capsule_position_W", 3, self._calc_position,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid, prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("age", 1, self._calc_age,
                                     prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})
        self.DeclareVectorOutputPort(
            "confidence", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._xd).value()[_CONF]),
            prerequisites_of_calc=xd)

    # -- events ----------------------------------------------------------------------------
    def _enabled(self, context) -> bool:
        if not self._enabled_port.HasValue(context):
            return True
        return bool(self._enabled_port.Eval(context)[0] > 0.5)

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._xd).CopyToVector()
        if not self._enabled(context):
            discrete_state.get_mutable_vector(self._xd).SetFromVector(x)
            return EventStatus.DidNothing()
        image = self._image_port.Eval(context)  # renders here, and only here
        state = self._state_port.Eval(context)
        X_WC = X_WB_from_state(state) @ self._X_BC
        x[_FRAMES] += 1
        rgb = image.data  # aliases Drake's cache: read only (the effects return a new array)
        if self._effects is not None:
            rng = np.random.default_rng([self._seed, int(x[_FRAMES])])
            blur = image_motion_px(state, self._X_BC, self._K, self._effects.exposure_time,
                                   ground_height=self._ground_height)
            rgb = apply_image_effects(rgb, self._effects, rng, K=self._K, blur_px=blur)
        expected = None
        depth = (X_WC.translation()[2] - self._plane_height) / max(
            -X_WC.rotation().matrix()[2, 2], 1e-3)
        if self._size_gate and depth > 0.0:
            expected = expected_cap_diameter_px(self._K, depth, self._cap_diameter)
        det = detect_capsule(rgb, self._K, self._dist, self._detection_params,
                             expected_diameter_px=expected)
        p_W = None
        if det is not None:
            try:
                p_W = pixel_to_ground(det.centroid_px, X_WC, self._K,
                                      plane_height=self._plane_height)
            except ValueError:
                p_W = None  # ray misses the plane (camera above the horizon): no fix
        confirmed = False
        if p_W is None:
            x[_RUN] = 0.0
        else:
            gate = 0.05 + 0.03 * max(depth, 0.0)
            near = (x[_RUN] > 0 and np.hypot(*(p_W[:2] - x[_CAND])) <= gate)
            x[_RUN] = x[_RUN] + 1.0 if near else 1.0
            x[_CAND] = p_W[:2]
            confirmed = x[_RUN] >= self._confirm
        x[_CONF] = det.confidence if confirmed else 0.0
        if not confirmed:
            x[_VALID] = 0.0
        else:
            x[_P] = [p_W[0], p_W[1], self._ground_height]
            x[_VALID] = 1.0
            x[_T_LAST] = context.get_time()
            x[_HITS] += 1
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x)
        return EventStatus.Succeeded()

    # -- outputs ---------------------------------------------------------------------------
    def _calc_position(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._xd).value()[_P])

    def _calc_valid(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._xd).value()[_VALID])

    def _calc_age(self, context, output):
        t_last = context.get_discrete_state(self._xd).value()[_T_LAST]
        output.SetAtIndex(0, float(detection_age(t_last, context.get_time())))

    # -- diagnostics -----------------------------------------------------------------------
    def frames_processed(self, context) -> int:
        """Number of images this system has evaluated (each one a render)."""
        return int(context.get_discrete_state(self._xd).value()[_FRAMES])

    def detections(self, context) -> int:
        return int(context.get_discrete_state(self._xd).value()[_HITS])

    @staticmethod
    def AddToBuilder(builder, *, sensor, state_port, enabled_port=None,
                     name: str = "capsule_vision", **kwargs) -> "CapsuleVision":
        """Adds CapsuleVision, wiring sensor's colour image, the vehicle state and ``enabled``."""
        system = builder.AddNamedSystem(name, CapsuleVision(**kwargs))
        builder.Connect(sensor.color_image_output_port(), system.GetInputPort("color_image"))
        builder.Connect(state_port, system.GetInputPort("state"))
        if enabled_port is not None:
            builder.Connect(enabled_port, system.GetInputPort("enabled"))
        return system


def detect_at_altitude(image_rgb, altitude: float, *, camera: HandCameraConfig = HandCameraConfig(),
                       capsule: CapsuleShape = CapsuleShape(), dist=None,
                       detection: DetectionParams = DetectionParams()):
    """``detect_capsule`` with the size gate CapsuleVision uses, for a level camera on a
    vehicle at body ``altitude`` [m] (e.g. to annotate saved mission frames)."""
    K = camera_intrinsics(camera)
    depth = altitude + camera.p_BC[2] - capsule.cap_top_height
    expected = expected_cap_diameter_px(K, depth, capsule.cap_diameter) if depth > 0.0 else None
    return detect_capsule(image_rgb, K, dist, detection, expected_diameter_px=expected)


__all__ = ["CapsuleVision", "STATE_FRAMES", "STATE_POSITION", "STATE_SIZE", "STATE_T_LAST",
           "STATE_VALID", "detect_at_altitude", "detection_age", "initial_vision_state"]

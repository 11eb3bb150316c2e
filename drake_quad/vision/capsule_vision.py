"""CapsuleVision: camera image -> capsule world position, at the camera rate, only when enabled.

Thesis 5.4.5: at hover the camera is switched on, the cap's centroid is found (5.4.4) and
mapped to world coordinates (5.4.3); the result is the set-point of the position loop.

One system serves one mission or a batch of ``n`` (drake_quad.plants.width): each sample
has its own image input (its own camera on its own scene) and its own detector state;
vector ports are component-major (entry i of sample j at i n + j), so at n = 1 every port
is the single mission's.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from drake_quad.plants.width import FROZEN_PORT, check_width, frozen_mask
from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import (DetectionParams, detect_capsule,
                                         expected_cap_diameter_px)
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.projection import ground_gate_view, pixel_to_ground
from drake_quad.vision.capsule_geometry import CapsuleShape
from drake_quad.vision.scene import X_WB_from_state, per_sample

# discrete state layout (rows; at width n row r of sample j is entry r n + j)
_P = slice(0, 3)  # capsule position in W [m]
_VALID = 3  # 1 if the last processed frame had a detection
_T_LAST = 4  # time of the last valid detection [s] (NaN: never)
_FRAMES = 5  # number of frames processed (images evaluated)
_HITS = 6  # number of frames with a (confirmed) detection
_CAND = slice(7, 9)  # last raw detection (x, y) [m]
_RUN = 9  # consecutive raw detections consistent with each other
_CONF = 10  # confidence of the last processed frame (0: no cap)
_N = 11


def initial_vision_state() -> np.ndarray:
    """One sample's initial detector state: no position, never detected, no frames."""
    init = np.zeros(_N)
    init[_P] = np.nan
    init[_T_LAST] = np.nan
    init[_CAND] = np.nan
    return init


def detection_age(t_last, t):
    """Seconds since the last valid detection at time ``t``; +inf where there has been
    none (``t_last`` NaN). Scalars or (n,) arrays."""
    return np.where(np.isnan(t_last), np.inf, t - t_last)


class CapsuleVision(LeafSystem):
    """Finds the capsule's blue cap in the eye-in-hand image and outputs its world position.

    .. pydrake_system::

        name: CapsuleVision
        input_ports:
        - color_image
        - state
        - enabled (optional)
        - frozen (optional)
        output_ports:
        - capsule_position_W
        - valid
        - age
        - confidence

    ``color_image`` is the RgbdSensor's ImageRgba8U; ``state`` the vehicle's 12-state
    (thesis 3.4), giving the camera pose X_WC = X_WB(state) X_BC at capture (the image and
    the state are read in the same update, so they belong to the same instant).
    ``enabled`` (1-vector, > 0.5 = on); disconnected means always enabled. ``frozen``
    (1-vector, > 0.5: the sample has ended, drake_quad.plants.width); disconnected means
    never frozen.

    A periodic discrete update at ``camera.rate_hz`` runs the detector (5.4.4) and the
    attitude-compensated projection (5.4.3) only when enabled and not frozen; otherwise
    the image port is not evaluated, so nothing is rendered, and the outputs hold.

    ``capsule_position_W``: the capsule's base centre (x, y, ground_height), from the cap
    centroid projected onto the plane z = ground_height + cap top height (an upright
    capsule on the ground). ``valid``: 1 if the last processed frame contained the cap,
    else 0 (the position then keeps the last valid value). ``age``: seconds since the last
    valid detection, +inf if there has been none. ``confidence``: the detector's confidence
    in the last processed frame (0 when it said "no cap" or the frame was not confirmed).

    Width ``n`` (default 1): n samples side by side, each with its own image input
    (``color_image_0`` ... ``color_image_{n-1}``; at n = 1 just ``color_image``, see
    :meth:`color_image_input_port`), so each sample's camera renders its own scene.
    ``state`` has 12 n entries, ``enabled`` and ``frozen`` n, the outputs 3 n, n, n, n,
    the discrete state 11 n, all component-major (module doc); only the enabled, unfrozen
    samples' images are evaluated at a tick. A sample's outputs are exactly those the
    width-1 system gives it alone. ``seed``, ``effects`` and ``burial_depth`` are one value
    for every sample or a sequence of n (each sample's scene); the rest is shared.

    Field gates (beyond the thesis): the detector gets the cap's expected diameter in
    pixels at the current height (``size_gate``) and the ground's normal in the camera frame
    (the perspective of the tilted camera, detection.local_expected_diameter_px); a detection counts only once
    ``confirm_frames`` consecutive frames agree within ``0.05 m + 0.03 h`` on the ground
    (temporal consistency: one stray blue blob never becomes a set-point). ``effects``
    (ImageEffects) degrades each rendered frame first (exposure, noise, lens distortion,
    motion blur from ``state``'s velocities; the noise is seeded by ``seed`` and the frame
    count; with ``effects.vehicle_shadow``, the vehicle's shadow drawn from ``state``, for a
    scene whose renderer leaves the vehicle out); the detector then undistorts with the
    same coefficients. ``burial_depth`` [m]
    lowers the plane the cap is projected on (the expected depth of the impact model).
    """

    def __init__(self, *, n: int = 1, camera: HandCameraConfig = HandCameraConfig(), K=None,
                 dist=None, detection: DetectionParams = DetectionParams(),
                 capsule: CapsuleShape = CapsuleShape(), ground_height: float = 0.0,
                 effects=None, seed=0, size_gate: bool = True, confirm_frames: int = 2,
                 burial_depth=0.0):
        super().__init__()
        self._n = n = check_width(n, "CapsuleVision")
        if not math.isfinite(ground_height):
            raise ValueError(f"ground_height must be finite, got {ground_height!r}")
        if not (isinstance(confirm_frames, int) and 1 <= confirm_frames <= 10):
            raise ValueError(f"confirm_frames must be an int in [1, 10], got {confirm_frames!r}")
        effects = per_sample(effects, n, "CapsuleVision.effects",
                             lambda v: v is None or isinstance(v, ImageEffects))
        seeds = per_sample(seed, n, "CapsuleVision.seed", lambda v: isinstance(v, Integral))
        depths = per_sample(burial_depth, n, "CapsuleVision.burial_depth",
                            lambda v: isinstance(v, Real))
        for d in depths:
            if not (0.0 <= d < capsule.cap_top_height):
                raise ValueError(f"burial_depth must be in [0, {capsule.cap_top_height}) m, "
                                 f"got {d!r}")
        self._camera = camera
        self._K = camera_intrinsics(camera) if K is None else np.asarray(K, dtype=float)
        if self._K.shape != (3, 3):
            raise ValueError(f"K must be 3x3, got shape {self._K.shape}")
        dist = None if dist is None else np.asarray(dist, dtype=float)
        self._effects = effects
        self._dist = [e.dist_array if e is not None and e.dist is not None else dist
                      for e in effects]
        self._seed = [int(s) for s in seeds]
        self._size_gate = bool(size_gate)
        self._confirm = int(confirm_frames)
        self._cap_diameter = capsule.cap_diameter
        self._detection_params = detection
        self._ground_height = float(ground_height)
        self._plane_height = [float(ground_height) + capsule.cap_top_height - float(d)
                              for d in depths]
        self._X_BC = camera.X_BC

        names = ["color_image"] if n == 1 else [f"color_image_{j}" for j in range(n)]
        self._image_ports = [self.DeclareAbstractInputPort(
            name, AbstractValue.Make(ImageRgba8U())) for name in names]
        self._state_port = self.DeclareVectorInputPort("state", 12 * n)
        self._enabled_port = self.DeclareVectorInputPort("enabled", n)
        self._frozen_port = self.DeclareVectorInputPort(FROZEN_PORT, n)

        self._xd = self.DeclareDiscreteState(
            np.repeat(initial_vision_state(), n))  # row r of sample j at r n + j
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / camera.rate_hz, 0.0, self._update)

        xd = {self.xd_ticket()}
        self.DeclareVectorOutputPort("capsule_position_W", 3 * n, self._calc_position,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("valid", n, self._calc_row(_VALID),
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("age", n, self._calc_age,
                                     prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})
        self.DeclareVectorOutputPort("confidence", n, self._calc_row(_CONF),
                                     prerequisites_of_calc=xd)

    @property
    def n(self) -> int:
        """The width (number of samples)."""
        return self._n

    def color_image_input_port(self, j: int = 0):
        """Sample ``j``'s image input (``color_image`` at n = 1)."""
        return self._image_ports[self._check_sample(j)]

    def _check_sample(self, j) -> int:
        if not (isinstance(j, Integral) and 0 <= j < self._n):
            raise ValueError(f"sample index j = {j!r}; allowed: 0 <= j < {self._n}")
        return int(j)

    def _rows(self, r: int) -> slice:
        """Row ``r`` of every sample in the component-major discrete state."""
        return slice(r * self._n, (r + 1) * self._n)

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._xd).value()

    # -- events ----------------------------------------------------------------------------
    def _rendering(self, context) -> np.ndarray:
        """Indices of the samples whose camera renders at this tick (enabled, unfrozen)."""
        n = self._n
        on = (np.ones(n, dtype=bool) if not self._enabled_port.HasValue(context)
              else self._enabled_port.Eval(context) > 0.5)
        return np.flatnonzero(on & ~frozen_mask(self._frozen_port, context, n))

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._xd).CopyToVector()
        on = self._rendering(context)
        if on.size == 0:
            discrete_state.get_mutable_vector(self._xd).SetFromVector(x)
            return EventStatus.DidNothing()
        n, t = self._n, context.get_time()
        if n == 1:
            image = self._image_ports[0].Eval(context)  # renders here, and only here
            self._step(x, image, self._state_port.Eval(context), t, 0)
        else:
            X = x.reshape(_N, n)
            S = self._state_port.Eval(context).reshape(12, n)
            for j in on:
                image = self._image_ports[j].Eval(context)  # renders sample j's scene
                col = X[:, j].copy()
                self._step(col, image, S[:, j].copy(), t, j)
                X[:, j] = col
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x)
        return EventStatus.Succeeded()

    def _step(self, x, image, state, t: float, j: int) -> None:
        """Sample ``j``'s detector update on its state ``x`` (11, changed in place) from its
        ``image`` and vehicle ``state`` (12) at time ``t``."""
        plane = self._plane_height[j]
        X_WB = X_WB_from_state(state)
        X_WC = X_WB @ self._X_BC
        x[_FRAMES] += 1
        rgb = image.data  # aliases Drake's cache: read only (the effects return a new array)
        effects = self._effects[j]
        if effects is not None:
            rng = np.random.default_rng([self._seed[j], int(x[_FRAMES])])
            blur = image_motion_px(state, self._X_BC, self._K, effects.exposure_time,
                                   ground_height=self._ground_height)
            shadow = None
            if effects.vehicle_shadow is not None:
                size = self._camera.width, self._camera.height
                shadow = effects.vehicle_shadow.mask(X_WB, X_WC, self._K, *size)
            rgb = apply_image_effects(rgb, effects, rng, K=self._K, blur_px=blur,
                                      shadow=shadow)
        depth, expected, normal = ground_gate_view(self._K, X_WC, plane, self._cap_diameter)
        if not self._size_gate:
            expected = normal = None
        det = detect_capsule(rgb, self._K, self._dist[j], self._detection_params,
                             expected_diameter_px=expected, ground_normal_camera=normal)
        p_W = None
        if det is not None:
            try:
                p_W = pixel_to_ground(det.centroid_px, X_WC, self._K, plane_height=plane)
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
            x[_T_LAST] = t
            x[_HITS] += 1

    # -- outputs ---------------------------------------------------------------------------
    def _calc_position(self, context, output):
        output.SetFromVector(self._x(context)[0:3 * self._n])  # rows 0-2: x, y, z

    def _calc_row(self, r: int):
        """The calc of an output that is row ``r`` of the state (a float at n = 1)."""
        if self._n == 1:
            return lambda c, o: o.SetAtIndex(0, self._x(c)[r])
        return lambda c, o: o.SetFromVector(self._x(c)[self._rows(r)])

    def _calc_age(self, context, output):
        t = context.get_time()
        if self._n == 1:
            t_last = float(self._x(context)[_T_LAST])
            output.SetAtIndex(0, math.inf if math.isnan(t_last) else t - t_last)
        else:
            output.SetFromVector(detection_age(self._x(context)[self._rows(_T_LAST)], t))

    # -- diagnostics -----------------------------------------------------------------------
    def frames_processed(self, context, j: int = 0) -> int:
        """Number of images sample ``j`` has evaluated (each one a render)."""
        return int(self._x(context)[_FRAMES * self._n + self._check_sample(j)])

    def detections(self, context, j: int = 0) -> int:
        """Number of sample ``j``'s frames with a confirmed detection."""
        return int(self._x(context)[_HITS * self._n + self._check_sample(j)])

    @staticmethod
    def AddToBuilder(builder, *, sensor, state_port, enabled_port=None, frozen_port=None,
                     name: str = "capsule_vision", **kwargs) -> "CapsuleVision":
        """Adds CapsuleVision, wiring the sensor's colour image, the vehicle state,
        ``enabled`` and ``frozen`` (None: left disconnected). ``sensor``: one RgbdSensor,
        or a sequence of one per sample (the width n is its length)."""
        sensors = list(sensor) if isinstance(sensor, (list, tuple)) else [sensor]
        system = builder.AddNamedSystem(name, CapsuleVision(n=len(sensors), **kwargs))
        for j, s in enumerate(sensors):
            builder.Connect(s.color_image_output_port(), system.color_image_input_port(j))
        builder.Connect(state_port, system.GetInputPort("state"))
        if enabled_port is not None:
            builder.Connect(enabled_port, system.GetInputPort("enabled"))
        if frozen_port is not None:
            builder.Connect(frozen_port, system.GetInputPort(FROZEN_PORT))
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


__all__ = ["CapsuleVision", "detect_at_altitude", "detection_age", "initial_vision_state"]

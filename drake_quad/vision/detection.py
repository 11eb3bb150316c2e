"""Sensor-cap detection: the image-processing algorithm of thesis 5.4.4.1 with OpenCV.

Steps (5.4.4.1): obtain the image -> remove distortion and Gaussian-filter -> colour
segmentation in HSV -> thresholding and connected components -> blob analysis (area,
roundness) -> cap detection -> centroid (x_a, y_a) and image centre (x_b, y_b) -> the
vector between them.

Design choices (documented in the README's thesis-to-code table):

* Search, then refine. Connected components are found on the full-resolution HSV mask
  of the raw image (cheap); the chosen blob's region is then Gaussian-blurred, segmented
  again and its centroid taken from saturation-weighted moments (sub-pixel). This keeps a
  512x512 frame well under 3 ms.
* Blur. sigma = 5 px (thesis 5.4.4.2) is the upper limit; it is reduced to half the blob's
  own radius, because a 5 px blur erases a cap 3.5 px across (the cap seen from 5 m). The
  thesis chose sigma for its own image scale; the purpose (noise removal) is kept.
* Distortion. For a point feature, undistorting the centroid (cv2.undistortPoints) is
  equivalent to undistorting the whole image first and far cheaper; ``debug=True`` also
  returns the undistorted image for the figures.
* No cap -> None. A blob must pass the hue window, minimum saturation/value, minimum area
  and minimum roundness; otherwise nothing is returned (never a guess).
* Gates for a cluttered field (beyond the thesis). Given the cap's expected diameter in
  pixels (``expected_cap_diameter_px``: f d_s / Z for the 0.04 m cap at the current height),
  a blob whose equivalent diameter sqrt(4 A / pi) is outside [size_ratio_min,
  size_ratio_max] times it is not the cap (tarps, lids, balls, boxes, puddles); a blob
  touching the image border may be a cut-off larger object and is refused; the confidence
  is roundness x mean saturation x a size score exp(-ln(ratio)^2 / (2 0.35^2)), and a best
  blob below ``min_confidence`` gives None.
* Shape gates (beyond the thesis), on the blob's cap coverage alpha (drake_quad.vision.
  cap_gates: per pixel the red+green the cap's pure blue hides and the blue it adds, against
  a ring of background around the blob; the capsule's grey body and its shadow fail one of
  the two), D = sqrt(4 sum(alpha) / pi) [px]:

  - size: sum(alpha) over the cap's expected area at the blob (``local_expected_diameter_px``:
    the lens's local scale and, given the ground's normal, the tilted camera's perspective,
    +-12 % in area at the image's edge for a 5 deg tilt) in [0.5, 1.2];
  - axis ratio of alpha^2 >= 0.78 - 0.5 / D under 14 px (a 12:7 rectangle 0.58; from 14 px
    the outline refuses rectangles, and the gate would refuse a cap tilted beyond ~ 38 deg);
  - cornerness, the 4-fold harmonic of the isotropised alpha^2 (any ellipse 0, any
    rectangle 3/7), <= 0.12 + 0.5 / D from 5 px (below, the pixel grid's own 4-fold
    pattern reads as much);
  - circularity (isotropised: any ellipse 1, any rectangle 0.79) of the outline alpha = 1/2
    (smoothed by 0.5 px, upsampled bilinearly to ~ 48 px across) >= 0.975 - 0.35 / D, its
    solidity >= 0.93 - 0.1 / D (a ring of inner radius half the outer: 0.75).

  Among the blobs that pass, the cap is the best axis ratio x circularity x size score.
  The thresholds come from rendered campaign frames (the realistic field, three seeds,
  196-211 caps and 528-558 cap-blue plates in view per altitude: rectangles 12:7 of 1, 1.5
  and 2.5 times the cap's area, a square and half-discs, strips, rings; the plates lie on
  the ground, 0.12 m below the cap's top, so they read (Z_cap / Z_ground)^2 = 0.48 of
  their area at 0.5 m, 0.88 at 2 m, 0.95 at 5 m). Lowest of the cap / highest of the plates:
  circularity 0.985 / 0.885 at 0.5 m (66 px), 0.980 / 0.899 at 1 m (23 px), 0.964 / 0.966
  at 2 m (10 px), 0.950 / 0.975 at 3 m (6.4 px); solidity 0.95-0.98 / the rings' 0.77-0.87
  at 0.5-3 m; highest cornerness of the cap 0.05, 0.09, 0.15, 0.19 at 0.5, 1, 2, 3 m against
  the square's lowest 0.30, 0.37, 0.24, 0.11 (5th percentile 0.19 at 3 m); highest coverage
  area of the cap 1.02, 1.09, 1.18, 1.19 (its 5 mm blue side seen obliquely) against the 1.5x
  plates' lowest 0.48 (their depth), 1.01, 1.09, 0.91. At 5 m (3.7 px) no shape is
  resolved: the pixel grid alone makes an upright disc read 4 x 3 pixels (axis ratio 0.73)
  or 3 x 3 (1.0) by where its centre falls, a 12:7 rectangle of the cap's area 4 x 2 (0.45)
  to 4 x 3 (0.73), and a disc's pixel count runs 9 to 12 for its 10.7 px of area; there the
  cap's and the plates' coverage areas (cap up to 1.29, the 1.5x plates from 0.82), axis
  ratios (cap from 0.64, the rectangle up to 0.77) and outlines (cap's circularity from
  0.88, the plates' up to 0.98) overlap, and the gates trade misses against false reports
  (the vision campaign's table gives both).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.checks.ranges import check_bool, check_int, check_range
from drake_quad.vision.cap_gates import (RING_OUTER_PX, blue_coverage, coverage_moments,
                                         coverage_outline, outline_measures)


@dataclasses.dataclass(frozen=True)
class DetectionParams:
    """Thresholds of the blue-cap detector. OpenCV HSV: H in [0, 180), S and V in [0, 255]."""

    hue_min: int = 100  # OpenCV H units (= 200 deg); cap hue is 120 (240 deg, thesis 5.4.4)
    hue_max: int = 135  # OpenCV H units (= 270 deg); blue mixed with soil drifts to magenta
    sat_min: int = 100  # of 255 (39 %): pure blue is 255; soil ~ 115 but hue ~ 33 deg
    val_min: int = 40  # of 255: rejects near-black shading
    blur_sigma_px: float = 5.0  # px, Gaussian blur (thesis 5.4.4.2), upper limit
    blur_sigma_per_radius: float = 0.5  # sigma <= this x blob radius (so small caps survive)
    min_area_px: int = 4  # px, smallest accepted blob (the cap at 5 m is ~ 10 px)
    max_area_fraction: float = 0.25  # of the image: larger blue regions are not the cap
    min_roundness: float = 0.45  # minor/major axis ratio of the binary blob (disc = 1), coarse
    # The gates below are taken on the blob's cap coverage (drake_quad.vision.cap_gates); D
    # is its equivalent diameter sqrt(4 sum(alpha) / pi) [px]. Each threshold's reason is the
    # measured spread of the cap against the cap-blue plates (module docstring).
    min_soft_roundness: float = 0.78  # alpha^2-weighted axis ratio >= this - slack / D
    soft_roundness_slack_px: float = 0.5  # px: 0.65 at 3.7 px, 0.73 at 10 px (12:7: 0.58)
    # px: from this D up, the outline's circularity refuses a rectangle (<= 0.91 at 23 px
    # against 0.96) and the axis ratio gate is off: it would refuse caps tilted beyond ~ 38 deg
    soft_roundness_max_diameter_px: float = 14.0
    max_cornerness: float = 0.12  # the coverage's 4-fold harmonic <= this + slack / D
    cornerness_slack_px: float = 0.5  # px: 0.2 at 6.4 px, 0.17 at 10 px (rectangle 3/7)
    cornerness_min_diameter_px: float = 5.0  # px: below, the pixel grid's own 4-fold pattern
    #                                          reads as much (the cap at 3.7 px: up to 0.34)
    min_circularity: float = 0.975  # of the upsampled coverage outline, >= this - slack / D
    circularity_slack_px: float = 0.35  # px: 0.88 at 3.7 px, 0.94 at 10 px (square 0.79)
    min_solidity: float = 0.93  # upsampled outline / its convex hull, >= this - slack / D
    solidity_slack_px: float = 0.1  # px (a ring of inner / outer radius 1/2: 0.75)
    size_ratio_min: float = 0.5  # binary equivalent diameter / expected cap diameter, coarse
    size_ratio_max: float = 1.7  # coarse upper gate on the binary blob (mixed rim pixels count)
    soft_area_ratio_min: float = 0.5  # sum(alpha) / expected cap area (burial, tilt: < 1)
    soft_area_ratio_max: float = 1.2  # the cap <= 1.19 at 0.5-3 m (its 5 mm blue side seen
    #                                   obliquely); the 1.5x plates >= 1.14 at 2 m, 0.94 at 3 m
    reject_border: bool = True  # a blob touching the image border is not trusted
    min_confidence: float = 0.2  # below it: "no cap"

    def __post_init__(self):
        check_int("DetectionParams.hue_min", self.hue_min, 0, 178)
        check_int("DetectionParams.hue_max", self.hue_max, self.hue_min + 1, 179)
        check_int("DetectionParams.sat_min", self.sat_min, 0, 255)
        check_int("DetectionParams.val_min", self.val_min, 0, 255)
        check_range("DetectionParams.blur_sigma_px", self.blur_sigma_px, 0.0, 50.0, unit="px")
        check_range("DetectionParams.blur_sigma_per_radius", self.blur_sigma_per_radius, 0.0,
                    10.0, lo_open=True)
        check_int("DetectionParams.min_area_px", self.min_area_px, 1, 100000, unit="px")
        check_range("DetectionParams.max_area_fraction", self.max_area_fraction, 0.0, 1.0,
                    lo_open=True)
        for f in ("min_roundness", "min_soft_roundness", "min_circularity", "min_solidity"):
            check_range(f"DetectionParams.{f}", getattr(self, f), 0.0, 1.0)
        check_range("DetectionParams.max_cornerness", self.max_cornerness, 0.0, 1.0)
        check_range("DetectionParams.cornerness_min_diameter_px",
                    self.cornerness_min_diameter_px, 0.0, math.inf, unit="px")
        for f in ("soft_roundness_slack_px", "cornerness_slack_px", "circularity_slack_px",
                  "solidity_slack_px"):
            check_range(f"DetectionParams.{f}", getattr(self, f), 0.0, 10.0, unit="px")
        check_range("DetectionParams.soft_roundness_max_diameter_px",
                    self.soft_roundness_max_diameter_px, 0.0, math.inf, unit="px")
        check_range("DetectionParams.size_ratio_min", self.size_ratio_min, 0.05, 1.0,
                    hi_open=True)
        check_range("DetectionParams.size_ratio_max", self.size_ratio_max, 1.0, 20.0,
                    lo_open=True)
        check_range("DetectionParams.soft_area_ratio_min", self.soft_area_ratio_min, 0.0, 1.0,
                    hi_open=True)
        check_range("DetectionParams.soft_area_ratio_max", self.soft_area_ratio_max, 1.0,
                    400.0, lo_open=True)
        check_bool("DetectionParams.reject_border", self.reject_border)
        check_range("DetectionParams.min_confidence", self.min_confidence, 0.0, 1.0,
                    hi_open=True)


SIZE_SCORE_SIGMA = 0.35  # width of the size score in ln(ratio) (ratio 1.42 -> 0.61)


def size_score(area_px: float, expected_diameter_px: float | None) -> float:
    """exp(-ln(r)^2 / (2 0.35^2)) with r = sqrt(4 A / pi) / expected; 1 if nothing expected."""
    if expected_diameter_px is None:
        return 1.0
    r = np.sqrt(4.0 * area_px / np.pi) / expected_diameter_px
    return float(np.exp(-np.log(r) ** 2 / (2.0 * SIZE_SCORE_SIGMA**2)))


def expected_cap_diameter_px(K, height_above_cap: float, cap_diameter: float = 0.04) -> float:
    """f d_s / Z: the cap's diameter in pixels seen from ``height_above_cap`` [m] along the
    optical axis (pinhole, Eq 5.2), f the mean of K's focal lengths."""
    check_range("height_above_cap", height_above_cap, 0.0, math.inf, lo_open=True, unit="m")
    K = np.asarray(K, float)
    return float(0.5 * (K[0, 0] + K[1, 1]) * cap_diameter / height_above_cap)


@dataclasses.dataclass(frozen=True)
class Detection:
    """One detected cap. Pixel coordinates follow OpenCV: (u right, v down), pixel centres at
    integers; ``centroid_px`` is undistorted when distortion coefficients were given."""

    centroid_px: tuple[float, float]  # (u, v) px, sub-pixel (x_a, y_a of 5.4.4.1)
    area_px: float  # px, pixels of the cap's blob in the raw (unblurred) segmentation
    roundness: float  # minor/major axis ratio of the blurred blob, 1 for a disc seen head-on
    confidence: float  # in [0, 1]: roundness x mean saturation x size score (heuristic)
    vector_from_centre_px: tuple[float, float]  # (u - c_x, v - c_y), 5.4.4.1 last step
    blur_sigma_px: float  # px, the blur actually applied
    stages: dict | None = None  # intermediate images when debug=True (RGB uint8 / masks)


def _cv2():
    """OpenCV, single-threaded: the detector's calls on a 512x512 frame or a small ROI take
    well under a millisecond each, and OpenCV's worker threads only contend with the other
    processes of a loaded machine (campaign workers), where a call then waits for a
    descheduled worker. Process-wide (cv2.setNumThreads)."""
    import cv2

    if cv2.getNumThreads() != 1:
        cv2.setNumThreads(1)
    return cv2


def _hsv_mask(hsv, p: DetectionParams):
    import cv2

    return cv2.inRange(hsv, (p.hue_min, p.sat_min, p.val_min), (p.hue_max, 255, 255))


def _roundness(mu20, mu02, mu11) -> float:
    tr = mu20 + mu02
    det_term = np.sqrt(max((mu20 - mu02) ** 2 + 4.0 * mu11**2, 0.0))
    lam_max = 0.5 * (tr + det_term)
    lam_min = 0.5 * (tr - det_term)
    if lam_max <= 0.0:
        return 0.0
    return float(np.sqrt(max(lam_min, 0.0) / lam_max))


def local_expected_diameter_px(expected_diameter_px: float, uv, K, dist=None,
                               ground_normal_camera=None) -> float:
    """The cap's expected diameter [px] at the (distorted) pixel ``uv``, from its value
    along the optical axis (f d_s / Z): times sqrt(1 / det J) of the undistortion map J
    at uv (``dist``: the lens shrinks an image towards its edges), and, with the ground's
    unit normal n in the camera frame, times |n . (x / f_x, y / f_y, 1)|^(3/2) / |n_z| at
    the undistorted pixel (x, y from the principal point): a disc on the ground images to
    f^2 A |n . r|^3 / (h^2 cos^3 a) (r the unit ray at angle a from the axis, h the
    camera's height over the ground) against f^2 A n_z^2 / h^2 along the axis."""
    K = np.asarray(K, float)
    u, v = float(uv[0]), float(uv[1])
    scale = 1.0
    if dist is not None:
        cv2 = _cv2()
        pts = np.array([[[u, v], [u + 1.0, v], [u, v + 1.0]]], np.float64)
        q = cv2.undistortPoints(pts, K, np.asarray(dist, float), P=K).reshape(3, 2)
        det = (q[1, 0] - q[0, 0]) * (q[2, 1] - q[0, 1]) - (q[2, 0] - q[0, 0]) * (q[1, 1] - q[0, 1])
        scale = 1.0 / math.sqrt(max(det, 1e-6))
        u, v = float(q[0, 0]), float(q[0, 1])
    if ground_normal_camera is not None:
        n = ground_normal_camera
        x, y = (u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1]
        scale *= abs(n[0] * x + n[1] * y + n[2]) ** 1.5 / abs(n[2])
    return expected_diameter_px * scale


def _passes_size_and_roundness(area_px, roundness, cornerness, p: DetectionParams,
                               expected_diameter_px) -> bool:
    """The coverage size gate (with an expected diameter), roundness and cornerness gates."""
    if area_px <= 0.0:
        return False
    d = math.sqrt(4.0 * area_px / math.pi)
    if expected_diameter_px is not None:
        ratio = area_px / (0.25 * math.pi * expected_diameter_px**2)
        if not p.soft_area_ratio_min <= ratio <= p.soft_area_ratio_max:
            return False
    if d >= p.cornerness_min_diameter_px and (
            cornerness > p.max_cornerness + p.cornerness_slack_px / d):
        return False
    return (d >= p.soft_roundness_max_diameter_px
            or roundness >= p.min_soft_roundness - p.soft_roundness_slack_px / d)


def _passes_outline(area_px, circularity, solidity, p: DetectionParams) -> bool:
    """The circularity and solidity gates of ``p`` on the upsampled coverage outline."""
    d = math.sqrt(4.0 * area_px / math.pi)
    return (circularity >= p.min_circularity - p.circularity_slack_px / d
            and solidity >= p.min_solidity - p.solidity_slack_px / d)


def _as_rgb(image) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.dtype != np.uint8:
        raise ValueError(
            f"image_rgb must be an (H, W, 3) RGB or (H, W, 4) RGBA uint8 array, got shape "
            f"{img.shape} dtype {img.dtype}"
        )
    return img[:, :, :3]


def detect_capsule(image_rgb, K=None, dist=None, params: DetectionParams = DetectionParams(),
                   *, expected_diameter_px: float | None = None, ground_normal_camera=None,
                   debug: bool = False) -> Detection | None:
    """Finds the blue cap in an RGB(A) uint8 image; None if there is none.

    ``K`` (3x3) gives the image centre (c_x, c_y) for the vector and is needed with ``dist``
    (OpenCV distortion coefficients) to undistort the centroid. Without K the centre is
    ((W-1)/2, (H-1)/2). ``expected_diameter_px`` (``expected_cap_diameter_px``) turns the
    size gate on; it is the cap's diameter at the plane it lies on, along the optical axis
    (f d_s / Z). At a blob away from the image centre the gates expect it scaled
    (``local_expected_diameter_px``) by the lens distortion's local magnification (with
    ``dist``) and, given ``ground_normal_camera`` (the unit normal of the ground in the
    camera frame, R_CW [0, 0, 1]), by the perspective of a tilted camera. OpenCV runs
    single-threaded (``_cv2``).
    """
    cv2 = _cv2()

    rgb = _as_rgb(image_rgb)
    H, W = rgb.shape[:2]
    if K is not None:
        K = np.asarray(K, dtype=float)
        if K.shape != (3, 3):
            raise ValueError(f"K must be 3x3, got shape {K.shape}")
        cx, cy = K[0, 2], K[1, 2]
    else:
        cx, cy = (W - 1) / 2.0, (H - 1) / 2.0
    if dist is not None and K is None:
        raise ValueError("dist given without K: undistortion needs the intrinsic matrix")
    if expected_diameter_px is not None:
        check_range("expected_diameter_px", expected_diameter_px, 0.0, math.inf,
                    lo_open=True, unit="px")
    if ground_normal_camera is not None:
        n_C = np.asarray(ground_normal_camera, float).reshape(-1)
        if n_C.shape != (3,) or not abs(np.linalg.norm(n_C) - 1.0) < 1e-6 or abs(n_C[2]) < 0.1:
            raise ValueError(f"ground_normal_camera must be a unit 3-vector with |z| >= 0.1 "
                             f"(the ground seen by the camera), got {ground_normal_camera!r}")
        if K is None or expected_diameter_px is None:
            raise ValueError("ground_normal_camera needs K and expected_diameter_px")
        ground_normal_camera = n_C
    p = params
    stages = {} if debug else None

    # 1. Segmentation of the raw frame for the blob search (thresholding + components).
    img = np.asarray(image_rgb)
    # one conversion for a contiguous RGB frame (RGB -> HSV, OpenCV's H in [0, 180))
    rgb3 = (cv2.cvtColor(img, cv2.COLOR_RGBA2RGB) if img.shape[2] == 4
            else np.ascontiguousarray(img))
    hsv = cv2.cvtColor(rgb3, cv2.COLOR_RGB2HSV)
    mask = _hsv_mask(hsv, p)
    # components only inside the bounding box of all candidate pixels (usually tiny)
    bx, by, bw, bh = cv2.boundingRect(mask)
    if debug:
        stages["image"] = rgb.copy()
        stages["search_mask"] = mask.copy()
        if dist is not None:
            stages["undistorted"] = cv2.undistort(rgb, K, np.asarray(dist, float))
    if bw == 0 or bh == 0:
        if debug:
            _debug_fill(stages, rgb, mask, None)
        return None
    n, labels_b, stats, _ = cv2.connectedComponentsWithStats(
        np.ascontiguousarray(mask[by:by + bh, bx:bx + bw]), connectivity=8)
    stats = stats.copy()
    stats[:, cv2.CC_STAT_LEFT] += bx
    stats[:, cv2.CC_STAT_TOP] += by

    # 2. Blob analysis: area, size, border (vectorised over the components: a noisy field
    #    frame has hundreds of 1-3 px specks), then roundness (second moments) per survivor.
    max_area = p.max_area_fraction * H * W
    area_all = stats[:, cv2.CC_STAT_AREA]
    left, top = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    right = left + stats[:, cv2.CC_STAT_WIDTH]
    bottom = top + stats[:, cv2.CC_STAT_HEIGHT]
    ok = (area_all >= p.min_area_px) & (area_all <= max_area)
    ok[0] = False  # the background label
    if p.reject_border:
        ok &= (left > 0) & (top > 0) & (right < W) & (bottom < H)
    if expected_diameter_px is not None:
        ratio = np.sqrt(4.0 * area_all / np.pi) / expected_diameter_px
        ok &= (ratio >= p.size_ratio_min) & (ratio <= p.size_ratio_max)
    best, best_score = None, -1.0
    pad = RING_OUTER_PX + 1
    for i in np.flatnonzero(ok):
        area = int(area_all[i])
        x0, y0, w, h = (int(left[i]), int(top[i]), int(stats[i, cv2.CC_STAT_WIDTH]),
                        int(stats[i, cv2.CC_STAT_HEIGHT]))
        comp = (labels_b[y0 - by:y0 - by + h, x0 - bx:x0 - bx + w] == i).astype(np.uint8)
        m = cv2.moments(comp, binaryImage=True)
        r = _roundness(m["mu20"], m["mu02"], m["mu11"]) if area >= 3 else 0.0
        if r < p.min_roundness:
            continue
        # the gates on the cap coverage of a window around the blob (cap_gates)
        xa, ya = max(x0 - pad, 0), max(y0 - pad, 0)
        xb, yb = min(x0 + w + pad, W), min(y0 + h + pad, H)
        blob = np.zeros((yb - ya, xb - xa), np.uint8)
        blob[y0 - ya:y0 - ya + h, x0 - xa:x0 - xa + w] = comp
        alpha = blue_coverage(rgb3[ya:yb, xa:xb], blob)
        soft_area, soft_round, corners = coverage_moments(alpha)
        expected = expected_diameter_px
        if expected is not None and (dist is not None or ground_normal_camera is not None):
            expected = local_expected_diameter_px(
                expected, (x0 + m["m10"] / m["m00"], y0 + m["m01"] / m["m00"]), K, dist,
                ground_normal_camera)
        if not _passes_size_and_roundness(soft_area, soft_round, corners, p, expected):
            continue
        circularity, solidity = coverage_outline(alpha, soft_area)
        if not _passes_outline(soft_area, circularity, solidity, p):
            continue
        score = (soft_area * soft_round if expected is None
                 else soft_round * circularity * size_score(soft_area, expected))
        if score > best_score:
            best, best_score = (i, area, x0, y0, w, h), score
    if best is None:
        if debug:
            _debug_fill(stages, rgb, mask, None)
        return None

    # 3. Gaussian blur of the blob's region (sigma <= 5 px, 5.4.4.2), re-segment, centroid.
    i, area, x0, y0, w, h = best
    radius = np.sqrt(area / np.pi)
    sigma = min(p.blur_sigma_px, p.blur_sigma_per_radius * radius)
    pad = int(np.ceil(3 * sigma)) + 3
    xa, ya = max(x0 - pad, 0), max(y0 - pad, 0)
    xb, yb = min(x0 + w + pad, W), min(y0 + h + pad, H)
    crop = rgb3[ya:yb, xa:xb]
    if sigma > 0.1:
        crop_blur = cv2.GaussianBlur(crop, (0, 0), sigmaX=sigma, sigmaY=sigma,
                                     borderType=cv2.BORDER_REPLICATE)
    else:
        crop_blur = crop
    hsv_c = cv2.cvtColor(np.ascontiguousarray(crop_blur), cv2.COLOR_RGB2HSV)
    mask_c = _hsv_mask(hsv_c, p)
    nc, lab_c, _, _ = cv2.connectedComponentsWithStats(mask_c, connectivity=8)
    # keep the component under the raw blob's centroid (or the largest overlap with it)
    raw_c = np.zeros(lab_c.shape, dtype=bool)
    raw_c[y0 - ya:y0 - ya + h, x0 - xa:x0 - xa + w] = (
        labels_b[y0 - by:y0 - by + h, x0 - bx:x0 - bx + w] == i)
    overlap = np.bincount(lab_c[raw_c], minlength=nc)
    overlap[0] = 0
    if overlap.max() == 0:
        if debug:
            _debug_fill(stages, rgb, mask, None)
        return None
    keep = lab_c == int(np.argmax(overlap))
    # value-weighted moments: sub-pixel, symmetric for a blurred disc, and the dim,
    # obliquely lit side of the cap counts less than its bright top face
    sat = hsv_c[:, :, 1].astype(np.float32)
    val = hsv_c[:, :, 2].astype(np.float32)
    wgt = np.where(keep, val - (p.val_min - 1), 0.0).astype(np.float32)
    mw = cv2.moments(wgt, binaryImage=False)
    if mw["m00"] <= 0.0:
        return None
    u = xa + mw["m10"] / mw["m00"]
    v = ya + mw["m01"] / mw["m00"]
    mb = cv2.moments(keep.astype(np.uint8), binaryImage=True)
    roundness = _roundness(mb["mu20"], mb["mu02"], mb["mu11"])
    if roundness < p.min_roundness or mb["m00"] < p.min_area_px:
        if debug:
            _debug_fill(stages, rgb, mask, None)
        return None
    mean_sat = float(sat[keep].mean()) / 255.0
    confidence = float(np.clip(roundness * mean_sat * size_score(area, expected_diameter_px),
                               0.0, 1.0))
    if confidence < p.min_confidence:
        if debug:
            _debug_fill(stages, rgb, mask, None)
        return None

    # 4. Remove distortion at the feature (equivalent to undistorting the image first).
    if dist is not None:
        pts = cv2.undistortPoints(np.array([[[u, v]]], dtype=np.float64), K,
                                  np.asarray(dist, dtype=float), P=K)
        u, v = float(pts[0, 0, 0]), float(pts[0, 0, 1])

    if debug:
        blurred_full = cv2.GaussianBlur(rgb3, (0, 0), sigmaX=max(sigma, 0.1))
        hsv_full = cv2.cvtColor(blurred_full, cv2.COLOR_RGB2HSV)
        mask_full = _hsv_mask(hsv_full, p)
        stages["blurred"] = blurred_full.copy()  # RGB
        stages["hsv"] = hsv_full
        seg = blurred_full.copy()
        seg[mask_full == 0] = 0
        stages["segmented"] = seg
        stages["binary"] = mask_full
        stages["crop_box"] = (xa, ya, xb, yb)
    return Detection(
        centroid_px=(float(u), float(v)),
        area_px=float(area),
        roundness=roundness,
        confidence=confidence,
        vector_from_centre_px=(float(u - cx), float(v - cy)),
        blur_sigma_px=float(sigma),
        stages=stages,
    )


def _debug_fill(stages, rgb, mask, _):
    import cv2

    blurred = cv2.GaussianBlur(rgb, (0, 0), sigmaX=5.0)
    stages["blurred"] = blurred
    seg = blurred.copy()
    seg[mask == 0] = 0
    stages["segmented"] = seg
    stages["binary"] = mask


def draw_detection(image_rgb, detection: Detection | None, K=None) -> np.ndarray:
    """RGB copy of the image with the image centre, the centroid and the vector drawn (Fig 5.20)."""
    import cv2

    rgb = np.ascontiguousarray(_as_rgb(image_rgb).copy())
    H, W = rgb.shape[:2]
    cx, cy = ((K[0][2], K[1][2]) if K is not None else ((W - 1) / 2, (H - 1) / 2))
    c = (int(round(cx)), int(round(cy)))
    cv2.drawMarker(rgb, c, (255, 255, 255), cv2.MARKER_CROSS, 20, 1)
    if detection is not None:
        u, v = detection.centroid_px
        q = (int(round(u)), int(round(v)))
        r = max(4, int(round(np.sqrt(detection.area_px / np.pi))) + 3)
        cv2.circle(rgb, q, r, (255, 255, 0), 1, cv2.LINE_AA)
        cv2.arrowedLine(rgb, c, q, (255, 0, 255), 1, cv2.LINE_AA, tipLength=0.05)
    return rgb


__all__ = ["Detection", "DetectionParams", "detect_capsule", "draw_detection",
           "expected_cap_diameter_px", "local_expected_diameter_px", "outline_measures",
           "size_score"]

"""The cap's soft (grey-level) blob measures: what the detector's gates test.

The renderer samples each pixel at its centre (no anti-aliasing), so a blob a few pixels
across has a staircase outline whose binary area, axis ratio and circularity depend on
where the pixel grid falls; the lens remap and motion blur then mix the cap's blue with
what lies next to it. The gates are taken on the cap's *coverage* instead: per pixel, the
fraction of the pixel's light that comes from the cap's blue,

    alpha = clip(min(1 - (R + G) / (R + G)_bg, (B - k (R + G)) / (0.25 e_ref)), 0, 1),
    k = max(B_bg / (R + G)_bg, 0.55),

with the background (..)_bg the median over a ring 2-4 px outside the blob and e_ref the
blue excess B - k (R + G) of the blob's brightest pixels (its 90th percentile). The cap's
blue has R = G = 0 (thesis 5.4.4: R = 0, G = 0, B = 255), so a pixel of which a fraction
alpha is cap and the rest background hides alpha of the background's red+green whatever
the cap's shading (the first term: the cap in the vehicle's shadow counts whole); the
second term asks that the pixel also add blue, at least a quarter of the cap's brightest
per unit alpha. That keeps the capsule's own surroundings out: its shadow darkens red,
green and blue alike (no blue excess), and its grey body (B / (R + G) = 0.57 / 1.10 = 0.52,
hence k >= 0.55 rather than the soil's ~ 0.32) is brighter in red+green than the soil where
it is lit and adds no excess where it is dark. Rim pixels covered under ~ 15 % fail the
second term, so sum(alpha) reads the cap's area up to ~ 15 % low at 4 px (a perimeter
effect, the same for the plates); blur and the lens remap move light between pixels and
keep its sum.

From alpha (``soft_measures``):

* area: sum of alpha [px];
* roundness: the minor/major axis ratio of the alpha^2-weighted second moments (the square
  weighs the cap's pure pixels over the mixed ones at its rim, where a grey body or a
  shadow touches it);
* cornerness: the 4-fold harmonic |sum w z^4| / sum w |z|^4 of w = alpha^2 at the
  positions z that make its second moments isotropic (``coverage_moments``): 0 for any
  ellipse, 3/7 for any rectangle; from sums over alpha, it sees a square's corners where
  its outline is a few pixels (a 6.6 px square >= 0.19 in 95 % of frames, the cap
  6.4 px across <= 0.19);
* circularity and solidity (``outline_measures``) of the outline alpha = 1/2 of alpha
  smoothed by a Gaussian of OUTLINE_SIGMA_PX and upsampled bilinearly by
  ``upsample_factor`` (4 below 12 px across): the staircase of a point-sampled disc becomes
  a smooth curve, also in a render without blur or lens remap (a disc 4 px across there
  reads >= 0.90 and 0.93): a disc 23 px across reads >= 0.98, a rectangle or a half-disc of
  that size <= 0.9 (10 px across: >= 0.96 against up to 0.97).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

RING_INNER_PX = 2  # [px] alpha is taken this far out; the background ring starts beyond
RING_OUTER_PX = 4  # [px] ... and ends here (enough soil pixels for a median)
EREF_PERCENTILE = 90.0  # [%] of the blob's blue excess taken as a pure cap pixel's
BLUE_FLOOR = 0.25  # [-] of e_ref: a covered pixel adds at least this much blue per unit alpha
GREY_BLUE_PER_RG = 0.55  # [-] B / (R + G) of a grey surface (the capsule body: 0.52)
OUTLINE_SIGMA_PX = 0.5  # [px] alpha is smoothed so before the outline is drawn
UPSAMPLED_DIAMETER_PX = 48.0  # [px] the outline is upsampled until about this many across


@dataclasses.dataclass(frozen=True)
class SoftMeasures:
    """A blob's coverage measures (see the module docstring); pixel units."""

    area_px: float  # sum of the coverage alpha [px]
    roundness: float  # minor/major axis ratio of the alpha^2-weighted moments (disc 1)
    cornerness: float  # 4-fold harmonic of the isotropised alpha^2 (ellipse 0, rectangle 3/7)
    circularity: float  # 4 pi A / P^2 of the upsampled outline, isotropised (disc 1)
    solidity: float  # upsampled outline's pixels / its convex hull's (ring 1 - (r/R)^2)
    centroid_px: tuple[float, float]  # (u, v) alpha-weighted, in the window's pixels


def upsample_factor(diameter_px: float) -> int:
    """1 to 4: the outline is measured about UPSAMPLED_DIAMETER_PX across."""
    return int(min(4, max(1, math.ceil(UPSAMPLED_DIAMETER_PX / max(diameter_px, 1.0)))))


def _order_stat(values, q: float) -> float:
    """The value of rank round(q (n - 1)) of a 1-D array (a quantile without interpolation)."""
    k = int(round(q * (values.size - 1)))
    return float(np.partition(values, k)[k])


def blue_coverage(window_rgb, blob) -> np.ndarray:
    """alpha (float32, the window's shape) of the cap's blue in an RGB window around one
    blob (``blob``: uint8, nonzero on the blob's segmented pixels, the window's shape);
    zero beyond RING_INNER_PX of the blob. The window must reach RING_OUTER_PX past it."""
    import cv2

    w = np.asarray(window_rgb, np.float32)
    b = np.ascontiguousarray(blob, np.uint8)
    k3 = np.ones((3, 3), np.uint8)
    near = cv2.dilate(b, k3, iterations=RING_INNER_PX) > 0
    ring = (cv2.dilate(b, k3, iterations=RING_OUTER_PX) > 0) & ~near
    rg = w[..., 0] + w[..., 1]
    blue = w[..., 2]
    if ring.any():
        bg_rg, bg_b = _order_stat(rg[ring], 0.5), _order_stat(blue[ring], 0.5)
    else:  # a blob filling its window: no background to compare with
        bg_rg, bg_b = float(rg.max()), 0.0
    bg_rg = max(bg_rg, 1.0)
    excess = blue - max(bg_b / bg_rg, GREY_BLUE_PER_RG) * rg
    inside = b > 0
    e_ref = max(_order_stat(excess[inside], EREF_PERCENTILE / 100.0) if inside.any()
                else 0.0, 1.0)
    alpha = np.minimum(1.0 - rg / bg_rg, excess / (BLUE_FLOOR * e_ref))
    np.clip(alpha, 0.0, 1.0, out=alpha)
    alpha[~near] = 0.0
    return alpha.astype(np.float32)


def outline_measures(blob) -> tuple[float, float]:
    """(circularity, solidity) of one 8-connected blob (uint8 image, nonzero inside).

    circularity: 4 pi A / P^2 of its convex hull (the polygon through its outermost boundary
    pixels: a noisy dent does not lengthen it) after the linear map that makes the blob's
    second moments isotropic. A disc seen at any tilt or obliquity is an ellipse, which that
    map turns back into a disc: 1; any rectangle becomes a square: pi / 4 = 0.79; a
    half-disc 0.85. solidity: its pixels over the pixels of that hull: 1 for a convex shape,
    1 - (r_i / r_o)^2 for a ring."""
    import cv2

    b = np.ascontiguousarray(blob, dtype=np.uint8)
    contours, _ = cv2.findContours(b, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return 0.0, 0.0
    hull = cv2.convexHull(np.vstack(contours))
    filled = np.zeros_like(b)
    cv2.fillConvexPoly(filled, hull, 1)
    solidity = cv2.countNonZero(b) / max(cv2.countNonZero(filled), 1)
    m = cv2.moments(b, binaryImage=True)
    cov = np.array([[m["mu20"], m["mu11"]], [m["mu11"], m["mu02"]]]) / max(m["m00"], 1.0)
    w, v = np.linalg.eigh(cov)
    if len(hull) < 3 or w[0] <= 1e-9:
        return 0.0, float(solidity)
    # hull vertices in the blob's principal axes, each axis scaled by 1 / its sigma
    p = (hull.reshape(-1, 2) - (m["m10"] / m["m00"], m["m01"] / m["m00"])) @ v / np.sqrt(w)
    q = np.roll(p, -1, axis=0)
    area = 0.5 * abs(float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1])))
    perimeter = float(np.sum(np.hypot(*(q - p).T)))
    circularity = 4.0 * math.pi * area / perimeter**2 if perimeter > 0 else 0.0
    return float(circularity), float(solidity)


def _roundness(mu20, mu02, mu11) -> float:
    tr = mu20 + mu02
    d = math.sqrt(max((mu20 - mu02) ** 2 + 4.0 * mu11**2, 0.0))
    hi, lo = 0.5 * (tr + d), 0.5 * (tr - d)
    return math.sqrt(max(lo, 0.0) / hi) if hi > 0.0 else 0.0


def coverage_moments(alpha) -> tuple[float, float, float]:
    """(area [px], roundness, cornerness) of a coverage ``alpha``: sum(alpha); the
    minor/major axis ratio of the alpha^2-weighted second moments; and the 4-fold harmonic
    |sum w z^4| / sum w |z|^4 (w = alpha^2, z the pixel's position in the map that makes
    those second moments isotropic, as a complex number): 0 for any ellipse (a disc at any
    tilt), 3/7 for any rectangle (the unit square's integrals of Re z^4 = x^4 - 6 x^2 y^2
    + y^4 and of |z|^4 are -16/15 and 112/45)."""
    import cv2

    a = np.ascontiguousarray(alpha, np.float32)
    area = float(cv2.sumElems(a)[0])
    if area <= 0.0:
        return 0.0, 0.0, 0.0
    w = a * a
    m2 = cv2.moments(w)
    roundness = _roundness(m2["mu20"], m2["mu02"], m2["mu11"])
    cov = np.array([[m2["mu20"], m2["mu11"]], [m2["mu11"], m2["mu02"]]]) / m2["m00"]
    lam, vec = np.linalg.eigh(cov)
    if lam[0] <= 1e-9:
        return area, roundness, 1.0
    ys, xs = np.nonzero(w)
    p = (np.stack([xs - m2["m10"] / m2["m00"], ys - m2["m01"] / m2["m00"]], axis=1) @ vec
         / np.sqrt(lam))
    z2 = (p[:, 0] + 1j * p[:, 1]) ** 2
    wi = w[ys, xs]
    cornerness = float(abs(np.sum(wi * z2 * z2)) / max(np.sum(wi * np.abs(z2) ** 2), 1e-12))
    return area, roundness, cornerness


def coverage_outline(alpha, area_px: float) -> tuple[float, float]:
    """(circularity, solidity) of the outline alpha = 1/2 of ``alpha`` upsampled bilinearly
    (``upsample_factor`` of the blob's equivalent diameter), its largest component's."""
    import cv2

    a = cv2.GaussianBlur(np.ascontiguousarray(alpha, np.float32), (0, 0), OUTLINE_SIGMA_PX)
    f = upsample_factor(math.sqrt(4.0 * max(area_px, 0.0) / math.pi))
    up = a if f == 1 else cv2.resize(a, None, fx=f, fy=f, interpolation=cv2.INTER_LINEAR)
    outline = (up >= 0.5).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(outline, connectivity=8)
    if n <= 1:
        return 0.0, 0.0
    j = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return outline_measures((labels == j).astype(np.uint8))


def soft_measures(alpha) -> SoftMeasures:
    """All coverage measures of ``alpha`` (``blue_coverage``) for one blob."""
    import cv2

    area, roundness, cornerness = coverage_moments(alpha)
    if area <= 0.0:
        return SoftMeasures(0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0))
    m = cv2.moments(np.ascontiguousarray(alpha, np.float32))
    circularity, solidity = coverage_outline(alpha, area)
    return SoftMeasures(area, roundness, cornerness, circularity, solidity,
                        (m["m10"] / m["m00"], m["m01"] / m["m00"]))


__all__ = ["SoftMeasures", "blue_coverage", "coverage_moments", "coverage_outline",
           "outline_measures", "soft_measures", "upsample_factor"]

"""The survey field the camera sees: a typed, seeded configuration and its random draws.

``FieldConfig`` is a YAML-loadable dataclass (the ``field`` section of a mission scenario
and of ``drake-quad vision-campaign``); ``validate_field`` checks it and names the full
field path. ``realistic: false`` keeps the flat scene (plain soil, a camera headlight, no
image effects). What the realistic scene contains (drake_quad.vision.terrain builds it,
drake_quad.vision.optics degrades the images):

* ground: procedurally generated soil, grass and gravel textures (``diffuse_map`` PNGs on
  tiled ground meshes), stones (half-buried lumpy low-poly meshes) and grass tufts as
  geometry;
* a sun (directional light, random elevation and azimuth) casting shadows (RenderEngineVtk
  shadow map) and a dimmer, unshadowed sky light at 55 deg elevation opposite it;
  ``renderer: gl`` draws the same scene and lights with RenderEngineGl, which has no
  shadows: only the vehicle's (an image effect, vision.vehicle_shadow) remains;
* blue decoys that differ from the cap in shape or size (tarps, bottles, boxes, balls,
  bucket lids, puddles);
* the capsule at a burial depth and tilt drawn from the impact energy (``burial_pose``);
* per image: exposure variation, read and shot noise, motion blur from the vehicle's
  velocity during the exposure and the lens distortion of the calibration model
  (OpenCV k1, k2, p1, p2, k3, thesis 5.4.2.1).

(No ``from __future__ import annotations``: yaml_load_typed reads the hints.)
"""

import dataclasses as dc
import math

import numpy as np

from drake_quad.checks.ranges import (check_bool, check_int, check_interval, check_range,
                                     check_vector)
from drake_quad.vision.camera import RENDERERS


@dc.dataclass(kw_only=True)
class FieldConfig:
    """The survey field: ground, clutter, light, image effects, burial (units per field)."""
    # false: the flat scene of thesis 5.4 (plain soil, headlight, ideal images).
    realistic: bool = True
    # Seed of the layout, textures, sun, burial and image noise.
    seed: int = 0
    # Fractions of soil, grass and gravel ground tiles (each >= 0, sum > 0).
    texture_mix: list[float] = dc.field(default_factory=lambda: [0.5, 0.3, 0.2])
    # [m] side of one texture tile on the ground.
    tile_size: float = 2.0
    # [px] texture resolution per tile side.
    texture_px: int = 1024
    # The ground's kinds drawn at the tile corners and blended across the tiles along
    # noise-bent edges (no straight seam; one texture per corner pattern, about 30 on a
    # mission's field); false: one kind per tile (3 textures, straight seams between tiles).
    ground_blend: bool = True
    # [m] margin of the textured ground around the sites (beyond it: plain soil, Meshcat
    # only; the camera at 10 m sees 5.8 m from its axis).
    textured_margin: float = 8.0
    # [m] radius around each site with stones, tufts and decoys.
    clutter_radius: float = 5.0
    # [1/m^2] stones per square metre within the clutter radius.
    stone_density: float = 0.5
    # [1/m^2] grass tufts per square metre within the clutter radius.
    tuft_density: float = 0.5
    # Blue decoys per site (shapes and sizes other than the cap's).
    decoys_per_site: int = 6
    # [m] clear radius around a cap site (no clutter lies on the capsule).
    keep_out_radius: float = 0.5
    # [deg] sun elevation range [min, max] above the horizon.
    sun_elevation: list[float] = dc.field(default_factory=lambda: [25.0, 80.0])
    # [deg] sun azimuth range [min, max] (0 = from +x, 90 = from +y).
    sun_azimuth: list[float] = dc.field(default_factory=lambda: [-180.0, 180.0])
    # [-] sun intensity (RenderEngineVtk light intensity).
    sun_intensity: float = 0.85
    # [-] sky intensity (one light at 55 deg elevation opposite the sun).
    sky_intensity: float = 0.4
    # The camera's render engine: "vtk" (RenderEngineVtk, headless EGL, the sun's shadows)
    # or "gl" (RenderEngineGl: GLX, an Xvfb server is started when DISPLAY is unset; no
    # shadows of the scene, the vehicle's shadow is still drawn as an image effect).
    renderer: str = "vtk"
    # The sun's shadows (RenderEngineVtkParams.cast_shadows; the sky light casts none; with
    # renderer "gl" the vehicle's alone).
    shadows: bool = True
    # [px] shadow map size (RenderEngineVtkParams.shadow_map_size).
    shadow_map_size: int = 1024
    # [-] exposure gain range [min, max] per image (1 = nominal, >1 saturates highlights).
    exposure_gain: list[float] = dc.field(default_factory=lambda: [0.75, 1.35])
    # [DN] read-noise sigma (8-bit digital numbers).
    read_noise: float = 2.0
    # [DN^0.5] shot-noise factor: sigma = shot_noise sqrt(signal in DN).
    shot_noise: float = 0.4
    # [s] exposure time; motion blur is the image motion during it.
    exposure_time: float = 0.008
    # Lens distortion (OpenCV k1, k2, p1, p2, k3, the calibration's model, 5.4.2.1).
    lens_distortion: list[float] = dc.field(
        default_factory=lambda: [-0.06, 0.015, 0.0, 0.0, 0.0])
    # [Pa] soil penetration resistance range [min, max] (loose to firm topsoil).
    soil_resistance: list[float] = dc.field(default_factory=lambda: [1.0e5, 1.0e6])
    # [deg] tilt scale of a capsule that barely penetrates (less when deeper).
    max_tilt: float = 15.0


def _num(path, v, lo, hi, *, integer=False, unit=""):
    if integer:
        check_int(path, v, lo, hi, unit=unit)
    else:
        check_range(path, v, lo, hi, unit=unit)


def _listed(v):
    return list(v) if isinstance(v, tuple) else v


def _pair(path, v, lo, hi, unit=""):
    check_interval(path, _listed(v), lo, hi, unit=unit)


def validate_field(f: FieldConfig, path: str = "field") -> None:
    """Raises ValueError naming the first bad field as ``path.name`` with its allowed range."""
    if not isinstance(f, FieldConfig):
        raise ValueError(f"{path} must be a FieldConfig, got {type(f).__name__}")
    check_bool(f"{path}.realistic", f.realistic)
    if f.renderer not in RENDERERS:
        raise ValueError(f"{path}.renderer = {f.renderer!r}; allowed: "
                         f"{', '.join(repr(r) for r in RENDERERS)}")
    check_bool(f"{path}.shadows", f.shadows)
    check_bool(f"{path}.ground_blend", f.ground_blend)
    _num(f"{path}.seed", f.seed, 0, 2**31 - 1, integer=True)
    check_vector(f"{path}.texture_mix", _listed(f.texture_mix), 3, 0.0, 1.0,
                 names=("soil", "grass", "gravel"))
    if sum(f.texture_mix) <= 0.0:
        raise ValueError(f"{path}.texture_mix = {f.texture_mix!r}; the sum must be > 0")
    _num(f"{path}.tile_size", f.tile_size, 0.5, 50.0, unit="m")
    _num(f"{path}.texture_px", f.texture_px, 64, 4096, integer=True, unit="px")
    _num(f"{path}.textured_margin", f.textured_margin, 1.0, 200.0, unit="m")
    _num(f"{path}.clutter_radius", f.clutter_radius, 0.5, 50.0, unit="m")
    _num(f"{path}.stone_density", f.stone_density, 0.0, 20.0, unit="1/m^2")
    _num(f"{path}.tuft_density", f.tuft_density, 0.0, 20.0, unit="1/m^2")
    _num(f"{path}.decoys_per_site", f.decoys_per_site, 0, 100, integer=True)
    _num(f"{path}.keep_out_radius", f.keep_out_radius, 0.05, 10.0, unit="m")
    if f.keep_out_radius >= f.clutter_radius:
        raise ValueError(f"{path}.keep_out_radius = {f.keep_out_radius!r}; must be below "
                         f"{path}.clutter_radius = {f.clutter_radius!r}")
    _pair(f"{path}.sun_elevation", f.sun_elevation, 5.0, 90.0, unit="deg")
    _pair(f"{path}.sun_azimuth", f.sun_azimuth, -360.0, 360.0, unit="deg")
    _num(f"{path}.sun_intensity", f.sun_intensity, 0.0, 5.0)
    _num(f"{path}.sky_intensity", f.sky_intensity, 0.0, 5.0)
    if f.sun_intensity + f.sky_intensity <= 0.0:
        raise ValueError(f"{path}.sun_intensity + sky_intensity must be > 0 (a lit scene)")
    _num(f"{path}.shadow_map_size", f.shadow_map_size, 64, 8192, integer=True, unit="px")
    _pair(f"{path}.exposure_gain", f.exposure_gain, 0.1, 5.0)
    _num(f"{path}.read_noise", f.read_noise, 0.0, 50.0, unit="DN")
    _num(f"{path}.shot_noise", f.shot_noise, 0.0, 5.0, unit="DN^0.5")
    _num(f"{path}.exposure_time", f.exposure_time, 0.0, 0.1, unit="s")
    check_vector(f"{path}.lens_distortion", _listed(f.lens_distortion), 5, -1.0, 1.0,
                 names=("k1", "k2", "p1", "p2", "k3"))
    _pair(f"{path}.soil_resistance", f.soil_resistance, 1.0e3, 1.0e8, unit="Pa")
    _num(f"{path}.max_tilt", f.max_tilt, 0.0, 60.0, unit="deg")


def flat_field() -> FieldConfig:
    """The flat scene of thesis 5.4 (``realistic: false``)."""
    return FieldConfig(realistic=False)


@dc.dataclass(frozen=True)
class Sun:
    """One draw of the sun: elevation and azimuth [deg]; ``direction_W`` is the light's
    travel direction (from the sun towards the ground)."""

    elevation_deg: float
    azimuth_deg: float

    @property
    def direction_W(self) -> np.ndarray:
        e, a = math.radians(self.elevation_deg), math.radians(self.azimuth_deg)
        return -np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def draw_sun(f: FieldConfig, rng: np.random.Generator) -> Sun:
    """Sun elevation uniform in sin(elevation) between the limits (uniform over the sky
    band), azimuth uniform."""
    s0, s1 = (math.sin(math.radians(e)) for e in f.sun_elevation)
    e = math.degrees(math.asin(rng.uniform(s0, s1)))
    return Sun(elevation_deg=e, azimuth_deg=float(rng.uniform(*f.sun_azimuth)))


# Burial model (chosen, documented in the README): the capsule enters the soil against a
# constant penetration resistance q (cone-index-like, Pa) over its cross-section
# A = pi r^2, so the impact energy E is spent over the depth d = E / (q A); q is drawn per
# capsule in ``soil_resistance``. The tilt is |N(0, max_tilt)| scaled by (1 - d / L): a
# capsule that barely enters can lean, a deeply embedded one is held upright by the soil.


def burial_depth(impact_energy: float, soil_resistance: float, body_radius: float) -> float:
    """Penetration depth d = E / (q pi r^2) [m] of a capsule hitting with energy E [J]."""
    if not (impact_energy >= 0.0 and soil_resistance > 0.0 and body_radius > 0.0):
        raise ValueError(f"burial_depth needs E >= 0, q > 0, r > 0; got {impact_energy!r}, "
                         f"{soil_resistance!r}, {body_radius!r}")
    return impact_energy / (soil_resistance * math.pi * body_radius**2)


@dc.dataclass(frozen=True)
class Burial:
    """A capsule at rest in the soil: depth of its base [m], tilt from vertical [rad] and
    the azimuth of the tilt axis [rad]."""

    depth: float
    tilt: float
    azimuth: float


def draw_burial(f: FieldConfig, rng: np.random.Generator, *, impact_energy: float,
                body_radius: float, body_length: float) -> Burial:
    """Depth from the energy (``burial_depth``), capped at 80 % of the body; tilt as above."""
    q = math.exp(rng.uniform(math.log(f.soil_resistance[0]), math.log(f.soil_resistance[1])))
    d = min(burial_depth(impact_energy, q, body_radius), 0.8 * body_length)
    tilt = abs(rng.normal(0.0, math.radians(f.max_tilt))) * (1.0 - d / body_length)
    return Burial(depth=d, tilt=min(tilt, math.radians(60.0)),
                  azimuth=float(rng.uniform(-math.pi, math.pi)))


__all__ = ["Burial", "FieldConfig", "Sun", "burial_depth", "draw_burial", "draw_sun",
           "flat_field", "validate_field"]

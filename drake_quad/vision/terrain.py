"""Builds the realistic survey field of ``FieldConfig`` in SceneGraph (drake_quad.vision.field).

* ``ground_texture``: tileable soil / grass / gravel RGB textures (numpy + OpenCV, seeded);
  ``blend_texture``: a tile whose corners are of different kinds, the kinds meeting along
  noise-bent edges (no straight boundary, no seam at the tile borders); written as PNG
  ``diffuse_map`` files into a cache directory, the tiles of each corner pattern in one OBJ
  mesh (every tile maps its texture once: UVs in [0, 1]).
* ``AddField``: the textured ground (and plain soil beyond it), stones, grass tufts and blue
  decoys around each site, and returns a ``FieldLayout`` (what was placed where);
* ``field_vtk_params``: the sun and sky lights with shadows for RenderEngineVtk;
  ``AddFieldRenderer``: that engine, or RenderEngineGl with the same lights (``renderer``).

The meshes (ground tiles, stones, grass) and the file cache are in
``drake_quad.vision.field_meshes``. OpenCV is imported inside the functions that use it.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
from pydrake.geometry import (
    Box,
    Cylinder,
    Ellipsoid,
    GeometryInstance,
    IllustrationProperties,
    LightParameter,
    Mesh,
    PerceptionProperties,
    Rgba,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw

from drake_quad.vision.camera import SKY_RGB, AddGlRenderer, AddVtkRenderer, gl_params, vtk_params
from drake_quad.vision.field import FieldConfig, Sun, draw_sun, validate_field
from drake_quad.vision.field_meshes import (
    STONE_GREYS, STONE_SHAPES, TUFT_COLOURS, blades_obj, cached_obj, default_cache_dir,
    stones_obj, tiles_obj, write_atomic)
from drake_quad.vision.scene import SOIL_RGB, AddGround, _add_anchored, _label

TEXTURE_KINDS = ("soil", "grass", "gravel")
# Decoy colours: blues of litter and tarps (hue 215-250 deg), a dark muddy-water blue.
DECOY_BLUES = ((0.05, 0.15, 0.85), (0.10, 0.25, 0.95), (0.15, 0.10, 0.80), (0.0, 0.05, 0.6))
PUDDLE_RGB = (0.12, 0.20, 0.42)


def _noise(rng, size, cells, octaves=4):
    """Tileable value noise in [0, 1]: octaves of random grids, wrap-padded and upsampled."""
    import cv2

    out = np.zeros((size, size), np.float32)
    amp, total = 1.0, 0.0
    for o in range(octaves):
        n = max(2, cells * 2**o)
        g = rng.random((n, n)).astype(np.float32)
        g = np.pad(g, 2, mode="wrap")
        s = size / n
        big = cv2.resize(g, (int(round((n + 4) * s)),) * 2, interpolation=cv2.INTER_CUBIC)
        off = int(round(2 * s))
        out += amp * big[off:off + size, off:off + size]
        total += amp
        amp *= 0.5
    out /= total
    return (out - out.min()) / max(float(np.ptp(out)), 1e-6)


def _wrapped(draw, size, x, y, r):
    """Calls draw(x, y) at the position and at its wrapped copies near the edges."""
    for dx in ((0, -size) if x > size - r else (0, size) if x < r else (0,)):
        for dy in ((0, -size) if y > size - r else (0, size) if y < r else (0,)):
            draw(x + dx, y + dy)


def ground_texture(kind: str, size: int = 1024, seed: int = 0) -> np.ndarray:
    """A tileable (size, size, 3) RGB uint8 texture of ``kind`` (soil, grass or gravel)."""
    import cv2

    if kind not in TEXTURE_KINDS:
        raise ValueError(f"texture kind must be one of {TEXTURE_KINDS}, got {kind!r}")
    rng = np.random.default_rng([seed, TEXTURE_KINDS.index(kind)])
    n = _noise(rng, size, 4)[..., None]
    fine = _noise(rng, size, 48, octaves=2)[..., None]
    soil = np.array(SOIL_RGB, np.float32) * (0.72 + 0.35 * n) * (0.9 + 0.2 * fine)
    img = soil.copy()
    if kind == "soil":
        for _ in range(size * 3):  # pebbles and dark specks
            x, y = rng.uniform(0, size, 2)
            r = float(rng.uniform(0.7, 2.5)) * size / 1024
            c = tuple(float(v) for v in np.array(SOIL_RGB) * rng.uniform(0.45, 1.25))
            _wrapped(lambda a, b: cv2.circle(img, (int(a), int(b)), max(1, int(r)), c, -1),
                     size, x, y, 4)
    elif kind == "grass":
        img *= 0.8
        for _ in range(size * 12):  # blades: short strokes in greens and straw
            x, y = rng.uniform(0, size, 2)
            ln = rng.uniform(6, 22) * size / 1024
            a = rng.uniform(0, math.pi)
            dx, dy = ln * math.cos(a), ln * math.sin(a)
            g = rng.uniform(0.3, 0.75)
            c = (float(g * rng.uniform(0.45, 0.9)), float(g), float(g * rng.uniform(0.15, 0.4)))
            _wrapped(lambda p, q: cv2.line(img, (int(p), int(q)), (int(p + dx), int(q + dy)), c,
                                           1, cv2.LINE_AA), size, x, y, ln + 2)
    else:  # gravel: packed grey-beige stones with a lit and a shaded side
        img = img * 0.6 + 0.25
        for _ in range(size * 3):
            x, y = rng.uniform(0, size, 2)
            r = float(rng.uniform(3, 10)) * size / 1024
            base = rng.uniform(0.35, 0.8) * np.array([1.0, rng.uniform(0.9, 1.0),
                                                      rng.uniform(0.78, 0.95)])
            ax = (max(1, int(r)), max(1, int(r * rng.uniform(0.6, 1.0))))
            ang = float(rng.uniform(0, 180))

            def stone(p, q, base=base, ax=ax, ang=ang):
                cv2.ellipse(img, (int(p), int(q)), ax, ang, 0, 360,
                            tuple(float(v) for v in base * 0.7), -1, cv2.LINE_AA)
                cv2.ellipse(img, (int(p - ax[0] * 0.2), int(q - ax[1] * 0.2)),
                            (max(1, int(ax[0] * 0.75)), max(1, int(ax[1] * 0.75))), ang, 0, 360,
                            tuple(float(v) for v in base), -1, cv2.LINE_AA)
            _wrapped(stone, size, x, y, r + 2)
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


# The ground's kind is drawn at the tile corners; inside a tile the kinds meet along a line
# that noise bends. Kind k's weight at a point (s, t) of a tile (its texture coordinates in
# [0, 1]) is the bilinear interpolation of "corner is k" over the 4 corners plus
# BLEND_NOISE (n_k(s, t) - 1/2), n_k a tileable noise of its own per kind; the blend is the
# softmax of the weights at temperature BLEND_EDGE. Along a tile's side the interpolation
# depends only on that side's two corners and n_k repeats from tile to tile, so the ground is
# continuous across every border (every texture tiles too), and no boundary is straight.
BLEND_NOISE = 0.45  # [-] amplitude of the mask noise (weights span 0..1 over a tile)
BLEND_EDGE = 0.04  # [-] softmax temperature: the width of a blended edge (~8 cm on 2 m)


def blend_noises(size: int, seed: int) -> list:
    """The tileable mask noises n_k of ``blend_texture``, one per kind (TEXTURE_KINDS)."""
    return [_noise(np.random.default_rng([seed, 7, k]), size, 2, octaves=4)
            for k in range(len(TEXTURE_KINDS))]


def blend_texture(corners, bases, noises) -> np.ndarray:
    """The (size, size, 3) RGB uint8 texture of a tile whose corners (s, t) = (0, 0), (1, 0),
    (0, 1), (1, 1) (s along the image's columns, t along its rows) are of the kinds
    ``corners`` (indices into TEXTURE_KINDS), blending ``bases`` (the kinds'
    ``ground_texture``, in TEXTURE_KINDS order) with the masks of ``noises``
    (``blend_noises``); four equal corners give that kind's."""
    corners = tuple(int(c) for c in corners)
    if len(corners) != 4 or not all(0 <= c < len(TEXTURE_KINDS) for c in corners):
        raise ValueError(f"corners = {corners!r}; need 4 indices into {TEXTURE_KINDS}")
    size = bases[0].shape[0]
    if len(set(corners)) == 1:
        return bases[corners[0]].copy()
    s = (np.arange(size, dtype=np.float32) + 0.5) / size
    S, T = np.meshgrid(s, s)  # S along the columns, T along the rows
    bilinear = ((1 - S) * (1 - T), S * (1 - T), (1 - S) * T, S * T)
    kinds = sorted(set(corners))
    logits = []
    for k in kinds:
        w = sum(b for b, c in zip(bilinear, corners) if c == k)
        logits.append((w + BLEND_NOISE * (noises[k] - 0.5)) / BLEND_EDGE)
    logits = np.stack(logits)
    p = np.exp(logits - logits.max(axis=0))
    p /= p.sum(axis=0)
    out = np.zeros((size, size, 3), np.float32)
    for k, pk in zip(kinds, p):
        out += pk[..., None] * bases[k]
    return (out + 0.5).astype(np.uint8)


def texture_file(kind: str, size: int, seed: int, cache_dir=None) -> pathlib.Path:
    """PNG of ``ground_texture(kind, size, seed)`` in the cache (written once)."""
    import cv2

    d = pathlib.Path(cache_dir) if cache_dir is not None else default_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{kind}_{size}_{seed}.png"
    if not path.exists():
        bgr = cv2.cvtColor(ground_texture(kind, size, seed), cv2.COLOR_RGB2BGR)
        write_atomic(path, lambda p: cv2.imwrite(str(p), bgr))
    return path


def blend_files(combos, size: int, seed: int, cache_dir=None) -> dict:
    """{corner kinds: PNG} of ``blend_texture`` for each of ``combos`` in the cache (written
    once; a uniform tile's is its kind's ``texture_file``)."""
    import cv2

    d = pathlib.Path(cache_dir) if cache_dir is not None else default_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    bases, noises, files = None, None, {}
    for combo in combos:
        if len(set(combo)) == 1:
            files[combo] = texture_file(TEXTURE_KINDS[combo[0]], size, seed, d)
            continue
        path = d / f"blend{''.join(str(c) for c in combo)}_{size}_{seed}.png"
        if not path.exists():
            if bases is None:
                bases = [cv2.cvtColor(cv2.imread(str(texture_file(k, size, seed, d))),
                                      cv2.COLOR_BGR2RGB) for k in TEXTURE_KINDS]
                noises = blend_noises(size, seed)
            bgr = cv2.cvtColor(blend_texture(combo, bases, noises), cv2.COLOR_RGB2BGR)
            write_atomic(path, lambda p: cv2.imwrite(str(p), bgr,
                                                     [cv2.IMWRITE_PNG_COMPRESSION, 1]))
        files[combo] = path
    return files


@dataclasses.dataclass
class FieldLayout:
    """What ``AddField`` placed. ``footprints``: (x, y, radius) of every stone, tuft and decoy
    (for placing a capsule clear of them); ``decoys``: (kind, x, y, size) per decoy."""

    sun: Sun | None
    sites: list
    textured_box: tuple  # (x_min, y_min, x_max, y_max) of the textured ground [m]
    footprints: list = dataclasses.field(default_factory=list)
    decoys: list = dataclasses.field(default_factory=list)
    texture_files: dict = dataclasses.field(default_factory=dict)
    # the ground's kind (index into TEXTURE_KINDS) at the tile corners x0 + i t, y0 + j t:
    # (x0, y0, t, kinds of shape (nx + 1, ny + 1)); None on the flat field
    ground_corners: tuple | None = None

    def clear_of_clutter(self, xy, radius: float) -> bool:
        """True if a disc of ``radius`` at ``xy`` overlaps no stone, tuft or decoy."""
        if not self.footprints:
            return True
        f = np.asarray(self.footprints, float)
        d = np.hypot(f[:, 0] - xy[0], f[:, 1] - xy[1])
        return bool(np.all(d > f[:, 2] + radius))


def _add_textured(scene_graph, sid, shape, name, png, rgb_illustration):
    gid = scene_graph.RegisterAnchoredGeometry(sid, GeometryInstance(RigidTransform(), shape,
                                                                     name))
    perception = PerceptionProperties()
    perception.AddProperty("phong", "diffuse_map", str(png))
    perception.AddProperty("label", "id", _label())
    scene_graph.AssignRole(sid, gid, perception)
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", Rgba(*rgb_illustration, 1.0))
    scene_graph.AssignRole(sid, gid, illustration)
    return gid


_TEXTURE_MEAN_RGB = {"soil": SOIL_RGB, "grass": (0.45, 0.50, 0.25), "gravel": (0.62, 0.58, 0.50)}


def _add_ground(scene_graph, sid, f: FieldConfig, box, cache_dir, layout):
    x0, y0, x1, y1 = box
    t = f.tile_size
    nx, ny = int(math.ceil((x1 - x0) / t)), int(math.ceil((y1 - y0) / t))
    if nx * ny > 20000:
        raise ValueError(f"field: the textured ground needs {nx * ny} tiles (> 20000); raise "
                         "field.tile_size or lower field.textured_margin")
    rng = np.random.default_rng([f.seed, 1])
    # patchy kinds at the tile corners: a smooth random field, cut at the mix quantiles
    patch = _noise(rng, (max(nx, ny) + 1) * 4, 2, octaves=2)[::4, ::4][:nx + 1, :ny + 1]
    mix = np.asarray(f.texture_mix, float)
    edges = (np.quantile(patch, np.cumsum(mix / mix.sum())[:-1]) if patch.size > 1 else [])
    corner = np.searchsorted(edges, patch)  # (nx + 1, ny + 1): the kind at x0 + i t, y0 + j t
    layout.ground_corners = (x0, y0, t, corner)
    # a tile's texture: s along +x, t along -y (the image's rows run down: OBJ v = 1 - t)
    combos = {}
    for i in range(nx):
        for j in range(ny):
            c = ((int(corner[i, j + 1]), int(corner[i + 1, j + 1]), int(corner[i, j]),
                  int(corner[i + 1, j])) if f.ground_blend else (int(corner[i, j]),) * 4)
            combos.setdefault(c, []).append((x0 + i * t, y0 + j * t))
    d = pathlib.Path(cache_dir) if cache_dir is not None else default_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    pngs = blend_files(sorted(combos), f.texture_px, f.seed, d)
    for combo, tiles in sorted(combos.items()):
        tag = "".join(str(c) for c in combo)
        obj = d / f"ground_{tag}_{f.seed}_{x0:g}_{y0:g}_{nx}x{ny}_{t:g}.obj"
        if not obj.exists():
            text = tiles_obj(tiles, t)
            write_atomic(obj, lambda p: p.write_text(text))
        rgb = np.mean([_TEXTURE_MEAN_RGB[TEXTURE_KINDS[c]] for c in combo], axis=0)
        _add_textured(scene_graph, sid, Mesh(str(obj)), f"ground_{tag}", pngs[combo],
                      tuple(float(v) for v in rgb))
        layout.texture_files[combo] = pngs[combo]
    # plain soil beyond the textured square for Meshcat only: the camera never looks past
    # the margin near a site, and the shadow maps (fitted to the perceived scene's bounds)
    # stay sharp when the rendered scene is just the textured square
    side = max(x1 - x0, y1 - y0) + 200.0
    gid = scene_graph.RegisterAnchoredGeometry(sid, GeometryInstance(
        RigidTransform([(x0 + x1) / 2, (y0 + y1) / 2, -0.052]), Box(side, side, 0.1),
        "ground_plain"))
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", Rgba(*SOIL_RGB, 1.0))
    scene_graph.AssignRole(sid, gid, illustration)


def _scatter(rng, centre, r_min, r_max, clear=(), margin=0.0):
    """A point uniform over the annulus r_min..r_max around ``centre``, redrawn (up to 100
    times) while it lies inside any other site's clear disc (x, y, radius) + ``margin``:
    the clutter of one site must not land on the capsule of a site nearby (a tarp of the
    base's clutter under a capsule 2.8 m away hid it). None if no draw is clear."""
    for _ in range(100):
        r = math.sqrt(rng.uniform(r_min**2, r_max**2))
        a = rng.uniform(-math.pi, math.pi)
        x, y = centre[0] + r * math.cos(a), centre[1] + r * math.sin(a)
        if all(math.hypot(x - cx, y - cy) > cr + margin for cx, cy, cr in clear):
            return x, y
    return None


# [-] the stones' grey level (their red channel; green and blue a little lower).
STONE_GREY_RANGE = (0.35, 0.75)


def _add_clutter(scene_graph, sid, f: FieldConfig, site, keep_out, rng, layout, tag,
                 cache_dir, clear):
    area = math.pi * (f.clutter_radius**2 - keep_out**2)
    stones = [[] for _ in range(STONE_GREYS)]  # (variant, X_WG, semi-axes, rgb) per grey band
    for i in range(int(rng.poisson(f.stone_density * area))):
        xy = _scatter(rng, site, keep_out, f.clutter_radius, clear)
        if xy is None:
            continue
        x, y = xy
        a, b, c = rng.uniform(0.02, 0.12), rng.uniform(0.02, 0.10), rng.uniform(0.015, 0.06)
        grey = rng.uniform(*STONE_GREY_RANGE)
        rgb = (grey, grey * rng.uniform(0.92, 1.0), grey * rng.uniform(0.8, 0.95))
        X = RigidTransform(RollPitchYaw(0, 0, rng.uniform(0, math.pi)), [x, y, 0.0])
        lo, hi = STONE_GREY_RANGE
        band = min(int((grey - lo) / (hi - lo) * STONE_GREYS), STONE_GREYS - 1)
        stones[band].append((i % STONE_SHAPES, X, (a, b, c), rgb))
        layout.footprints.append((x, y, max(a, b)))
    for k, group in enumerate(stones):
        if group:
            rgb = tuple(float(c) for c in np.mean([s[3] for s in group], axis=0))
            obj = cached_obj(cache_dir, f"stones_{tag}", stones_obj([s[:3] for s in group]))
            _add_anchored(scene_graph, sid, RigidTransform(), Mesh(str(obj)),
                          f"{tag}_stones_{k}", rgb)
    blades = [[] for _ in range(TUFT_COLOURS)]  # (X_WG, height, rgb) per colour group
    for i in range(int(rng.poisson(f.tuft_density * area))):
        xy = _scatter(rng, site, keep_out, f.clutter_radius, clear)
        if xy is None:
            continue
        x, y = xy
        for j in range(int(rng.integers(3, 7))):
            h = rng.uniform(0.05, 0.2)
            g = rng.uniform(0.3, 0.7)
            rgb = (g * rng.uniform(0.5, 1.0), g, g * rng.uniform(0.1, 0.35))
            rpy = RollPitchYaw(rng.normal(0, 0.35), rng.normal(0, 0.35), 0.0)
            p = np.array([x, y, 0.0]) + np.r_[rng.normal(0, 0.015, 2), 0.0]
            X = RigidTransform(rpy, p) @ RigidTransform([0, 0, h / 2])
            blades[(i + j) % TUFT_COLOURS].append((X, h, rgb))
        layout.footprints.append((x, y, 0.08))
    for k, group in enumerate(blades):
        if group:
            rgb = tuple(float(c) for c in np.mean([b[2] for b in group], axis=0))
            obj = cached_obj(cache_dir, f"tufts_{tag}", blades_obj(group))
            _add_anchored(scene_graph, sid, RigidTransform(), Mesh(str(obj)),
                          f"{tag}_tufts_{k}", rgb)


DECOY_KINDS = ("tarp", "bottle", "box", "ball", "lid", "puddle")


def _add_decoys(scene_graph, sid, f: FieldConfig, site, keep_out, rng, layout, tag, clear):
    for i in range(f.decoys_per_site):
        kind = DECOY_KINDS[int(rng.integers(len(DECOY_KINDS)))]
        rgb = DECOY_BLUES[int(rng.integers(len(DECOY_BLUES)))]
        yaw = RollPitchYaw(0, 0, rng.uniform(0, math.pi))
        if kind == "tarp":  # a flat sheet 0.4-1.5 m
            w, ln = rng.uniform(0.4, 1.5), rng.uniform(0.4, 1.5)
            size, shape, z = max(w, ln), Box(w, ln, 0.004), 0.002
        elif kind == "bottle":  # lying on its side: elongated
            r, ln = rng.uniform(0.03, 0.045), rng.uniform(0.15, 0.3)
            size, z = ln, r
            shape = Cylinder(r, ln)
            yaw = RollPitchYaw(math.pi / 2, 0, rng.uniform(0, math.pi))
        elif kind == "box":  # a crate or carton 0.1-0.3 m
            s = rng.uniform(0.1, 0.3)
            size, shape, z = s, Box(s, s * rng.uniform(0.6, 1.0), s * 0.6), 0.3 * s
        elif kind == "ball":  # >= 2x the cap's diameter
            r = rng.uniform(0.04, 0.1)
            size, shape, z = 2 * r, Sphere(r), r
        elif kind == "lid":  # a round bucket lid, 2.5-8x the cap
            r = rng.uniform(0.05, 0.16)
            size, shape, z = 2 * r, Cylinder(r, 0.01), 0.005
        else:  # muddy water: a flat dark-blue ellipse 0.3-1 m
            a, b = rng.uniform(0.15, 0.5), rng.uniform(0.1, 0.4)
            size, shape, z, rgb = 2 * max(a, b), Ellipsoid(a, b, 0.002), 0.0, PUDDLE_RGB
        xy = _scatter(rng, site, keep_out + size / 2, f.clutter_radius, clear, size / 2)
        if xy is None:
            continue
        x, y = xy
        X = RigidTransform(yaw.ToRotationMatrix(), [x, y, z])
        _add_anchored(scene_graph, sid, X, shape, f"{tag}_decoy_{i}_{kind}", rgb)
        layout.footprints.append((x, y, size / 2 + 0.02))
        layout.decoys.append((kind, x, y, size))


# The sky is one light at 55 deg elevation opposite the sun. Only the sun casts a shadow: the
# sky light is a point light (RenderEngineVtk's point lights cast none) SKY_DISTANCE away in
# that direction, unattenuated, so over the field (tens of metres) it is directional within
# ~2 deg. Every shadow-casting light costs one more shadow-map pass of the whole scene per
# frame (software GL), and a real overcast sky gives soft shading, not a second hard shadow.
SKY_ELEVATION_DEG = 55.0
SKY_DISTANCE = 1000.0  # [m]
SUN_COLOR = (1.0, 0.97, 0.92)  # [-] linear RGB of the sun's light
SKY_COLOR = (0.9, 0.95, 1.0)  # [-] linear RGB of the sky light


def field_lights(f: FieldConfig, sun: Sun | None, centre=(0.0, 0.0)) -> list:
    """The sun (directional, casts the shadows) and the sky light opposite it (a distant
    point light around ``centre`` (x, y) [m]: no shadow), in the world frame."""
    if sun is None:
        return None
    lights = [LightParameter(type="directional", frame="world", intensity=f.sun_intensity,
                             direction=list(sun.direction_W), color=Rgba(*SUN_COLOR, 1))]
    if f.sky_intensity > 0:
        e, a = math.radians(SKY_ELEVATION_DEG), math.radians(sun.azimuth_deg + 180.0)
        u = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        p = np.array([centre[0], centre[1], 0.0]) + SKY_DISTANCE * u
        lights.append(LightParameter(type="point", frame="world", intensity=f.sky_intensity,
                                     position=list(p), color=Rgba(*SKY_COLOR, 1)))
    return lights


def field_vtk_params(f: FieldConfig, sun: Sun | None, centre=(0.0, 0.0)):
    """RenderEngineVtkParams of the field: its lights and the sun's shadow (the headlight
    if flat)."""
    if not f.realistic:
        return vtk_params()
    params = vtk_params(lights=field_lights(f, sun, centre), clear_rgb=SKY_RGB)
    params.cast_shadows = bool(f.shadows)
    params.shadow_map_size = int(f.shadow_map_size)
    return params


def AddFieldRenderer(scene_graph, f: FieldConfig, sun: Sun | None, centre=(0.0, 0.0), *,
                     name: str = "vtk") -> None:
    """Adds the renderer ``name`` of ``f.renderer`` with the field's lights (unless
    SceneGraph has it): RenderEngineVtk with :func:`field_vtk_params`, or RenderEngineGl
    with the same lights and clear colour and no shadows (it has none)."""
    vtk = field_vtk_params(f, sun, centre)
    if f.renderer == "gl":
        AddGlRenderer(scene_graph, name, params=gl_params(
            lights=vtk.lights, clear_rgb=tuple(vtk.default_clear_color)))
    else:
        AddVtkRenderer(scene_graph, name, params=vtk)


def AddField(scene_graph, f: FieldConfig, *, sites, cap_sites=None, cache_dir=None,
             ground_size: float = 200.0, renderer_name: str = "vtk",
             layout_seed: int = 0) -> FieldLayout:
    """Adds the field of ``f`` around ``sites`` (list of (x, y) [m]) and its renderer.

    The textures and the tile pattern follow ``f.seed`` (cached files); the sun, stones,
    tufts and decoys follow (``f.seed``, ``layout_seed``) (e.g. a mission's own seed).

    ``cap_sites`` (default: all sites) get the clear ``keep_out_radius``; other sites keep
    only a 1 m clear radius (the landing pad of the base). No site's clutter lies in another
    site's clear disc (decoys: with their whole extent). Flat (``realistic: false``): the
    plain ground of ``AddGround`` and the headlight renderer. Call it before adding cameras:
    it adds the renderer ``renderer_name`` with the field's lights (:func:`AddFieldRenderer`).
    """
    validate_field(f)
    sites = [tuple(float(c) for c in s) for s in sites]
    if not sites:
        raise ValueError("AddField: need at least one site (x, y)")
    if not f.realistic:
        AddFieldRenderer(scene_graph, f, None, name=renderer_name)
        AddGround(scene_graph, size=ground_size)
        xs = [s[0] for s in sites]
        ys = [s[1] for s in sites]
        return FieldLayout(sun=None, sites=sites, textured_box=(min(xs), min(ys), max(xs),
                                                                max(ys)))
    rng = np.random.default_rng([f.seed, 0, int(layout_seed)])
    sun = draw_sun(f, rng)
    xs, ys = [s[0] for s in sites], [s[1] for s in sites]
    AddFieldRenderer(scene_graph, f, sun, (float(np.mean(xs)), float(np.mean(ys))),
                     name=renderer_name)
    m, t = f.textured_margin, f.tile_size
    box = (math.floor((min(xs) - m) / t) * t, math.floor((min(ys) - m) / t) * t,
           math.ceil((max(xs) + m) / t) * t, math.ceil((max(ys) + m) / t) * t)
    layout = FieldLayout(sun=sun, sites=sites, textured_box=box)
    sid = scene_graph.RegisterSource("field")
    _add_ground(scene_graph, sid, f, box, cache_dir, layout)
    caps = sites if cap_sites is None else [tuple(map(float, s)) for s in cap_sites]
    keep = [f.keep_out_radius if s in caps else max(1.0, f.keep_out_radius) for s in sites]
    for k, site in enumerate(sites):
        keep_out = keep[k]
        others = [(*o, r) for j, (o, r) in enumerate(zip(sites, keep)) if j != k]
        _add_clutter(scene_graph, sid, f, site, keep_out, rng, layout, f"site{k}",
                     cache_dir, others)
        _add_decoys(scene_graph, sid, f, site, keep_out, rng, layout, f"site{k}", others)
    return layout


__all__ = ["AddField", "AddFieldRenderer", "DECOY_KINDS", "FieldLayout", "TEXTURE_KINDS", "blend_files",
           "blend_noises", "blend_texture", "default_cache_dir", "field_lights",
           "field_vtk_params", "ground_texture", "texture_file"]

"""The meshes and files of the realistic field (drake_quad.vision.terrain): the
textured ground tiles, the lumpy stones and the grass blades (merged per colour) as
OBJ text, written once into a cache directory (atomic writes, so parallel
campaign workers never read a half-written file)."""

from __future__ import annotations

import functools
import hashlib
import math
import os
import pathlib
import tempfile

import numpy as np


def default_cache_dir() -> pathlib.Path:
    return pathlib.Path(tempfile.gettempdir()) / "drake_quad_field"


def write_atomic(path: pathlib.Path, write) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{path.suffix}")
    write(tmp)
    os.replace(tmp, path)


def tiles_obj(tiles, tile: float) -> str:
    lines = ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1", "vn 0 0 1"]
    for k, (x0, y0) in enumerate(tiles):
        lines += [f"v {x0} {y0} 0", f"v {x0 + tile} {y0} 0", f"v {x0 + tile} {y0 + tile} 0",
                  f"v {x0} {y0 + tile} 0"]
        a = 4 * k + 1
        lines += [f"f {a}/1/1 {a + 1}/2/1 {a + 2}/3/1", f"f {a}/1/1 {a + 2}/3/1 {a + 3}/4/1"]
    return "\n".join(lines) + "\n"


def plate_obj(outer, inner=None, thickness: float = 0.004) -> str:
    """OBJ text of a flat plate of ``thickness`` [m] whose top face (z = thickness / 2) is the
    convex polygon ``outer`` ((x, y) [m], counter-clockwise), or, with ``inner`` (as many
    vertices, counter-clockwise, inside ``outer``), the band between the two (a ring).
    Outward normals on the top, bottom and side faces."""
    outer = np.asarray(outer, float)
    inner = None if inner is None else np.asarray(inner, float)
    h = thickness / 2.0
    lines, nv, k = [], 0, 0  # lines, vertices and normals written

    def face(points, n):  # a convex polygon, counter-clockwise seen from where n points
        nonlocal nv, k
        lines.extend(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in points)
        lines.append(f"vn {n[0]:.6f} {n[1]:.6f} {n[2]:.6f}")
        k += 1
        lines.extend(f"f {nv + 1}//{k} {nv + j}//{k} {nv + j + 1}//{k}"
                     for j in range(2, len(points)))
        nv += len(points)

    def walls(ring, sign):  # sign +1: the outer outline (normals outwards), -1: the hole's
        for i in range(len(ring)):
            (x0, y0), (x1, y1) = ring[i], ring[(i + 1) % len(ring)]
            n = sign * np.array([y1 - y0, x0 - x1, 0.0]) / max(math.hypot(x1 - x0, y1 - y0),
                                                               1e-12)
            a, b = (x0, y0), (x1, y1)
            if sign < 0:
                a, b = b, a
            face([(*a, -h), (*b, -h), (*b, h), (*a, h)], n)

    up, down = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)
    if inner is None:
        face([(x, y, h) for x, y in outer], up)
        face([(x, y, -h) for x, y in outer[::-1]], down)
    else:
        m = len(outer)
        for i in range(m):
            p, q = outer[i], outer[(i + 1) % m]
            pi, qi = inner[i], inner[(i + 1) % m]
            face([(*pi, h), (*p, h), (*q, h), (*qi, h)], up)
            face([(*pi, -h), (*qi, -h), (*q, -h), (*p, -h)], down)
        walls(inner, -1.0)
    walls(outer, 1.0)
    return "\n".join(lines) + "\n"


STONE_SHAPES = 4  # lumpy low-poly unit stones (each stone one of them, scaled and posed)


def _icosphere(levels: int):
    """Unit icosphere: (vertices, triangles) after ``levels`` subdivisions."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        mid, out = {}, []

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                mid[k] = len(v) - 1
            return mid[k]
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = out
    return np.array(v), np.array(f)


@functools.lru_cache(maxsize=STONE_SHAPES)
def _stone_mesh(variant: int):
    """(vertices, vertex normals, triangles) of a lumpy unit stone: an icosphere with 320
    faces, radius jittered by smooth seeded noise within +-12 %, vertex normals (a low-poly
    mesh: Drake's Ellipsoid tessellates ~20x finer and every triangle is drawn again in each
    shadow pass). Made once per variant and process (read-only arrays): a field of ~70
    stones asked for them ~70 times, 3 s of a realistic mission's build."""
    v, f = _icosphere(2)
    rng = np.random.default_rng([7, int(variant)])
    k = rng.normal(size=(6, 3))
    bump = sum(np.sin(v @ k[i] * 2.0 + rng.uniform(0, 2 * math.pi)) for i in range(6)) / 6
    v = v * (1.0 + 0.12 * bump / max(float(np.abs(bump).max()), 1e-9))[:, None]
    n = np.zeros_like(v)
    for a, b, c in f:
        fn = np.cross(v[b] - v[a], v[c] - v[a])
        n[[a, b, c]] += fn
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for a in (v, n, f):
        a.flags.writeable = False
    return v, n, f


# Stones are merged into STONE_GREYS meshes per site, grouped by grey level (each stone in
# the group of its grey's band, the group drawn in its stones' mean colour): every separate
# geometry costs RenderEngineVtk about 0.5 MB (a polydata and an actor, mapper and buffers in
# each of its colour, depth and label pipelines) in every sample's engine, and a draw call in
# the colour and the shadow pass.
STONE_GREYS = 4


def stones_obj(stones) -> str:
    """OBJ text of the stones ``(variant, X_WG, semi-axes (a, b, c))``: each the unit stone
    ``variant`` (one of STONE_SHAPES lumpy unit stones) scaled by its semi-axes and posed
    at X_WG (the normals mapped by the inverse transpose and normalised, as Mesh(scale3)
    does)."""
    lines, nv = [], 0
    for variant, X, abc in stones:
        v, n, f = _stone_mesh(variant)
        R, t = X.rotation().matrix(), X.translation()
        S = np.asarray(abc, float)
        vw = (v * S) @ R.T + t
        nw = (n / S) @ R.T
        nw /= np.linalg.norm(nw, axis=1, keepdims=True)
        lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vw]
        lines += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in nw]
        lines += [f"f {a + nv + 1}//{a + nv + 1} {b + nv + 1}//{b + nv + 1} "
                  f"{c + nv + 1}//{c + nv + 1}" for a, b, c in f]
        nv += len(v)
    return "\n".join(lines) + "\n"


# Grass blades are merged into TUFT_COLOURS meshes per site (each blade one 6 x 20 mm x h box;
# a blade's own green is replaced by its group's mean): a few hundred separate boxes cost one
# draw call each, in the colour pass and again in the shadow pass.
TUFT_COLOURS = 3
_BOX_FACES = (((0, 0, 1), (0, 1, 3, 2)), ((0, 0, -1), (4, 6, 7, 5)),
              ((1, 0, 0), (1, 5, 7, 3)), ((-1, 0, 0), (0, 2, 6, 4)),
              ((0, 1, 0), (2, 3, 7, 6)), ((0, -1, 0), (0, 4, 5, 1)))


def blades_obj(blades) -> str:
    """OBJ text of boxes (6 x 20 mm x h) at the poses X_WG, faces with outward normals."""
    lines, nv = [], 0
    for X, h, _ in blades:
        R, t = X.rotation().matrix(), X.translation()
        corners = [R @ np.array([sx * 0.003, sy * 0.01, sz * h / 2]) + t
                   for sz in (1, -1) for sy in (-1, 1) for sx in (-1, 1)]
        for n_B, quad in _BOX_FACES:
            n = R @ np.array(n_B, float)
            lines += [f"v {c[0]:.5f} {c[1]:.5f} {c[2]:.5f}" for c in (corners[q] for q in quad)]
            lines.append(f"vn {n[0]:.5f} {n[1]:.5f} {n[2]:.5f}")
            k = nv // 4 + 1
            a = nv + 1
            lines += [f"f {a}//{k} {a + 1}//{k} {a + 2}//{k}", f"f {a}//{k} {a + 2}//{k} {a + 3}//{k}"]
            nv += 4
    return "\n".join(lines) + "\n"


def cached_obj(cache_dir, stem: str, text: str) -> pathlib.Path:
    """Writes ``text`` once as ``<stem>_<hash>.obj`` in the cache; returns the path."""
    d = pathlib.Path(cache_dir) if cache_dir is not None else default_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{stem}_{hashlib.sha1(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        write_atomic(path, lambda p: p.write_text(text))
    return path


__all__ = ["STONE_GREYS", "STONE_SHAPES", "TUFT_COLOURS", "blades_obj", "cached_obj", "default_cache_dir",
           "plate_obj", "stones_obj", "tiles_obj", "write_atomic"]

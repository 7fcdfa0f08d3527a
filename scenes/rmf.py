"""Open-RMF building maps as meshes: ``python -m scenes.rmf MAP.building.yaml --out OUT.glb``.

An Open-RMF ``*.building.yaml`` (github.com/open-rmf/rmf_traffic_editor's format) draws each
level of a building on its floor-plan image: vertices in pixels, walls between two
vertices, floors as polygons of vertices, a measurement that gives the scale, and an
elevation per level. This builds the mesh the project's slicer and renderer take (metres,
Z up; image rows point down, so y is flipped):

- every level at its elevation, so a building of several levels is one multi-storey mesh
  (``scenes.slice --floor all`` / ``e2e.render_dataset`` split it again by storey);
- walls as boxes ``WALL_THICKNESS`` thick and ``WALL_HEIGHT`` high along each wall segment,
  floors as slabs ``FLOOR_THICKNESS`` thick under each floor polygon (``--no-floors``:
  none, a building as a floorless scan would be);
- textures by the names the map gives (``texture_name``), from ``--textures`` (default the
  project's copies in ``scenes/rmf_maps/textures``), one texture tile per
  ``texture_scale`` metres (1 m when the map gives none); a name without an image gets a
  flat grey.

Doors are left open (doorways), and furniture, lifts and lanes are left out: the map holds
only their names. Levels without a measurement take the scale of the first level that has
one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from fileio import atomic_write

WALL_HEIGHT = 2.5
WALL_THICKNESS = 0.1
FLOOR_THICKNESS = 0.1
#: Where the project keeps the textures its building maps name (Apache-2.0, see SOURCE.txt).
TEXTURES = Path(__file__).parent / "rmf_maps" / "textures"


class BuildingMapError(ValueError):
    """A building map that cannot be turned into a mesh; the message names the file."""


def param(params: dict, key: str, default=None):
    """A value of an RMF parameter dict, where each entry is ``[type code, value]``."""
    v = params.get(key) if isinstance(params, dict) else None
    return v[1] if isinstance(v, list) and len(v) == 2 else default


def level_scale(level: dict) -> float | None:
    """Metres per pixel of a level, from its first measurement (None without one)."""
    verts = level.get("vertices") or []
    for a, b, params in level.get("measurements") or []:
        pixels = float(np.hypot(verts[a][0] - verts[b][0], verts[a][1] - verts[b][1]))
        metres = param(params, "distance")
        if pixels > 0 and metres:
            return float(metres) / pixels
    return None


def triangulate(poly: np.ndarray) -> np.ndarray:
    """Triangles (T, 3) of vertex indices of a simple polygon (P, 2), by ear clipping."""
    n = len(poly)
    if n < 3:
        return np.zeros((0, 3), np.int64)
    area = 0.5 * float(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1)
                              - np.roll(poly[:, 0], -1) * poly[:, 1]))
    idx = list(range(n)) if area > 0 else list(range(n))[::-1]  # counter-clockwise

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    tris = []
    guard = 0
    while len(idx) > 3 and guard < 10 * n * n:
        guard += 1
        for k in range(len(idx)):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross(a, b, c) <= 1e-12:
                continue  # reflex or flat corner: no ear
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = poly[j]
                if cross(a, b, p) >= 0 and cross(b, c, p) >= 0 and cross(c, a, p) >= 0:
                    inside = True
                    break
            if not inside:
                tris.append((i0, i1, i2))
                idx.pop(k)
                break
        else:  # no ear found (a self-touching polygon): drop a flat corner and go on
            idx.pop(0)
    if len(idx) == 3:
        tris.append(tuple(idx))
    return np.array(tris, np.int64).reshape(-1, 3)


def _material(name: str | None, textures: Path, cache: dict):
    """A trimesh material for a texture name (None where there is no such image)."""
    import trimesh
    from PIL import Image

    if name not in cache:
        path = textures / f"{name}.png"
        cache[name] = (trimesh.visual.material.SimpleMaterial(
            image=Image.open(path).convert("RGB")) if name and path.is_file() else None)
    return cache[name]


def _finish(vertices: list, faces: list, uvs: list, material):
    import trimesh

    offsets = np.cumsum([0] + [len(v) for v in vertices[:-1]])
    mesh = trimesh.Trimesh(np.concatenate(vertices),
                           np.concatenate([f + o for f, o in zip(faces, offsets, strict=True)]),
                           process=False)
    if material is not None:
        mesh.visual = trimesh.visual.TextureVisuals(uv=np.concatenate(uvs), material=material)
    else:
        mesh.visual.face_colors = [150, 150, 150, 255]
    return mesh


def wall_quads(p: np.ndarray, q: np.ndarray, z: float, tile: float = 1.0):
    """Vertices (24, 3), faces (12, 3) and UVs (24, 2) of a wall box from p to q (x, y),
    WALL_THICKNESS thick, from z to z + WALL_HEIGHT, outward faces, one tile per metre."""
    d = q - p
    length = float(np.hypot(*d))
    u = d / length
    nrm = np.array([-u[1], u[0]]) * WALL_THICKNESS / 2
    h = WALL_HEIGHT
    c = [p - nrm, q - nrm, q + nrm, p + nrm]  # footprint corners, counter-clockwise
    verts, uvs = [], []
    for k in range(4):  # the four sides
        a, b = c[k], c[(k + 1) % 4]
        w = float(np.hypot(*(b - a)))
        verts += [[*a, z], [*b, z], [*b, z + h], [*a, z + h]]
        uvs += [[0, 0], [w / tile, 0], [w / tile, h / tile], [0, h / tile]]
    verts += [[*c[k], z + h] for k in range(4)] + [[*c[k], z] for k in (3, 2, 1, 0)]
    uvs += [[0, 0], [length, 0], [length, 0.1], [0, 0.1]] * 2
    faces = []
    for k in range(6):
        o = 4 * k
        faces += [[o, o + 1, o + 2], [o, o + 2, o + 3]]
    return np.array(verts, float), np.array(faces, np.int64), np.array(uvs, float)


def build(path: str | Path, textures: str | Path = TEXTURES, floors: bool = True) -> list:
    """The parts (trimesh.Trimesh, metres, Z up) of a building map's mesh."""
    import yaml

    path, textures = Path(path), Path(textures)
    try:
        doc = yaml.safe_load(path.read_text())
        levels = doc["levels"]
        assert isinstance(levels, dict) and levels
    except (OSError, yaml.YAMLError, KeyError, TypeError, AssertionError) as e:
        raise BuildingMapError(f"{path}: not an Open-RMF building map ({type(e).__name__}: "
                               f"{e}); expected a 'levels' mapping") from e
    scales = [level_scale(lv) for lv in levels.values()]
    default = next((s for s in scales if s), None)
    if default is None:
        raise BuildingMapError(f"{path}: no level has a measurement, so its scale is unknown")
    cache: dict = {}
    parts = []
    for (name, level), scale in zip(levels.items(), scales, strict=True):
        scale = scale or default
        z = float(level.get("elevation") or 0.0)
        xy = np.array([[v[0], -v[1]] for v in level.get("vertices") or []], float) * scale
        groups: dict = {}  # texture name -> (vertices, faces, uvs)
        for wall in level.get("walls") or []:
            a, b, params = wall[0], wall[1], wall[2] if len(wall) > 2 else {}
            if a >= len(xy) or b >= len(xy):
                raise BuildingMapError(f"{path}: level {name}: a wall names vertex "
                                       f"{max(a, b)} of {len(xy)}")
            if np.allclose(xy[a], xy[b]):
                continue
            v, f, uv = wall_quads(xy[a], xy[b], z)
            g = groups.setdefault(("wall", param(params, "texture_name")), ([], [], []))
            g[0].append(v), g[1].append(f), g[2].append(uv)
        for floor in (level.get("floors") or []) if floors else []:
            ids = floor.get("vertices") or []
            if any(i >= len(xy) for i in ids):
                raise BuildingMapError(f"{path}: level {name}: a floor names a vertex past "
                                       f"the {len(xy)} it has")
            poly = xy[ids]
            tris = triangulate(poly)
            if not len(tris):
                continue
            params = floor.get("parameters") or {}
            tile = float(param(params, "texture_scale", 1.0) or 1.0)
            top = np.c_[poly, np.full(len(poly), z)]
            bottom = np.c_[poly, np.full(len(poly), z - FLOOR_THICKNESS)]
            v = np.concatenate([top, bottom])
            f = np.concatenate([tris, tris[:, ::-1] + len(poly)])  # up, and down underneath
            g = groups.setdefault(("floor", param(params, "texture_name")), ([], [], []))
            g[0].append(v), g[1].append(f), g[2].append(np.concatenate([poly, poly]) / tile)
        for (_, tex), (v, f, uv) in groups.items():
            parts.append(_finish(v, f, uv, _material(tex, textures, cache)))
    if not parts:
        raise BuildingMapError(f"{path}: no walls or floors to build")
    return parts


def main(argv: list[str] | None = None) -> int:
    import trimesh

    ap = argparse.ArgumentParser(prog="python -m scenes.rmf", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map", help="an Open-RMF *.building.yaml")
    ap.add_argument("--out", required=True, help="the mesh to write (.glb)")
    ap.add_argument("--textures", default=str(TEXTURES),
                    help="folder of <texture_name>.png (default: the project's copies)")
    ap.add_argument("--floors", action=argparse.BooleanOptionalAction, default=True,
                    help="build the floor slabs (--no-floors: walls only)")
    args = ap.parse_args(argv)
    try:
        parts = build(args.map, args.textures, args.floors)
    except BuildingMapError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda t: trimesh.Scene(parts).export(t, file_type="glb"))
    faces = sum(len(p.faces) for p in parts)
    lo = np.min([p.bounds[0] for p in parts], 0)
    hi = np.max([p.bounds[1] for p in parts], 0)
    print(f"wrote {out}: {len(parts)} parts, {faces} faces, "
          f"{hi[0] - lo[0]:.1f} x {hi[1] - lo[1]:.1f} x {hi[2] - lo[2]:.1f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Procedural indoor scenes: ``python -m scenes.generate --count N --out scenes/generated/``.

Each scene is a building of W x D metres split recursively into rooms (a split may
leave a corridor, 0.9-2 m wide, between its halves), with a doorway in every inner wall,
furniture against the walls and in the middle of rooms, and clutter of many heights.
A scene's *style* varies what a mapper could otherwise learn by heart: open plans (large
rooms with pillars) or many small rooms; textured or flat-coloured floors and walls
(flat only in about one scene in four, like meshes with vertex colours); pale or saturated
palettes; rugs (flat, never obstacles) and wall shelves above head height (visible, not
obstacles) beside boxes, tables, beds and low clutter that are. Meshes are GLB in metres,
Z up, like the project's real scenes, so they load, slice and render the same way. One
seed decides everything. Light is not part of a mesh: ``e2e.render_dataset --light-jitter``
varies its strength per scene when the views are rendered.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from fileio import atomic_write

WALL_HEIGHT = 2.6
WALL_THICKNESS = 0.12
DOOR_WIDTH = (0.9, 1.3)


@dataclass
class Room:
    x0: float
    y0: float
    x1: float
    y1: float
    corridor: bool = False


@dataclass
class Style:
    """Per-scene appearance and layout choices, drawn from the scene's seed."""

    open_plan: bool
    textured_floor: bool
    textured_walls: bool
    saturated: bool
    corridor: float  # corridor width in metres
    clutter: int  # small objects per room, at most

    @classmethod
    def draw(cls, rng: np.random.Generator) -> Style:
        flat = rng.random() < 0.25  # a flat-coloured scene, floor and walls
        return cls(open_plan=bool(rng.random() < 0.3), textured_floor=not flat,
                   textured_walls=bool(not flat and rng.random() < 0.5),
                   saturated=bool(rng.random() < 0.4), corridor=float(rng.uniform(0.9, 2.0)),
                   clutter=int(rng.integers(0, 6)))

    def colour(self, rng: np.random.Generator, lo: int = 120) -> np.ndarray:
        """A wall or furniture colour: pale (all channels >= lo) or saturated."""
        if not self.saturated:
            return rng.integers(lo, 250, 3)
        c = rng.integers(20, 250, 3)
        c[rng.integers(3)] = rng.integers(0, 60)
        return c


def _flat(lo, hi, rgb):
    """An axis-aligned box of one flat colour."""
    import trimesh

    b = trimesh.creation.box(extents=np.subtract(hi, lo))
    b.apply_translation(np.add(lo, hi) / 2)
    b.visual.face_colors = np.array([*rgb, 255], np.uint8)
    return b


#: Public furniture and object models (scripts/import_furniture.py; SOURCE.txt beside them)
FURNITURE_DIR = Path(__file__).parent / "furniture"
#: A model may be scaled by this much (either way) to fit the place of the box it replaces
FIT_SCALE = (0.5, 1.6)


def furniture_library(folder: Path = FURNITURE_DIR) -> dict[str, list]:
    """The bundled models by role ("furniture", "clutter"): lists of (name, meshes), each
    model's footprint centred on the origin and its bottom at z = 0 (``models.json``)."""
    import trimesh

    manifest = folder / "models.json"
    if not manifest.exists():
        raise FileNotFoundError(f"{manifest}: no furniture models (scripts/import_furniture.py)")
    library: dict[str, list] = {}
    for name, info in json.loads(manifest.read_text()).items():
        path = folder / f"{name}.glb"
        try:
            meshes = trimesh.load(path, force="scene").dump()
        except Exception as exc:  # noqa: BLE001 - any loader error: name the file
            raise ValueError(f"{path}: cannot load furniture model ({exc})") from exc
        library.setdefault(info["role"], []).append((name, meshes))
    return library


def _placed(models: list[tuple[str, list]], lo, hi,
            rng: np.random.Generator) -> tuple[str, list] | None:
    """One of ``models`` (name, meshes), drawn among those that fit, turned by a multiple of
    90 degrees about z and scaled uniformly to fill the footprint of the box ``lo``..``hi``
    (standing on its bottom): its name and posed copies of its meshes. A model fits when
    that scale is within FIT_SCALE; None when none does."""
    import trimesh

    turn = int(rng.integers(4))
    fits = []
    for name, meshes in models:
        ext = np.max([m.bounds[1] for m in meshes], 0) - np.min([m.bounds[0] for m in meshes], 0)
        mx, my = (ext[1], ext[0]) if turn % 2 else (ext[0], ext[1])
        k = min((hi[0] - lo[0]) / mx, (hi[1] - lo[1]) / my)
        if FIT_SCALE[0] <= k <= FIT_SCALE[1]:
            fits.append((name, meshes, k))
    if not fits:
        return None
    name, meshes, k = fits[rng.integers(len(fits))]
    spin = trimesh.transformations.rotation_matrix(turn * np.pi / 2, (0, 0, 1))
    at = trimesh.transformations.translation_matrix(
        [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return name, [m.copy().apply_transform(at @ np.diag([k, k, k, 1.0]) @ spin) for m in meshes]


def _texture(rng: np.random.Generator, base: np.ndarray, kinds: tuple[str, ...]):
    """A 64 px procedural texture: tiles, planks, stripes, plaster noise or bricks."""
    from PIL import Image

    px = 64
    other = np.clip(base + rng.integers(-60, 60, 3), 0, 255)
    i, j = np.mgrid[:px, :px]
    kind = kinds[rng.integers(len(kinds))]
    if kind == "tiles":
        n = int(rng.choice([8, 16, 32]))
        pattern = ((i // n + j // n) % 2)[..., None].astype(float)
    elif kind == "planks":
        pattern = ((j // 8) % 2)[..., None] * 0.6 + 0.4 * (np.sin(i / 3.0 + j) > 0)[..., None]
    elif kind == "stripes":
        pattern = ((j // int(rng.choice([4, 8, 16]))) % 2)[..., None] * 0.5
    elif kind == "bricks":
        row = i // 8
        pattern = (((j + 8 * (row % 2)) % 16 == 0) | (i % 8 == 0))[..., None] * 0.8
    else:  # plaster: smooth noise
        pattern = np.kron(rng.random((8, 8)), np.ones((8, 8)))[..., None] * 0.4
    tex = base * (1 - pattern) + other * pattern
    noise = rng.integers(-12, 12, tex.shape)
    return Image.fromarray(np.clip(tex.astype(int) + noise, 0, 255).astype(np.uint8))


def _textured_box(lo, hi, material):
    """A box whose faces carry ``material``, one texture tile per metre."""
    import trimesh

    b = trimesh.creation.box(extents=np.subtract(hi, lo))
    b.apply_translation(np.add(lo, hi) / 2)
    b.unmerge_vertices()
    normals = np.abs(b.face_normals).argmax(1)  # the axis each face looks along
    uv = np.zeros((len(b.vertices), 2))
    for f, axis in zip(b.faces, normals, strict=True):
        keep = [a for a in range(3) if a != axis]
        uv[f] = b.vertices[f][:, keep]
    b.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    return b


def _floor(x1: float, y1: float, rng: np.random.Generator, style: Style):
    """A floor slab (top at z = 0): a procedural tile / plank texture or a flat colour."""
    import trimesh

    base = rng.integers(90, 220, 3)
    v = np.array([[0, 0, 0], [x1, 0, 0], [x1, y1, 0], [0, y1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    mesh = trimesh.Trimesh(v, faces, process=False)
    if style.textured_floor:
        image = _texture(rng, base, ("tiles", "planks", "plaster"))
        mesh.visual = trimesh.visual.TextureVisuals(
            uv=v[:, :2] / 1.0,  # one texture tile per metre
            material=trimesh.visual.material.SimpleMaterial(image=image))
    else:
        mesh.visual.face_colors = np.array([*base, 255], np.uint8)
    slab = _flat((0, 0, -0.1), (x1, y1, -0.005), (80, 80, 80))  # underside, below the floor
    return [mesh, slab]


def _split(room: Room, rng: np.random.Generator, min_side: float,
           rooms: list[Room], walls: list[tuple], corridor: float) -> None:
    w, d = room.x1 - room.x0, room.y1 - room.y0
    if max(w, d) < 2 * min_side + 0.5 or (min(w, d) < 2 * min_side and rng.random() < 0.5):
        rooms.append(room)
        return
    vertical = w >= d  # split the long side with a wall parallel to the short one
    lo, hi = (room.x0, room.x1) if vertical else (room.y0, room.y1)
    cut = rng.uniform(lo + min_side, hi - min_side)
    gap = corridor if corridor and rng.random() < 0.35 and hi - lo > 2 * min_side + corridor else 0
    for at in ((cut,) if not gap else (cut - gap / 2, cut + gap / 2)):
        walls.append(("x" if vertical else "y", at,
                      (room.y0, room.y1) if vertical else (room.x0, room.x1)))
    if vertical:
        a, b = Room(room.x0, room.y0, cut - gap / 2, room.y1), Room(cut + gap / 2, room.y0,
                                                                     room.x1, room.y1)
    else:
        a, b = Room(room.x0, room.y0, room.x1, cut - gap / 2), Room(room.x0, cut + gap / 2,
                                                                     room.x1, room.y1)
    if gap:
        rooms.append(Room(*((cut - gap / 2, room.y0, cut + gap / 2, room.y1) if vertical
                            else (room.x0, cut - gap / 2, room.x1, cut + gap / 2)),
                          corridor=True))
    _split(a, rng, min_side, rooms, walls, corridor)
    _split(b, rng, min_side, rooms, walls, corridor)


def _wall_with_doors(axis: str, at: float, span: tuple[float, float], doors: list[float],
                     rgb, door_width: float, material=None) -> list:
    """Wall segments along ``span`` at x = at (axis 'x') or y = at, cut by doorways;
    textured with ``material`` when one is given, else flat ``rgb``."""
    def _box(lo, hi, rgb):
        return _textured_box(lo, hi, material) if material is not None else _flat(lo, hi, rgb)

    pieces, start = [], span[0]
    for c in sorted(doors) + [None]:
        end = span[1] if c is None else c - door_width / 2
        if end - start > 0.05:
            t = WALL_THICKNESS / 2
            lo, hi = ((at - t, start, 0), (at + t, end, WALL_HEIGHT)) if axis == "x" else \
                ((start, at - t, 0), (end, at + t, WALL_HEIGHT))
            pieces.append(_box(lo, hi, rgb))
        if c is not None:
            start = c + door_width / 2
            lintel = ((at - WALL_THICKNESS / 2, c - door_width / 2, 2.05),
                      (at + WALL_THICKNESS / 2, c + door_width / 2, WALL_HEIGHT)) \
                if axis == "x" else ((c - door_width / 2, at - WALL_THICKNESS / 2, 2.05),
                                     (c + door_width / 2, at + WALL_THICKNESS / 2, WALL_HEIGHT))
            pieces.append(_box(*lintel, rgb))
    return pieces


def _furniture(room: Room, rng: np.random.Generator, keep_clear: list[tuple],
               swap=None) -> list:
    """Tables, shelves and beds: boxes kept off the doorways' approach. ``swap(lo, hi)``, when
    given, may return a public model to stand in the box's place instead (None: keep it)."""
    out = []
    for _ in range(rng.integers(1, 5)):
        kind = rng.choice(["table", "shelf", "bed", "cabinet"])
        sx, sy, h = {"table": (rng.uniform(0.6, 1.6), rng.uniform(0.6, 1.0), 0.75),
                     "shelf": (rng.uniform(0.8, 2.0), 0.4, rng.uniform(1.2, 2.0)),
                     "bed": (rng.uniform(1.4, 2.0), rng.uniform(0.9, 1.6), 0.5),
                     "cabinet": (rng.uniform(0.4, 1.0), rng.uniform(0.4, 0.6), 0.9)}[kind]
        if rng.random() < 0.5:
            sx, sy = sy, sx
        if room.x1 - room.x0 < sx + 0.6 or room.y1 - room.y0 < sy + 0.6:
            continue
        x = rng.uniform(room.x0 + 0.15, room.x1 - 0.15 - sx)
        y = rng.uniform(room.y0 + 0.15, room.y1 - 0.15 - sy)
        if any(x - 0.8 < cx < x + sx + 0.8 and y - 0.8 < cy < y + sy + 0.8
               for cx, cy in keep_clear):
            continue
        rgb = rng.integers(30, 240, 3)
        model = swap((x, y, 0.0), (x + sx, y + sy, h)) if swap else None
        if model:
            out += model
        elif kind == "table":  # a top on four legs: free space underneath
            out.append(_flat((x, y, h - 0.05), (x + sx, y + sy, h), rgb))
            for lx, ly in ((x, y), (x + sx - 0.06, y), (x, y + sy - 0.06),
                           (x + sx - 0.06, y + sy - 0.06)):
                out.append(_flat((lx, ly, 0), (lx + 0.06, ly + 0.06, h - 0.05), rgb))
        else:
            out.append(_flat((x, y, 0), (x + sx, y + sy, h), rgb))
    return out


def _clutter(room: Room, rng: np.random.Generator, keep_clear: list[tuple],
             style: Style, swap=None) -> list:
    """Small objects of many heights (boxes 0.15-1.2 m, obstacles), rugs (2 cm, free) and
    wall shelves above 1.6 m (free below), kept off the doorways' approach; ``swap`` as in
    ``_furniture``, for the boxes."""
    out = []
    w, d = room.x1 - room.x0, room.y1 - room.y0
    for _ in range(rng.integers(0, style.clutter + 1)):
        kind = rng.choice(["box", "box", "rug", "high_shelf"])
        if kind == "rug":
            sx, sy, z0, z1 = rng.uniform(0.8, 2.5), rng.uniform(0.6, 2.0), 0.0, 0.02
        elif kind == "high_shelf":
            sx, sy = rng.uniform(0.6, 1.6), 0.3
            z0 = rng.uniform(1.65, 2.0)
            z1 = z0 + 0.05
        else:
            sx, sy, z0, z1 = rng.uniform(0.2, 0.6), rng.uniform(0.2, 0.6), 0.0, \
                rng.uniform(0.15, 1.2)
        if rng.random() < 0.5:
            sx, sy = sy, sx
        if w < sx + 0.4 or d < sy + 0.4:
            continue
        x = rng.uniform(room.x0 + 0.1, room.x1 - 0.1 - sx)
        y = rng.uniform(room.y0 + 0.1, room.y1 - 0.1 - sy)
        if kind != "rug" and any(x - 0.8 < cx < x + sx + 0.8 and y - 0.8 < cy < y + sy + 0.8
                                 for cx, cy in keep_clear):
            continue
        colour = style.colour(rng, lo=30)
        model = swap((x, y, z0), (x + sx, y + sy, z1)) if swap and kind == "box" else None
        out += model or [_flat((x, y, z0), (x + sx, y + sy, z1), colour)]
    return out


def _pillars(room: Room, rng: np.random.Generator, keep_clear: list[tuple],
             rgb) -> list:
    """A grid of square pillars through a large open room."""
    out = []
    step = rng.uniform(2.5, 4.0)
    side = rng.uniform(0.25, 0.5)
    for x in np.arange(room.x0 + step, room.x1 - 1.0, step):
        for y in np.arange(room.y0 + step, room.y1 - 1.0, step):
            if any(abs(x - cx) < 1.0 and abs(y - cy) < 1.0 for cx, cy in keep_clear):
                continue
            out.append(_flat((x - side / 2, y - side / 2, 0),
                             (x + side / 2, y + side / 2, WALL_HEIGHT), rgb))
    return out


def generate_scene(seed: int, size: tuple[float, float] = (8.0, 16.0),
                   min_room: float = 2.5, floorless: float = 0.0, furniture: float = 0.0,
                   library: dict[str, list] | None = None):
    """A trimesh.Scene and a description of its layout (with its ``style``). With
    probability ``floorless`` (drawn on a stream of its own, so the rest of the scene is the
    same either way) the floor mesh is left out, as in meshes that have none; the renderer
    then assumes and draws one (``e2e.render_dataset``). With ``furniture`` > 0, each
    furniture and clutter box is replaced with that probability by a public model of the
    same role (``furniture_library``, or ``library``) scaled into its place, also drawn on
    a stream of its own: the layout, and every box not replaced, stay the same."""
    import trimesh
    from trimesh.visual.material import SimpleMaterial

    rng = np.random.default_rng(seed)
    style = Style.draw(rng)
    swaps = {"furniture": None, "clutter": None}
    models_used: list[str] = []
    if furniture > 0:
        library = furniture_library() if library is None else library
        pick = np.random.default_rng([seed, 3])

        def make_swap(role):
            def swap(lo, hi):
                if pick.random() >= furniture or not library.get(role):
                    return None
                placed = _placed(library[role], lo, hi, pick)
                if placed is None:
                    return None
                models_used.append(placed[0])
                return placed[1]
            return swap
        swaps = {role: make_swap(role) for role in swaps}
    w, d = (float(np.round(rng.uniform(*size) * 4) / 4) for _ in range(2))
    rooms: list[Room] = []
    walls: list[tuple] = []
    min_side = rng.uniform(4.0, 6.0) if style.open_plan else min_room
    _split(Room(0.0, 0.0, w, d), rng, min_side, rooms, walls, style.corridor)
    parts = _floor(w, d, rng, style)
    no_floor = bool(np.random.default_rng([seed, 2]).random() < floorless)
    floor_parts = len(parts)
    # a few wall materials per scene (the renderer draws one mesh per material)
    materials = [SimpleMaterial(image=_texture(rng, style.colour(rng), ("stripes", "bricks",
                                                                         "plaster", "tiles")))
                 for _ in range(2)] if style.textured_walls else []
    doors_at = []
    for axis, at, span in walls:
        width = rng.uniform(*DOOR_WIDTH)
        length = span[1] - span[0]
        n_doors = 1 if length < 6 else 2
        centres = sorted(rng.uniform(span[0] + width, span[1] - width, n_doors)) \
            if length > 2 * width + 0.2 else [span[0] + length / 2]
        material = materials[rng.integers(len(materials))] if materials else None
        parts += _wall_with_doors(axis, at, span, centres, style.colour(rng), width, material)
        doors_at += [(at, c) if axis == "x" else (c, at) for c in centres]
    outer = style.colour(rng)
    t = WALL_THICKNESS
    top = WALL_HEIGHT
    for lo, hi in (((-t, -t, 0), (0, d + t, top)), ((w, -t, 0), (w + t, d + t, top)),
                   ((0, -t, 0), (w, 0, top)), ((0, d, 0), (w, d + t, top))):
        parts.append(_textured_box(lo, hi, materials[0]) if materials else _flat(lo, hi, outer))
    for room in rooms:
        parts += _furniture(room, rng, doors_at, swaps["furniture"])
        if not room.corridor:
            parts += _clutter(room, rng, doors_at, style, swaps["clutter"])
            if style.open_plan and min(room.x1 - room.x0, room.y1 - room.y0) > 5.0:
                parts += _pillars(room, rng, doors_at, outer)
    if no_floor:
        parts = parts[floor_parts:]
    scene = trimesh.Scene(parts)
    layout = {"seed": seed, "size_m": [w, d], "rooms": len(rooms), "walls": len(walls),
              "doors": len(doors_at), "parts": len(parts), "style": asdict(style),
              "floor": not no_floor, "models": sorted(models_used)}
    return scene, layout


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m scenes.generate", description=__doc__)
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--out", default="scenes/generated")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--size", type=float, nargs=2, default=(8.0, 16.0), metavar=("MIN", "MAX"),
                    help="building side in metres, uniform in MIN..MAX (8 16)")
    ap.add_argument("--floorless", type=float, default=0.0, metavar="P",
                    help="the share of scenes left without a floor mesh (0)")
    ap.add_argument("--furniture", type=float, default=0.0, metavar="P",
                    help="replace each furniture / clutter box with probability P by a public "
                    "model (scenes/furniture: Gazebo models, CC-BY-3.0) scaled into its place (0)")
    args = ap.parse_args(argv)
    if not 0 <= args.furniture <= 1 or not 0 <= args.floorless <= 1:
        ap.error("--furniture and --floorless are probabilities in [0, 1]")
    library = furniture_library() if args.furniture > 0 else None
    out = Path(args.out)
    seeds = np.random.SeedSequence(args.seed).generate_state(args.count)
    for k, s in enumerate(seeds):
        scene, layout = generate_scene(int(s), tuple(args.size), floorless=args.floorless,
                                       furniture=args.furniture, library=library)
        path = out / f"generated_{k:04d}" / "scene.glb"
        atomic_write(path, lambda t, scene=scene: scene.export(t, file_type="glb"))
        (path.parent / "layout.json").write_text(json.dumps(
            {**layout, "run_seed": args.seed, "index": k}, indent=2))
        print(f"{path}: {layout['size_m'][0]:.2f} x {layout['size_m'][1]:.2f} m, "
              f"{layout['rooms']} rooms, {layout['doors']} doorways, {layout['parts']} parts"
              + ("" if layout["floor"] else ", no floor")
              + (f", {len(layout['models'])} public models" if layout["models"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())

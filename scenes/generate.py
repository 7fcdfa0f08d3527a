"""Procedural indoor scenes: ``python -m scenes.generate --count N --out scenes/generated/``.

Each scene is a building of W x D metres split recursively into rooms (a split may
leave a corridor between its halves), with a doorway in every inner wall, furniture
boxes against the walls and in the middle of rooms, a textured floor, and a colour per
wall and piece of furniture. Meshes are GLB in metres, Z up, like the project's real
scenes, so they load, slice and render the same way. One seed decides everything.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planners.npz import atomic_write

WALL_HEIGHT = 2.6
WALL_THICKNESS = 0.12
DOOR_WIDTH = (0.9, 1.3)


@dataclass
class Room:
    x0: float
    y0: float
    x1: float
    y1: float


def _box(lo, hi, rgb):
    import trimesh

    b = trimesh.creation.box(extents=np.subtract(hi, lo))
    b.apply_translation(np.add(lo, hi) / 2)
    b.visual.face_colors = np.array([*rgb, 255], np.uint8)
    return b


def _floor(x1: float, y1: float, rng: np.random.Generator):
    """A floor slab (top at z = 0) with a procedural tile or plank texture."""
    import trimesh
    from PIL import Image

    px = 64
    base = rng.integers(90, 220, 3)
    other = np.clip(base + rng.integers(-60, 60, 3), 0, 255)
    i, j = np.mgrid[:px, :px]
    if rng.random() < 0.5:  # tiles
        pattern = ((i // 16 + j // 16) % 2)[..., None]
    else:  # planks with grain
        pattern = ((j // 8) % 2)[..., None] * 0.6 + 0.4 * (np.sin(i / 3.0 + j) > 0)[..., None]
    tex = (base * (1 - pattern) + other * pattern).astype(np.uint8)
    noise = rng.integers(-12, 12, tex.shape)
    image = Image.fromarray(np.clip(tex.astype(int) + noise, 0, 255).astype(np.uint8))
    v = np.array([[0, 0, 0], [x1, 0, 0], [x1, y1, 0], [0, y1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    uv = v[:, :2] / 1.0  # one texture tile per metre
    mesh = trimesh.Trimesh(v, faces, process=False)
    mesh.visual = trimesh.visual.TextureVisuals(
        uv=uv, material=trimesh.visual.material.SimpleMaterial(image=image))
    slab = _box((0, 0, -0.1), (x1, y1, -0.005), (80, 80, 80))  # underside, below the floor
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
                            else (room.x0, cut - gap / 2, room.x1, cut + gap / 2))))
    _split(a, rng, min_side, rooms, walls, corridor)
    _split(b, rng, min_side, rooms, walls, corridor)


def _wall_with_doors(axis: str, at: float, span: tuple[float, float], doors: list[float],
                     rgb, door_width: float) -> list:
    """Wall segments along ``span`` at x = at (axis 'x') or y = at, cut by doorways."""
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


def _furniture(room: Room, rng: np.random.Generator, keep_clear: list[tuple]) -> list:
    """Tables, shelves and beds: boxes kept off the doorways' approach."""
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
        if kind == "table":  # a top on four legs: free space underneath
            out.append(_box((x, y, h - 0.05), (x + sx, y + sy, h), rgb))
            for lx, ly in ((x, y), (x + sx - 0.06, y), (x, y + sy - 0.06),
                           (x + sx - 0.06, y + sy - 0.06)):
                out.append(_box((lx, ly, 0), (lx + 0.06, ly + 0.06, h - 0.05), rgb))
        else:
            out.append(_box((x, y, 0), (x + sx, y + sy, h), rgb))
    return out


def generate_scene(seed: int, size: tuple[float, float] = (8.0, 16.0),
                   min_room: float = 2.5, corridor: float = 1.5):
    """A trimesh.Scene and a description of its layout."""
    import trimesh

    rng = np.random.default_rng(seed)
    w, d = (float(np.round(rng.uniform(*size) * 4) / 4) for _ in range(2))
    rooms: list[Room] = []
    walls: list[tuple] = []
    _split(Room(0.0, 0.0, w, d), rng, min_room, rooms, walls, corridor)
    parts = _floor(w, d, rng)
    doors_at = []
    for axis, at, span in walls:
        width = rng.uniform(*DOOR_WIDTH)
        length = span[1] - span[0]
        n_doors = 1 if length < 6 else 2
        centres = sorted(rng.uniform(span[0] + width, span[1] - width, n_doors)) \
            if length > 2 * width + 0.2 else [span[0] + length / 2]
        parts += _wall_with_doors(axis, at, span, centres, rng.integers(120, 250, 3), width)
        doors_at += [(at, c) if axis == "x" else (c, at) for c in centres]
    outer = rng.integers(120, 250, 3)
    t = WALL_THICKNESS
    top = WALL_HEIGHT
    for lo, hi in (((-t, -t, 0), (0, d + t, top)), ((w, -t, 0), (w + t, d + t, top)),
                   ((0, -t, 0), (w, 0, top)), ((0, d, 0), (w, d + t, top))):
        parts.append(_box(lo, hi, outer))
    for room in rooms:
        parts += _furniture(room, rng, doors_at)
    scene = trimesh.Scene(parts)
    layout = {"seed": seed, "size_m": [w, d], "rooms": len(rooms), "walls": len(walls),
              "doors": len(doors_at), "parts": len(parts)}
    return scene, layout


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m scenes.generate", description=__doc__)
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--out", default="scenes/generated")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--size", type=float, nargs=2, default=(8.0, 16.0), metavar=("MIN", "MAX"),
                    help="building side in metres, uniform in MIN..MAX (8 16)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    seeds = np.random.SeedSequence(args.seed).generate_state(args.count)
    for k, s in enumerate(seeds):
        scene, layout = generate_scene(int(s), tuple(args.size))
        path = out / f"generated_{k:04d}" / "scene.glb"
        atomic_write(path, lambda t, scene=scene: scene.export(t, file_type="glb"))
        (path.parent / "layout.json").write_text(json.dumps(
            {**layout, "run_seed": args.seed, "index": k}, indent=2))
        print(f"{path}: {layout['size_m'][0]:.2f} x {layout['size_m'][1]:.2f} m, "
              f"{layout['rooms']} rooms, {layout['doors']} doorways, {layout['parts']} parts")
    return 0


if __name__ == "__main__":
    sys.exit(main())

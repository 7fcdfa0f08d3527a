"""How often a navigable cell's view sees the obstacle in the cell it faces.

The paper's mapper decides "is the cell in front an obstacle" from one view; the answer can
be learned only where that cell's obstacle is in the picture. For sampled (navigable cell,
direction) pairs whose facing cell is an obstacle, this renders depth at each camera pitch and
counts the views in which at least ``min_pixels`` pixels land inside the facing cell's
footprint and the slicer's obstacle band. A level 90-degree camera at 1.25 m sees the floor
only from 1.25 m ahead, so low obstacles right in front are out of view.

    python -m e2e.nav.visibility scenes/train/small_house/scene.glb --pitch 0 -20 -30 -40
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from e2e.nav.views import VIEW_DIRECTIONS
from planners.grid import ACTIONS
from renderers.settings import ViewSettings
from scenes.mesh import load_mesh
from scenes.slice import BAND, SceneSlice, slice_mesh


def facing_obstacles(grid: SceneSlice) -> np.ndarray:
    """(K, 5) int: (row, col, direction, row', col') for every navigable cell whose
    neighbour along ACTIONS[direction] is an obstacle."""
    out = []
    h, w = grid.navigable.shape
    rows, cols = np.nonzero(grid.navigable)
    for k, (dr, dc) in enumerate(ACTIONS):
        rr, cc = rows + dr, cols + dc
        inside = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
        r, c, rr, cc = rows[inside], cols[inside], rr[inside], cc[inside]
        hit = grid.obstacle[rr, cc]
        out.append(np.stack([r[hit], c[hit], np.full(hit.sum(), k), rr[hit], cc[hit]], 1))
    return np.concatenate(out).astype(np.int64)


def visible_fraction(mesh_path: str | Path, pitches: list[float], samples: int = 300,
                     camera_height: float = ViewSettings.camera_height,
                     hfov: float = ViewSettings.hfov, image_size: int = 64,
                     band: tuple[float, float] = BAND, min_pixels: int = 3,
                     seed: int = 0) -> dict:
    """{pitch: fraction of the sampled facing-obstacle views that see the obstacle}."""
    from renderers.offscreen import ViewRenderer, backproject, camera_pose

    mesh = load_mesh(mesh_path)
    grid = slice_mesh(mesh, cell=0.25)
    cases = facing_obstacles(grid)
    if len(cases) == 0:
        raise ValueError(f"{mesh_path}: no navigable cell faces an obstacle")
    pick = np.random.default_rng(seed).choice(len(cases), min(samples, len(cases)),
                                              replace=False)
    half = grid.cell / 2
    out = {}
    with ViewRenderer(mesh.parts, image_size, hfov) as renderer:
        for pitch in pitches:
            seen = 0
            for r, c, k, rr, cc in cases[pick]:
                pos = np.array(grid.cell_centre(r, c, camera_height))
                _, depth = renderer.render(pos, VIEW_DIRECTIONS[k], depth=True, pitch=pitch)
                pts = backproject(depth, camera_pose(pos, VIEW_DIRECTIONS[k], pitch), hfov)
                x0, y0, _ = grid.cell_centre(rr, cc, 0.0)
                z = pts[:, 2] - grid.floor_z
                inside = (np.abs(pts[:, 0] - x0) <= half) & (np.abs(pts[:, 1] - y0) <= half) \
                    & (z >= band[0]) & (z <= band[1])
                seen += int(inside.sum() >= min_pixels)
            out[float(pitch)] = seen / len(pick)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m e2e.nav.visibility", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("meshes", nargs="+", help="scene meshes (GLB/OBJ/PLY, Z up)")
    ap.add_argument("--pitch", type=float, nargs="+", default=[0.0, -20.0, -30.0, -40.0])
    ap.add_argument("--samples", type=int, default=300, help="views per mesh (300)")
    ViewSettings.add_arguments(ap, ("camera_height",))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, help="write {mesh: {pitch: fraction}} here")
    args = ap.parse_args(argv)
    result = {}
    for m in args.meshes:
        result[m] = visible_fraction(m, args.pitch, args.samples, args.camera_height,
                                     seed=args.seed)
        print(m, "  ".join(f"pitch {p:+.0f}: {f:.2f}" for p, f in result[m].items()),
              flush=True)
    if args.json:
        args.json.write_text(json.dumps({"seed": args.seed, "samples": args.samples,
                                         "camera_height": args.camera_height,
                                         "visible": result}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Contact sheet of views: ``python -m renderers.sheet MESH --out views.png``.

One row per random navigable cell (``--cells``), its four views left to right (view k
faces the neighbour along action k: -y, +y, -x, +x). With ``--compare``, each cell's
row is followed by the same views rendered as the benchmark's baseline (parts as
loaded, pyrender's PBR shader and 4x multisampling), and the mean absolute difference
is printed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from renderers.settings import COMPASS, ViewSettings


def render_cells(parts, positions: list[tuple[float, float, float]], view: ViewSettings,
                 gl: str, **overrides) -> np.ndarray:
    """(cells, 4, S, S, 3) uint8 views of each position, in the COMPASS order."""
    from renderers.offscreen import ViewRenderer

    with ViewRenderer(parts, gl=gl, **{**view.renderer_options(), **overrides}) as r:
        return np.stack([np.stack([r.render(p, d, pitch=view.pitch) for d in COMPASS])
                         for p in positions])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m renderers.sheet", description=__doc__)
    ap.add_argument("mesh")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--cells", type=int, default=4, help="rows: random navigable cells (4)")
    ViewSettings.add_arguments(ap)
    ap.add_argument("--gl", choices=("auto", "egl", "osmesa"), default="auto")
    ap.add_argument("--compare", action="store_true",
                    help="add a row of baseline renders under each cell's row")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    from PIL import Image

    from renderers.benchmark import BASELINE
    from renderers.offscreen import select_gl
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    select_gl(args.gl)
    mesh = load_mesh(args.mesh)
    grid = slice_mesh(mesh)
    cells = np.argwhere(grid.navigable)
    if len(cells) == 0:
        print(f"error: {args.mesh}: no navigable cell to render from", file=sys.stderr)
        return 2
    pick = cells[np.random.default_rng(args.seed).choice(len(cells), min(args.cells,
                                                                         len(cells)),
                                                         replace=False)]
    view = ViewSettings.from_args(args)
    positions = [grid.cell_centre(r, c, view.camera_height) for r, c in pick]
    views = render_cells(mesh.parts, positions, view, args.gl)
    rows = [views]
    if args.compare:
        base = render_cells(mesh.parts, positions, view, args.gl, **BASELINE)
        diff = np.abs(views.astype(float) - base).mean()
        print(f"mean absolute difference from the baseline: {diff:.2f} grey levels")
        rows = [views, base]
    sheet = np.stack(rows, axis=1).reshape(-1, 4, *views.shape[2:])  # cell rows interleaved
    sheet = np.concatenate([np.concatenate(list(row), axis=1) for row in sheet], axis=0)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(sheet).save(args.out)
    print(f"wrote {args.out}: {len(pick)} cells x 4 views"
          + (" (each followed by its baseline row)" if args.compare else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())

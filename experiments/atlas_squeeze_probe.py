"""Do the Open-RMF airport's false obstacles come from textures squeezed in the atlas?

    python experiments/atlas_squeeze_probe.py   (about 2 min on one thread)

The airport terminal's floors repeat their 128 px images up to 283 x 65 times; before
``renderers.meshprep.MIN_TILE_PX`` the atlas shrank one repeat to 4.7-15 px, a flat colour
from the camera. This renders the views of 300 of its cells (seed 0) that face a navigable
cell, once as before (MIN_TILE_PX = 0) and once with the fix (16), and prints the shipped
mapper's false obstacles, view by view, on each. Needs the airport's mesh and rendered grid
(bash scripts/e2e_data.sh unseen).
"""

from __future__ import annotations

import sys

import numpy as np

MESH = "data/e2e/scenes_unseen_rmf/airport_terminal.glb"
GRID = "data/e2e/unseen/airport_terminal/grid.npz"


def main() -> int:
    import torch

    from e2e.model import load_e2e
    from e2e.nav.views import VIEW_DIRECTIONS
    from planners.grid import ACTIONS
    from renderers import meshprep
    from renderers.offscreen import ViewRenderer
    from renderers.settings import ViewSettings
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    torch.set_num_threads(1)
    mesh = load_mesh(MESH)
    grid = slice_mesh(mesh)
    rendered = np.load(GRID)
    assert (rendered["navigable"] == grid.navigable).all(), "the mesh is not the rendered one"
    cells = rendered["cells"]
    cells = cells[np.random.default_rng(0).choice(len(cells), 300, replace=False)]
    view = ViewSettings()
    mapper, _, _ = load_e2e("checkpoints/e2e_spt_nav15")
    nav = grid.navigable
    out = {}
    for min_px in (0, 16):
        meshprep.MIN_TILE_PX = min_px
        imgs = []
        with ViewRenderer(list(mesh.parts), **view.renderer_options()) as r:
            for rr, cc in cells:
                pos = grid.cell_centre(rr, cc, view.camera_height)
                for k, d in enumerate(VIEW_DIRECTIONS):
                    dr, dc = ACTIONS[k]
                    if nav[rr + dr, cc + dc]:
                        imgs.append(r.render(pos, d, pitch=view.pitch))
        p = torch.sigmoid(mapper.encode(torch.from_numpy(np.stack(imgs)), 128)).numpy()
        out[min_px] = (np.stack(imgs).astype(float), p)
        print(f"MIN_TILE_PX={min_px:2d}: {len(p)} views facing a free cell, false obstacles "
              f"{100 * (p >= 0.5).mean():.2f}%, mean p {p.mean():.3f}")
    changed = np.abs(out[0][0] - out[16][0]).mean(axis=(1, 2, 3)) > 1
    print(f"views the fix changes: {100 * changed.mean():.1f}%; false obstacles among them "
          f"{100 * (out[0][1][changed] >= 0.5).mean():.2f}% before, "
          f"{100 * (out[16][1][changed] >= 0.5).mean():.2f}% after")
    return 0


if __name__ == "__main__":
    sys.exit(main())

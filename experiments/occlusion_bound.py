"""Could occlusion culling make a lean frame cheaper?
``python experiments/occlusion_bound.py [MESH] [--cells 15]``.

For the four views of random navigable cells (pitched camera, 128 px, EGL), the share of the
faces the lean frames draw (runs of ``CULL_RUN`` faces whose boxes reach the frustum) whose
run's bounding box lies wholly behind the frame's own final depth over the box's screen
rectangle: what a box test against a depth pyramid (Hi-Z) could leave out with every occluder
known for free. An upper bound: a real renderer must first draw some occluders to get a depth
to test against, and a frame's cost follows the faces it draws (docs/speed.md).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from renderers.offscreen import _CORNERS, ViewRenderer, frustum_keep, select_gl  # noqa: E402
from renderers.settings import COMPASS, ViewSettings  # noqa: E402
from scenes.mesh import load_mesh  # noqa: E402
from scenes.slice import slice_mesh  # noqa: E402


def hidden_runs(draw: dict, keep: np.ndarray, view: np.ndarray, depth: np.ndarray,
                yfov: float, znear: float) -> np.ndarray:
    """Which kept runs of one draw have boxes wholly behind ``depth`` (linear, far where
    nothing was hit) over their screen rectangles; boxes reaching the near plane never are."""
    size = depth.shape[0]
    idx = np.flatnonzero(keep)
    lo, hi = draw["lo"][idx], draw["hi"][idx]
    corners = np.where(_CORNERS[None], hi[:, None], lo[:, None])  # (R, 8, 3)
    cam = corners @ view[:3, :3].T + view[:3, 3]
    z = -cam[..., 2]
    f = 1 / math.tan(yfov / 2)
    x = np.clip(cam[..., 0] / np.maximum(z, 1e-6) * f, -1, 1)
    y = np.clip(cam[..., 1] / np.maximum(z, 1e-6) * f, -1, 1)
    c0 = np.floor((x.min(1) + 1) / 2 * size).astype(int).clip(0, size - 1)
    c1 = np.ceil((x.max(1) + 1) / 2 * size).astype(int).clip(1, size)
    r0 = np.floor((1 - y.max(1)) / 2 * size).astype(int).clip(0, size - 1)
    r1 = np.ceil((1 - y.min(1)) / 2 * size).astype(int).clip(1, size)
    hidden = np.zeros(len(idx), bool)
    for j in np.flatnonzero((z > znear).all(1)):
        hidden[j] = z[j].min() > depth[r0[j]:r1[j], c0[j]:c1[j]].max() + 1e-3
    return idx[hidden]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mesh", nargs="?", default="scenes/train/small_house/scene.glb")
    ap.add_argument("--cells", type=int, default=15)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    select_gl("egl")
    mesh = load_mesh(args.mesh)
    grid = slice_mesh(mesh)
    cells = np.argwhere(grid.navigable)
    pick = cells[np.random.default_rng(args.seed).integers(len(cells), size=args.cells)]
    view = ViewSettings()
    faces = kept = hidden = 0
    with ViewRenderer(mesh.parts, view.image_size, gl="egl") as r:
        r.render((0.0, 0.0, view.camera_height), COMPASS[0])
        if not r.lean:
            print(f"{args.mesh}: the lean frames cannot draw this scene", file=sys.stderr)
            return 1
        cam = r.scene.main_camera_node.camera
        for row, col in pick:
            pos = grid.cell_centre(row, col, view.camera_height)
            for d in COMPASS:
                _, depth = r.render(pos, d, depth=True, pitch=view.pitch)
                depth = np.where(depth > 0, depth, cam.zfar)
                pose = r.scene.get_pose(r.scene.main_camera_node)
                for draw in r._frames.draws:
                    keep = frustum_keep(draw["lo"], draw["hi"], pose, math.degrees(cam.yfov),
                                        cam.znear, cam.zfar)
                    n = (draw["end"] - draw["first"]) // 3
                    faces += n.sum()
                    kept += n[keep].sum()
                    hidden += n[hidden_runs(draw, keep, np.linalg.inv(pose), depth, cam.yfov,
                                            cam.znear)].sum()
    views = 4 * len(pick)
    print(f"{args.mesh}: {views} views, {faces / views:.0f} faces a view (prepared); in the "
          f"frustum {kept / faces:.1%}; of those, boxes wholly behind the final depth "
          f"{hidden / kept:.1%}; left to draw with such culling {(kept - hidden) / faces:.1%} "
          f"({kept / max(kept - hidden, 1):.2f}x fewer faces than the lean frames draw)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

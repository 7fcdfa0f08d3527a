"""Where a rendered view's time goes (issue 50, rendering): ``python
experiments/render_profile.py [MESH] [--rounds 3]``, one process, LP_NUM_THREADS as set.

Renders the same views of random navigable cells (default: the bundled small house) at 128 px
with the default settings, then changes one thing at a time, in alternating rounds on the same
views, and prints each path's median ms a view:

- *default*: as ``e2e.render_dataset`` renders;
- *nothing drawn*: the meshes hidden, so a frame is pyrender's Python, the clear and the
  read-back (the per-frame overhead that batching views into one frame could save);
- *16 px*: the same scene at 16x16, so pixels cost almost nothing and what is left is the
  geometry (vertex work, clipping, binning) and pyrender's per-draw Python;
- *back faces culled*: without ``SKIP_CULL_FACES`` (not usable as such: Gazebo meshes wind
  their faces both ways; it says what culling could save).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from renderers.benchmark import DEFAULT_MESH  # noqa: E402
from renderers.offscreen import ViewRenderer, camera_pose, select_gl  # noqa: E402
from renderers.settings import COMPASS, ViewSettings  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mesh", nargs="?", default=str(DEFAULT_MESH))
    ap.add_argument("--cells", type=int, default=60, help="cells (4 views each; 60)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--gl", default="egl")
    args = ap.parse_args(argv)
    select_gl(args.gl)
    import pyrender

    from renderers.meshprep import prepare_parts
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    m = load_mesh(args.mesh)
    grid = slice_mesh(m)
    cells = np.argwhere(grid.navigable)
    pick = cells[np.random.default_rng(0).integers(len(cells), size=args.cells)]
    view = ViewSettings()
    poses = [camera_pose(np.asarray(grid.cell_centre(r, c, view.camera_height), float), d,
                         view.pitch) for r, c in pick for d in COMPASS]
    options = {**view.renderer_options(), "gl": args.gl}
    big = ViewRenderer(m.parts, **{**options, "image_size": 128})
    small = ViewRenderer(m.parts, **{**options, "image_size": 16})
    flags = pyrender.RenderFlags

    def frames(r: ViewRenderer, flag) -> float:
        r.renderer.render(r.scene, flags=flag)  # warm
        t0 = time.perf_counter()
        for pose in poses:
            r.scene.set_pose(r.camera, pose)
            r.scene.set_pose(r.light, pose)
            r.renderer.render(r.scene, flags=flag)
        return 1000 * (time.perf_counter() - t0) / len(poses)

    def hidden(r: ViewRenderer) -> float:
        for n in r.scene.mesh_nodes:
            n.mesh.is_visible = False
        try:
            return frames(r, flags.SKIP_CULL_FACES)
        finally:
            for n in r.scene.mesh_nodes:
                n.mesh.is_visible = True

    paths = {"default": lambda: frames(big, flags.SKIP_CULL_FACES),
             "nothing drawn": lambda: hidden(big),
             "16 px": lambda: frames(small, flags.SKIP_CULL_FACES),
             "back faces culled": lambda: frames(big, flags.NONE)}
    times: dict[str, list[float]] = {k: [] for k in paths}
    for _ in range(args.rounds):
        for name, run in paths.items():
            times[name].append(run())
    faces = sum(len(p.faces) for p in prepare_parts(m.parts, view.cluster))
    print(f"{Path(args.mesh).parent.name}: {len(poses)} views, {len(m.triangles)} faces "
          f"({faces} after meshprep), median of {args.rounds} rounds")
    print("| path | ms a view | share of default |")
    print("|---|---|---|")
    base = statistics.median(times["default"])
    for name, ts in times.items():
        t = statistics.median(ts)
        print(f"| {name} | {t:.2f} | {t / base:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

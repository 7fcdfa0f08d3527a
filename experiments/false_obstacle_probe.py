"""Which views does the shipped navigation mapper read as obstacles where the cell ahead is
free? A probe of a few rendered scenes, no crops needed.

    python experiments/false_obstacle_probe.py data/e2e/unseen/airport_terminal \
        data/e2e/val/rmf_office

For each scene folder (``e2e.render_dataset`` output): 60 cells from each of 4 views files
drawn with seed 0, every view of such a cell that faces a navigable cell (so the cell ahead
is free); the mapper's probability for each view alone, the share of views at p >= 0.5
(false obstacles, view by view), by the share of near-black pixels in the view (black: the
mesh ends there). ``--sheet PNG`` writes, for the first scene, up to 8 such false-obstacle
views above 8 views read as free.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    import torch

    from e2e.model import load_e2e
    from e2e.nav.views import decode_views
    from planners.grid import ACTIONS

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--checkpoint", default="checkpoints/e2e_spt_nav15")
    ap.add_argument("--sheet", default="")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    mapper, _, _ = load_e2e(args.checkpoint)
    bins = (0, 0.05, 0.25, 0.5, 1.01)
    for n, root in enumerate(map(Path, args.scenes)):
        rng = np.random.default_rng(0)
        grid = np.load(root / "grid.npz")
        nav, cells = grid["navigable"], grid["cells"]
        files = sorted(root.glob("views_*.npz"))
        imgs, black = [], []
        for f in rng.choice(files, min(4, len(files)), replace=False):
            first = int(f.stem.split("_")[1]) * 256
            views = decode_views(dict(np.load(f)))
            for i in rng.choice(len(views), min(60, len(views)), replace=False):
                r, c = cells[first + i]
                for k, (dr, dc) in enumerate(ACTIONS):
                    rr, cc = r + dr, c + dc
                    if 0 <= rr < nav.shape[0] and 0 <= cc < nav.shape[1] and nav[rr, cc]:
                        imgs.append(views[i, k])
                        black.append(float((views[i, k].max(-1) < 8).mean()))
        p = torch.sigmoid(mapper.encode(torch.from_numpy(np.stack(imgs)), 128)).numpy()
        black = np.array(black)
        cols = []
        for a, b in zip(bins, bins[1:], strict=False):
            m = (black >= a) & (black < b)
            fo = f"{100 * (p[m] >= 0.5).mean():5.1f}%" if m.any() else "    -"
            cols.append(f"black {a:.2f}-{min(b, 1):.2f}: {m.sum():4d} views, {fo}")
        high = [round(float(x), 2) for x in np.sort(p[p >= 0.5])[:8]]
        print(f"{root.name:22s} {len(p)} views, false obstacles {100 * (p >= 0.5).mean():.2f}% "
              f"(p of those {high}) | " + " | ".join(cols))
        if args.sheet and n == 0:
            from PIL import Image

            fo = np.flatnonzero(p >= 0.5)[:8]
            ok = np.flatnonzero((p < 0.5) & (black < 0.05))[:8]
            rows = [np.concatenate([imgs[i] for i in sel], 1) for sel in (fo, ok) if len(sel)]
            width = max(r.shape[1] for r in rows)
            rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0))) for r in rows]
            Image.fromarray(np.concatenate(rows, 0)).save(args.sheet)
            print(f"wrote {args.sheet}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

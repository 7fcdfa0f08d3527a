"""What a mapper of longer reach says about the cells only its farther outputs see.

    .venv/bin/python experiments/reach_probe.py runs/partial/spt_k25_reach3/checkpoint \
        --data data/e2e/val --max-maps 30 --keep-views 0.5 \
        --json results/e2e/partial_training/reach3_probe_val30_p05.json

With a share P of the views kept (keep seed 0, ``e2e.evaluate``'s), the cells of the first
``--max-maps`` crops of each scene that no kept neighbour's view faces but some kept view
faces from 2..R cells away: how many there are, how many are true obstacles, and what the
mapper calls them (binary at its threshold): the free rule would call them all free, so the
farther outputs earn their place only if they find obstacles there without calling free
cells obstacles. Reads validation only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from e2e.model import load_e2e
from e2e.nav.dataset import RenderedScenes, used_cells
from e2e.nav.mapper import crop_maps, faced_at, faced_cells
from e2e.nav.scoring import EncodedViews, drop_views, kept_cells


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--data", default="data/e2e/val")
    ap.add_argument("--max-maps", type=int, default=30)
    ap.add_argument("--keep-views", type=float, default=0.5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    mapper, _, _ = load_e2e(args.checkpoint)
    mapper.eval()
    reach = mapper.cfg.reach
    data = RenderedScenes(args.data, image_size=mapper.cfg.image_size)
    views = EncodedViews(mapper, data, args.max_maps, bf16=True)
    totals = {"cells": 0, "obstacles": 0, "said_obstacle": 0, "said_right_obstacle": 0,
              "said_wrong_obstacle": 0}
    by_distance = {d: dict(totals) for d in range(2, reach + 1)}
    for s in range(len(data)):
        crops = data.crops[s]
        n = min(len(crops["goals"]), args.max_maps)
        cells, local = used_cells(crops["cell_index"][:n])
        kept = kept_cells(data.names[s], cells, args.keep_views, 0)
        cells, local = drop_views(cells, local, kept)
        probs, zero = views(s, cells)
        index = torch.from_numpy(local)
        with torch.no_grad():
            maps = crop_maps(probs, zero, index, torch.from_numpy(crops["rotation"][:n]),
                             0.0).numpy() >= 0.5
        truth = crops["maps"][:n].astype(bool)
        nearer = faced_cells(index).numpy()
        for d in range(2, reach + 1):
            only = faced_at(index, d).numpy() & ~nearer  # seen first from d cells away
            nearer = nearer | only
            row = by_distance[d]
            row["cells"] += int(only.sum())
            row["obstacles"] += int((only & truth).sum())
            row["said_obstacle"] += int((only & maps).sum())
            row["said_right_obstacle"] += int((only & maps & truth).sum())
            row["said_wrong_obstacle"] += int((only & maps & ~truth).sum())
    for row in by_distance.values():
        for k in totals:
            totals[k] += row[k]
    out = {"checkpoint": args.checkpoint, "data": args.data, "max_maps": args.max_maps,
           "keep_views": args.keep_views, "keep_seed": 0, "reach": reach,
           "by_distance": by_distance, "all": totals,
           "free_rule_accuracy": 1 - totals["obstacles"] / max(totals["cells"], 1),
           "mapper_accuracy": (totals["cells"] - totals["obstacles"] - totals[
               "said_wrong_obstacle"] + totals["said_right_obstacle"]) / max(totals["cells"], 1)}
    print(json.dumps(out, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

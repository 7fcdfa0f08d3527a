"""What the flip estimator's labels say about each cell, with all views and with a share.

    .venv/bin/python experiments/flip_label_probe.py checkpoints/e2e_spt_nav15 \
        --data data/e2e/val --max-maps 30 --keep-views 1 0.5 --unseen free obstacle \
        --json results/e2e/partial_training/flip_labels_val30.json

``e2e.train --estimator flip --flip-rule label`` (the navigation recipe) thresholds the
mapper's map at 0.5, flips candidate cells one at a time through the frozen planner and
labels a cell "obstacle helps" where the flip to obstacle lowers the action-distance loss
(``e2e.nav.flips``). This probe flips *every* candidate (the cells some kept view faces
within the mapper's reach, goal excepted) of the first ``--max-maps`` crops of each scene,
with the views of a share P of the cells kept (keep seed 0, ``e2e.evaluate``'s) and the
cells no kept view faces set by a rule, and counts the labels against the true map: how
often a true wall is labelled obstacle (the labels' recall), how often a free cell is (the
labels' false obstacles, which a mapper trained on them learns to call), and how often a
flip changes nothing (labelled free in training). Split by whether a neighbour's view faces
the cell (distance 1) or only a view 2..R cells away. Reads validation only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from e2e.model import load_e2e
from e2e.nav.dataset import RenderedScenes, used_cells
from e2e.nav.flips import flip_deltas, sample_cells, without_goals
from e2e.nav.mapper import crop_maps, faced_at, faced_cells, unseen_value
from e2e.nav.scoring import EncodedViews, drop_views, kept_cells
from e2e.train import training_maps

KEYS = ("cells", "helps_obstacle", "helps_free", "no_change")


def empty() -> dict:
    return {f"{t}_{k}": 0 for t in ("wall", "free") for k in KEYS}


def count(row: dict, truth: torch.Tensor, delta: torch.Tensor) -> None:
    """Add the picked cells' labels (``delta`` < 0: obstacle helps) to ``row`` by truth."""
    for name, sel in (("wall", truth), ("free", ~truth)):
        d = delta[sel]
        row[f"{name}_cells"] += int(sel.sum())
        row[f"{name}_helps_obstacle"] += int((d < 0).sum())
        row[f"{name}_helps_free"] += int((d > 0).sum())
        row[f"{name}_no_change"] += int((d == 0).sum())


def picked(x: torch.Tensor, idx: torch.Tensor, real: torch.Tensor) -> torch.Tensor:
    """The values of (B, M, M) ``x`` at the picked cells ``idx`` (B, k) that are real."""
    return x.flatten(1).gather(1, idx)[real]


def rates(row: dict) -> dict:
    out = dict(row)
    for t in ("wall", "free"):
        n = max(row[f"{t}_cells"], 1)
        out[f"{t}_labelled_obstacle"] = row[f"{t}_helps_obstacle"] / n
        out[f"{t}_no_change_share"] = row[f"{t}_no_change"] / n
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--data", default="data/e2e/val")
    ap.add_argument("--max-maps", type=int, default=30)
    ap.add_argument("--keep-views", type=float, nargs="+", default=[1.0, 0.5])
    ap.add_argument("--unseen", nargs="+", default=["free"], choices=("free", "obstacle", "full"),
                    help="full: those cells take the mapper's own map from every view "
                    "(e2e.train --train-unseen full)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    mapper, planner, _ = load_e2e(args.checkpoint)
    mapper.eval()
    planner.eval()
    reach = mapper.cfg.reach
    data = RenderedScenes(args.data, image_size=mapper.cfg.image_size)
    views = EncodedViews(mapper, data, args.max_maps, bf16=True)
    results = {}
    for share in args.keep_views:
        for rule in args.unseen:
            by_base = {"base_free_near": empty(), "base_obstacle_near": empty(),
                       "base_free_far": empty(), "base_obstacle_far": empty()}
            for s in range(len(data)):
                crops = data.crops[s]
                n = min(len(crops["goals"]), args.max_maps)
                every, local_full = used_cells(crops["cell_index"][:n])
                cells, local = every, local_full
                kept = np.ones(len(every), bool)
                if share < 1:
                    kept = kept_cells(data.names[s], every, share, 0)
                    cells, local = drop_views(every, local_full, kept)
                probs, zero = views(s, cells)
                index = torch.from_numpy(local)
                rotation = torch.from_numpy(crops["rotation"][:n])
                goals = torch.from_numpy(crops["goals"][:n]).long()
                with torch.no_grad():
                    if rule == "full":  # e2e.train.training_maps's fill, from every view
                        whole, _ = views(s, every)  # rows of every cell, not renumbered
                        masked = np.where((local_full >= 0) & kept[np.maximum(local_full, 0)],
                                          local_full, -1)
                        base = training_maps(whole, zero, torch.from_numpy(masked),
                                             torch.from_numpy(local_full), rotation,
                                             mapper.cfg, "full")
                    else:
                        base = crop_maps(probs, zero, index, rotation, unseen_value(rule))
                    base = (base >= 0.5).float()
                cand = without_goals(faced_cells(index, reach), goals)
                near = faced_at(index, 1)
                truth = torch.from_numpy(crops["maps"][:n].astype(bool))
                dist = torch.from_numpy(crops["dist"][:n]).float()
                k = int(cand.flatten(1).sum(1).max())  # every candidate of every crop
                idx, real = sample_cells(cand, k, torch.Generator().manual_seed(0))
                weight = torch.full_like(dist, 1.0 / dist[0].numel())
                _, delta = flip_deltas(base, planner, goals, dist, weight, idx)
                d, t = delta[real], picked(truth, idx, real)
                b, nr = picked(base, idx, real) > 0.5, picked(near, idx, real)
                for key, sel in (("base_free_near", ~b & nr), ("base_obstacle_near", b & nr),
                                 ("base_free_far", ~b & ~nr), ("base_obstacle_far", b & ~nr)):
                    count(by_base[key], t[sel], d[sel])
            total = empty()
            for row in by_base.values():
                for key in total:
                    total[key] += row[key]
            results[f"P={share:g} unseen={rule}"] = {
                "keep_views": share, "unseen": rule,
                "all": rates(total), **{k: rates(v) for k, v in by_base.items()}}
            r = results[f"P={share:g} unseen={rule}"]["all"]
            print(f"P = {share:g}, unseen {rule}: walls labelled obstacle "
                  f"{r['wall_labelled_obstacle']:.3f} of {r['wall_cells']}, free cells "
                  f"labelled obstacle {r['free_labelled_obstacle']:.3f} of {r['free_cells']}",
                  flush=True)
    out = {"checkpoint": args.checkpoint, "data": args.data, "max_maps": args.max_maps,
           "keep_seed": 0, "reach": reach, "results": results}
    print(json.dumps(out, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()

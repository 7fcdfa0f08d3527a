"""How the M = 30 Fast Marching planner does on crops of real building slices, against the
random-rectangle maps it was trained on: the anytime agent's 30x30 failures come from
distances that leak through long thin walls (experiments/anytime_wall_leak.py), which
building slices are full of.

Crops: M x M windows of the validation scenes' 0.25 m navigable slices
(``data/e2e/val/*/grid.npz``, written by ``bash scripts/e2e_data.sh val``), randomly rotated,
free fraction 0.25-0.95 (the real-world sets' sampler, ``planners.domains.real``), a random
free goal, Fast Marching targets. Beside them the first maps of the rectangle validation set.
For each: the share of cells whose best move the planner picks (``planners.metrics``), and
how often it puts a cell 3 or more moves nearer the goal than it is (the leak).

    python experiments/scene_crops_probe.py --json results/large/scene_crops_probe.json

Validation scenes and sets only: it informs what to train on next.
"""

from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path

import numpy as np
import torch

from planners.checkpoints import load_model
from planners.datasets import load_dataset, random_goals, target_distances
from planners.domains.real import RealSource, real_crops
from planners.evaluate import model_planner
from planners.metrics import action_accuracy
from planners.symmetry import symmetrized


def scores(model, maps, goals, dist) -> dict:
    pred = model_planner(model, batch=32)(maps, goals, False)
    reach = (dist >= 0) & (maps == 0)
    err = pred[reach] - dist[reach]
    acc, cells = action_accuracy(pred, dist, maps)
    return {"accuracy": acc, "cells": cells, "mean_error": float(err.mean()),
            "share_3_nearer": float((err <= -3).mean()),
            "share_3_farther": float((err >= 3).mean())}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default="checkpoints/spt_nav30_fmm")
    ap.add_argument("--grids", default="data/e2e/val/*/grid.npz")
    ap.add_argument("--rectangles", default="data/nav30_fmm_val.npz")
    ap.add_argument("--maps", type=int, default=500)
    ap.add_argument("--views", type=int, nargs="+", default=[1, 4])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--json")
    a = ap.parse_args()
    torch.set_num_threads(1)
    paths = sorted(glob.glob(a.grids))
    if not paths or any("/test/" in p or "/unseen/" in p for p in paths):
        raise SystemExit(f"{a.grids}: no validation grids (or a held-out one)")
    model, info = load_model(a.checkpoint)
    model.eval()
    m = int(info["train_meta"]["size"])
    sources = [RealSource(p, np.load(p)["navigable"].astype(bool)) for p in paths]
    rng = np.random.default_rng(a.seed)
    maps, _ = real_crops(rng, a.maps, sources, m, (0.25, 0.95))
    goals = random_goals(rng, maps)
    dist = target_distances("fmm", maps, goals, False)
    rect = load_dataset(a.rectangles)
    sets = {"scene crops": (maps, goals, dist),
            "rectangles": tuple(rect[k][:a.maps] for k in ("maps", "goals", "dist"))}
    out = {"checkpoint": a.checkpoint, "grids": paths, "maps": a.maps, "seed": a.seed,
           "wall_cells": {k: float((v[0] == 1).mean()) for k, v in sets.items()}, "rows": {}}
    for views in a.views:
        for name, (mp, g, d) in sets.items():
            r = scores(symmetrized(model, views), mp, g, d)
            out["rows"][f"{name}, {views} view{'s' if views > 1 else ''}"] = r
            print(f"{name:12s} {views} views: best move {100 * r['accuracy']:.2f}%, mean error "
                  f"{r['mean_error']:+.2f}, 3+ nearer {100 * r['share_3_nearer']:.1f}%, "
                  f"3+ farther {100 * r['share_3_farther']:.1f}%")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()

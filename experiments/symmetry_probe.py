"""Does averaging a learned planner over the grid's symmetries make it more exact?

A grid planner's true distances are equivariant under the eight symmetries of the square
(rotations by 90 degrees, and those after a transpose). A learned one is only roughly so; its
errors under the eight views of one map are partly independent, so their mean may be the
better estimate (test-time augmentation). This probe scores a checkpoint on the first N maps
of a dataset with 1, 2 (identity + transpose), 4 (rotations) and 8 (all) views averaged.

    python experiments/symmetry_probe.py checkpoints/spt_nav30_fmm data/nav30_fmm_val.npz \
        --maps 500 --json results/large/symmetry_probe_spt_nav30_fmm.json

Validation sets only: it informs a choice.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from planners.checkpoints import load_model
from planners.datasets import load_dataset
from planners.evaluate import score
from planners.symmetry import VIEWS, from_view, to_view


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoint")
    ap.add_argument("data")
    ap.add_argument("--maps", type=int, default=500)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    if "test" in Path(a.data).name:
        raise SystemExit(f"{a.data}: a test set; this probe informs a choice, use validation")
    data = load_dataset(a.data)
    n = min(a.maps, len(data["maps"]))
    data = {**data, **{k: data[k][:n] for k in ("maps", "goals", "dist")}}
    model, _ = load_model(a.checkpoint)
    model.eval()
    views = VIEWS[8]  # each view planned once; the averages of planners.symmetry from them
    preds = {}
    t0 = time.perf_counter()
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"]).long()
    with torch.no_grad():
        for k, t in views:
            mv, gv = to_view(maps, goals, k, t)
            out = [model(mv[i:i + 64].contiguous(), gv[i:i + 64]).float()
                   for i in range(0, n, 64)]
            preds[(k, t)] = from_view(torch.cat(out), k, t).numpy()
    sets = {"1 (identity)": VIEWS[1], "2 (identity, transpose)": VIEWS[2],
            "4 (rotations)": VIEWS[4], "8 (all)": views}
    rows = {}
    for name, vs in sets.items():
        s = score(np.mean([preds[v] for v in vs], 0), data)
        rows[name] = {"accuracy": s["accuracy"], "mse": s["mse_reachable"]}
        print(f"{name:26s} accuracy {100 * s['accuracy']:.2f}  mse {s['mse_reachable']:.2f}")
    single = [score(preds[v], data)["accuracy"] for v in views]
    print("each view alone:", " ".join(f"{100 * x:.2f}" for x in single))
    if a.json:
        out = {"checkpoint": a.checkpoint, "data": a.data, "maps": n, "views": rows,
               "each_view_accuracy": single, "seconds": time.perf_counter() - t0}
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()

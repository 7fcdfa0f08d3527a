"""Why an arm mapper trained through the frozen SPT collapses to "every configuration free"
without a logit bound: the planner's response to a soft configuration space.

    .venv/bin/python experiments/arm_planner_response.py --data data/manip18_val.npz

Validation maps only. Prints (1) for uniform maps of value p, how well the gradient of the
training loss (for each ``--supervision``; the mapper's runs use seed 0) with respect to each
cell ranks the true obstacles (AUC of -d loss / d cell: 0.5 = no information), and (2) the
planner's output at one true obstacle cell, in the otherwise all-free map, as that cell's
value goes from 0 to 1; with ``--flip-maps N``, (3) the AUC of minus the loss change when one
cell of the all-free *binary* map is set to obstacle, on its own, for every cell of N maps.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from e2e.arm.mapper import SUPERVISION, ArmData, masked_mse, supervision
from e2e.model import load_planner
from e2e.nav.probe import auc


@torch.no_grad()
def flip_aucs(planner, data: ArmData, kinds: list[str], n: int) -> dict[str, float]:
    """Per supervision: the AUC, for the true obstacles, of minus the loss change when one
    cell of the all-free binary map becomes an obstacle (all cells of the first n maps)."""
    m = data.maps.shape[-1]
    eye = torch.eye(m * m).view(m * m, m, m)
    changes: dict[str, list[np.ndarray]] = {k: [] for k in kinds}
    for b in range(min(n, len(data))):
        goal = data.goals[b: b + 1]
        pred = torch.cat([planner(eye[i: i + 108], goal.expand(len(eye[i: i + 108]), 2))
                          for i in range(0, m * m, 108)]).float()
        base = planner(torch.zeros(1, m, m), goal).float()
        for kind in kinds:
            target, mask = supervision(kind, data.dist[b: b + 1], goal, torch.tensor([b]), 0)
            loss = [(((p - target) ** 2) * mask).sum((-2, -1)) / mask.sum() for p in (pred, base)]
            changes[kind].append((loss[0] - loss[1]).numpy())
    obstacle = data.maps[:min(n, len(data))].reshape(-1) == 1
    out = {}
    for kind in kinds:
        out[kind] = auc(-np.concatenate(changes[kind]), obstacle)
        print(f"{kind}: AUC of the loss change of single obstacle flips in the all-free map, "
              f"for the true obstacles {out[kind]:.3f}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default="data/manip18_val.npz")
    ap.add_argument("--maps", type=int, default=256)
    ap.add_argument("--planner", default="spt")
    ap.add_argument("--supervision", nargs="+", default=["dense"], choices=SUPERVISION)
    ap.add_argument("--flip-maps", type=int, default=0,
                    help="also (3): on this many maps, every cell set to obstacle on its own in "
                    "the all-free binary map, and the AUC of the loss change for the true "
                    "obstacles (a binary, sampled-map signal, against the soft gradient of (1))")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    data = ArmData(args.data, args.maps)
    planner, _ = load_planner(args.planner, None, torus=True)
    planner.eval().requires_grad_(False)
    true = torch.from_numpy(data.maps).float()
    out = {"data": args.data, "maps": len(data), "gradient_auc": {}, "response": {}}
    index = torch.arange(len(data))
    for kind in args.supervision:
        target, mask = supervision(kind, data.dist, data.goals, index, seed=0)
        key = "gradient_auc" if kind == "dense" else f"gradient_auc_{kind}"
        out[key] = {}
        for v in (0.0, 0.05, 0.1, 0.2, 0.25, 0.5):
            x = torch.full(true.shape, v, requires_grad=True)
            masked_mse(planner(x, data.goals), target, mask).backward()
            out[key][v] = auc(-x.grad.flatten().numpy(), data.maps.reshape(-1) == 1)
            print(f"{kind}, uniform map p = {v:.2f}: AUC of the gradient for the true "
                  f"obstacles {out[key][v]:.3f}")
    if args.flip_maps:
        out["flip_auc"] = flip_aucs(planner, data, args.supervision, args.flip_maps)
    rng = np.random.default_rng(0)
    cells = [(b, *rng.permutation(np.argwhere(data.maps[b] == 1))[0])
             for b in range(len(data)) if data.maps[b].any()]
    for v in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0):
        x = torch.zeros_like(true)
        for b, r, c in cells:
            x[b, r, c] = v
        with torch.no_grad():
            pred = planner(x, data.goals)
        out["response"][v] = float(np.mean([float(pred[b, r, c]) for b, r, c in cells]))
        print(f"one obstacle cell at {v:.1f} in an all-free map: the planner's distance there "
              f"{out['response'][v]:.2f} (true: -1)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

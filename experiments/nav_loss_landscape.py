"""Does the navigation mapper's training loss prefer the true map? A planner-only diagnostic
on validation scenes (no views, no mapper).

    .venv/bin/python experiments/nav_loss_landscape.py MESH... --crops 10 --json OUT.json

For crops of each scene (sliced and cut as ``e2e.render_dataset`` does), the frozen planner
is given binary maps and the loss against the true action distances is measured per crop:

- the true map and the trivial map (a cell is free when a navigable cell of the crop faces
  it), for reference;
- **from the true map**, every faced cell flipped on its own (goal excepted): the fraction
  of flips that lower the loss, i.e. where the loss locally prefers a wrong map;
- **from the trivial map**, every faced cell set to obstacle on its own: how well the loss
  change ranks the true obstacles among the faced cells (ROC AUC of -change; 0.5 = no
  information), and the fractions of true obstacles / free cells whose flip lowers the loss.
  At a near-free binary map this is what an expected-loss (sampled binary map) gradient sees;
  beside it, the same AUC for the gradient of the loss with respect to the soft map there.

Each for the paper's MSE over all cells and for two other losses on the same targets: L1,
and the MSE of the errors divided by (1 + true distance), which lowers the weight of far
cells.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from e2e.model import load_planner
from e2e.nav.mapper import faced_cells
from e2e.nav.probe import auc
from planners.metrics import action_accuracy
from scenes.crops import sample_crops
from scenes.mesh import load_mesh
from scenes.slice import slice_mesh

LOSSES = {
    "mse": lambda p, d: ((p - d) ** 2).mean((-2, -1)),
    "l1": lambda p, d: (p - d).abs().mean((-2, -1)),
    "relative_mse": lambda p, d: (((p - d) / (1 + d.clamp(min=0))) ** 2).mean((-2, -1)),
}


def crop_landscape(planner, true: np.ndarray, goal: np.ndarray, dist: np.ndarray,
                   faced: np.ndarray) -> dict:
    """Loss changes of single flips from the true and from the trivial map of one crop."""
    m = true.shape[0]
    trivial = (~faced).astype(np.float32)
    cells = [tuple(c) for c in np.argwhere(faced) if tuple(c) != tuple(goal)]
    maps = [true.astype(np.float32), trivial]
    for base in maps[:2]:  # faced cells are free in the trivial map: a flip sets obstacle
        for r, c in cells:
            flipped = base.copy()
            flipped[r, c] = 1.0 - flipped[r, c]
            maps.append(flipped)
    maps_t = torch.from_numpy(np.stack(maps))
    goals = torch.from_numpy(np.repeat(goal[None], len(maps), 0)).long()
    with torch.no_grad():
        pred = torch.cat([planner(maps_t[i: i + 256], goals[i: i + 256]).float()
                          for i in range(0, len(maps), 256)])
    d = torch.from_numpy(dist).float()
    n = len(cells)
    obstacle = np.array([true[r, c] == 1 for r, c in cells])
    out = {"faced": n, "faced_obstacles": int(obstacle.sum())}
    for name, loss in LOSSES.items():
        values = loss(pred, d).numpy()
        l_true, l_triv = values[0], values[1]
        from_true = values[2: 2 + n] - l_true
        from_triv = values[2 + n:] - l_triv
        out[name] = {"true": float(l_true), "trivial": float(l_triv),
                     "true_flips_lowering": int((from_true < 0).sum()),
                     "trivial_obstacle_flips_lowering": int((from_triv[obstacle] < 0).sum()),
                     "trivial_free_flips_lowering": int((from_triv[~obstacle] < 0).sum()),
                     "trivial_change": from_triv.tolist(), "obstacle": obstacle.tolist()}
    # the soft-map gradient at the trivial map (what training on soft maps follows there)
    soft = torch.from_numpy(trivial[None]).requires_grad_(True)
    soft_pred = planner(soft, torch.from_numpy(goal[None]).long()).float()
    grads = {}
    for name, loss in LOSSES.items():
        g, = torch.autograd.grad(loss(soft_pred, d[None]).sum(), soft, retain_graph=True)
        grads[name] = g[0].numpy()
    for name in LOSSES:
        out[name]["trivial_gradient"] = [float(grads[name][r, c]) for r, c in cells]
    acc = [action_accuracy(pred[i: i + 1].numpy(), dist[None], true[None])[0]
           for i in (0, 1)]
    out["plan_accuracy"] = {"true": acc[0], "trivial": acc[1]}
    out["size"] = m
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("meshes", nargs="+", help="validation scene meshes (never test scenes)")
    ap.add_argument("--crops", type=int, default=10, help="crops per scene")
    ap.add_argument("--planner", default="spt")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    planner, _ = load_planner(args.planner, None)
    planner.eval().requires_grad_(False)
    rng = np.random.default_rng(args.seed)
    per_scene: dict[str, list[dict]] = {}
    for mesh in args.meshes:
        grid = slice_mesh(load_mesh(mesh))
        crops = sample_crops(grid.navigable, 15, args.crops, rng)
        faced = faced_cells(torch.from_numpy(crops.cell_index)).numpy()
        name = Path(mesh).parent.name if Path(mesh).name == "scene.glb" else Path(mesh).stem
        per_scene[name] = [crop_landscape(planner, crops.maps[i], crops.goals[i],
                                          crops.dist[i], faced[i])
                           for i in range(len(crops.maps))]
        print(f"{name}: {len(crops.maps)} crops")
    summary = {}
    for loss in LOSSES:
        rows = [r for rs in per_scene.values() for r in rs]
        change = np.concatenate([r[loss]["trivial_change"] for r in rows])
        obstacle = np.concatenate([r[loss]["obstacle"] for r in rows]).astype(bool)
        faced = sum(r["faced"] for r in rows)
        summary[loss] = {
            "true": float(np.mean([r[loss]["true"] for r in rows])),
            "trivial": float(np.mean([r[loss]["trivial"] for r in rows])),
            "crops_true_below_trivial": int(sum(r[loss]["true"] < r[loss]["trivial"]
                                                for r in rows)),
            "true_flips_lowering": sum(r[loss]["true_flips_lowering"] for r in rows) / faced,
            "trivial_obstacle_flips_lowering": float((change[obstacle] < 0).mean()),
            "trivial_free_flips_lowering": float((change[~obstacle] < 0).mean()),
            "trivial_flip_auc": auc(-change, obstacle),
            "trivial_gradient_auc": auc(-np.concatenate(
                [r[loss]["trivial_gradient"] for r in rows]), obstacle),
        }
        s = summary[loss]
        print(f"{loss:13s} true {s['true']:.3f} trivial {s['trivial']:.3f} (true lower in "
              f"{s['crops_true_below_trivial']}/{len(rows)} crops); flips from the true map "
              f"lowering it {s['true_flips_lowering']:.3f}; from the trivial map: obstacles "
              f"{s['trivial_obstacle_flips_lowering']:.3f}, free "
              f"{s['trivial_free_flips_lowering']:.3f}, AUC {s['trivial_flip_auc']:.3f} "
              f"(soft gradient {s['trivial_gradient_auc']:.3f})")
    if args.json:
        Path(args.json).write_text(json.dumps({"meshes": args.meshes, "crops": args.crops,
                                               "seed": args.seed, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

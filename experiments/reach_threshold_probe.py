"""Thresholds of their own for a longer-reach mapper's near and far outputs, on validation.

    .venv/bin/python experiments/reach_threshold_probe.py \
        runs/partial/spt_k25_reach3_fast_full/checkpoint_last \
        --near-from checkpoints/e2e_spt_nav15 \
        --data data/e2e/val --max-maps 30 --keep-views 0.5 --keep-seeds 0 2 3 \
        --json results/e2e/partial_training/reach3_fast_full_thresholds_val30_p05.json

A mapper of reach R (``e2e.train --reach``) has, for each view, the obstacle probability of
the cell in front (d = 1) and of the cells 2..R ahead; the map calls a cell an obstacle at
0.5 whichever output speaks for it. Here the near output is thresholded at ``t_near`` and
the farther ones at ``t_far`` (a shift of each output's logit by -logit(t), as
``e2e.evaluate --threshold`` does for all of them), and every pair of the grid is scored
through the mapper's frozen planner on the first ``--max-maps`` crops of each scene with a
share P of the views kept, the cells no kept view faces free (the fine-tunes' validation
protocol). ``t_far = 1`` leaves the far outputs out (the free rule there: the reach-1 map).
With ``--near-from`` the grid is also scored with the near output taken from that reach-1
mapper (both trunks encode the views): is the far outputs' map worth adding to the shipped
mapper's own?
Every view is encoded once; each keep seed (0: the fine-tunes' validation; 2, 3: other
draws of the same crops, to see whether a choice on seed 0 holds) is scored from the same
encoding. Reads validation only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from e2e.model import load_e2e
from e2e.nav.dataset import RenderedScenes
from e2e.nav.mapper import logit_shift
from e2e.nav.scoring import EncodedViews, evaluate_scenes
from fileio import atomic_write

KEYS = ("map_accuracy", "plan_accuracy", "plan_accuracy_where_map_matters",
        "obstacle_recall_faced", "false_obstacle_rate_faced", "maps")


def shifted(p: torch.Tensor, t: float) -> torch.Tensor:
    """Probabilities whose 0.5 threshold is ``t`` of ``p``'s (t = 1: never an obstacle)."""
    if t >= 1:
        return torch.full_like(p, 1e-6)  # > 0, so the max over views still sees a faced cell
    logit = torch.logit(p.clamp(1e-7, 1 - 1e-7))
    return torch.sigmoid(logit - logit_shift(t))


QUANTILES = (0.5, 0.9, 0.99, 0.999, 1.0)


def output_quantiles(far_views: EncodedViews, near_views: EncodedViews | None) -> dict:
    """Quantiles of each output's probability over every view the scored crops use."""
    own = torch.cat([p for _, p in far_views.cache.values()]).float()
    rows = {f"own d={d + 1}": own[..., d].flatten() for d in range(own.shape[-1])}
    if near_views is not None:
        rows["near-from d=1"] = torch.cat([p for _, p in near_views.cache.values()]).flatten()
    q = torch.tensor(QUANTILES)
    return {k: dict(zip(map(str, QUANTILES), torch.quantile(v.float()[:2 ** 24], q).tolist(),
                        strict=True)) for k, v in rows.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint", help="a mapper of reach > 1")
    ap.add_argument("--near-from", help="a reach-1 mapper whose output replaces the near one")
    ap.add_argument("--data", default="data/e2e/val")
    ap.add_argument("--max-maps", type=int, default=30)
    ap.add_argument("--keep-views", type=float, default=0.5)
    ap.add_argument("--keep-seeds", type=int, nargs="+", default=[0, 2, 3])
    ap.add_argument("--near", type=float, nargs="+", default=[0.45, 0.5, 0.55, 0.6, 0.65])
    ap.add_argument("--far", type=float, nargs="+", default=[0.5, 0.55, 0.6, 0.65, 1.0])
    ap.add_argument("--near-from-near", type=float, nargs="+", default=[0.5, 0.6, 0.7],
                    help="the near thresholds scored with --near-from's near output")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args()
    if 1 in args.keep_seeds:
        raise SystemExit("keep seed 1 is the held-out tables' draw: choose on others")
    torch.set_num_threads(args.threads)
    mapper, planner, info = load_e2e(args.checkpoint)
    mapper.eval()
    if mapper.cfg.reach < 2:
        raise SystemExit(f"{args.checkpoint}: reach {mapper.cfg.reach}, this probe needs > 1")
    data = RenderedScenes(args.data, image_size=mapper.cfg.image_size,
                          expect=dict(info["view_settings"]))
    far_views = EncodedViews(mapper, data, args.max_maps, bf16=True)
    near_views = None
    if args.near_from:
        near, _, _ = load_e2e(args.near_from)
        near.eval()
        if near.cfg.reach != 1 or near.cfg.image_size != mapper.cfg.image_size:
            raise SystemExit(f"{args.near_from}: --near-from takes a reach-1 mapper of the "
                             f"same image size ({mapper.cfg.image_size} px)")
        near_views = EncodedViews(near, data, args.max_maps, bf16=True)
    for v in (far_views, near_views):  # encode every scene's views first
        for s in tqdm(range(len(data)) if v is not None else (), desc="encoding", unit="scene"):
            v(s, np.zeros(0, dtype=np.int64))
    quantiles = output_quantiles(far_views, near_views)  # where the outputs lie
    print(json.dumps(quantiles))
    scores = {}
    sources = ["own"] + (["near-from"] if near_views is not None else [])
    grid = [(seed, source, t_near, t_far) for seed in args.keep_seeds for source in sources
            for t_near in (args.near if source == "own" else args.near_from_near)
            for t_far in args.far]
    for seed, source, t_near, t_far in grid:
        def probs(s, cells, source=source, t_near=t_near, t_far=t_far):
            p, zero = far_views(s, cells)
            p = p.clone()
            if source == "near-from":
                p[..., 0] = near_views(s, cells)[0]
            p[..., 0] = shifted(p[..., 0], t_near)
            p[..., 1:] = shifted(p[..., 1:], t_far)
            return p, zero

        res = evaluate_scenes(mapper, planner, data, args.max_maps, unseen="free",
                              view_probs=probs, keep_views=args.keep_views,
                              keep_seed=seed)
        key = f"seed {seed} {source} near {t_near} far {t_far}"
        scores[key] = {k: res[k] for k in KEYS}
        print(f"{key}: map {res['map_accuracy']:.4f} plan {res['plan_accuracy']:.4f} "
              f"(where the map matters {res['plan_accuracy_where_map_matters']:.4f}) "
              f"faced recall {res['obstacle_recall_faced']:.4f} false obstacles "
              f"{res['false_obstacle_rate_faced']:.4f}", flush=True)
        if args.json:  # after every row: a cut run keeps what it scored
            out = {"checkpoint": args.checkpoint, "near_from": args.near_from,
                   "output_quantiles": quantiles,
                   "data": args.data, "max_maps": args.max_maps,
                   "keep_views": args.keep_views, "keep_seeds": args.keep_seeds,
                   "unseen": "free", "scores": scores}
            atomic_write(args.json, lambda tmp, out=out: Path(tmp).write_text(
                json.dumps(out, indent=2)))


if __name__ == "__main__":
    main()

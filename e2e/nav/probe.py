"""Do a trunk's features tell "obstacle in front" from "floor in front"? A linear probe.

    python -m e2e.nav.probe --trunk random depth:checkpoints/depth_nav64 mapper:runs/cand/X \\
        --data data/e2e/val --fit val_generated_0000 val_generated_0001 ... --json OUT.json

A diagnostic, not a model: for up to ``--cells`` cells of each scene of a rendered folder,
each view's 512-d trunk feature (eval mode) and its label, whether the cell it faces is an
obstacle in the scene's slice; a logistic regression (full-batch L-BFGS, balanced classes)
fitted on the ``--fit`` scenes is scored on the others by ROC AUC and balanced accuracy.
The labels never reach a shipped model; run it on validation scenes only.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

from e2e.nav.dataset import RenderedScenes, scene_grid
from e2e.nav.depth import pick_cells
from e2e.nav.mapper import NavMapper, normalise
from planners.grid import ACTIONS


def facing_labels(scene_dir: Path, cells: np.ndarray) -> np.ndarray:
    """(n, 4) bool: view k of cell i faces an obstacle (off the grid counts as one)."""
    grid, all_cells = scene_grid(scene_dir)
    nav, rc = grid.navigable, all_cells[cells]
    h, w = nav.shape
    out = np.ones((len(rc), 4), bool)
    for k, (dr, dc) in enumerate(ACTIONS):
        r, c = rc[:, 0] + dr, rc[:, 1] + dc
        ok = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        out[ok, k] = ~nav[r[ok], c[ok]]
    return out


def load_model(spec: str, image_size: int) -> torch.nn.Module:
    """The model whose trunk is probed: ``random`` (an untrained mapper, seed 0),
    ``depth:CHECKPOINT`` (e2e.nav.depth train) or ``mapper:CHECKPOINT`` (e2e.train)."""
    if spec == "random":
        torch.manual_seed(0)
        return NavMapper(image_size).eval()
    kind, _, path = spec.partition(":")
    if kind == "depth":
        from e2e.nav.depth import load_depthnet

        return load_depthnet(path)[0].eval()
    if kind == "mapper":
        from e2e.model import load_e2e

        return load_e2e(path)[0].eval()
    raise ValueError(f"unknown trunk '{spec}' (random, depth:PATH or mapper:PATH)")


@torch.no_grad()
def features(model: torch.nn.Module, images: torch.Tensor, chunk: int = 256) -> torch.Tensor:
    """The 512-d trunk features (N, 512) of uint8 views, normalised as the model does."""
    out = []
    for i in range(0, len(images), chunk):
        with torch.autocast("cpu", torch.bfloat16):
            x = normalise(images[i: i + chunk], model.mean, model.std, model.cfg.norm)
            out.append(model.trunk(x).float())
    return torch.cat(out)


def fit_probe(x: torch.Tensor, y: torch.Tensor, l2: float = 1e-3) -> tuple:
    """Logistic regression on standardised features, classes weighted to balance."""
    mu, sd = x.mean(0), x.std(0) + 1e-6
    x = (x - mu) / sd
    w = torch.zeros(x.shape[1], requires_grad=True)
    b = torch.zeros((), requires_grad=True)
    pos = float(y.mean())
    weight = torch.where(y > 0, 0.5 / pos, 0.5 / (1 - pos))
    opt = torch.optim.LBFGS([w, b], max_iter=200, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = (torch.nn.functional.binary_cross_entropy_with_logits(
            x @ w + b, y, weight=weight) + l2 * (w ** 2).sum())
        loss.backward()
        return loss

    opt.step(closure)
    return w.detach(), b.detach(), mu, sd


def auc(score: np.ndarray, y: np.ndarray) -> float:
    """ROC AUC by ranks (ties averaged)."""
    from scipy.stats import rankdata

    r = rankdata(score)
    p = int(y.sum())
    return float((r[y].sum() - p * (p + 1) / 2) / (p * (len(y) - p)))


def probe(specs: list[str], data_dir: str, fit: list[str], cells: int, image_size: int,
          seed: int = 0) -> dict:
    data = RenderedScenes(data_dir, image_size=image_size, cache_gb=0.0)
    images, labels, fitting = [], [], []
    for s, name in enumerate(data.names):
        pick = pick_cells(name, cells, data.info[s]["navigable_cells"], seed)
        images.append(torch.from_numpy(data.views(s, pick)).flatten(0, 1))
        labels.append(facing_labels(data.dirs[s], pick).reshape(-1))
        fitting.append(np.full(4 * len(pick), name in fit))
    images = torch.cat(images)
    y, on = np.concatenate(labels), np.concatenate(fitting)
    out = {"data": data_dir, "fit_scenes": fit, "views": int(len(y)),
           "obstacle_fraction": float(y.mean()), "trunks": {}}
    for spec in specs:
        x = features(load_model(spec, image_size), images)
        w, b, mu, sd = fit_probe(x[on], torch.from_numpy(y[on]).float())
        score = (((x[~on] - mu) / sd) @ w + b).numpy()
        yt = y[~on]
        pred = score > 0
        balanced = 0.5 * (pred[yt].mean() + (~pred[~yt]).mean())
        out["trunks"][spec] = {"auc": auc(score, yt), "balanced_accuracy": float(balanced),
                               "recall": float(pred[yt].mean()),
                               "specificity": float((~pred[~yt]).mean())}
        print(f"{spec}: AUC {out['trunks'][spec]['auc']:.3f}, balanced accuracy "
              f"{balanced:.3f} on {len(yt)} held-out views")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m e2e.nav.probe", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trunk", nargs="+", required=True)
    ap.add_argument("--data", required=True, help="a rendered folder (validation scenes)")
    ap.add_argument("--fit", nargs="+", required=True, help="scenes the probe is fitted on")
    ap.add_argument("--cells", type=int, default=500, help="cells per scene (500)")
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    try:
        res = probe(args.trunk, args.data, args.fit, args.cells, args.image_size)
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What one end-to-end training step costs: plain per-crop training against ``e2e.train``'s
encode-once step, in the same process, on the same crops; with ``--evaluate CHECKPOINT``,
what ``e2e.evaluate`` costs per crop, the mapper's plain trunk against its folded one.

    python -m e2e.benchmark --data data/e2e/train --image-size 64 --steps 4
    python -m e2e.benchmark --data data/e2e/val --evaluate checkpoints/e2e_spt_nav15

*Plain*: every crop's views go through the mapper with gradient (the crop's navigable cells'
views plus one all-zero image; ``NavMapper.forward``), then the planner and the loss.
*Encode-once*: groups of ``--crops-per-step`` nearby crops; each view they use is encoded
once without gradient, and only the views the loss depends on are re-encoded with gradient
(``e2e.train.step_gradients``). Printed: images/s through the mapper with gradient, crop
losses per image encoded, seconds per crop, and the wall time of a training run of
``--epochs`` over the folder's crops at that speed, with the ratio of the two.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from e2e.model import load_planner
from e2e.nav.dataset import RenderedDataset, RenderedScenes
from e2e.nav.mapper import NORMS, NavMapper
from e2e.train import E2EConfig, group_batch, sample_group, step_gradients
from fileio import atomic_write
from planners.machine import cpu_name
from planners.precision import use_bf16


def time_plain(mapper, planner, ds: RenderedDataset, crops: list[int], batch: int,
               bf16: bool) -> dict:
    images = 0
    t0 = time.perf_counter()
    for i in range(0, len(crops), batch):
        items = [ds[j] for j in crops[i: i + batch]]
        views = torch.stack([it["views"] for it in items])
        observed = torch.stack([it["observed"] for it in items])
        with torch.autocast("cpu", torch.bfloat16, enabled=bf16):
            maps = mapper(views, observed).float()
        pred = planner(maps, torch.stack([it["goals"] for it in items]))
        loss = ((pred - torch.stack([it["dist"] for it in items])) ** 2).mean()
        loss.backward()
        images += 4 * int(observed.sum()) + 1
    seconds = time.perf_counter() - t0
    return {"crops": len(crops), "images_with_grad": images, "images_encoded": images,
            "seconds": seconds}


def time_encode_once(mapper, planner, data: RenderedScenes, cfg: E2EConfig, steps: int,
                     seed: int) -> dict:
    crops = encoded = with_grad = 0
    seconds = 0.0
    for k in range(steps):
        rng = np.random.default_rng([seed, k])
        s, pick = sample_group(data, rng, cfg.crops_per_step, cfg.slack)
        data.views(s)  # decoding is not what is measured (both methods share it)
        t0 = time.perf_counter()
        batch = group_batch(data, s, pick, cfg, rng)
        _, n = step_gradients(mapper, planner, batch, cfg, torch.device("cpu"))
        seconds += time.perf_counter() - t0
        crops += len(pick)
        encoded += len(batch["images"]) + n + 1
        with_grad += n + 1
    return {"crops": crops, "images_with_grad": with_grad, "images_encoded": encoded,
            "seconds": seconds}


def bench_evaluate(args: argparse.Namespace) -> dict:
    """ms per crop of ``e2e.evaluate`` (views decoded and encoded, planned, scored) of a
    checkpoint on the first ``--max-maps`` crops of each scene: the path before 1.1 (the
    mapper's plain trunk; every view of a scene decoded on one thread) against the folded
    trunk (``NavMapper.folded_trunk``; only the views the crops use decoded, on torch's
    threads) and, with ``--int8``, the int8 trunk (``e2e.nav.quantize``, from the checkpoint's
    ``NAME.int8.json``), in turn in every round, best of ``--repeats``, same crops. Every
    row decodes its views on the clock (the cache emptied before it) unless
    ``--decoded-beforehand``. The fp32 rows must agree; int8's scores are printed beside
    them."""
    from e2e.model import load_e2e
    from e2e.nav.mapper import mapper_bf16
    from e2e.nav.scoring import evaluate_scenes

    mapper, planner, _ = load_e2e(args.evaluate)
    bf16 = mapper_bf16(args.bf16, mapper, torch.device("cpu"))
    int8 = None
    if args.int8:
        from e2e.nav.quantize import load_int8

        t0 = time.perf_counter()
        record = load_int8(mapper, args.evaluate)
        int8, build_s = mapper.int8, time.perf_counter() - t0
        mapper.int8 = None
        print(f"int8 trunk ({record['engine']}) built in {build_s:.1f} s")
    data = RenderedScenes(args.data, image_size=mapper.cfg.image_size, cache_gb=8)
    rows = {"plain trunk (before 1.1)": (False, None, True), "folded trunk": (True, None, False)}
    if int8 is not None:
        rows["int8 trunk"] = (True, int8, False)
    best: dict = {}
    scores: dict = {}
    for _ in range(args.repeats):
        for name, (fold, trunk, before) in rows.items():
            mapper.fold, mapper.int8 = fold, trunk
            data.decode_threads, data.keep_only = (1, False) if before else (0, True)
            if args.decoded_beforehand:
                for s in range(len(data)):
                    data.views(s)
            else:
                data._views.clear()  # every row decodes its views on the clock
            t0 = time.perf_counter()
            r = evaluate_scenes(mapper, planner, data, args.max_maps, bf16=bf16)
            ms = 1000 * (time.perf_counter() - t0) / r["maps"]
            best[name] = min(best.get(name, ms), ms)
            scores[name] = {k: r[k] for k in ("map_accuracy", "plan_accuracy", "mse", "maps")}
    mapper.fold, mapper.int8 = True, None
    data.decode_threads, data.keep_only = 0, True
    base = next(iter(best.values()))
    print(f"{args.evaluate} on {scores[next(iter(rows))]['maps']} crops of {len(data)} "
          f"scenes, bf16 {bf16}, {args.threads} threads, views decoded "
          f"{'beforehand' if args.decoded_beforehand else 'on the clock'}, best of "
          f"{args.repeats}")
    print("| path | ms / crop | against before 1.1 | map accuracy | plan accuracy | mse |\n"
          "|---|---|---|---|---|---|")
    for name in best:
        sc = scores[name]
        print(f"| {name} | {best[name]:.1f} | {base / best[name]:.2f}x | "
              f"{100 * sc['map_accuracy']:.2f} | {100 * sc['plan_accuracy']:.2f} | "
              f"{sc['mse']:.4f} |")
    return {"ms_per_crop": best, "scores": scores,
            "speedup": {k: base / v for k, v in best.items()}, "bf16": bf16,
            "cpu": cpu_name()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m e2e.benchmark", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, nargs="+", help="rendered folder(s)")
    ap.add_argument("--image-size", type=int, default=128)
    ap.add_argument("--norm", choices=NORMS, default="batch")
    ap.add_argument("--steps", type=int, default=4, help="encode-once steps timed")
    ap.add_argument("--plain-crops", type=int, default=8, help="crops timed the plain way")
    ap.add_argument("--plain-batch", type=int, default=2)
    ap.add_argument("--crops-per-step", type=int, default=32)
    ap.add_argument("--slack", type=int, default=3)
    ap.add_argument("--epochs", type=float, default=2.0, help="for the projected wall time")
    ap.add_argument("--no-bf16", dest="bf16", action="store_false")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--evaluate", metavar="CHECKPOINT", default=None,
                    help="time e2e.evaluate of this checkpoint instead (plain against folded "
                    "trunk) on --max-maps crops per scene")
    ap.add_argument("--int8", action="store_true",
                    help="--evaluate: time the int8 trunk too (the checkpoint's NAME.int8.json)")
    ap.add_argument("--decoded-beforehand", action="store_true",
                    help="--evaluate: decode every view before the clocks (default: each row "
                    "decodes its own)")
    ap.add_argument("--max-maps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    args.bf16 = use_bf16(args.bf16, "cpu")
    if args.evaluate:
        out = bench_evaluate(args)
        if args.json:
            atomic_write(Path(args.json), lambda t: Path(t).write_text(json.dumps(
                {**out, "args": vars(args)}, indent=2)))
        return 0
    data = RenderedScenes(args.data, image_size=args.image_size, cache_gb=8)
    ds = RenderedDataset(args.data[0], image_size=args.image_size, cache_gb=8)  # one crop
    # at a time, from the first folder
    planner, _ = load_planner("spt", None)
    planner.eval().requires_grad_(False)
    torch.manual_seed(args.seed)
    mapper = NavMapper(args.image_size, args.norm).train()
    cfg = E2EConfig([], "", "", image_size=args.image_size, norm=args.norm,
                    crops_per_step=args.crops_per_step, slack=args.slack, bf16=args.bf16)
    rng = np.random.default_rng(args.seed)
    plain_crops = sorted(rng.choice(len(ds), size=min(args.plain_crops, len(ds)),
                                    replace=False).tolist())
    for j in plain_crops:  # decode outside the clock
        ds.data.views(ds.index[j][0])
    time_encode_once(mapper, planner, data, cfg, 1, args.seed + 1)  # warm-up
    rows = {"plain": time_plain(mapper, planner, ds, plain_crops, args.plain_batch, args.bf16),
            "encode_once": time_encode_once(mapper, planner, data, cfg, args.steps, args.seed)}
    total_crops = args.epochs * data.maps
    print(f"{args.image_size} px, {args.norm} norm, bf16 {args.bf16}, {args.threads} threads, "
          f"{data.maps} crops in {len(data)} scenes")
    print("| method | images/s with gradient | crop losses per image encoded | s per crop | "
          f"{args.epochs:g} epochs (h) |\n|---|---|---|---|---|")
    for name, r in rows.items():
        r["images_per_s_with_grad"] = r["images_with_grad"] / r["seconds"]
        r["crops_per_image"] = r["crops"] / r["images_encoded"]
        r["s_per_crop"] = r["seconds"] / r["crops"]
        r["run_hours"] = total_crops * r["s_per_crop"] / 3600
        print(f"| {name} | {r['images_per_s_with_grad']:.0f} | {r['crops_per_image']:.4f} | "
              f"{r['s_per_crop']:.3f} | {r['run_hours']:.1f} |")
    ratio = rows["plain"]["s_per_crop"] / rows["encode_once"]["s_per_crop"]
    print(f"encode-once is {ratio:.1f}x faster per crop loss than plain per-crop training")
    if args.json:
        out = {"rows": rows, "speedup": ratio, "args": vars(args)}
        atomic_write(Path(args.json), lambda t: Path(t).write_text(json.dumps(out, indent=2)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Score a planner on a dataset: ``python -m planners.evaluate --planner dijkstra --data F.npz``.

Prints and writes (``--json``) at least ``accuracy``, ``cells``, ``maps``, ``mse`` and
``ms_per_map`` (wall time of batched planning divided by the number of maps).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fileio import atomic_write
from planners.allocator import keep_freed_memory
from planners.datasets import DatasetError, is_torus, load_dataset
from planners.exact import EXACT_DISTANCES, action_distances
from planners.machine import machine_info
from planners.metrics import action_accuracy, mse, mse_by_distance

#: A planner maps (B,M,M) maps and (B,2) goals to (B,M,M) predicted action distances.
Planner = Callable[[np.ndarray, np.ndarray, bool], np.ndarray]


def exact_planner(name: str) -> Planner:
    """An exact planner of ``planners.exact.EXACT_DISTANCES`` over batches ("dijkstra" is
    "bfs": Dijkstra on unit-cost grids; "fmm" plans bounded maps only)."""
    name = "bfs" if name == "dijkstra" else name
    if name == "bfs":  # batched and wrap-around aware
        return lambda maps, goals, torus: action_distances(maps, goals, torus=torus).astype(
            np.float32)
    distance = EXACT_DISTANCES[name]

    def plan(maps: np.ndarray, goals: np.ndarray, torus: bool) -> np.ndarray:
        if torus:
            raise DatasetError(f"the {name} planner does not plan wrap-around maps")
        return np.stack([distance(m, tuple(g)) for m, g in zip(maps, goals, strict=True)])

    return plan


EXACT_NAMES = ("dijkstra", *EXACT_DISTANCES)


def model_planner(model, device: str = "cpu", bf16: bool = False, batch: int = 256) -> Planner:
    """Wrap a learned planner (torch module) as a numpy ``Planner``, batched inference."""
    import torch

    from planners.precision import measured_bf16

    model = model.to(device).eval()
    kind = torch.device(device).type
    chosen: dict[str, bool] = {}

    def choose(maps: np.ndarray, goals: np.ndarray) -> bool:
        """The bf16 request, kept only where a forward pass of 64 of these maps is measured
        faster under autocast (``planners.precision.measured_bf16``)."""
        m = torch.from_numpy(np.ascontiguousarray(maps[:64])).to(device)
        g = torch.from_numpy(np.ascontiguousarray(goals[:64])).long().to(device)

        def run(b: bool) -> None:
            with torch.autocast(kind, torch.bfloat16, enabled=b):
                model(m, g)

        return measured_bf16(bf16, run, ("planner", type(model).__name__, tuple(m.shape)),
                             kind, what=type(model).__name__)

    def plan(maps: np.ndarray, goals: np.ndarray, torus: bool) -> np.ndarray:
        if "bf16" not in chosen:
            chosen["bf16"] = choose(maps, goals) if bf16 else False
        from tqdm import tqdm

        out = []
        starts = range(0, len(maps), batch)
        with torch.no_grad(), torch.autocast(kind, torch.bfloat16, enabled=chosen["bf16"]):
            for i in tqdm(starts, desc=type(model).__name__, unit="batch", leave=False,
                          disable=len(starts) < 4):  # a bar with an ETA on the long sets
                m = torch.from_numpy(np.ascontiguousarray(maps[i: i + batch])).to(device)
                g = torch.from_numpy(np.ascontiguousarray(goals[i: i + batch])).long()
                out.append(model(m, g.to(device)).float().cpu().numpy())
        return np.concatenate(out)

    return plan


def checkpoint_planner(path: str, data_meta: dict, device: str = "cpu", bf16: bool = False,
                       batch: int = 256, symmetries: int = 1) -> tuple[Planner, dict]:
    """Load a checkpoint and check it fits the dataset (wrap-around must match); with
    ``symmetries`` > 1 it is averaged over that many symmetries of the square
    (``planners.symmetry``), ``batch`` maps a pass counting every view."""
    from planners.checkpoints import CheckpointError, load_model
    from planners.symmetry import symmetrized

    model, info = load_model(path, map_location=device)
    trained = info.get("train_meta", {})
    if trained and is_torus(trained) != is_torus(data_meta):
        raise CheckpointError(
            f"{path}: trained on {'wrap-around' if is_torus(trained) else 'bounded'} maps "
            f"({trained.get('domain')}), but the dataset is {data_meta.get('domain')}")
    return model_planner(symmetrized(model, symmetries), device, bf16,
                         max(1, batch // symmetries)), info


def score(pred: np.ndarray, data: dict) -> dict:
    """The metrics of predictions ``pred`` (N,M,M) against a loaded dataset."""
    torus = is_torus(data["meta"])
    acc, cells = action_accuracy(pred, data["dist"], data["maps"], torus=torus)
    reach = data["dist"] >= 0
    return {
        "accuracy": acc,
        "cells": cells,
        "maps": int(len(data["maps"])),
        "mse": mse(pred, data["dist"]),
        "mse_reachable": mse(pred[reach], data["dist"][reach]),
        "mse_by_distance": {str(k): v for k, v in mse_by_distance(pred, data["dist"]).items()},
        "by_region_size": by_region_size(pred, data, torus),
        **({"by_source": by_source(pred, data, torus)} if "source_index" in data else {}),
    }


#: Buckets of the goal's reachable region (cells, the goal included) for by_region_size
REGION_SIZES = ((1, 20), (21, 50), (51, 100), (101, 10**9))


def by_region_size(pred: np.ndarray, data: dict, torus: bool) -> list[dict]:
    """Accuracy by the size of the region the goal can be reached from: small regions are
    rare in the 0-5 obstacle training sets and most maps of the More Obstacles ones."""
    size = (data["dist"] >= 0).sum(axis=(1, 2))
    rows = []
    for lo, hi in REGION_SIZES:
        rows.append({"region_cells": f"{lo}-{hi}" if hi < 10**9 else f"{lo}+",
                     **picked_accuracy(pred, data, (size >= lo) & (size <= hi), torus)})
    return rows


def by_source(pred: np.ndarray, data: dict, torus: bool) -> list[dict]:
    """Accuracy per source map of a real-world set (crops carry ``source_index``)."""
    paths = [source["path"] for source in data["meta"].get("sources", [])]
    rows = []
    for s in np.unique(data["source_index"]):
        rows.append({"source": paths[s] if s < len(paths) else str(s),
                     **picked_accuracy(pred, data, data["source_index"] == s, torus)})
    return rows


def picked_accuracy(pred: np.ndarray, data: dict, pick: np.ndarray, torus: bool) -> dict:
    """``maps``, ``accuracy`` and ``cells`` of the maps ``pick`` selects (NaN when none)."""
    acc, cells = action_accuracy(pred[pick], data["dist"][pick], data["maps"][pick],
                                 torus=torus) if pick.any() else (float("nan"), 0)
    return {"maps": int(pick.sum()), "accuracy": acc, "cells": cells}


def evaluate(planner: Planner, data: dict, warmup: bool = True) -> dict:
    """Run ``planner`` on all maps of ``data`` in one batch and score it."""
    torus = is_torus(data["meta"])
    maps, goals = data["maps"], data["goals"]
    if warmup:  # compile / allocate outside the timed call
        planner(maps[:2], goals[:2], torus)
    t0 = time.perf_counter()
    pred = planner(maps, goals, torus)
    seconds = time.perf_counter() - t0
    result = score(pred, data)
    result["ms_per_map"] = 1e3 * seconds / len(maps)
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.evaluate", description=__doc__)
    ap.add_argument("--planner", default=None, choices=EXACT_NAMES,
                    help="an exact planner (default dijkstra unless --checkpoint is given)")
    ap.add_argument("--checkpoint", help="a learned planner: NAME.safetensors (+ NAME.json)")
    ap.add_argument("--data", required=True, help="dataset .npz (or folder of shards)")
    ap.add_argument("--json", help="write the result here")
    ap.add_argument("--device", default="cpu", help="torch device for --checkpoint")
    ap.add_argument("--bf16", action="store_true", help="bfloat16 autocast inference")
    ap.add_argument("--batch-size", type=int, default=256, help="maps per inference batch")
    ap.add_argument("--threads", type=int, default=0, help="torch CPU threads (0 = default)")
    ap.add_argument("--symmetries", type=int, choices=(1, 2, 4, 8), default=1,
                    help="--checkpoint: the mean of its predictions over this many symmetries "
                    "of the square (planners.symmetry; 1: the model alone)")
    args = ap.parse_args(argv)
    keep_freed_memory()
    if args.planner and args.checkpoint:
        ap.error("give --planner or --checkpoint, not both")
    if args.symmetries > 1 and not args.checkpoint:
        ap.error("--symmetries averages a learned planner: give --checkpoint")
    from planners.checkpoints import CheckpointError

    extra: dict = {}
    try:
        data = load_dataset(args.data)
        if args.checkpoint:
            import torch

            from planners.precision import use_bf16

            if args.threads:
                torch.set_num_threads(args.threads)
            args.bf16 = use_bf16(args.bf16, torch.device(args.device).type)
            planner, info = checkpoint_planner(args.checkpoint, data["meta"], args.device,
                                               args.bf16, args.batch_size, args.symmetries)
            name = info["model"]
            extra = {"checkpoint": args.checkpoint, "model_config": info.get("config"),
                     "device": args.device, "bf16": args.bf16, "batch_size": args.batch_size,
                     **({"symmetries": args.symmetries} if args.symmetries > 1 else {})}
        else:
            name = args.planner or "dijkstra"
            if name == "fmm" and is_torus(data["meta"]):
                raise DatasetError(f"{args.data}: fmm plans bounded maps only; this set wraps "
                                   "around")
            planner = exact_planner(name)
    except (DatasetError, CheckpointError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    result = evaluate(planner, data)
    meta = data["meta"]
    result.update(planner=name, **extra, data=str(args.data),
                  data_meta={k: meta.get(k) for k in ("domain", "size", "count", "obstacles",
                                                      "seed", "torus", "format_version")},
                  machine=machine_info(args.device if args.checkpoint else "cpu"))
    print(f"{name} on {args.data}: accuracy {result['accuracy']:.4f} over "
          f"{result['cells']} cells of {result['maps']} maps, mse {result['mse']:.4f}, "
          f"{result['ms_per_map']:.4f} ms/map")
    print("  by the goal's region: " + ", ".join(
        f"{r['region_cells']} cells {r['accuracy']:.4f} ({r['maps']} maps)"
        for r in result["by_region_size"] if r["maps"]))
    if args.json:
        atomic_write(args.json, lambda t: Path(t).write_text(json.dumps(result, indent=2) + "\n"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Monocular depth from the mapper's views, learnt from RGB-D renders (no maps).

Two uses: the **Classical** baseline of the paper's Table 3 (predicted depth -> points ->
map -> exact planner, ``e2e.nav.classical``) and a **trunk initialisation** for the navigation
mapper (``e2e.train --init-trunk``): a ResNet18 trunk trained from scratch to tell how far
every part of a view is has features that separate "obstacle in front" from "floor in front",
which the planner's gradient alone did not teach a trunk from scratch.

``python -m e2e.nav.depth render DIR --out DEPTH_DIR --cells N`` renders, for N random navigable
cells of every scene of a rendered folder DIR (``e2e.render_dataset``), the depth of their
four views at the scene's own camera (``scene.json``), directly at ``--size`` pixels (32:
each pixel a pinhole ray, no pooling across depth edges). ``DEPTH_DIR/<scene>.npz`` holds
``cells`` int64 (n,), indices into the scene's views (``grid.npz`` ``cells``), and ``depth``
float16 (n, 4, D, D), metres along the camera axis, 0 where nothing was hit; a finished
scene is skipped on a rerun, a scene is written whole (temp file, then rename).

``python -m e2e.nav.depth train --depth DEPTH_DIR --views DIR --val-depth ... --val-views ...
--out checkpoints/depth_nav`` trains :class:`DepthNet`: the mapper's trunk (same
construction, same input size and normalisation) and fully connected 512 -> 512 -> D^2
giving log depth, L1 on log depth (no hit = ``DEPTH_MAX``), flips and jitter as in
``e2e.train``; resumable, best-validation checkpoint ``NAME.safetensors`` + ``NAME.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from e2e.nav.dataset import RenderedDataError, RenderedScenes, augment_views, scene_grid
from e2e.nav.mapper import MEAN, STD, make_trunk, normalise
from e2e.nav.pool import map_jobs
from e2e.nav.views import VIEW_DIRECTIONS
from fileio import atomic_write, save_npz
from planners.checkpoints import CheckpointError, read_pair, stem, weights_sha256, write_pair
from planners.machine import machine_info
from planners.precision import use_bf16
from planners.train import (
    Logs,
    add_config_flags,
    git_commit,
    optimizer_state,
    restore_optimizer,
    warmup_cosine,
)

DEPTH_MAX = 10.0  # m: depth targets are clipped to this; "nothing hit" counts as this far
DEPTH_MIN = 0.05  # m: the renderer's near plane


# ---------------------------------------------------------------- rendering depth targets

def pick_cells(name: str, count: int, total: int, seed: int) -> np.ndarray:
    """``count`` of a scene's ``total`` view cells (sorted), from the seed and the scene's
    name (so adding scenes to a folder does not change the others' picks)."""
    rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
    return np.sort(rng.choice(total, size=min(count, total), replace=False)).astype(np.int64)


def render_scene_depth(scene_dir: Path, out: Path, count: int, size: int, seed: int,
                       gl: str = "auto") -> dict:
    """Depth of the four views of ``count`` cells of one rendered scene, at its camera."""
    from renderers.offscreen import ViewRenderer
    from renderers.settings import ViewSettings
    from scenes.mesh import floor_part, load_mesh

    t0 = time.perf_counter()
    info = json.loads((scene_dir / "scene.json").read_text())
    grid, cells = scene_grid(scene_dir)
    pick = pick_cells(scene_dir.name, count, len(cells), seed)
    depth = np.zeros((len(pick), 4, size, size), np.float16)
    mesh = load_mesh(info["mesh"], up=info.get("up", "z"))
    if info.get("floor", "mesh").endswith("drawn"):  # the floor the views show, as rendered
        mesh.parts.append(floor_part(mesh.bounds, grid.floor_z - 0.002))
    with ViewRenderer(mesh.parts, image_size=size, hfov=info["hfov"], gl=gl,
                      cluster=info.get("cluster", ViewSettings.cluster)) as renderer:
        for i, (r, c) in enumerate(cells[pick]):
            pos = grid.cell_centre(int(r), int(c), info["camera_height"])
            for k, d in enumerate(VIEW_DIRECTIONS):
                _, z = renderer.render(pos, d, depth=True, pitch=info["pitch"])
                depth[i, k] = z
    save_npz(out / f"{scene_dir.name}.npz", {"cells": pick, "depth": depth})
    return {"scene": scene_dir.name, "cells": int(len(pick)), "views": int(4 * len(pick)),
            "seconds": time.perf_counter() - t0}


def _render_job(job: tuple) -> dict | str:
    scene_dir, out, count, size, seed, gl = job
    try:
        return render_scene_depth(scene_dir, out, count, size, seed, gl)
    except (OSError, ValueError, RuntimeError) as e:
        return f"{scene_dir}: {e}"


def render_depth(root: str | Path, out: str | Path, count: int, size: int = 32,
                 seed: int = 0, workers: int = 1, gl: str = "auto") -> dict:
    """Render the depth targets of every scene of a rendered folder; returns the summary."""
    root, out = Path(root), Path(out)
    data = RenderedScenes(root)  # checks the folder
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(d, out, count, size, seed, gl) for d in data.dirs
            if not (out / f"{d.name}.npz").exists()]
    results = map_jobs(_render_job, jobs, workers)
    failed = [r for r in results if isinstance(r, str)]
    for r in results:
        print(f"error: {r}" if isinstance(r, str) else
              f"{r['scene']}: {r['views']} depth views in {r['seconds']:.1f} s")
    previous = {}
    if (out / "summary.json").exists():
        previous = json.loads((out / "summary.json").read_text()).get("per_scene", {})
    per_scene = previous | {r["scene"]: r for r in results if not isinstance(r, str)}
    summary = {"source": str(root), "size": size, "cells_per_scene": count, "seed": seed,
               "view_settings": data.settings, "scenes": len(per_scene),
               "views": sum(r["views"] for r in per_scene.values()),
               "seconds": sum(r["seconds"] for r in per_scene.values()), "per_scene": per_scene}
    atomic_write(out / "summary.json", lambda p: Path(p).write_text(json.dumps(summary, indent=2)))
    if failed:
        raise RuntimeError(f"{len(failed)} scene(s) failed: {failed[0]}")
    return summary


# ---------------------------------------------------------------- the network

@dataclass
class DepthConfig:
    image_size: int = 64  # views are resized to this (the mapper's --image-size)
    size: int = 32  # depth output side D
    norm: str = "batch"
    hidden: int = 512


class DepthNet(nn.Module):
    """uint8 views (N, S, S, 3) -> depth (N, D, D) in metres (``forward`` gives log depth).
    ``trunk`` is built exactly as the mapper's (``e2e.nav.mapper.make_trunk``)."""

    def __init__(self, image_size: int = 64, size: int = 32, norm: str = "batch",
                 hidden: int = 512) -> None:
        super().__init__()
        self.cfg = DepthConfig(image_size, size, norm, hidden)
        self.config = asdict(self.cfg)
        self.trunk = make_trunk(norm)
        self.head = nn.Sequential(nn.Linear(512, hidden), nn.ReLU(), nn.Linear(hidden, size ** 2))
        with torch.no_grad():  # start at about 2 m everywhere
            self.head[-1].bias.fill_(math.log(2.0))
        self.register_buffer("mean", torch.tensor(MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        s = self.cfg.image_size
        if images.shape[-3:] != (s, s, 3):
            raise ValueError(f"views are {tuple(images.shape[-3:])}, the depth network takes "
                             f"{s}x{s}x3")
        x = normalise(images, self.mean, self.std, self.cfg.norm)
        return self.head(self.trunk(x)).float().view(-1, self.cfg.size, self.cfg.size)

    @torch.no_grad()
    def predict(self, images: torch.Tensor, chunk: int = 256, bf16: bool = True
                ) -> torch.Tensor:
        """Depth in metres (N, D, D), clipped to the targets' range, ``chunk`` images at a
        time, in eval mode."""
        mode = self.training
        self.eval()
        out = [torch.zeros(0, self.cfg.size, self.cfg.size)]
        for i in range(0, len(images), chunk):
            with torch.autocast(images.device.type, torch.bfloat16,
                                enabled=use_bf16(bf16, images.device.type)):
                out.append(self(images[i: i + chunk]).exp().clamp(DEPTH_MIN, DEPTH_MAX).cpu())
        self.train(mode)
        return torch.cat(out)


def log_target(depth: torch.Tensor) -> torch.Tensor:
    """Log of the clipped depth; no hit (0) counts as ``DEPTH_MAX``."""
    d = depth.float()
    d = torch.where(d > 0, d, torch.full_like(d, DEPTH_MAX))
    return d.clamp(DEPTH_MIN, DEPTH_MAX).log()


def save_depthnet(path: str | Path, net: DepthNet, info: dict) -> None:
    write_pair(path, net.state_dict(), {"model": "DepthNet", "config": net.config, **info})


def load_depthnet(path: str | Path) -> tuple[DepthNet, dict]:
    """A depth checkpoint written by ``e2e.nav.depth train`` (refused, naming the file, if not)."""
    tensors, info = read_pair(path)
    if info.get("model") != "DepthNet":
        raise CheckpointError(f"{stem(path)}.json: a {info.get('model')} checkpoint, not a "
                              "DepthNet (e2e.nav.depth train)")
    net = DepthNet(**info["config"])
    net.load_state_dict(tensors)
    return net.eval(), info


# ---------------------------------------------------------------- data and training

class DepthViews:
    """The views and depth targets of a depth folder: every picked cell's four views
    (decoded at ``image_size``) and depths, in memory; ``limit`` keeps at most that many cells
    per scene (the first of a seeded shuffle)."""

    def __init__(self, depth_dir: str | Path, views_dir: str | Path, image_size: int,
                 limit: int = 0, seed: int = 0) -> None:
        depth_dir = Path(depth_dir)
        if not (depth_dir / "summary.json").exists():
            raise RenderedDataError(f"{depth_dir}: no summary.json (run e2e.nav.depth render)")
        self.summary = json.loads((depth_dir / "summary.json").read_text())
        scenes = RenderedScenes(views_dir, image_size=image_size, cache_gb=0.0)
        images, depths = [], []
        for s, name in enumerate(scenes.names):
            f = depth_dir / f"{name}.npz"
            if not f.exists():
                raise RenderedDataError(f"{f}: missing (its scene is in {views_dir})")
            with np.load(f, allow_pickle=False) as z:
                cells, depth = z["cells"], z["depth"]
            if limit and len(cells) > limit:
                keep = np.sort(pick_cells(name, limit, len(cells), seed))
                cells, depth = cells[keep], depth[keep]
            images.append(scenes.views(s, cells).reshape(-1, image_size, image_size, 3))
            depths.append(depth.reshape(-1, *depth.shape[-2:]))
        self.images = torch.from_numpy(np.concatenate(images))
        self.depth = torch.from_numpy(np.concatenate(depths))
        self.names = scenes.names

    def __len__(self) -> int:
        return len(self.images)


@dataclass
class DepthTrainConfig:
    depth: str
    views: str
    val_depth: str
    val_views: str
    out: str
    run_dir: str | None = None
    image_size: int = 64
    epochs: float = 3.0
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-4
    warmup_steps: int = 100
    val_cells: int = 100  # validation cells per scene
    val_every: int = 500
    save_every: int = 100
    log_every: int = 20
    bf16: bool = True
    max_minutes: float = 0.0
    seed: int = 0
    threads: int = 0
    init: str = ""  # start from this depth checkpoint's weights (any image size)


def depth_metrics(net: DepthNet, data: DepthViews, chunk: int = 256, bf16: bool = True
                  ) -> dict:
    """L1 of log depth over all pixels; absolute relative error and the fraction within
    1.25x over pixels that hit something within 5 m (where the maps are made)."""
    pred = net.predict(data.images, chunk, bf16)
    target = log_target(data.depth)
    l1 = float((pred.log() - target).abs().mean())
    d = data.depth.float()
    near = (d > 0) & (d <= 5.0)
    p, t = pred[near], d[near]
    ratio = torch.maximum(p / t, t / p)
    return {"l1_log": l1, "abs_rel": float(((p - t).abs() / t).mean()),
            "delta_1.25": float((ratio < 1.25).float().mean()), "views": len(data)}


def depth_batch(data: DepthViews, step: int, cfg: DepthTrainConfig
                ) -> tuple[torch.Tensor, torch.Tensor]:
    """Step ``step``'s batch, reproducible from the seed: random views, each flipped left-right
    (its depth too) with probability 1/2 and brightness / contrast jittered."""
    rng = np.random.default_rng([cfg.seed, step])
    idx = torch.from_numpy(rng.integers(len(data), size=cfg.batch_size))
    images, depth = data.images[idx], data.depth[idx]
    flip = torch.from_numpy(rng.random(cfg.batch_size) < 0.5)
    images = torch.where(flip[:, None, None, None], images.flip(2), images)
    depth = torch.where(flip[:, None, None], depth.flip(2), depth)
    return augment_views(images, ["jitter"], rng), depth


def init_weights(net: DepthNet, path: str) -> dict:
    """Copy a depth checkpoint's weights into ``net``: the network does not depend on the
    image size, so a 64 px network can start a 128 px one. Refused, naming the file, if its
    depth size, norm or head width differ. Returns its path and SHA-256 for the record."""
    other, _ = load_depthnet(path)
    for k in ("size", "norm", "hidden"):
        if other.config[k] != net.config[k]:
            raise CheckpointError(f"{stem(path)}.json: {k} {other.config[k]!r}, this run's "
                                  f"{net.config[k]!r}")
    net.load_state_dict(other.state_dict())
    return {"path": str(path), "sha256": weights_sha256(path),
            "image_size": other.config["image_size"]}


def load_resume(resume: Path, cfg: DepthTrainConfig, net: DepthNet,
                opt: torch.optim.Optimizer) -> dict:
    """Restore weights and optimiser from a run's resume state; its step, best, seconds."""
    state = {"step": 0, "best": {}, "seconds": 0.0}
    if not resume.with_suffix(".json").exists():
        return state
    tensors, info = read_pair(resume)
    if info["config"]["depth"] != cfg.depth:
        raise ValueError(f"{resume}.json belongs to another run (on {info['config']['depth']})")
    net.load_state_dict({k[4:]: v for k, v in tensors.items() if k.startswith("net.")})
    restore_optimizer(opt, tensors, info["optimizer"])
    return {k: info[k] for k in state}


def save_resume(resume: Path, cfg: DepthTrainConfig, net: DepthNet,
                opt: torch.optim.Optimizer, state: dict) -> None:
    opt_tensors, opt_info = optimizer_state(opt)
    write_pair(resume, {f"net.{k}": v for k, v in net.state_dict().items()} | opt_tensors,
               {"config": asdict(cfg), "optimizer": opt_info, **state})


def train_depth(cfg: DepthTrainConfig, progress: bool = True) -> dict:
    """Train (or resume) a depth network; returns the best validation metrics."""
    from tqdm import tqdm

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    cfg.bf16 = use_bf16(cfg.bf16, "cpu")
    data = DepthViews(cfg.depth, cfg.views, cfg.image_size)
    val = DepthViews(cfg.val_depth, cfg.val_views, cfg.image_size, cfg.val_cells, cfg.seed)
    torch.manual_seed(cfg.seed)
    size = int(data.depth.shape[-1])
    net = DepthNet(cfg.image_size, size)
    start = init_weights(net, cfg.init) if cfg.init else None
    opt = torch.optim.AdamW(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    run_dir = Path(cfg.run_dir or Path("runs") / Path(cfg.out).name)
    run_dir.mkdir(parents=True, exist_ok=True)
    resume = run_dir / "resume"
    state = load_resume(resume, cfg, net, opt)
    total = max(1, round(cfg.epochs * len(data) / cfg.batch_size))
    info = {"training": asdict(cfg), "seed": cfg.seed, "git_commit": git_commit(),
            "data": {"depth": data.summary | {"per_scene": None}, "scenes": data.names,
                     "views": len(data)},
            "val_data": {"scenes": val.names, "views": len(val)}, "init": start,
            "torch": torch.__version__,
            "machine": machine_info("cpu")}
    logs = Logs(run_dir, ("step", "epoch", "lr", "train_loss", "val_l1_log", "val_abs_rel",
                          "val_delta_1.25", "seconds"), resumed_at=state["step"])
    bar = tqdm(total=total, initial=state["step"], unit="step", disable=not progress,
               desc=f"depth {Path(cfg.out).name}", mininterval=0.1 if sys.stderr.isatty() else 60)
    t0 = time.perf_counter() - state["seconds"]
    running = []
    net.train()
    while state["step"] < total:
        step = state["step"]
        images, depth = depth_batch(data, step, cfg)
        for g in opt.param_groups:
            g["lr"] = lr = cfg.lr * warmup_cosine(step, total, cfg.warmup_steps)
        with torch.autocast("cpu", torch.bfloat16, enabled=cfg.bf16):
            pred = net(images)
        loss = (pred.float() - log_target(depth)).abs().mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        running.append(float(loss.detach()))
        state["step"] = step = step + 1
        state["seconds"] = time.perf_counter() - t0
        bar.update(1)
        row = {"step": step, "epoch": step * cfg.batch_size / len(data), "lr": lr,
               "seconds": state["seconds"]}
        if step % cfg.log_every == 0:
            logs.write({**row, "train_loss": sum(running) / len(running)})
            bar.set_postfix(loss=f"{sum(running) / len(running):.3f}")
            running = []
        if step % cfg.val_every == 0 or step == total:
            m = depth_metrics(net, val, bf16=cfg.bf16)
            logs.write({**row, **{f"val_{k}": v for k, v in m.items()}})
            bar.write(f"step {step}: val L1(log) {m['l1_log']:.4f}, abs rel "
                      f"{m['abs_rel']:.3f}, within 1.25x {m['delta_1.25']:.3f}")
            if not state["best"] or m["l1_log"] < state["best"]["l1_log"]:
                state["best"] = m | {"step": step, "seconds": state["seconds"]}
                save_depthnet(cfg.out, net, {**info, "validation": state["best"],
                                             "selected_on": "validation l1_log"})
        stop = bool(cfg.max_minutes) and state["seconds"] > 60 * cfg.max_minutes
        if step % cfg.save_every == 0 or step == total or stop:
            save_resume(resume, cfg, net, opt, state)
        if stop:
            bar.write(f"stopping at step {step}; rerun the same command to resume")
            break
    bar.close()
    logs.close()
    return state["best"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m e2e.nav.depth", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="depth targets for a rendered folder")
    r.add_argument("data", help="a folder written by e2e.render_dataset")
    r.add_argument("--out", required=True, help="depth folder (one .npz per scene)")
    r.add_argument("--cells", type=int, default=600, help="cells per scene (600; 4 views each)")
    r.add_argument("--size", type=int, default=32, help="depth image side in pixels (32)")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--workers", type=int, default=1)
    r.add_argument("--gl", choices=("auto", "egl", "osmesa"), default="auto")
    t = sub.add_parser("train", help="train a depth network")
    paths = ("depth", "views", "val_depth", "val_views", "out")
    for f in paths:
        t.add_argument("--" + f.replace("_", "-"), required=True)
    add_config_flags(t, DepthTrainConfig("", "", "", "", ""), paths)
    args = ap.parse_args(argv)
    try:
        if args.command == "train":
            cfg = DepthTrainConfig(**{k: v for k, v in vars(args).items() if k != "command"})
            best = train_depth(cfg)
            print(json.dumps(best, indent=2))
        if args.command == "render":
            s = render_depth(args.data, args.out, args.cells, args.size, args.seed,
                             args.workers, args.gl)
            print(f"{args.out}: {s['scenes']} scenes, {s['views']} depth views, "
                  f"{s['seconds']:.0f} s of rendering")
    except (RenderedDataError, CheckpointError, RuntimeError, OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Train a learned planner on a planning dataset.

    python -m planners.train --model spt --data TRAIN.npz --val VAL.npz --out checkpoints/NAME

Defaults are the paper's (SGD, lr 1.0, x0.9 per epoch, 40 epochs, batch 20, MSE against
targets with -1 on obstacles and unreachable cells); every setting is a flag. The best
validation checkpoint goes to ``NAME.safetensors`` + ``NAME.json``; logs (CSV,
TensorBoard) and the resume state go to ``--run-dir`` (default ``runs/NAME``). SIGTERM or
Ctrl-C saves the step it is on and exits 143 / 130; rerun the same command after that, or
after a kill (which loses the steps since the last ``--save-every``), and it resumes.
``torchrun --nproc_per_node N -m planners.train ...`` trains data-parallel (gloo on CPU,
nccl on GPU); ``--batch-size`` is then the global batch.
"""

from __future__ import annotations

import argparse
import csv
import functools
import inspect
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
import torch.distributed as dist
from torch import nn

from planners.allocator import keep_freed_memory
from planners.checkpoints import read_pair, save_model, write_pair
from planners.datasets import DatasetError, is_torus, load_dataset
from planners.domains.manip import shear_theta2
from planners.exact import action_distances
from planners.machine import machine_info
from planners.metrics import action_accuracy
from planners.models import MODELS, GridPlanner


@dataclass
class TrainConfig:
    model: str
    data: str
    val: str
    out: str
    run_dir: str | None = None
    model_args: dict = field(default_factory=dict)
    epochs: int = 40
    steps: int = 0  # training steps; 0 = epochs x steps per epoch
    # a run in legs (the larger maps' queue): this run is the steps [schedule_offset,
    # schedule_offset + its own) of one schedule of schedule_steps (0: this run's own), each leg
    # warm-started (--init) from the one before; warm-up counts this run's own steps
    schedule_offset: int = 0
    schedule_steps: int = 0
    batch_size: int = 20
    optimizer: str = "sgd"  # sgd | adamw
    lr: float = 1.0
    momentum: float = 0.0
    weight_decay: float = 0.0
    schedule: str = "step"  # step (x lr_decay per epoch) | cosine (per step) | constant
    lr_decay: float = 0.9
    warmup_steps: int = 0
    grad_clip: float = 0.0  # 0 = off
    # leave free cells the goal cannot reach (target -1) out of the training loss: the paper's
    # MSE counts them, which on crops of real buildings (a tenth of their free cells) is most
    # of the loss, for cells no path from the goal ever visits; obstacles stay in
    ignore_unreachable: bool = False
    max_train_maps: int = 0  # 0 = all
    val_maps: int = 0  # 0 = all
    val_every: int = 0  # steps; 0 = once per epoch
    save_every: int = 200  # steps between resume states
    log_every: int = 50
    max_minutes: float = 0.0  # stop (resumably) after this much wall time; 0 = no limit
    # none | dihedral (a random flip / transpose of each batch) | arm (a random turn / mirror of
    # the arm's workspace: the configuration-space symmetries, wrap-around data only) | torus
    # (every symmetry of the wrap-around grid: other generators' axes, zeros and directions) |
    # conventions (half the batches arm, half torus with relative or absolute theta2)
    augment: str = "none"
    init: str = ""  # start from this checkpoint's weights (same model); fresh optimiser
    seed: int = 0
    threads: int = 0  # torch CPU threads; 0 = torch's default
    device: str = "auto"


#: Settings a warm start (``--init``) may change: VIN's and GPPN's weights are those of one
#: iteration, whatever their count K (SPT's do not depend on M either, which is no setting).
WARM_START_FREE = frozenset({"k"})


def git_commit() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, cwd=Path(__file__).parent)
        return head + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def warmup_cosine(step: int, total: int, warmup_steps: int, offset: int = 0) -> float:
    """Linear warm-up over ``warmup_steps``, times a cosine from 1 to 0 over ``total``, taken
    ``offset`` steps further on (a run in legs: the warm-up is the leg's, the cosine the
    whole schedule's)."""
    warm = min(1.0, (step + 1) / warmup_steps) if warmup_steps else 1.0
    return warm * 0.5 * (1 + math.cos(math.pi * min(step + offset, total) / total))


def total_steps(cfg: TrainConfig, steps_per_epoch: int) -> int:
    """The steps of this run: ``--steps``, else its epochs."""
    return cfg.steps or cfg.epochs * steps_per_epoch


def lr_factor(cfg: TrainConfig, step: int, steps_per_epoch: int) -> float:
    total = cfg.schedule_steps or total_steps(cfg, steps_per_epoch)
    warm = min(1.0, (step + 1) / cfg.warmup_steps) if cfg.warmup_steps else 1.0
    at = step + cfg.schedule_offset  # where this step is on the schedule
    if cfg.schedule == "step":
        return warm * cfg.lr_decay ** (at // steps_per_epoch)
    if cfg.schedule == "cosine":
        return warmup_cosine(step, total, cfg.warmup_steps, cfg.schedule_offset)
    if cfg.schedule == "constant":
        return warm
    raise ValueError(f"unknown schedule '{cfg.schedule}' (step, cosine or constant)")


def make_optimizer(cfg: TrainConfig, model: nn.Module) -> torch.optim.Optimizer:
    if cfg.optimizer == "sgd":
        return torch.optim.SGD(model.parameters(), lr=cfg.lr, momentum=cfg.momentum,
                               weight_decay=cfg.weight_decay)
    if cfg.optimizer == "adamw":
        return torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    raise ValueError(f"unknown optimizer '{cfg.optimizer}' (sgd or adamw)")


def optimizer_state(opt: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict]:
    """Split an optimizer's state into tensors (for safetensors) and JSON."""
    sd = opt.state_dict()
    tensors, scalars = {}, {}
    for idx, state in sd["state"].items():
        for key, value in state.items():
            if torch.is_tensor(value):
                tensors[f"opt.{idx}.{key}"] = value
            else:
                scalars[f"{idx}.{key}"] = value
    return tensors, {"param_groups": sd["param_groups"], "scalars": scalars}


def restore_optimizer(opt: torch.optim.Optimizer, tensors: dict, info: dict) -> None:
    state: dict[int, dict] = {}
    for name, value in tensors.items():
        if name.startswith("opt."):
            _, idx, key = name.split(".", 2)
            state.setdefault(int(idx), {})[key] = value
    for name, value in info["scalars"].items():
        idx, key = name.split(".", 1)
        state.setdefault(int(idx), {})[key] = value
    opt.load_state_dict({"state": state, "param_groups": info["param_groups"]})


@torch.no_grad()
def validate(model: GridPlanner, maps: torch.Tensor, goals: torch.Tensor, dist_: torch.Tensor,
             maps_np: np.ndarray, torus: bool, batch: int = 256) -> dict:
    model.eval()
    preds = []
    for i in range(0, len(maps), batch):
        preds.append(model(maps[i: i + batch], goals[i: i + batch]).float().cpu())
    model.train()
    pred = torch.cat(preds)
    acc, cells = action_accuracy(pred.numpy(), dist_.cpu().numpy(), maps_np, torus=torus)
    return {"val_loss": float(((pred - dist_.cpu()) ** 2).mean()), "val_accuracy": acc,
            "val_cells": cells}


class Logs:
    """CSV rows (and TensorBoard scalars where tensorboard is installed), rank 0 only.
    ``fields`` are the CSV columns; every numeric one but step and seconds is also a scalar."""

    FIELDS = ("step", "epoch", "lr", "train_loss", "val_loss", "val_accuracy", "seconds")

    def __init__(self, run_dir: Path, fields: tuple[str, ...] = FIELDS,
                 resumed_at: int = 0) -> None:
        self.path = run_dir / "log.csv"
        self.fields = fields
        if resumed_at and self.path.exists():  # drop rows of steps the resumed run repeats
            with self.path.open(newline="") as f:
                rows = [r for r in csv.DictReader(f) if int(r["step"]) <= resumed_at]
            with self.path.open("w", newline="") as f:
                writer = csv.DictWriter(f, list(fields), extrasaction="ignore")
                writer.writeheader()
                writer.writerows(rows)
        new = not self.path.exists()
        self.file = self.path.open("a", newline="")
        self.csv = csv.DictWriter(self.file, list(fields), extrasaction="ignore")
        if new:
            self.csv.writeheader()
        try:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(str(run_dir / "tensorboard"))
        except ImportError:
            self.tb = None

    def write(self, row: dict) -> None:
        self.csv.writerow(row)
        self.file.flush()
        if self.tb is not None:
            for k in self.fields:
                if k not in ("step", "epoch", "seconds") and row.get(k) not in (None, ""):
                    self.tb.add_scalar(k, row[k], row["step"])

    def close(self) -> None:
        self.file.close()
        if self.tb is not None:
            self.tb.close()


#: The 8 symmetries of the square grid: (transpose, flip rows, flip columns). Each maps a
#: planning problem to another with the same action distances moved along (on a torus too).
DIHEDRAL = [(t, r, c) for t in (False, True) for r in (False, True) for c in (False, True)]


def dihedral(maps: torch.Tensor, goals: torch.Tensor, dists: torch.Tensor,
             which: tuple[bool, bool, bool]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Apply one grid symmetry to a batch of (B,M,M) maps/distances and (B,2) goals."""
    transpose, flip_rows, flip_cols = which
    m = maps.shape[-1]
    if transpose:
        maps, dists, goals = maps.transpose(1, 2), dists.transpose(1, 2), goals.flip(1)
    if flip_rows:
        maps, dists = maps.flip(1), dists.flip(1)
        goals = torch.stack([m - 1 - goals[:, 0], goals[:, 1]], 1)
    if flip_cols:
        maps, dists = maps.flip(2), dists.flip(2)
        goals = torch.stack([goals[:, 0], m - 1 - goals[:, 1]], 1)
    return maps.contiguous(), goals.contiguous(), dists.contiguous()


def arm_symmetries(m: int) -> list[tuple[int, bool]]:
    """The 2m symmetries of the arm's configuration-space distribution (each one of the
    workspace, ``planners.domains.manip``): (k, mirror) = the workspace mirrored in the
    line through the base when ``mirror``, then turned by 2*pi*k/m. Unlike the square's
    dihedral group these map arm configuration spaces to arm configuration spaces."""
    return [(k, mirror) for mirror in (False, True) for k in range(m)]


def arm_symmetry(maps: torch.Tensor, goals: torch.Tensor, dists: torch.Tensor,
                 which: tuple[int, bool]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Apply one arm symmetry to (B,M,M) wrap-around maps / distances and (B,2) goals: the
    mirror takes cell (i, j) to (-i, -j) mod M, the turn rolls theta1 (rows) by k."""
    k, mirror = which
    m = maps.shape[-1]
    if mirror:
        neg = (-torch.arange(m)) % m
        maps, dists, goals = maps[:, neg][:, :, neg], dists[:, neg][:, :, neg], (-goals) % m
    maps, dists = maps.roll(k, 1), dists.roll(k, 1)
    goals = torch.stack([(goals[:, 0] + k) % m, goals[:, 1]], 1)
    return maps.contiguous(), goals.contiguous(), dists.contiguous()


def torus_symmetries(m: int) -> list[tuple[int, int, tuple[bool, bool, bool]]]:
    """The 8 m^2 symmetries of the wrap-around grid's planning problem: (di, dj, dihedral) =
    one of DIHEDRAL, then both axes rolled by (di, dj). Each is another generator's
    convention for the same arm (which axis is theta1, each angle's zero and direction); the
    arm's own 2m symmetries (:func:`arm_symmetries`) are among them."""
    return [(di, dj, which) for which in DIHEDRAL for di in range(m) for dj in range(m)]


def torus_symmetry(maps: torch.Tensor, goals: torch.Tensor, dists: torch.Tensor,
                   which: tuple[int, int, tuple[bool, bool, bool]]
                   ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Apply one of :func:`torus_symmetries` to (B,M,M) wrap-around maps / distances and
    (B,2) goals."""
    di, dj, square = which
    maps, goals, dists = dihedral(maps, goals, dists, square)
    m = maps.shape[-1]
    maps, dists = maps.roll((di, dj), (1, 2)), dists.roll((di, dj), (1, 2))
    goals = (goals + torch.tensor([di, dj], device=goals.device)) % m
    return maps.contiguous(), goals.contiguous(), dists.contiguous()


def arm_as_torus(k: int, mirror: bool, m: int) -> tuple[int, int, tuple[bool, bool, bool]]:
    """The torus symmetry that is the arm symmetry (k, mirror): -i mod m is the flip m-1-i
    rolled by 1."""
    return ((k + 1) % m, 1, (False, True, True)) if mirror else (k % m, 0, (False,) * 3)


def conventions(m: int) -> list[tuple[bool, int, int, tuple[bool, bool, bool]]]:
    """(absolute, *torus symmetry), half of them the arm's own symmetries of relative-angle
    maps (the training distribution; each of its 2m listed 8m times) and half every other
    generator's convention: both readings of theta2 times :func:`torus_symmetries`."""
    own = [(False, *arm_as_torus(k, mirror, m)) for k, mirror in arm_symmetries(m)]
    return own * (8 * m) + [(a, *t) for a in (False, True) for t in torus_symmetries(m)]


def convention(maps: torch.Tensor, goals: torch.Tensor, dists: torch.Tensor,
               which: tuple[bool, int, int, tuple[bool, bool, bool]]
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Apply one of :func:`conventions` to relative-angle arm maps: when ``absolute``, the
    batch as the absolute-angle configuration spaces of the same workspaces
    (``planners.domains.manip.shear_theta2``; not a symmetry, so the distances are searched
    again exactly), then the torus symmetry."""
    absolute, *square = which
    if absolute:
        sheared, moved = shear_theta2(maps.cpu().numpy(), goals.cpu().numpy())
        exact = action_distances(sheared, moved, torus=True, parallel=False)
        maps = torch.from_numpy(sheared).to(maps.device)
        goals = torch.from_numpy(moved).to(goals.device)
        dists = torch.from_numpy(exact).to(dists.device, dists.dtype)
    return torus_symmetry(maps, goals, dists, tuple(square))


class Augmentation(NamedTuple):
    """One --augment: its elements for maps of side M, how one acts on a batch, and whether
    it needs wrap-around maps."""

    group: Callable[[int], list]
    apply: Callable[..., tuple[torch.Tensor, torch.Tensor, torch.Tensor]]
    torus: bool


AUGMENT = {"dihedral": Augmentation(lambda m: DIHEDRAL, dihedral, False),
           "arm": Augmentation(arm_symmetries, arm_symmetry, True),
           "torus": Augmentation(torus_symmetries, torus_symmetry, True),
           "conventions": Augmentation(conventions, convention, True)}


@functools.cache
def group_elements(augment: str, m: int) -> tuple:
    """The elements of ``AUGMENT[augment]`` for maps of side m, built once (batch_at picks
    one per step; conventions has 32 m^2)."""
    return tuple(AUGMENT[augment].group(m))


def init_distributed(device: str, threads: int = 0) -> tuple[int, int, str]:
    """(world size, rank, device) of this process; under torchrun, joins the process group
    (gloo on CPU, nccl on GPU, each process on the GPU of its LOCAL_RANK, made current so
    that collectives and DDP use it). ``device`` 'auto' picks cuda when there is one."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and world > 1:
        device = f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}"
    if device.startswith("cuda"):
        torch.cuda.set_device(torch.device(device))
    if world > 1:
        dist.init_process_group("nccl" if device.startswith("cuda") else "gloo")
    if threads:
        torch.set_num_threads(threads)
    return world, rank, device


def wrap_ddp(model: nn.Module, world: int, device: torch.device) -> nn.Module:
    """The model under DistributedDataParallel when several processes train (on its GPU)."""
    if world == 1:
        return model
    ids = [device.index if device.index is not None else torch.cuda.current_device()] \
        if device.type == "cuda" else None
    return nn.parallel.DistributedDataParallel(model, device_ids=ids)


def _as_tensors(data: dict, device: torch.device, limit: int = 0):
    n = limit or len(data["maps"])
    return (torch.from_numpy(data["maps"][:n]).to(device),
            torch.from_numpy(data["goals"][:n]).long().to(device),
            torch.from_numpy(data["dist"][:n].astype(np.float32)).to(device))


@dataclass
class Run:
    """Everything a training run works with, built by :func:`setup_run`."""

    cfg: TrainConfig
    world: int
    rank: int
    device: torch.device
    model: GridPlanner
    train_set: tuple  # (maps, goals, dists) tensors on the device
    val_set: tuple  # (maps, goals, dists) tensors and the val maps as numpy
    torus: bool
    info: dict  # what every checkpoint of the run records
    run_dir: Path
    steps_per_epoch: int
    step: int = 0
    best: dict = field(default_factory=dict)
    seconds: float = 0.0
    running: list = field(default_factory=lambda: [0.0, 0])  # train loss sum, steps since a log


def setup_run(cfg: TrainConfig) -> Run:
    """Check the settings, load the data, build (or --init) the model."""
    world, rank, cfg.device = init_distributed(cfg.device, cfg.threads)
    device = torch.device(cfg.device)
    if cfg.model not in MODELS:
        raise ValueError(f"unknown model '{cfg.model}' (expected one of {sorted(MODELS)})")
    if cfg.batch_size % world:
        raise ValueError(f"batch size {cfg.batch_size} does not split over {world} processes")
    if cfg.augment != "none" and cfg.augment not in AUGMENT:
        raise ValueError(f"unknown --augment '{cfg.augment}' (expected none, "
                         f"{' or '.join(AUGMENT)})")
    train_data, val_data = load_dataset(cfg.data), load_dataset(cfg.val)
    torus = is_torus(train_data["meta"])
    if cfg.augment != "none" and AUGMENT[cfg.augment].torus and not torus:
        raise DatasetError(f"{cfg.data}: --augment {cfg.augment} rolls the axes around, which "
                           "needs wrap-around (manipulation) maps")
    if cfg.augment == "conventions" and train_data["meta"].get("arm_angles") == "absolute":
        raise DatasetError(f"{cfg.data}: --augment conventions shears relative-angle maps "
                           "into absolute ones; these are absolute already (use torus)")
    if is_torus(val_data["meta"]) != torus:
        raise DatasetError(f"{cfg.val}: wrap-around differs from the training set {cfg.data}")
    model_args = dict(cfg.model_args)
    if "torus" in inspect.signature(MODELS[cfg.model]).parameters:  # VIN, GPPN padding
        model_args.setdefault("torus", torus)
    torch.manual_seed(cfg.seed)
    model = MODELS[cfg.model](**model_args).to(device)
    info = {"training": asdict(cfg), "world_size": world, "seed": cfg.seed,
            "train_meta": train_data["meta"], "val_meta": val_data["meta"],
            "git_commit": git_commit(), "torch": torch.__version__,
            "machine": machine_info(device)}
    if cfg.init:
        from planners.checkpoints import load_model

        start, init_info = load_model(cfg.init, expect=cfg.model)
        differ = {k for k in start.config.keys() | model.config.keys()
                  if start.config.get(k) != model.config.get(k)}
        if differ - WARM_START_FREE:
            raise ValueError(f"{cfg.init}: settings {start.config} differ from this run's "
                             f"{model.config} (a warm start may change only "
                             f"{', '.join(sorted(WARM_START_FREE))})")
        model.load_state_dict(start.state_dict())
        info["init"] = {k: init_info.get(k) for k in  # what the start had been through
                        ("training", "validation", "init", "git_commit")}
        info["init"] |= {"checkpoint": str(cfg.init), "config": start.config,
                         "train_size": init_info.get("train_meta", {}).get("size")}
    train_set = _as_tensors(train_data, device, cfg.max_train_maps)
    steps_per_epoch = len(train_set[0]) // cfg.batch_size
    if steps_per_epoch == 0:
        raise DatasetError(f"{cfg.data}: {len(train_set[0])} maps are fewer than one batch")
    if cfg.schedule_steps and (cfg.schedule_offset < 0 or cfg.schedule_offset
                               + total_steps(cfg, steps_per_epoch) > cfg.schedule_steps):
        raise ValueError(f"--schedule-offset {cfg.schedule_offset} + this run's "
                         f"{total_steps(cfg, steps_per_epoch)} steps lie outside the schedule "
                         f"of --schedule-steps {cfg.schedule_steps}")
    val_limit = cfg.val_maps or len(val_data["maps"])
    info["selected_on"] = {"data": cfg.val, "seed": val_data["meta"].get("seed"),
                           "maps": min(val_limit, len(val_data["maps"])),
                           "metric": "val_accuracy", "rule": "highest",
                           "every_steps": cfg.val_every or steps_per_epoch}
    val_set = (*_as_tensors(val_data, device, val_limit), val_data["maps"][:val_limit])
    run_dir = Path(cfg.run_dir or Path("runs") / Path(cfg.out).name)
    return Run(cfg, world, rank, device, model, train_set, val_set, torus, info, run_dir,
               steps_per_epoch)


def resume_run(run: Run, opt: torch.optim.Optimizer) -> None:
    """Load the run's resume state (weights, optimiser, step, best, time) when it has one."""
    resume = run.run_dir / "resume"
    if not resume.with_suffix(".json").exists():
        return
    tensors, info = read_pair(resume)
    if info["config"]["model"] != run.cfg.model or info["config"]["data"] != run.cfg.data:
        raise ValueError(f"{resume}.json belongs to another run ({info['config']['model']} "
                         f"on {info['config']['data']}); use another --run-dir")
    run.model.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model.")})
    restore_optimizer(opt, tensors, info["optimizer"])
    run.step, run.best, run.seconds = info["step"], info["best"], info["seconds"]
    run.running = info.get("running", [0.0, 0])  # saved since signal stops: mid-log steps


def save_resume(run: Run, opt: torch.optim.Optimizer) -> None:
    if run.rank != 0:
        return
    opt_tensors, opt_info = optimizer_state(opt)
    tensors = {f"model.{k}": v for k, v in run.model.state_dict().items()} | opt_tensors
    write_pair(run.run_dir / "resume", tensors,
               {"config": asdict(run.cfg), "optimizer": opt_info, "step": run.step,
                "best": run.best, "seconds": run.seconds, "running": run.running})


def epoch_batch(seed: int, step: int, steps_per_epoch: int, n: int, batch_size: int,
                rank: int = 0, world: int = 1) -> torch.Tensor:
    """This process's indices into ``n`` items for ``step``: batch ``step % steps_per_epoch``
    of the epoch's permutation (from the seed and the epoch), split evenly across ranks."""
    epoch, i = divmod(step, steps_per_epoch)
    perm = torch.randperm(n, generator=torch.Generator().manual_seed(seed * 100003 + epoch))
    per_rank = batch_size // world
    idx = perm[i * batch_size: (i + 1) * batch_size]
    return idx[rank * per_rank: (rank + 1) * per_rank]


def pick_symmetry(seed: int, step: int, count: int) -> int:
    """The index of ``step``'s symmetry among ``count``, from the seed and the step alone."""
    gen = torch.Generator().manual_seed(seed * 7919 + step)
    return int(torch.randint(count, (1,), generator=gen))


def batch_at(run: Run, step: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """This process's share of the batch of ``step``: an epoch's permutation from the seed,
    then one symmetry per batch (when augmenting), reproducible from seed + step."""
    cfg, (maps, goals, dists) = run.cfg, run.train_set
    idx = epoch_batch(cfg.seed, step, run.steps_per_epoch, len(maps), cfg.batch_size,
                      run.rank, run.world).to(run.device)
    bm, bg, bd = maps[idx], goals[idx], dists[idx]
    if cfg.augment != "none":
        aug = AUGMENT[cfg.augment]
        elements = group_elements(cfg.augment, maps.shape[-1])
        bm, bg, bd = aug.apply(bm, bg, bd, elements[pick_symmetry(cfg.seed, step, len(elements))])
    return bm, bg, bd


def validate_and_keep(run: Run, row: dict, logs: Logs, bar) -> None:
    """Rank 0: score the validation set, log it, save the checkpoint when it is the best."""
    if run.rank == 0:
        metrics = validate(run.model, *run.val_set, run.torus)
        logs.write({**row, **metrics})
        bar.write(f"step {run.step} epoch {run.step / run.steps_per_epoch:.2f}: val accuracy "
                  f"{metrics['val_accuracy']:.4f}, val loss {metrics['val_loss']:.4f}")
        if not run.best or metrics["val_accuracy"] > run.best["val_accuracy"]:
            run.best = {**metrics, "step": run.step, "epoch": run.step / run.steps_per_epoch,
                        "seconds": run.seconds}
            save_model(run.cfg.out, run.model, {**run.info, "validation": run.best})
    if run.world > 1:
        dist.barrier()


def planning_loss(pred: torch.Tensor, maps: torch.Tensor, target: torch.Tensor,
                  ignore_unreachable: bool = False) -> torch.Tensor:
    """The MSE against the targets (-1 on obstacles and unreachable cells) over every cell, or,
    with ``ignore_unreachable``, over every cell but the free ones the goal cannot reach."""
    err = (pred - target) ** 2
    if not ignore_unreachable:
        return err.mean()
    counted = ~((maps == 0) & (target < 0))
    return (err * counted).sum() / counted.sum().clamp(min=1)


def train_step(run: Run, opt: torch.optim.Optimizer, ddp: nn.Module, lr: float) -> float:
    """One optimiser step on the batch of ``run.step`` at rate ``lr``; returns its loss."""
    for group in opt.param_groups:
        group["lr"] = lr
    bm, bg, bd = batch_at(run, run.step)
    loss = planning_loss(ddp(bm, bg), bm, bd, run.cfg.ignore_unreachable)
    opt.zero_grad(set_to_none=True)
    loss.backward()
    if run.cfg.grad_clip:
        nn.utils.clip_grad_norm_(run.model.parameters(), run.cfg.grad_clip)
    opt.step()
    return loss.item()


def train(cfg: TrainConfig, progress: bool = True) -> dict:
    """Run (or resume) a training run; returns the best validation metrics."""
    from tqdm import tqdm

    run = setup_run(cfg)
    opt = make_optimizer(cfg, run.model)
    resume_run(run, opt)
    ddp = wrap_ddp(run.model, run.world, run.device)
    total = total_steps(cfg, run.steps_per_epoch)
    val_every = cfg.val_every or run.steps_per_epoch
    logs = None
    if run.rank == 0:
        run.run_dir.mkdir(parents=True, exist_ok=True)
        (run.run_dir / "config.json").write_text(json.dumps(asdict(cfg), indent=2))
        logs = Logs(run.run_dir, resumed_at=run.step)
    bar = tqdm(total=total, initial=run.step, unit="step", disable=not progress or run.rank,
               desc=f"{cfg.model} {Path(cfg.out).name}",
               mininterval=0.1 if sys.stderr.isatty() else 60)
    t_start = time.perf_counter() - run.seconds
    with Stopper(cfg.max_minutes, run.world, run.device) as stopper:
        while run.step < total:
            lr = cfg.lr * lr_factor(cfg, run.step, run.steps_per_epoch)
            loss = train_step(run, opt, ddp, lr)
            run.step += 1
            run.running = [run.running[0] + loss, run.running[1] + 1]
            run.seconds = time.perf_counter() - t_start
            bar.update(1)
            row = {"step": run.step, "epoch": run.step / run.steps_per_epoch, "lr": lr,
                   "seconds": run.seconds}
            if run.rank == 0 and run.step % cfg.log_every == 0:
                row["train_loss"] = run.running[0] / run.running[1]
                bar.set_postfix(loss=f"{row['train_loss']:.3f}")
                logs.write(row)
                run.running = [0.0, 0]
            if run.step % val_every == 0 or run.step == total:
                validate_and_keep(run, row, logs, bar)
            stop = stopper(run.seconds)
            if run.step % cfg.save_every == 0 or run.step == total or stop:
                save_resume(run, opt)
            if stop:
                if run.rank == 0:
                    bar.write(f"stopping after {run.seconds / 60:.1f} min at step {run.step}; "
                              "rerun the same command to resume")
                break
    close_run(bar, logs, run.world)
    if run.step < total:  # a signal after the last step changes nothing
        stopper.raise_if_signalled(run.step)
    return run.best


class RunInterrupted(Exception):
    """A run stopped by a signal after saving its resume state; rerun the command to go on."""

    def __init__(self, signum: int, step: int) -> None:
        super().__init__(f"stopped by {signal.Signals(signum).name} at step {step}, resume "
                         "state saved; rerun the same command to resume")
        self.signum, self.step = signum, step


class Stopper:
    """When a run stops early: past ``max_minutes`` of training (0: never), or at SIGTERM /
    SIGINT (a cluster's pre-emption, Ctrl-C), which finish the step, save and stop instead of
    killing the run. A second signal acts as it would have. With several processes every rank
    stops at the same step (the flag is agreed on the run's device, as NCCL wants)."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self, max_minutes: float, world: int, device: torch.device | str = "cpu"
                 ) -> None:
        self.max_minutes, self.world, self.device = max_minutes, world, device
        self.signum = 0
        self._old: dict = {}

    def _caught(self, signum: int, frame) -> None:
        self.signum = signum
        signal.signal(signum, self._old.get(signum, signal.SIG_DFL))  # the next one kills

    def __enter__(self) -> Stopper:
        if threading.current_thread() is threading.main_thread():
            self._old = {s: signal.signal(s, self._caught) for s in self.SIGNALS}
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._old.items():
            signal.signal(s, handler)

    def __call__(self, elapsed: float) -> bool:
        """Whether to stop after this step, ``elapsed`` seconds into the run."""
        over = bool(self.max_minutes) and elapsed > 60 * self.max_minutes
        stop = torch.tensor([float(over or bool(self.signum))], device=self.device)
        if self.world > 1:
            dist.all_reduce(stop, op=dist.ReduceOp.MAX)
        return bool(stop[0].item())

    def raise_if_signalled(self, step: int) -> None:
        """After the run's resume state is saved and its logs closed."""
        if self.signum:
            raise RunInterrupted(self.signum, step)


def close_run(bar, logs: Logs | None, world: int) -> None:
    """Close a run's progress bar, logs and process group."""
    bar.close()
    if logs is not None:
        logs.close()
    if world > 1:  # together: a rank that tears down while another still writes its
        dist.barrier()  # checkpoint can abort in gloo ("terminate called without ...")
        dist.destroy_process_group()


def add_config_flags(ap: argparse.ArgumentParser, defaults, skip: tuple[str, ...] = ()
                     ) -> None:
    """A ``--flag`` per field of the dataclass instance ``defaults`` (underscores as dashes,
    its value the default; booleans as ``--x / --no-x``), except the fields in ``skip``."""
    for f in fields(defaults):
        if f.name in skip:
            continue
        default = getattr(defaults, f.name)
        flag = "--" + f.name.replace("_", "-")
        if isinstance(default, bool):
            ap.add_argument(flag, action=argparse.BooleanOptionalAction, default=default)
        else:
            ap.add_argument(flag, type=type(default) if default is not None else str,
                            default=default, help=f"default {default}")


def parse_args(argv: list[str] | None = None) -> TrainConfig:
    ap = argparse.ArgumentParser(prog="python -m planners.train", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    defaults = TrainConfig("", "", "", "")
    ap.add_argument("--model", required=True, choices=sorted(MODELS))
    ap.add_argument("--data", required=True, help="training dataset .npz")
    ap.add_argument("--val", required=True, help="validation dataset .npz")
    ap.add_argument("--out", required=True, help="checkpoint path without suffix")
    add_config_flags(ap, defaults, ("model", "data", "val", "out", "model_args"))
    ap.add_argument("--model-arg", action="append", default=[], metavar="KEY=VALUE",
                    help="model setting, e.g. d=64 layers=5 k=20 kernel=3 (repeatable)")
    args = vars(ap.parse_args(argv))
    model_args = {}
    for item in args.pop("model_arg"):
        key, _, value = item.partition("=")
        model_args[key] = json.loads(value) if value not in ("", None) else value
    return TrainConfig(**args, model_args=model_args)


def main(argv: list[str] | None = None) -> int:
    cfg = parse_args(argv)
    keep_freed_memory()
    try:
        best = train(cfg)
    except (DatasetError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RunInterrupted as e:
        print(e, file=sys.stderr)
        return 128 + e.signum  # the shell's code for a signal: not finished
    if best:
        print(f"best validation accuracy {best['val_accuracy']:.4f} at step {best['step']}; "
              f"checkpoint {cfg.out}.safetensors")
    return 0


if __name__ == "__main__":
    sys.exit(main())

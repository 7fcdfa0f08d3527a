"""Train a mapper through a pretrained planner, from action distances only.

    python -m e2e.train --planner spt --freeze    # data/rendered/train, validated on .../val
    python -m e2e.train --planner spt --freeze --data DIR --val DIR --out runs/mine/checkpoint
    python -m e2e.train --planner spt --freeze --data manip18_train.npz --val manip18_val.npz

Flags not given take the shipped recipe of the data's domain (``RECIPES``: navigation is
``checkpoints/e2e_spt_nav15``'s, manipulation ``checkpoints/e2e_spt_manip18``'s). A ``--data``
folder in splits (``DIR/train`` and ``DIR/val``, as ``python -m e2e.render_dataset scenes/``
writes them from ``scenes/train`` and ``scenes/val``) trains on the one and validates on the
other: with the defaults that is the shipped mapper's recipe on its own 45 training and 7
validation buildings. Any other folder without ``--val`` validates on a seeded
``--val-fraction`` of its scenes (printed, and recorded as ``val_scenes``). Without ``--out``
the checkpoint is ``runs/e2e_<planner>_<domain>/checkpoint`` beside its logs.

The domain follows from the data: folders written by ``e2e.render_dataset`` (``--data`` takes
several) train the navigation mapper (``NavTask``); a manipulation planner dataset (``.npz``
with ``workspace``) trains the arm's workspace -> configuration-space mapper (``ArmTask``,
``e2e.arm.mapper``). The planner is the shipped ``checkpoints/<planner>_nav15`` (or ``_manip18``)
unless ``--planner-checkpoint`` names another; ``--freeze`` keeps its weights fixed and it in
eval mode, otherwise it is fine-tuned jointly. The loss is the planner-training MSE between
predicted and true action distances (-1 on obstacles and unreachable cells; the arm's
``--supervision`` makes them noisy and/or sparse); the true map is never read.

Navigation: one step takes a scene and a group of up to ``--crops-per-step`` of its crops whose
windows lie within ``--slack`` cells of a random anchor crop's, so they share most of their
cells. It encodes each view those crops use once, without gradient; plans every crop from the
views' predictions; back-propagates the loss to the per-view predictions; then re-encodes, with
gradient, only the views whose prediction the loss depends on (the max over facing views passes
gradient to one view per cell) and back-propagates into the mapper. The gradient is the one
plain per-crop training would compute for the same crops, at a fraction of the images (``python
-m e2e.benchmark`` measures both). An epoch is ceil(crops / --crops-per-step) steps.
Manipulation: one step is ``--batch-size`` maps of an epoch's permutation of the first
``--max-train-maps`` maps (all if 0).

Logs (CSV, TensorBoard) and the resume state go to ``--run-dir`` (default ``runs/NAME``);
SIGTERM or Ctrl-C saves the step it is on and exits 143 / 130; rerun the same command after
that, or after a kill, to resume. ``--out`` gets the checkpoint best on
``--select`` at validation; a finished run also writes its final weights as ``NAME_last``
(a second candidate for selection). ``torchrun --nproc_per_node N -m e2e.train``
trains data-parallel: each process takes its own group, gradients are averaged.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from torch import nn

from e2e.arm.mapper import (
    ENCODERS,
    SUPERVISION,
    ArmData,
    ArmMapper,
    evaluate_arm,
    is_arm_data,
    masked_mse,
    redrawn_workspaces,
    require_circles,
    supervision,
)
from e2e.common import planner_input
from e2e.model import (
    Mapper,
    e2e_tensors,
    kind_of,
    load_e2e,
    load_e2e_tensors,
    load_planner,
    save_e2e,
)
from e2e.nav.dataset import RenderedDataError, RenderedScenes, augment_views, used_cells
from e2e.nav.flips import RULES, flip_surrogate, without_goals
from e2e.nav.mapper import (
    UNSEEN,
    NavMapper,
    crop_maps,
    faced_cells,
    mapper_bf16,
    norm_layers,
    unseen_value,
)
from e2e.nav.scoring import evaluate_scenes
from e2e.render_dataset import DEFAULT_OUT as DEFAULT_DATA
from planners.allocator import keep_freed_memory
from planners.checkpoints import CheckpointError, read_pair, stem, weights_sha256, write_pair
from planners.machine import machine_info
from planners.precision import use_bf16
from planners.train import (
    Logs,
    RunInterrupted,
    Stopper,
    add_config_flags,
    close_run,
    epoch_batch,
    git_commit,
    init_distributed,
    optimizer_state,
    pick_symmetry,
    restore_optimizer,
    warmup_cosine,
)

LOG_FIELDS = ("step", "epoch", "lr", "train_loss", "crops", "images", "val_loss",
              "val_map_accuracy", "val_plan_accuracy", "seconds")


#: --select: the validation metric that picks the checkpoint, and +1 = higher is better.
#: mse is the training loss itself (on the validation crops); plan accuracy, the paper's
#: metric, hardly moves when walls are missed but drops for every free cell marked occupied.
SELECT = {"plan_accuracy": ("plan_accuracy", 1), "mse": ("mse", -1),
          "map_accuracy": ("map_accuracy", 1)}


@dataclass
class E2EConfig:
    data: list[str]
    val: str  # "": navigation validates on val_scenes of --data (a seeded split by scene)
    out: str
    planner: str = "spt"
    val_fraction: float = 0.2  # without --val: the share of --data's scenes that validate
    val_scenes: list[str] = field(default_factory=list)  # without --val: chosen if empty
    planner_checkpoint: str = ""  # default checkpoints/<planner>_nav15
    freeze: bool = False
    run_dir: str | None = None
    image_size: int = 128  # views are resized to this (rendered size if equal)
    # batch | frozen (BatchNorm on the --init-trunk's running statistics: exact encode-once
    # gradient, training = validation) | group (exact too, slower on CPU)
    norm: str = "batch"
    unseen: str = "zero_view"  # cells no navigable neighbour faces: zero_view | obstacle | free
    # cells along a view's line of sight the mapper predicts (1: the one in front, the
    # paper's; e2e.nav.mapper); --init from a mapper of reach 1 keeps its output for the cell
    # in front and starts the farther ones at --init-logit
    reach: int = 1
    binary: bool = False  # the planner sees the map thresholded at 0.5 (straight-through)
    # soft: back-propagate the loss through the soft map; flip: plan the thresholded map with
    # single cells flipped and follow the loss changes (e2e.nav.flips; needs --freeze)
    estimator: str = "soft"
    flips: int = 16  # cells flipped per map (crop) and step with --estimator flip
    # what the flips' loss changes train: surrogate (their sizes) or label (their signs, as
    # class-balanced labels "obstacle helps"; e2e.nav.flips)
    flip_rule: str = "surrogate"
    flip_balance: bool = True  # with --flip-rule label: both classes weigh half a batch
    # with --flip-rule label: the weight of the "obstacle helps" labels (< 1: an obstacle is
    # called only on odds above 1 / weight; fewer false obstacles, which close paths)
    flip_pos_weight: float = 1.0
    eval_binary: bool = False  # train on soft maps; validate (select) and ship thresholded
    init_logit: float = 0.0  # initial bias of the mapper's last layer (-3: p = 0.05, "free")
    init_trunk: str = ""  # start the trunk from a depth network's (e2e.nav.depth train)
    # start the whole mapper from an e2e checkpoint of the same kind, mapper settings and planner
    # (a second stage; fresh optimiser and schedule; the planner still from --planner-checkpoint)
    init: str = ""
    trunk_lr: float = 1.0  # the trunk's learning rate, a multiple of --lr
    logit_penalty: float = 1.0  # weight of sum(relu(|logit| - margin)^2) / (crops M^2)
    logit_margin: float = 3.0  # |logit| allowed free of penalty (p in 0.047..0.953)
    # the margin at the end of the run, reached linearly from --logit-margin (0 = constant);
    # the arm starts narrow (1.4: p in 0.2..0.8, where the frozen planner's gradient points
    # at the obstacles, unlike near 0) and widens it so the final map can be near binary
    logit_margin_final: float = 0.0
    epochs: float = 10.0
    crops_per_step: int = 32
    slack: int = 6  # crops of a step lie within this many cells of the anchor's window
    lr: float = 3e-4
    weight_decay: float = 1e-4
    warmup_steps: int = 50
    grad_clip: float = 1.0  # 0 = off
    augment: list[str] = field(default_factory=lambda: ["flip", "jitter"])
    bf16: bool = True  # bf16 autocast for the mapper (CPU and GPU)
    chunk: int = 128  # images per mapper forward
    cache_gb: float = 6.0  # decoded training views kept in memory
    select: str = "plan_accuracy"  # the validation metric the shipped checkpoint is best on
    # partial views: each training crop keeps each of its cells' views with a share P drawn
    # per crop uniformly in [keep_views_min, keep_views_max] (1, 1: every view, the paper's)
    keep_views_min: float = 1.0
    keep_views_max: float = 1.0
    # with partial views in training, what the base map puts on the cells no kept view faces
    # within the reach: "" the mapper's rule (--unseen); "full" what the mapper itself draws
    # there from every view of the crop (no gradient; cells no view at all faces: obstacle).
    # The flips' labels then judge the kept views' cells in a map without the dropped views'
    # holes (measured: the labels hardly change, docs/e2e_navigation.md). No true map is read.
    train_unseen: str = ""
    # validation with this share of the cells' views kept (keep seed 0, e2e.evaluate's), the
    # cells no kept view faces by val_unseen ("": the mapper's rule)
    val_keep_views: float = 1.0
    val_unseen: str = ""
    val_every: int = 0  # steps; 0 = once per epoch
    val_maps: int = 0  # validation crops per scene; 0 = all
    save_every: int = 20
    log_every: int = 10
    max_minutes: float = 0.0
    seed: int = 0
    threads: int = 0
    device: str = "auto"
    # manipulation only (e2e.arm.mapper)
    supervision: str = "dense"  # dense | noisy | sparse | noisy-sparse (paper Section 5)
    # the mapper's down-sampling: grid (max-pool the image's grid) | polar (about the arm's
    # base, token rows = theta1; e2e.arm.mapper)
    arm_encoder: str = "grid"
    batch_size: int = 32  # maps per step
    max_train_maps: int = 0  # train on the first N maps of --data (0 = all)
    # the mapper sees each step's workspaces under one random symmetry (a turn about the base,
    # mirrored or not: ArmMapper.symmetries), its prediction moved back before the planner
    arm_augment: bool = False
    # the polar mapper's tokens also read their whole pooling window (ArmMapperConfig.fine);
    # --init from a mapper without it adds the windows at zero
    arm_fine: bool = False
    # each step redraws every map's workspace image by a raster rule drawn from the seed, the
    # map and the step (the pixel's centre as stored, its corner, any or all of it:
    # planners.domains.manip.RASTER_RULES), so the mapper does not learn one way of drawing
    arm_raster: bool = False


def sample_group(data: RenderedScenes, rng: np.random.Generator, count: int,
                 slack: int) -> tuple[int, np.ndarray]:
    """A scene (chosen in proportion to its crops) and up to ``count`` of its crops whose
    window corners lie within ``slack`` cells of a random anchor crop's (anchor first)."""
    sizes = np.array([len(c["goals"]) for c in data.crops])
    s = int(rng.choice(len(sizes), p=sizes / sizes.sum()))
    window = data.crops[s]["window"]
    anchor = int(rng.integers(len(window)))
    near = np.flatnonzero(np.abs(window - window[anchor]).max(1) <= slack)
    near = near[near != anchor]
    rest = rng.choice(near, size=min(len(near), count - 1), replace=False)
    return s, np.concatenate([[anchor], np.sort(rest)]).astype(np.int64)


def group_batch(data: RenderedScenes, s: int, pick: np.ndarray, cfg: E2EConfig,
                rng: np.random.Generator) -> dict:
    """The views, index, rotations, goals and distances of one step's crops (``local``: each
    crop's cells' view rows, -1 where dropped; ``local_full``: before any was dropped). The
    crops' true maps are not read."""
    crops = data.crops[s]
    cells, local = used_cells(crops["cell_index"][pick])
    images = torch.from_numpy(data.views(s, cells)).flatten(0, 1)  # (4 U, S, S, 3)
    if cfg.augment:
        images = augment_views(images, cfg.augment, rng)
    full = torch.from_numpy(local)
    if cfg.keep_views_min < 1:  # drawn after the augmentation: the same images either way
        local = drop_crop_views(local, len(cells), cfg.keep_views_min, cfg.keep_views_max,
                                rng)
    return {"images": images, "local": torch.from_numpy(local), "local_full": full,
            "rotation": torch.from_numpy(crops["rotation"][pick]),
            "goals": torch.from_numpy(crops["goals"][pick]).long(),
            "dist": torch.from_numpy(crops["dist"][pick]).float()}


def drop_crop_views(local: np.ndarray, n_cells: int, low: float, high: float,
                    rng: np.random.Generator) -> np.ndarray:
    """``local`` (crops, M, M; -1: no views) with each crop's cells kept by a share P drawn
    for that crop uniformly in [low, high], each cell by a draw of its own (a cell two crops
    use may be kept in one and not the other); the others lose their views (-1)."""
    share = rng.uniform(low, high, size=len(local))
    keep = rng.random((len(local), n_cells)) < share[:, None]
    crop = np.arange(len(local))[:, None, None]
    return np.where((local >= 0) & keep[crop, np.maximum(local, 0)], local, -1)


def training_maps(probs: torch.Tensor, zero: torch.Tensor, local: torch.Tensor,
                  local_full: torch.Tensor, rotation: torch.Tensor, mapper_cfg,
                  train_unseen: str = "") -> torch.Tensor:
    """The step's (B, M, M) maps from the per-view probabilities (``crop_maps``, the
    mapper's unseen rule on the cells no kept view faces within its reach); with
    ``train_unseen="full"`` those cells take, without gradient, the map the same views draw
    with every view of the crop (``local_full``), obstacle where no view at all faces a cell."""
    maps = crop_maps(probs, zero, local, rotation, unseen_value(mapper_cfg.unseen))
    if train_unseen != "full":
        return maps
    with torch.no_grad():
        whole = crop_maps(probs.detach(), zero, local_full, rotation, 1.0)
    return torch.where(faced_cells(local, mapper_cfg.reach), maps, whole)


def step_gradients(mapper: NavMapper, planner: nn.Module, batch: dict, cfg: E2EConfig,
                   device: torch.device) -> tuple[float, int]:
    """Accumulate the step's gradients in the mapper (and a trainable planner) by the
    two-pass scheme; returns the loss and the number of images encoded with gradient."""
    images = batch["images"].to(device)
    amp = dict(device_type=device.type, dtype=torch.bfloat16, enabled=cfg.bf16)
    logits = mapper.encode(images, cfg.chunk, cfg.bf16)  # pass 1: every view once, no graph
    probs = mapper.by_cell(torch.sigmoid(logits)).requires_grad_(True)
    with torch.autocast(**amp):
        zero = torch.sigmoid(mapper.zero_logit())
    local, goals = batch["local"].to(device), batch["goals"].to(device)
    maps = training_maps(probs, zero.float(), local, batch["local_full"].to(device),
                         batch["rotation"].to(device), mapper.cfg, cfg.train_unseen)
    dist_t = batch["dist"].to(device)
    if cfg.estimator == "flip":  # candidates: the faced cells, goal excepted
        candidates = without_goals(faced_cells(local, mapper.cfg.reach), goals)
        weight = torch.full_like(dist_t, 1.0 / dist_t.numel())
        loss, surrogate = flip_surrogate(maps, planner, goals, dist_t, weight, candidates,
                                         cfg.flips, batch["flip_gen"], cfg.flip_rule,
                                         cfg.flip_balance, cfg.flip_pos_weight)
        surrogate.backward()
    else:
        pred = planner(planner_input(maps, cfg.binary), goals)
        loss = ((pred.float() - dist_t) ** 2).mean()
        loss.backward()  # into probs, the zero image's path and a trainable planner
    # d(loss)/d(logit): through the sigmoid, plus the logit bound (a label-free penalty on
    # logits beyond +-margin, which would otherwise saturate and stop learning)
    p1 = probs.detach().reshape(logits.shape)  # (views,), or (views, reach)
    grad = probs.grad.reshape(logits.shape) * p1 * (1 - p1)
    if cfg.logit_penalty:
        over = (logits.abs() - cfg.logit_margin).clamp(min=0) * logits.sign()
        loss = loss + cfg.logit_penalty * float((over ** 2).sum()) / batch["dist"].numel()
        grad = grad + 2 * cfg.logit_penalty * over / batch["dist"].numel()
    # views the objective depends on
    used = torch.nonzero(grad.reshape(len(grad), -1).ne(0).any(1)).view(-1)
    norms = [m for m in mapper.modules() if isinstance(m, nn.BatchNorm2d)]
    momenta = [m.momentum for m in norms]
    for m in norms:  # running statistics come from pass 1, which saw every view
        m.momentum = 0.0
    for i in range(0, len(used), cfg.chunk):  # pass 2: those views again, with gradient
        idx = used[i: i + cfg.chunk]
        with torch.autocast(**amp):
            logit = mapper.view_logits(images[idx])
        (logit.float() * grad[idx]).sum().backward()
    for m, momentum in zip(norms, momenta, strict=True):
        m.momentum = momentum
    return float(loss.detach()), len(used)


def split_scenes(names: list[str], fraction: float, seed: int,
                 buildings: list[str] | None = None) -> list[str]:
    """The validation scenes of a split by scene: ``max(1, round(fraction n))`` of the ``n``
    buildings, drawn with ``seed``, all their scenes, sorted; at least one building is left
    to train on. ``buildings[i]`` names scene i's building (its storeys share one; default:
    each scene its own), so no building is both trained and validated on."""
    buildings = list(names) if buildings is None else list(buildings)
    unique = sorted(set(buildings))
    if len(unique) < 2:
        raise RenderedDataError(f"a split by scene needs two buildings or more, found "
                                f"{unique}: render more meshes, or give --val DIR")
    if not 0 < fraction < 1:
        raise ValueError(f"--val-fraction must lie in (0, 1), got {fraction}")
    k = min(len(unique) - 1, max(1, round(fraction * len(unique))))
    pick = {unique[i] for i in np.random.default_rng([seed, 7]).choice(len(unique), k,
                                                                       replace=False)}
    return sorted(n for n, b in zip(names, buildings, strict=True) if b in pick)


class NavTask:
    """Navigation: rendered scenes, the view mapper, a step = a group of nearby crops."""

    def __init__(self, cfg: E2EConfig) -> None:
        self.cfg = cfg
        train, val = cfg.data, cfg.val
        names = None
        if not cfg.val:  # validate on a share of the training folders' scenes
            found = RenderedScenes(cfg.data, cache_gb=0.0)
            every = found.names
            if not cfg.val_scenes:
                cfg.val_scenes = split_scenes(every, cfg.val_fraction, cfg.seed,
                                              [i.get("building", n) for n, i in
                                               zip(every, found.info, strict=True)])
            unknown = sorted(set(cfg.val_scenes) - set(every))
            if unknown:
                raise RenderedDataError(f"{cfg.data[0]}: no scenes {unknown} to validate on")
            names = [n for n in every if n not in cfg.val_scenes]
            val = cfg.data
            print(f"validating on {len(cfg.val_scenes)} of {len(every)} scenes of "
                  f"{' '.join(cfg.data)}: {', '.join(cfg.val_scenes)} (--val DIR to choose)",
                  flush=True)
        self.data = RenderedScenes(train, scenes=names, image_size=cfg.image_size,
                                   cache_gb=cfg.cache_gb)
        self.val = RenderedScenes(val, scenes=cfg.val_scenes or None, image_size=cfg.image_size,
                                  expect=self.data.settings, cache_gb=min(cfg.cache_gb, 1.0))

    def planner(self) -> tuple[nn.Module, dict]:
        return load_planner(self.cfg.planner, self.cfg.planner_checkpoint or None)

    def mapper(self) -> tuple[NavMapper, dict]:
        cfg = self.cfg
        mapper = NavMapper(cfg.image_size, cfg.norm, unseen=cfg.unseen,
                           binary=cfg.binary or cfg.eval_binary, reach=cfg.reach)
        with torch.no_grad():
            mapper.head[-1].bias.fill_(cfg.init_logit)
        trunk_info = init_trunk(mapper, cfg.init_trunk) if cfg.init_trunk else None
        return mapper, {"init_trunk": trunk_info}

    def param_groups(self, mapper: NavMapper) -> list[dict]:
        return [{"params": list(mapper.trunk.parameters()), "scale": self.cfg.trunk_lr},
                {"params": list(mapper.head.parameters()), "scale": 1.0}]

    def steps_per_epoch(self, world: int) -> int:
        return max(1, math.ceil(self.data.maps / self.cfg.crops_per_step / world))

    def summary(self) -> dict:
        return {"data": self.data.summary(), "val_data": self.val.summary(),
                "view_settings": self.data.settings}

    def step(self, mapper: NavMapper, planner: nn.Module, step: int, rank: int, world: int,
             device: torch.device) -> tuple[float, int, int]:
        """Accumulate one step's gradients; the loss, crops and images with gradient."""
        cfg = self.cfg
        rng = np.random.default_rng([cfg.seed, step, rank])
        s, pick = sample_group(self.data, rng, cfg.crops_per_step, cfg.slack)
        batch = group_batch(self.data, s, pick, cfg, rng)
        batch["flip_gen"] = torch.Generator().manual_seed(int(rng.integers(2 ** 62)))
        loss, images = step_gradients(mapper, planner, batch, cfg, device)
        return loss, len(pick), images

    def validate(self, mapper: NavMapper, planner: nn.Module) -> dict:
        return evaluate_scenes(mapper, planner, self.val, self.cfg.val_maps,
                               chunk=self.cfg.chunk, bf16=self.cfg.bf16,
                               keep_views=self.cfg.val_keep_views,
                               unseen=self.cfg.val_unseen or None)


class ArmTask:
    """Manipulation: workspace images -> configuration space (``e2e.arm.mapper``); a step =
    ``--batch-size`` maps of an epoch's permutation, with the run's supervision."""

    def __init__(self, cfg: E2EConfig) -> None:
        if len(cfg.data) != 1:
            raise ValueError("manipulation training takes one --data set")
        if not cfg.val:
            raise ValueError(f"{cfg.data[0]}: manipulation training needs --val (a planner "
                             "dataset of the same kind)")
        if cfg.supervision not in SUPERVISION:
            raise ValueError(f"unknown --supervision '{cfg.supervision}'")
        self.cfg = cfg
        self.data = ArmData(cfg.data[0], cfg.max_train_maps)
        if cfg.arm_raster:
            require_circles(self.data)  # before the planner and the validation set load
        self.val = ArmData(cfg.val, cfg.val_maps)
        for k in ("size", "workspace_size"):
            if getattr(self.data, k) != getattr(self.val, k):
                raise ValueError(f"{cfg.val}: {k} {getattr(self.val, k)} differs from the "
                                 f"training set's {getattr(self.data, k)}")

    def planner(self) -> tuple[nn.Module, dict]:
        return load_planner(self.cfg.planner, self.cfg.planner_checkpoint or None, torus=True)

    def mapper(self) -> tuple[ArmMapper, dict]:
        mapper = ArmMapper(self.data.workspace_size, self.data.size,
                           binary=self.cfg.binary or self.cfg.eval_binary,
                           encoder=self.cfg.arm_encoder, fine=self.cfg.arm_fine)
        with torch.no_grad():
            mapper.decoder.bias.fill_(self.cfg.init_logit)
        return mapper, {}

    def param_groups(self, mapper: ArmMapper) -> list[dict]:
        return [{"params": list(mapper.parameters()), "scale": 1.0}]

    def steps_per_epoch(self, world: int) -> int:
        return max(1, math.ceil(len(self.data) / self.cfg.batch_size))

    def summary(self) -> dict:
        return {"data": self.data.summary(), "val_data": self.val.summary(),
                "supervision": self.cfg.supervision}

    def batch(self, step: int, rank: int = 0, world: int = 1
              ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """This process's maps of ``step`` (an epoch's permutation from the seed), their
        targets and supervision mask (from the seed and map index: the same for any planner)."""
        cfg = self.cfg
        idx = epoch_batch(cfg.seed, step, self.steps_per_epoch(world), len(self.data),
                          cfg.batch_size, rank, world)
        target, mask = supervision(cfg.supervision, self.data.dist[idx], self.data.goals[idx],
                                   idx, cfg.seed)
        return idx, target, mask

    def step(self, mapper: ArmMapper, planner: nn.Module, step: int, rank: int, world: int,
             device: torch.device) -> tuple[float, int, int]:
        """Accumulate one step's gradients; the loss, maps and workspace images encoded."""
        cfg = self.cfg
        idx, target, mask = self.batch(step, rank, world)
        goals, target, mask = (t.to(device) for t in (self.data.goals[idx], target, mask))
        workspace = (redrawn_workspaces(self.data, idx, cfg.seed, step) if cfg.arm_raster
                     else self.data.workspace[idx]).to(device)
        with torch.autocast(device.type, torch.bfloat16, enabled=cfg.bf16):
            if cfg.arm_augment:
                logits = mapper.symmetry_logits(workspace, *self.symmetry(mapper, step))
            else:
                logits = mapper.logits(workspace)
        if cfg.estimator == "flip":  # every cell but the goal is a candidate
            candidates = without_goals(torch.ones_like(mask, dtype=torch.bool), goals)
            gen = torch.Generator().manual_seed(cfg.seed * 1_000_003 + step * world + rank)
            loss, objective = flip_surrogate(torch.sigmoid(logits.float()), planner, goals,
                                             target, mask / mask.sum().clamp(min=1.0),
                                             candidates, cfg.flips, gen, cfg.flip_rule,
                                             cfg.flip_balance, cfg.flip_pos_weight)
        else:
            with torch.autocast(device.type, torch.bfloat16, enabled=cfg.bf16):
                maps = planner_input(torch.sigmoid(logits), mapper.cfg.binary)
                pred = planner(maps, goals)
            loss = objective = masked_mse(pred, target, mask)
        if cfg.logit_penalty:  # label-free: keeps the map out of the planner's flat region
            margin = self.margin(step, world)
            bound = cfg.logit_penalty * ((logits.abs() - margin).clamp(min=0) ** 2).mean()
            loss, objective = loss + bound.detach(), objective + bound
        objective.backward()
        return float(loss.detach()), len(idx), len(idx)

    def symmetry(self, mapper: ArmMapper, step: int) -> tuple[int, bool]:
        """--arm-augment: the symmetry of ``step``, from the seed and the step alone."""
        group = mapper.symmetries()
        return group[pick_symmetry(self.cfg.seed, step, len(group))]

    def margin(self, step: int, world: int) -> float:
        """The logit bound at ``step``: --logit-margin, moving linearly to
        --logit-margin-final over the run when that is set."""
        cfg = self.cfg
        if not cfg.logit_margin_final:
            return cfg.logit_margin
        total = total_steps(cfg, self.steps_per_epoch(world))
        return cfg.logit_margin + (cfg.logit_margin_final - cfg.logit_margin) * min(
            step / total, 1.0)

    def validate(self, mapper: ArmMapper, planner: nn.Module) -> dict:
        return evaluate_arm(mapper, planner, self.val, bf16=self.cfg.bf16)


def total_steps(cfg: E2EConfig, steps_per_epoch: int) -> int:
    """The run's length in steps: ``--epochs`` of ``steps_per_epoch`` (at least one)."""
    return max(1, round(cfg.epochs * steps_per_epoch))


def build(cfg: E2EConfig, device: torch.device):
    """The task (data), mapper, planner and optimiser of a run."""
    if cfg.estimator not in ("soft", "flip"):
        raise ValueError(f"unknown --estimator '{cfg.estimator}' (soft or flip)")
    if cfg.flip_rule not in RULES:
        raise ValueError(f"unknown --flip-rule '{cfg.flip_rule}' ({' or '.join(RULES)})")
    if cfg.estimator == "flip" and not cfg.freeze:
        raise ValueError("--estimator flip plans without gradient: it needs --freeze")
    if cfg.flip_pos_weight <= 0:
        raise ValueError(f"--flip-pos-weight must be positive, not {cfg.flip_pos_weight}")
    if not 0 < cfg.keep_views_min <= cfg.keep_views_max <= 1:
        raise ValueError(f"--keep-views-min {cfg.keep_views_min} / --keep-views-max "
                         f"{cfg.keep_views_max}: shares with 0 < min <= max <= 1")
    if not 0 < cfg.val_keep_views <= 1:
        raise ValueError(f"--val-keep-views {cfg.val_keep_views}: a share in (0, 1]")
    if cfg.train_unseen not in ("", "full"):
        raise ValueError(f"--train-unseen {cfg.train_unseen!r}: 'full' (or '': the mapper's "
                         "rule)")
    if cfg.val_unseen not in ("", *UNSEEN):
        raise ValueError(f"--val-unseen {cfg.val_unseen!r}: one of {', '.join(UNSEEN)} (or '')")
    if cfg.norm == "frozen" and not (cfg.init_trunk or cfg.init):
        raise ValueError("--norm frozen keeps BatchNorm on its running statistics: start the "
                         "trunk from a trained one (--init-trunk or --init)")
    task = ArmTask(cfg) if is_arm_data(cfg.data) else NavTask(cfg)
    planner, planner_info = task.planner()
    planner = planner.to(device)
    torch.manual_seed(cfg.seed)
    mapper, mapper_info = task.mapper()
    if cfg.init:
        mapper_info["init"] = init_mapper(mapper, cfg.init, planner_info, cfg.init_logit)
    mapper = mapper.to(device)
    groups = task.param_groups(mapper)
    if cfg.freeze:
        planner.eval().requires_grad_(False)
    else:
        groups.append({"params": list(planner.parameters()), "scale": 1.0})
    trainable = [p for g in groups for p in g["params"]]
    opt = torch.optim.AdamW(groups, lr=cfg.lr, weight_decay=cfg.weight_decay)
    info = {"planner": {**planner_info, "frozen": cfg.freeze}, **mapper_info}
    return task, mapper, planner, info, trainable, opt


def init_trunk(mapper: NavMapper, path: str) -> dict:
    """Copy a depth network's trunk into the mapper's; what the checkpoint records of it."""
    from e2e.nav.depth import load_depthnet

    net, info = load_depthnet(path)
    if net.config["image_size"] != mapper.config["image_size"]:
        raise CheckpointError(f"{path}: the depth network's image_size is "
                              f"{net.config['image_size']}, the mapper's "
                              f"{mapper.config['image_size']}")
    if norm_layers(net.config["norm"]) != norm_layers(mapper.config["norm"]):
        raise CheckpointError(f"{path}: the depth network's norm is {net.config['norm']}, the "
                              f"mapper's {mapper.config['norm']}")
    mapper.trunk.load_state_dict(net.trunk.state_dict())
    return {"path": str(path), "sha256": weights_sha256(path),
            "validation": info.get("validation"), "scenes": info.get("data", {}).get("scenes")}


def init_mapper(mapper: Mapper, path: str, planner_info: dict, far_logit: float = 0.0
                ) -> dict:
    """Copy an e2e checkpoint's mapper into ``mapper`` (same kind and settings, trained through
    the same planner checkpoint); what the new checkpoint records of it. A navigation mapper
    of reach 1 may start one of longer reach: the cell in front keeps its output, the farther
    cells start at ``far_logit`` whatever the view (--init-logit; the recipe's -3 is "free"),
    so that with the cells no view faces free the new mapper starts with the old one's maps."""
    start, _, info = load_e2e(path, kind=kind_of(mapper))
    weights = stem(path).with_suffix(".safetensors")
    # ``binary`` (soft or thresholded map to the planner), the rule for cells no view faces
    # and the test-time views change no weight: a mapper shipped thresholded (``e2e.evaluate
    # --choose-binary``) may go on training soft, one trained with every view may go on with
    # partial views and the unseen cells free, and the reverse
    free = dict.fromkeys(("binary", "unseen", "turns", "mirror"))
    # an arm mapper without the fine windows may start one with them (added at zero), not
    # the reverse (its windows' weights would be lost)
    added = not start.config.get("fine", False) and mapper.config.get("fine", False)
    if added:
        free["fine"] = None
    # a navigation mapper of reach 1 may start one of a longer reach, not the reverse
    reach = mapper.config.get("reach", 1)
    widened = start.config.get("reach", 1) == 1 and reach > 1
    if widened:
        free["reach"] = None
    if {**start.config, **free} != {**mapper.config, **free}:
        raise CheckpointError(f"{weights}: mapper settings {start.config} differ from this "
                              f"run's {mapper.config}")
    if info["planner"]["sha256"] != planner_info["sha256"]:
        raise CheckpointError(f"{weights}: trained through {info['planner']['checkpoint']}, "
                              f"not this run's {planner_info['checkpoint']}")
    state = start.state_dict()
    if widened:
        last = f"head.{len(mapper.head) - 1}"
        weight, bias = state[f"{last}.weight"], state[f"{last}.bias"]
        state[f"{last}.weight"] = torch.cat([weight, weight.new_zeros(reach - 1, len(weight[0]))])
        state[f"{last}.bias"] = torch.cat([bias, bias.new_full((reach - 1,), far_logit)])
    missing, unexpected = mapper.load_state_dict(state, strict=not added)
    if unexpected or any(not k.startswith("fine.") for k in missing):
        raise CheckpointError(f"{weights}: weights {missing + unexpected} do not match")
    return {"path": str(path), "sha256": weights_sha256(path), "binary": start.config["binary"],
            **{k: info.get(k) for k in ("training", "validation", "init", "git_commit")}}


def load_resume(resume: Path, cfg: E2EConfig, mapper: NavMapper, planner: nn.Module,
                opt: torch.optim.Optimizer) -> dict:
    """Restore weights and optimiser from a run's resume state; its step, best, seconds."""
    state = {"step": 0, "best": {}, "last": {}, "seconds": 0.0,
             "running": [0.0, 0, 0, 0]}  # loss sum, steps, crops, images since the last log
    if not resume.with_suffix(".json").exists():
        return state
    tensors, info = read_pair(resume)
    if info["config"]["data"] != cfg.data or info["config"]["planner"] != cfg.planner:
        raise ValueError(f"{resume}.json belongs to another run ({info['config']['planner']} "
                         f"on {info['config']['data']}); use another --run-dir")
    load_e2e_tensors(mapper, planner, tensors)
    restore_optimizer(opt, tensors, info["optimizer"])
    return {k: info.get(k, v) for k, v in state.items()}  # "last", "running": newer keys


def log_training(state: dict, row: dict, logs: Logs, bar) -> None:
    """A training row (mean loss, crops and images since the last one); the sums start over."""
    loss, steps, crops, images = state["running"]
    logs.write({**row, "train_loss": loss / steps, "crops": crops, "images": images})
    bar.set_postfix(loss=f"{loss / steps:.3f}")
    state["running"] = [0.0, 0, 0, 0]


def log_validation(metrics: dict, row: dict, logs: Logs, bar) -> None:
    """A validation row in the logs and a line under the progress bar."""
    logs.write({**row, "val_loss": metrics["mse"], "val_map_accuracy": metrics["map_accuracy"],
                "val_plan_accuracy": metrics["plan_accuracy"]})
    bar.write(f"step {row['step']}: val map accuracy {metrics['map_accuracy']:.4f}, "
              f"plan accuracy {metrics['plan_accuracy']:.4f}, mse {metrics['mse']:.3f}")


def keep_best(metrics: dict, row: dict, state: dict, select: str) -> bool:
    """Whether ``metrics`` beat the run's best on ``select`` (then they become it)."""
    key, sign = SELECT[select]
    best = state["best"]
    if best and sign * metrics[key] <= sign * best[key]:
        return False
    state["best"] = dict(metrics) | {"step": row["step"], "epoch": row["epoch"],
                                     "seconds": row["seconds"]}
    return True


def save_last(out: Path, mapper: Mapper, planner: nn.Module, info: dict) -> None:
    """A finished run's final weights as ``NAME_last`` beside ``NAME``: a second candidate
    for selection (written once)."""
    last = stem(out).with_name(stem(out).name + "_last")
    if not last.with_suffix(".json").exists():
        save_e2e(last, mapper, planner, {**info, "kept": "the final weights"})


def optimise(task, mapper: Mapper, planner: nn.Module, opt: torch.optim.Optimizer,
             trainable: list[nn.Parameter], step: int, lr: float, cfg: E2EConfig, rank: int,
             world: int, device: torch.device) -> tuple[float, int, int]:
    """One optimiser step at ``lr`` (times each group's scale): the task's gradients,
    averaged over ranks, clipped; its loss, crops and images with gradient."""
    for g in opt.param_groups:
        g["lr"] = lr * g["scale"]
    opt.zero_grad(set_to_none=True)
    loss, crops, images = task.step(mapper, planner, step, rank, world, device)
    if world > 1:
        for p in trainable:
            if p.grad is not None:
                dist.all_reduce(p.grad)
                p.grad /= world
    if cfg.grad_clip:
        nn.utils.clip_grad_norm_(trainable, cfg.grad_clip)
    opt.step()
    return loss, crops, images


def train(cfg: E2EConfig, progress: bool = True) -> dict:
    """Run (or resume) an end-to-end run; returns the best validation metrics."""
    from tqdm import tqdm

    world, rank, cfg.device = init_distributed(cfg.device, cfg.threads)
    device = torch.device(cfg.device)
    cfg.bf16 = use_bf16(cfg.bf16, device.type)  # recorded as run: fp32 where bf16 is emulated
    task, mapper, planner, info, trainable, opt = build(cfg, device)
    out = Path(cfg.out)
    run_dir = Path(cfg.run_dir or Path("runs") / out.name)
    resume = run_dir / "resume"
    if cfg.bf16 and resume.with_suffix(".json").exists():  # a resumed run keeps its precision
        cfg.bf16 = bool(json.loads(resume.with_suffix(".json").read_text())["config"]["bf16"])
    elif cfg.bf16 and isinstance(mapper, NavMapper):  # kept only where measured faster
        fast = torch.tensor([int(mapper_bf16(True, mapper, device))], device=device)
        if world > 1:  # every process the same precision: bf16 only if faster on all
            dist.all_reduce(fast, op=dist.ReduceOp.MIN)
        cfg.bf16 = bool(fast.item())
    state = load_resume(resume, cfg, mapper, planner, opt)
    steps_per_epoch = task.steps_per_epoch(world)
    total = total_steps(cfg, steps_per_epoch)
    val_every = cfg.val_every or steps_per_epoch
    logs = None
    if rank == 0:
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "config.json").write_text(json.dumps(asdict(cfg), indent=2))
        logs = Logs(run_dir, LOG_FIELDS, resumed_at=state["step"])
    common = {**info, **task.summary(), "training": asdict(cfg), "seed": cfg.seed,
              "world_size": world, "git_commit": git_commit(), "torch": torch.__version__,
              "machine": machine_info(device)}

    def save_resume() -> None:
        if rank == 0:
            opt_tensors, opt_info = optimizer_state(opt)
            write_pair(resume, e2e_tensors(mapper, planner) | opt_tensors,
                       {"config": asdict(cfg), "optimizer": opt_info, **state})

    mapper.train()
    planner.train(not cfg.freeze)
    bar = tqdm(total=total, initial=state["step"], unit="step", disable=not progress or rank,
               desc=f"e2e {cfg.planner} {out.name}",
               mininterval=0.1 if sys.stderr.isatty() else 60)
    t_start = time.perf_counter() - state["seconds"]
    with Stopper(cfg.max_minutes, world, device) as stopper:
        while state["step"] < total:
            step = state["step"]
            lr = cfg.lr * warmup_cosine(step, total, cfg.warmup_steps)
            loss, crops, images = optimise(task, mapper, planner, opt, trainable, step, lr, cfg,
                                           rank, world, device)
            state["step"] = step = step + 1
            state["seconds"] = time.perf_counter() - t_start
            sums = state["running"]
            state["running"] = [sums[0] + loss, sums[1] + 1, sums[2] + crops, sums[3] + images]
            bar.update(1)
            row = {"step": step, "epoch": step / steps_per_epoch, "lr": lr,
                   "seconds": state["seconds"]}
            if rank == 0 and step % cfg.log_every == 0:
                log_training(state, row, logs, bar)
            if step % val_every == 0 or step == total:
                if rank == 0:
                    metrics = task.validate(mapper, planner)
                    mapper.train()
                    planner.train(not cfg.freeze)
                    log_validation(metrics, row, logs, bar)
                    state["last"] = dict(metrics) | {"step": step, "epoch": row["epoch"],
                                                     "seconds": row["seconds"]}
                    if keep_best(metrics, row, state, cfg.select):
                        save_e2e(out, mapper, planner, {**common, "validation": state["best"]})
                if world > 1:
                    dist.barrier()
            stop = stopper(state["seconds"])
            if step % cfg.save_every == 0 or step == total or stop:
                save_resume()
            if stop:
                bar.write(f"stopping after {state['seconds'] / 60:.1f} min at step {step}; "
                          "rerun the same command to resume")
                break
    if rank == 0 and state["step"] >= total:
        save_last(out, mapper, planner, {**common, "validation": state["last"]})
    close_run(bar, logs, world)
    if state["step"] < total:  # a signal after the last step changes nothing
        stopper.raise_if_signalled(state["step"])
    return state["best"]


#: The shipped recipes: what ``python -m e2e.train`` uses for a setting whose flag is not
#: given, by the data's domain (``--recipe none``: E2EConfig's plain defaults). Navigation is
#: the recipe of ``checkpoints/e2e_spt_nav15`` (its init_trunk names the depth network of the
#: run's image size), manipulation that of ``checkpoints/e2e_spt_manip18``.
RECIPES = {
    "nav": {"image_size": 128, "norm": "frozen", "unseen": "obstacle", "estimator": "flip",
            "flip_rule": "label", "flip_balance": False, "flip_pos_weight": 0.5,
            "eval_binary": True, "init_logit": -3.0, "init_trunk": "checkpoints/depth_nav{size}",
            "logit_margin": 4.0, "epochs": 0.3, "slack": 3, "lr": 1e-4, "val_every": 25,
            "val_maps": 30, "save_every": 20},
    "manip": {"epochs": 0.8, "lr": 5e-4, "warmup_steps": 200, "logit_penalty": 10.0,
              "logit_margin": 1.4, "logit_margin_final": 4.0, "val_every": 250,
              "val_maps": 1000, "save_every": 50, "bf16": False},
}
#: The flags of the first screen of ``--help``; the others are under "research settings".
USER_FLAGS = ("planner", "freeze", "epochs", "max_minutes", "image_size", "val_fraction",
              "run_dir", "planner_checkpoint", "bf16", "device", "threads", "seed")
_UNSET = object()


def domain_of(data: list[str]) -> str:
    """``manip`` for a planner dataset (``.npz``), else ``nav`` (rendered folders)."""
    return "manip" if is_arm_data(data) else "nav"


def split_folders(data: str) -> tuple[list[str], str]:
    """A rendered folder laid out in splits (``e2e.render_dataset scenes/`` makes
    ``DIR/train`` and ``DIR/val`` from ``scenes/train`` and ``scenes/val``): train on the one,
    validate on the other, by name. Any other folder: itself, and no validation folder (a
    share of its scenes validates)."""
    root = Path(data)
    train, val = root / "train", root / "val"
    if all(any(d.glob("*/scene.json")) for d in (train, val)):
        return [str(train)], str(val)
    return [data], ""


def parse_args(argv: list[str] | None = None) -> E2EConfig:
    ap = argparse.ArgumentParser(
        prog="python -m e2e.train", description="\n\n".join(__doc__.split("\n\n")[:3]),
        usage="python -m e2e.train [--planner {spt,vin,gppn}] [--freeze] [--data DIR ...] "
              "[--val DIR] [--out PATH] [options]",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Defaults shown are the navigation recipe (RECIPES['nav']); an arm dataset "
               "gets the manipulation recipe.")
    plain = E2EConfig([], "", "")
    shown = dataclasses.replace(plain, **RECIPES["nav"])
    ap.add_argument("--data", nargs="+", default=[DEFAULT_DATA],
                    help=f"rendered training folder(s), or a manipulation .npz ({DEFAULT_DATA})")
    ap.add_argument("--val", default="", help="rendered validation folder, or .npz (default: "
                    "navigation validates on --val-fraction of the --data scenes)")
    ap.add_argument("--out", default="", help="checkpoint path without suffix (default "
                    "runs/e2e_<planner>_<domain>/checkpoint)")
    ap.add_argument("--planner", choices=("spt", "vin", "gppn"), default=plain.planner)
    ap.add_argument("--recipe", choices=("auto", "none"), default="auto",
                    help="auto: the shipped recipe of the data's domain; none: the plain "
                    "E2EConfig defaults (as the research scripts ran)")
    research = ap.add_argument_group("research settings")
    research.add_argument("--supervision", choices=SUPERVISION, default=plain.supervision,
                          help="manipulation: the distance targets (dense; e2e.arm.mapper)")
    research.add_argument("--arm-encoder", choices=ENCODERS, default=plain.arm_encoder,
                          help="manipulation: the mapper's down-sampling (grid; e2e.arm.mapper)")
    research.add_argument("--select", choices=sorted(SELECT), default=plain.select,
                          help="validation metric of the kept checkpoint (plan_accuracy)")
    research.add_argument("--augment", nargs="*", choices=("flip", "jitter"),
                          default=plain.augment, help="view augmentations (flip jitter); "
                          "none: give the flag alone")
    own = ("data", "val", "out", "planner", "augment", "select", "supervision", "arm_encoder",
           "val_scenes")
    add_config_flags(ap, shown, own + tuple(f.name for f in dataclasses.fields(plain)
                                            if f.name not in USER_FLAGS))
    add_config_flags(research, shown, own + USER_FLAGS)
    given = argparse.Namespace(**{a.dest: _UNSET for a in ap._actions if a.dest != "help"})
    args = vars(ap.parse_args(argv, given))
    data = args["data"] if args["data"] is not _UNSET else [DEFAULT_DATA]
    domain = domain_of(data)
    recipe = RECIPES[domain] if args.pop("recipe") in (_UNSET, "auto") else {}
    settings = {}
    for f in dataclasses.fields(plain):
        value = args.get(f.name, _UNSET)
        if value is _UNSET:
            value = recipe.get(f.name, getattr(plain, f.name))
        settings[f.name] = value
    settings["data"] = data
    if len(data) == 1 and not settings["val"] and not settings["val_scenes"]:
        settings["data"], settings["val"] = split_folders(data[0])
    if isinstance(settings["init_trunk"], str):
        settings["init_trunk"] = settings["init_trunk"].format(size=settings["image_size"])
    if not settings["out"]:
        run = f"runs/e2e_{settings['planner']}_{domain}"
        settings["out"] = f"{run}/checkpoint"
        settings["run_dir"] = settings["run_dir"] or run
    return E2EConfig(**settings)


def missing_data(cfg: E2EConfig) -> str | None:
    """A message for training data that is not there yet, naming the command that makes it."""
    for path in [*cfg.data, *([cfg.val] if cfg.val else [])]:
        if Path(path).exists():
            continue
        if path.endswith(".npz"):
            make = f"python -m planners.make_dataset --domain manip --out {path} ..."
        else:
            make = "python -m e2e.render_dataset scenes/" + (
                "" if path == DEFAULT_DATA else f" --out {path}")
        return f"{path}: no training data there yet; make it with\n  {make}"
    return None


def main(argv: list[str] | None = None) -> int:
    cfg = parse_args(argv)
    keep_freed_memory()
    problem = missing_data(cfg)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 2
    print(f"run folder {cfg.run_dir or Path('runs') / Path(cfg.out).name} (logs, resume "
          f"state); checkpoint {cfg.out}.safetensors", flush=True)
    try:
        best = train(cfg)
    except (RenderedDataError, CheckpointError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RunInterrupted as e:
        print(e, file=sys.stderr)
        return 128 + e.signum  # the shell's code for a signal: not finished
    if best:
        print(f"best validation plan accuracy {best['plan_accuracy']:.4f} (map accuracy "
              f"{best['map_accuracy']:.4f}) at step {best['step']}; checkpoint "
              f"{cfg.out}.safetensors")
        if not is_arm_data(cfg.data):
            print(f"next, score it on rendered scenes:\n  python -m e2e.evaluate --checkpoint "
                  f"{cfg.out} --data DIR")
    return 0


if __name__ == "__main__":
    sys.exit(main())

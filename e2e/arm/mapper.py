"""End-to-end manipulation (paper Sections 3.2 and 5): workspace image -> configuration space.

The arm sees only a top-down P x P image of its workspace. ``ArmMapper`` turns it into the
probability that each of the M x M joint configurations collides; the predicted
configuration space goes to a frozen planner with the goal, as the navigation mapper's map
does. The mapper is the SPT architecture (``planners.models.spt``: N post-LayerNorm layers,
h heads, d-dimensional tokens, sinusoidal positional encoding) behind an encoder of 3x3
convolutions:

    conv3x3(1 -> c1), ReLU, conv3x3(c1 -> c2), ReLU      at P x P (a pixel's 5x5 context)
    max-pool to M x M (adaptive; P = 90 -> M = 18 is exact 5x5 windows: "is a circle here")
    conv3x3(c2 -> d), ReLU, conv3x3(d -> d), ReLU        at M x M

then one token per M x M cell. A token starts as the workspace patch at its position and
ends as the configuration at its position: the patch -> configuration correspondence (an
arm pose sweeps a curve through the workspace) is non-local, and attention learns it. A
shared linear decoder gives one logit per configuration.

``encoder="polar"`` down-samples another way: the image is first resampled (bilinear, fixed)
on a polar grid about the arm's base, 5M angles by 2M radii out to the links' reach, the same
3x3 convolutions run there (the angle axis wraps around), and a 5 x 2 max-pool whose windows
are centred on theta1 = 2 pi i / M gives the M x M tokens: token row i is then the
workspace's ray at theta1 of configuration row i, and turning the workspace about the base
shifts the tokens' rows exactly as it shifts the configuration space's. Nothing about the
links is built in; attention still has to learn where the second link sweeps. The max-pool
keeps whether a feature is in a token's window, not where; ``fine`` adds to each token a linear
map of its whole window (``PolarWindows``), zero at initialisation.

Supervision (``--supervision``, paper Section 5), reproducible from the run's seed and each
map's index so that every planner is trained on exactly the same targets:

- ``dense``: every cell's true action distance (-1 on colliding and unreachable cells);
- ``noisy``: N(0, 1) noise added to every cell's target, the -1 targets included (they are
  labels like the others; nothing tells the learner which cells they were);
- ``sparse``: only the cells of 5 shortest paths to the goal from random reachable start
  cells (wrap-around, ties broken at random), traced on the true distances, so the -1 targets
  are never supervised; the loss is averaged over supervised cells only;
- ``noisy-sparse``: the sparse cells with noisy targets.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from e2e.common import planner_input
from planners.datasets import DatasetError, is_torus, load_dataset
from planners.domains.manip import ARM_BASE, ARM_LINK, RASTER_RULES, arm_joints, workspace_image
from planners.grid import ACTIONS
from planners.metrics import action_correct
from planners.models.spt import TransformerLayer, positional_encoding

ARM_BASELINES = ("oracle", "free", "geometric")  # the maps of no learned mapper (predict_maps)
SUPERVISION = ("dense", "noisy", "sparse", "noisy-sparse")
PATHS = 5  # trajectories per map under sparse supervision (the paper's)
NOISE_SIGMA = 1.0  # the paper's


@dataclass
class ArmMapperConfig:
    workspace: int = 90  # P: the workspace image's side in pixels
    size: int = 18  # M: the configuration space's side
    channels: tuple[int, int] = (16, 32)  # c1, c2 of the full-resolution 3x3 convolutions
    d: int = 64
    layers: int = 5
    heads: int = 8
    d_fc: int = 512
    # the planner sees the configuration space thresholded at 0.5 (straight-through in
    # training; as ``e2e.nav.mapper.MapperConfig.binary``)
    binary: bool = False
    # grid: max-pool the image's own grid to M x M; polar: resample about the arm's base first
    encoder: str = "grid"
    # test-time symmetry (no weights): the probabilities averaged over ``turns`` evenly spaced
    # turns of the workspace about the base, each also mirrored when ``mirror``
    # (``ArmMapper.views``; 1 and False: the one plain prediction)
    turns: int = 1
    mirror: bool = False
    # polar only: each token also gets a linear map of its whole 5 x 2 window of the
    # full-resolution features (``PolarWindows``, zero at initialisation), so where an
    # obstacle's edge lies inside the window survives the max-pool
    fine: bool = False


ENCODERS = ("grid", "polar")
POLAR_ANGLES, POLAR_RADII = 5, 2  # polar samples per configuration row / column
ARM_REACH = 2 * ARM_LINK  # the two links' reach, in workspace widths


class PolarResample(nn.Module):
    """(B, 1, P, P) unit-square image -> (B, 1, 5M, 2M) samples at angle 2 pi a / 5M and
    radius (r + 1/2) / 2M * reach about the arm's base, bilinear."""

    def __init__(self, size: int) -> None:
        super().__init__()
        a, r = POLAR_ANGLES * size, POLAR_RADII * size
        phi = 2 * torch.pi * torch.arange(a, dtype=torch.float64) / a
        rho = (torch.arange(r, dtype=torch.float64) + 0.5) / r * ARM_REACH
        x = ARM_BASE[0] + rho[None] * torch.cos(phi[:, None])  # in the unit square
        y = ARM_BASE[1] + rho[None] * torch.sin(phi[:, None])
        # grid_sample's (x, y) = (column, row) in [-1, 1] over the pixels' outer edges
        self.register_buffer("grid", torch.stack([2 * x - 1, 2 * y - 1], -1)[None].float(),
                             persistent=False)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        grid = self.grid.expand(len(image), -1, -1, -1).to(image.dtype)
        return F.grid_sample(image, grid, mode="bilinear", align_corners=False)


class WrapPad(nn.Module):
    """Pad by one: around the angle axis (rows) circularly, the radius axis with zeros."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.pad(torch.cat([x[:, :, -1:], x, x[:, :, :1]], 2), (1, 1, 0, 0))


class PolarPool(nn.Module):
    """Max over 5 angles x 2 radii, the angle windows centred on the configuration rows."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.max_pool2d(torch.roll(x, POLAR_ANGLES // 2, 2), (POLAR_ANGLES, POLAR_RADII))


class PolarWindows(nn.Module):
    """(B, c, 5M, 2M) features -> (B, d, M, M): each token's 5 x 2 window (the max-pool's,
    ``PolarPool``) flattened and mapped linearly, so that the position of an edge inside the
    window reaches the token. Zero at initialisation: a mapper trained without it is unchanged
    until training moves it. Turning the workspace rolls the windows with the token rows."""

    def __init__(self, channels: int, d: int) -> None:
        super().__init__()
        self.linear = nn.Linear(channels * POLAR_ANGLES * POLAR_RADII, d)
        nn.init.zeros_(self.linear.weight)
        nn.init.zeros_(self.linear.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, a, r = x.shape
        m, n = a // POLAR_ANGLES, r // POLAR_RADII
        w = torch.roll(x, POLAR_ANGLES // 2, 2).view(b, c, m, POLAR_ANGLES, n, POLAR_RADII)
        w = w.permute(0, 2, 4, 1, 3, 5).reshape(b, m, n, -1)
        return self.linear(w).permute(0, 3, 1, 2)


def arm_encoder(kind: str, size: int, channels: tuple[int, int], d: int) -> nn.Sequential:
    """The 3x3 convolutions from the image to (B, d, M, M) (module docstring)."""
    c1, c2 = channels
    if kind == "grid":
        return nn.Sequential(
            nn.Conv2d(1, c1, 3, padding=1), nn.ReLU(), nn.Conv2d(c1, c2, 3, padding=1), nn.ReLU(),
            nn.AdaptiveMaxPool2d(size),
            nn.Conv2d(c2, d, 3, padding=1), nn.ReLU(), nn.Conv2d(d, d, 3, padding=1), nn.ReLU())
    if kind == "polar":
        return nn.Sequential(
            PolarResample(size), WrapPad(), nn.Conv2d(1, c1, 3), nn.ReLU(), WrapPad(),
            nn.Conv2d(c1, c2, 3), nn.ReLU(), PolarPool(),
            WrapPad(), nn.Conv2d(c2, d, 3), nn.ReLU(), WrapPad(), nn.Conv2d(d, d, 3), nn.ReLU())
    raise ValueError(f"unknown arm encoder '{kind}' (expected one of {ENCODERS})")


class ArmMapper(nn.Module):
    """``forward(workspace)``: uint8 / float (B, P, P), 1 inside an obstacle -> (B, M, M)
    collision probabilities; ``logits`` the same before the sigmoid."""

    def __init__(self, workspace: int = 90, size: int = 18,
                 channels: tuple[int, int] | list[int] = (16, 32), d: int = 64,
                 layers: int = 5, heads: int = 8, d_fc: int = 512, binary: bool = False,
                 encoder: str = "grid", turns: int = 1, mirror: bool = False,
                 fine: bool = False) -> None:
        super().__init__()
        if workspace < size:
            raise ValueError(f"workspace of {workspace} px is smaller than the {size}x{size} "
                             "configuration space")
        self.cfg = ArmMapperConfig(workspace, size, tuple(channels), d, layers, heads, d_fc,
                                   binary, encoder, turns, mirror, fine)
        self.views()  # refuses turns the encoder cannot take
        if fine and encoder != "polar":
            raise ValueError(f"fine windows need the polar encoder, not '{encoder}'")
        self.config = asdict(self.cfg)
        self.encoder = arm_encoder(encoder, size, self.cfg.channels, d)
        if fine:  # the encoder's layers before its max-pool, and the windows beside it
            self.pool_at = next(i for i, layer in enumerate(self.encoder)
                                if isinstance(layer, PolarPool))
            self.fine = PolarWindows(self.cfg.channels[1], d)
        self.layers = nn.ModuleList(TransformerLayer(d, heads, d_fc, 0.0) for _ in range(layers))
        self.decoder = nn.Linear(d, 1)
        self.register_buffer("pe", positional_encoding(size, d), persistent=False)

    def encode(self, workspace: torch.Tensor) -> torch.Tensor:
        """(B, P, P) images -> (B, d, M, M) tokens, before the positional encoding."""
        p = self.cfg.workspace
        if workspace.shape[-2:] != (p, p):
            raise ValueError(f"workspace images are {tuple(workspace.shape[-2:])}, the mapper "
                             f"takes {p}x{p}")
        x = workspace.float()[:, None]
        if not self.cfg.fine:
            return self.encoder(x)
        x = self.encoder[:self.pool_at](x)
        return self.encoder[self.pool_at:](x) + self.fine(x)

    def decode(self, x: torch.Tensor) -> torch.Tensor:
        """(B, d, M, M) tokens -> (B, M, M) logits: the Transformer and the per-cell decoder."""
        m = self.cfg.size
        z = x.flatten(2).transpose(1, 2) + self.pe.to(x.dtype)  # position j = row * M + col
        for layer in self.layers:
            z = layer(z)
        return self.decoder(z).view(len(x), m, m).float()

    def logits(self, workspace: torch.Tensor) -> torch.Tensor:
        return self.decode(self.encode(workspace))

    def views(self) -> list[tuple[int, bool]]:
        """The symmetries ``forward`` averages over, as (k, mirror) of
        ``planners.train.arm_symmetry`` (mirrored in the line through the base, then turned by
        2 pi k / M): ``turns`` evenly spaced k, each with and without the mirror when
        ``mirror``. The mirror is pixel-exact on the image (its rows reversed), and so is the
        half turn (rows and columns reversed), the only turn the grid encoder takes; the polar
        encoder takes any ``turns`` dividing M, as a roll of its token rows (its angle axis
        wraps and its pooling windows are centred on the rows, so the roll is what resampling
        the turned image would give)."""
        m, turns = self.cfg.size, self.cfg.turns
        allowed = self.allowed_turns()
        if turns not in allowed:
            raise ValueError(f"{turns} turns: the {self.cfg.encoder} encoder at M = {m} takes "
                             f"{', '.join(map(str, allowed))}")
        return self.group(turns, self.cfg.mirror)

    def allowed_turns(self) -> list[int]:
        """The numbers of evenly spaced turns the encoder takes exactly (``views``)."""
        m = self.cfg.size
        return [t for t in range(1, m + 1) if m % t == 0 and (self.cfg.encoder != "grid"
                                                             or t <= 2)]

    def group(self, turns: int, mirror: bool) -> list[tuple[int, bool]]:
        """(k, mirror) for ``turns`` evenly spaced k, with and without the mirror if ``mirror``."""
        m = self.cfg.size
        return [(k, mi) for mi in ((False, True) if mirror else (False,))
                for k in range(0, m, m // turns)]

    def symmetries(self) -> list[tuple[int, bool]]:
        """Every (k, mirror) ``symmetry_logits`` takes: 2M with the polar encoder, 4 with
        the grid's."""
        return self.group(self.allowed_turns()[-1], True)

    def symmetry_logits(self, workspace: torch.Tensor, k: int, mirror: bool) -> torch.Tensor:
        """The logits of ``workspace``'s configuration space read from its image mirrored (when
        ``mirror``) and turned by k rows, then moved back."""
        m = self.cfg.size
        if mirror:
            workspace = workspace.flip(-2)
        if k and self.cfg.encoder == "grid":  # the half turn (views() allows no other)
            x = self.encode(workspace.flip(-2, -1))
        else:
            x = self.encode(workspace).roll(k, 2)
        out = self.decode(x).roll(-k, 1)
        if mirror:
            neg = (-torch.arange(m, device=out.device)) % m
            out = out[:, neg][:, :, neg]
        return out

    def forward(self, workspace: torch.Tensor) -> torch.Tensor:
        views = self.views()
        if views == [(0, False)]:
            return torch.sigmoid(self.logits(workspace))
        return torch.stack([torch.sigmoid(self.symmetry_logits(workspace, k, mirror))
                            for k, mirror in views]).mean(0)


class ArmData:
    """A manipulation planner dataset (``planners.make_dataset --domain manip``) for
    end-to-end training: workspaces, goals and distances as tensors; the true
    configuration spaces are kept apart (``maps``) and only evaluation reads them."""

    def __init__(self, path: str | Path, limit: int = 0) -> None:
        data = load_dataset(path)
        if "workspace" not in data:
            raise DatasetError(f"{path}: not a manipulation dataset (no 'workspace' array)")
        if not is_torus(data["meta"]):
            raise DatasetError(f"{path}: manipulation maps must wrap around (meta torus)")
        n = min(len(data["maps"]), limit or len(data["maps"]))
        self.path, self.meta = str(path), data["meta"]
        self.workspace = torch.from_numpy(data["workspace"][:n])
        self.goals = torch.from_numpy(data["goals"][:n]).long()
        self.dist = torch.from_numpy(data["dist"][:n]).float()
        self.maps = data["maps"][:n]  # evaluation only
        self.circles = data["circles"][:n] if "circles" in data else None  # --arm-raster

    def __len__(self) -> int:
        return len(self.goals)

    @property
    def size(self) -> int:
        return self.maps.shape[-1]

    @property
    def workspace_size(self) -> int:
        return self.workspace.shape[-1]

    def summary(self) -> dict:
        return {"path": self.path, "maps": len(self), "size": self.size,
                "workspace": self.workspace_size, "meta": self.meta}


def is_arm_data(paths: list[str]) -> bool:
    """Whether ``--data`` is a manipulation planner dataset (a ``.npz``, or a folder of
    ``.npz`` shards) rather than rendered navigation folders (with ``summary.json``)."""
    p = Path(paths[0])
    return p.suffix == ".npz" or (p.is_dir() and not (p / "summary.json").exists()
                                  and any(p.glob("*.npz")))


def map_rng(seed: int, index: int, stream: int, *more: int) -> np.random.Generator:
    """The generator of map ``index``'s supervision: stream 0 = noise, 1 = paths (and 2, with
    the step, = its raster rule)."""
    return np.random.default_rng([seed, index, stream, *more])


def require_circles(data: ArmData) -> None:
    """Refuse a set whose images cannot be redrawn (``--arm-raster``): it has no circles."""
    if data.circles is None:
        raise DatasetError(f"{data.path}: no 'circles' array, so its images cannot be redrawn "
                           "(--arm-raster)")


def redrawn_workspaces(data: ArmData, idx: torch.Tensor, seed: int, step: int) -> torch.Tensor:
    """``--arm-raster``: maps ``idx``'s workspace images at ``step``, each drawn by a rule
    (``RASTER_RULES``, uniform) from the seed, its index and the step alone, so any planner
    and any number of processes see the same images."""
    require_circles(data)
    out = data.workspace[idx].clone()
    picks = np.array([map_rng(seed, int(i), 2, step).integers(len(RASTER_RULES)) for i in idx])
    for k, rule in enumerate(RASTER_RULES):
        sel = np.flatnonzero(picks == k)
        if rule != "centre" and len(sel):  # the stored images are the centre rule's
            circles = data.circles[idx.numpy()[sel]]
            out[sel] = torch.from_numpy(workspace_image(circles, data.workspace_size, rule))
    return out


def shortest_path(dist: np.ndarray, start: tuple[int, int], ties: np.ndarray
                  ) -> list[tuple[int, int]]:
    """The cells from ``start`` to the goal (``dist == 0``), each step to a wrap-around
    neighbour one closer; among several, the one whose ``ties[step, action]`` is largest."""
    m = dist.shape[-1]
    r, c = start
    path = [(r, c)]
    for step in range(int(dist[r, c])):
        here, best = dist[r, c], -1.0
        for a, (dr, dc) in enumerate(ACTIONS):
            nr, nc = (r + dr) % m, (c + dc) % m
            if dist[nr, nc] == here - 1 and ties[step, a] > best:
                best, nxt = ties[step, a], (nr, nc)
        r, c = nxt
        path.append((r, c))
    return path


def sparse_paths(dist: np.ndarray, rng: np.random.Generator, paths: int = PATHS
                 ) -> list[list[tuple[int, int]]]:
    """``paths`` shortest paths to the goal from start cells drawn uniformly (with
    replacement) from the reachable cells other than the goal (``dist > 0``), ties broken at
    random; none when the goal reaches no cell. Only ``dist`` is read, never the map."""
    m = dist.shape[-1]
    starts = np.flatnonzero(dist.reshape(-1) > 0)
    # fixed-size draws, so a map's paths do not depend on how long they are
    picks = rng.integers(max(len(starts), 1), size=paths)
    ties = rng.random((paths, m * m, len(ACTIONS)))
    if not len(starts):
        return []
    return [shortest_path(dist, divmod(int(starts[p]), m), ties[k])
            for k, p in enumerate(picks)]


def sparse_mask(dist: np.ndarray, goal: np.ndarray, rng: np.random.Generator,
                paths: int = PATHS) -> np.ndarray:
    """(M, M) bool: the goal and the cells of ``sparse_paths``."""
    mask = np.zeros(dist.shape, bool)
    mask[goal[0], goal[1]] = True
    for path in sparse_paths(dist, rng, paths):
        for r, c in path:
            mask[r, c] = True
    return mask


def supervision(kind: str, dist: torch.Tensor, goals: torch.Tensor, index: torch.Tensor,
                seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Targets and a float mask (1 = supervised) for maps ``index`` of a training set."""
    if kind not in SUPERVISION:
        raise ValueError(f"unknown supervision '{kind}' (expected one of {SUPERVISION})")
    target, mask = dist.clone(), torch.ones_like(dist)
    if kind == "dense":
        return target, mask
    d_np, g_np = dist.numpy(), goals.numpy()
    for b, i in enumerate(index.tolist()):
        if "noisy" in kind:
            noise = map_rng(seed, i, 0).standard_normal(d_np.shape[1:]) * NOISE_SIGMA
            target[b] += torch.from_numpy(noise).float()
        if "sparse" in kind:
            mask[b] = torch.from_numpy(sparse_mask(d_np[b], g_np[b], map_rng(seed, i, 1)))
    return target, mask


def masked_mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """The mean squared error over supervised cells (all cells under dense supervision)."""
    return (((pred.float() - target) ** 2) * mask).sum() / mask.sum().clamp(min=1.0)


def link_pixels(p: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """(M, M, S) rows and columns of the P x P image's pixels under both links of each
    configuration: S points evenly along each link, at least two per pixel they cross."""
    base, elbow, tip = arm_joints(m)
    t = np.linspace(0.0, 1.0, int(np.ceil(2 * ARM_LINK * p)) * 2 + 1)[:, None]
    pts = np.concatenate([base[..., None, :] + t * (elbow - base)[..., None, :],
                          elbow[..., None, :] + t * (tip - elbow)[..., None, :]], -2)
    # pixel (row, col) covers y in [row, row + 1) / P, x in [col, col + 1) / P
    rows, cols = (np.clip(np.floor(pts[..., k] * p).astype(np.int64), 0, p - 1)
                  for k in (1, 0))
    return rows, cols


def geometric_maps(workspace: torch.Tensor, m: int, batch: int = 256) -> torch.Tensor:
    """The classical reference (``--baseline geometric``): a configuration collides when a
    pixel under either link is an obstacle pixel (``link_pixels``). It knows the arm's base
    and links, which the mappers learn from distances alone; its errors are what the image
    leaves uncertain (sub-pixel edges)."""
    rows, cols = link_pixels(workspace.shape[-1], m)
    ws = workspace.bool().numpy()
    return torch.cat([torch.from_numpy(ws[i:i + batch][:, rows, cols].any(-1)).float()
                      for i in range(0, len(ws), batch)] or [torch.zeros((0, m, m))])


def edge_cells(maps: np.ndarray) -> np.ndarray:
    """(n, M, M) bool: the configurations with an 8-neighbour (wrap-around) of the other
    class, the colliding bands' edges."""
    edge = np.zeros(maps.shape, bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            edge |= np.roll(maps, (dr, dc), (1, 2)) != maps
    return edge


@torch.no_grad()
def predict_maps(mapper: ArmMapper | str, data: ArmData, n: int, batch: int = 256,
                 bf16: bool = False, progress: bool = False,
                 device: torch.device | str = "cpu") -> torch.Tensor:
    """(n, M, M) collision probabilities of the first ``n`` maps: the mapper's (its views
    averaged), or ``"oracle"`` (the true configuration space), ``"free"`` (all zeros) or
    ``"geometric"`` (``geometric_maps``)."""
    from tqdm import tqdm

    if mapper == "oracle":
        return torch.from_numpy(data.maps[:n]).float()
    if mapper == "free":
        return torch.zeros((n, data.size, data.size))
    if mapper == "geometric":
        return geometric_maps(data.workspace[:n], data.size)
    mapper.eval()
    out = []
    for i in tqdm(range(0, n, batch), disable=not progress, desc="maps", unit="batch"):
        with torch.autocast(torch.device(device).type, torch.bfloat16, enabled=bf16):
            out.append(mapper(data.workspace[i:i + batch].to(device)).float().cpu())
    return torch.cat(out) if out else torch.zeros((0, data.size, data.size))


@torch.no_grad()
def score_maps(maps: torch.Tensor, planner: nn.Module, data: ArmData, binary: bool,
               batch: int = 256) -> dict:
    """The metrics of ``evaluate_arm`` for predicted maps (the first ``len(maps)`` of
    ``data``), planned soft or thresholded at 0.5 (``binary``)."""
    device = next(iter(planner.parameters()), torch.zeros(0)).device
    planner.eval()
    n, m = len(maps), data.size
    right = correct = counted = 0
    sq = 0.0
    for i in range(0, n, batch):
        sl = slice(i, min(i + batch, n))
        true_map, dist = data.maps[sl], data.dist[sl].numpy()
        pred_map = planner_input(maps[sl].to(device), binary)
        pred = planner(pred_map, data.goals[sl].to(device)).float().cpu().numpy()
        ok, cnt = action_correct(pred, dist, true_map, torus=True)
        right += float(((maps[sl].numpy() >= 0.5) == (true_map == 1)).mean((1, 2)).sum())
        correct, counted = correct + int(ok.sum()), counted + int(cnt.sum())
        sq += float(((pred.astype(np.float64) - dist) ** 2).sum())
    return {"map_accuracy": right / max(n, 1), "plan_accuracy": correct / counted if counted
            else float("nan"), "mse": sq / (max(n, 1) * m * m), "maps": n, "cells": counted}


def evaluate_arm(mapper: ArmMapper | str, planner: nn.Module, data: ArmData, max_maps: int = 0,
                 batch: int = 256, bf16: bool = False, progress: bool = False) -> dict:
    """The ``e2e.evaluate`` fields on a manipulation set: ``map_accuracy`` (per map, the
    fraction of its M^2 configurations whose prediction, colliding iff p >= 0.5, is right;
    averaged over maps), ``plan_accuracy`` (the paper's metric, wrap-around, against the true
    distances on the true configuration space), ``mse`` (all cells, dense true targets),
    ``maps``, ``cells``, ``ms_per_map``. ``mapper`` may be a baseline's name
    (``ARM_BASELINES``, ``predict_maps``)."""
    device = next(iter(planner.parameters()), torch.zeros(0)).device
    n = min(len(data), max_maps or len(data))
    t0 = time.perf_counter()
    maps = predict_maps(mapper, data, n, batch, bf16, progress, device)
    binary = mapper.cfg.binary if isinstance(mapper, ArmMapper) else False
    out = score_maps(maps, planner, data, binary, batch)
    return {**out, "ms_per_map": 1000 * (time.perf_counter() - t0) / max(n, 1)}

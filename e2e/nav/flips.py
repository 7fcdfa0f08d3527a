"""The flip estimator (``e2e.train --estimator flip``): train a mapper through a frozen planner
on *binary* maps, from single-cell flips, instead of the gradient through a soft map.

The planner was trained on binary maps. Fed a soft map, its gradient with respect to a cell
says little about whether the cell is an obstacle: at the trivial navigation map it ranks the
true obstacles among the faced cells with ROC AUC 0.66, at the arm's all-free map 0.45, while
the loss change of setting that one cell to obstacle ranks them with 0.87 and 0.86
(``experiments/nav_loss_landscape.py``, ``experiments/arm_planner_response.py --flip-maps``, on
validation data). So: threshold the mapper's map at 0.5 (the base), pick ``k`` candidate
cells per map, and plan each base with each picked cell flipped, without gradient. For cell
i of map b, ``delta = L(base, i obstacle) - L(base, i free)`` is the exact change of the
expected loss per unit of p_i when the map's cells are independent Bernoulli variables with
the others held at the base (a one-sample local-expectation gradient). The surrogate
``sum(p_i * delta_i)`` carries it to the mapper: d surrogate / d p_i = delta_i. The loss
itself is still the planner-training loss on action distances; no map label is read.

That surrogate follows the deltas' sizes, and most flips of a wrong map make it much worse
(a false obstacle cuts paths) while the helpful ones gain little, so on the arm it pushed
every p down to the all-free map (README). ``rule="label"`` keeps only the deltas' signs: a
picked cell is labelled obstacle when setting it so lowers the loss (``delta < 0``), and the
objective is the binary cross-entropy of p_i against that label, the two classes weighted to
equal totals in each batch (``balance``), so the few helpful flips are not outvoted. It is
a ranking objective: its fixed point has p_i >= 0.5 where the planner prefers an obstacle.
"""

from __future__ import annotations

import torch
from torch import nn


def sample_cells(candidates: torch.Tensor, k: int, gen: torch.Generator) -> tuple[
        torch.Tensor, torch.Tensor]:
    """Up to ``k`` distinct cells per map drawn uniformly from ``candidates`` (B, M, M) bool:
    flat indices (B, k) and a (B, k) mask of the draws that are real (maps with fewer than
    ``k`` candidates fill the rest with masked entries)."""
    b = candidates.shape[0]
    flat = candidates.reshape(b, -1)
    keys = torch.rand(flat.shape, generator=gen).to(flat.device)
    keys = torch.where(flat, keys, torch.full_like(keys, 2.0))  # non-candidates sort last
    idx = keys.argsort(1)[:, :k]
    return idx, flat.gather(1, idx)


@torch.no_grad()
def flip_deltas(base: torch.Tensor, planner: nn.Module, goals: torch.Tensor,
                target: torch.Tensor, weight: torch.Tensor, idx: torch.Tensor,
                chunk: int = 256) -> tuple[torch.Tensor, torch.Tensor]:
    """The planner loss of each binary base map (B,) and, for each picked cell (B, k),
    ``L(cell obstacle) - L(cell free)``. A map's loss is ``sum(weight * (pred - target)^2)``,
    so with ``weight`` = 1 / (B M^2), or an arm mask over its total, the losses of a batch sum
    to the batch's loss."""
    b, m, w = base.shape
    k = idx.shape[1]
    variants = base[:, None].repeat(1, k, 1, 1).reshape(b, k, m * w)
    rows = torch.arange(b, device=base.device)[:, None].expand(b, k)
    cols = torch.arange(k, device=base.device)[None].expand(b, k)
    current = base.reshape(b, m * w).gather(1, idx)  # the picked cells' base values
    variants[rows, cols, idx] = 1.0 - current
    maps = torch.cat([base, variants.reshape(b * k, m, w)])
    owner = torch.cat([torch.arange(b), torch.arange(b).repeat_interleave(k)]).to(base.device)
    losses = []
    for i in range(0, len(maps), chunk):
        sl = slice(i, i + chunk)
        pred = planner(maps[sl], goals[owner[sl]]).float()
        losses.append((weight[owner[sl]] * (pred - target[owner[sl]]) ** 2).sum((-2, -1)))
    loss = torch.cat(losses)
    base_loss, flipped = loss[:b], loss[b:].view(b, k)
    sign = 1.0 - 2.0 * current  # +1: the flip set the cell to obstacle
    return base_loss, (flipped - base_loss[:, None]) * sign


RULES = ("surrogate", "label")


def without_goals(candidates: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
    """``candidates`` (B, M, M) bool with each map's goal cell (B, 2) taken out: the goal is
    free by definition, so flipping it says nothing."""
    out = candidates.clone()
    out[torch.arange(len(goals)), goals[:, 0], goals[:, 1]] = False
    return out


def label_objective(picked: torch.Tensor, delta: torch.Tensor, real: torch.Tensor,
                    balance: bool = True, pos_weight: float = 1.0) -> torch.Tensor:
    """Binary cross-entropy of the picked cells' p (B, k) against ``delta < 0`` (obstacle
    helps), over the real draws; with ``balance`` each class weighs half of the batch. The
    "obstacle helps" terms are then multiplied by ``pos_weight``: below 1 a calibrated p
    crosses 0.5 only where the odds of an obstacle label exceed 1 / pos_weight (fewer free
    cells called obstacles, the errors that close paths, at the cost of missed ones)."""
    if pos_weight <= 0:
        raise ValueError(f"pos_weight must be positive, not {pos_weight}")
    label = (delta < 0).float()
    if balance:
        pos, neg = (label * real).sum(), ((1 - label) * real).sum()
        w = real * torch.where(label > 0, 0.5 / pos.clamp(min=1), 0.5 / neg.clamp(min=1))
    else:
        w = real / real.sum().clamp(min=1)
    w = w * torch.where(label > 0, pos_weight, 1.0)
    p = picked.clamp(1e-6, 1 - 1e-6)
    return -(w * (label * p.log() + (1 - label) * (1 - p).log())).sum()


def flip_surrogate(maps: torch.Tensor, planner: nn.Module, goals: torch.Tensor,
                   target: torch.Tensor, weight: torch.Tensor, candidates: torch.Tensor,
                   k: int, gen: torch.Generator, rule: str = "surrogate",
                   balance: bool = True, pos_weight: float = 1.0
                   ) -> tuple[torch.Tensor, torch.Tensor]:
    """(the base maps' loss, the objective to back-propagate): ``maps`` (B, M, M) soft, in
    [0, 1], with its graph; the base is ``maps >= 0.5``. With ``rule="surrogate"`` the
    objective's gradient with respect to a picked cell is its ``delta`` times (the map's
    candidates / cells picked): an unbiased estimate of the full sum over candidates,
    whatever ``k``; other cells get none. With ``rule="label"``, ``label_objective``
    (``balance``, ``pos_weight``)."""
    if rule not in RULES:
        raise ValueError(f"unknown flip rule '{rule}' ({' or '.join(RULES)})")
    base = (maps.detach() >= 0.5).float()
    idx, real = sample_cells(candidates, k, gen)
    base_loss, delta = flip_deltas(base, planner, goals, target, weight, idx)
    real = real.float()
    scale = candidates.flatten(1).sum(1) / real.sum(1).clamp(min=1)
    picked = maps.reshape(maps.shape[0], -1).gather(1, idx)
    if rule == "label":
        return base_loss.sum(), label_objective(picked, delta, real, balance, pos_weight)
    surrogate = (picked * (delta * real * scale[:, None])).sum()
    return base_loss.sum(), surrogate

"""A learned planner averaged over the symmetries of the square (test-time augmentation).

The exact distances on a grid map are equivariant under the eight symmetries of the square:
rotate (or transpose) the map and the goal, plan, rotate the distances back, and nothing
changes. A learned planner is so only roughly, and its errors on the eight views of one map
are partly independent, so their mean is a better estimate than any one of them. Measured on
validation maps (``experiments/symmetry_probe.py``, docs/large_maps.md): the M = 30 SPT
trained on Fast Marching distances picks the best move on 83.7% of the cells with one view
and 91.2% with the mean of eight. The cost is that many forward passes (one batch).

``Symmetrized(model, views)`` has the planner interface (``forward(maps, goals)`` -> (B, M,
M)) for square maps; ``views`` is 1 (the model itself), 2 (and its transpose), 4 (the four
rotations) or 8 (all eight).
"""

from __future__ import annotations

import torch
from torch import nn

#: views -> the (quarter turns, transpose first) of each view averaged
VIEWS: dict[int, tuple[tuple[int, bool], ...]] = {
    1: ((0, False),),
    2: ((0, False), (0, True)),
    4: tuple((k, False) for k in range(4)),
    8: tuple((k, t) for t in (False, True) for k in range(4)),
}


def to_view(maps: torch.Tensor, goals: torch.Tensor, turns: int, transpose: bool
            ) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, M, M) maps and (B, 2) goals as seen transposed (when ``transpose``), then turned
    ``turns`` quarter turns counter-clockwise (``torch.rot90``: cell (r, c) goes to
    (M - 1 - c, r))."""
    m = maps.shape[-1]
    if transpose:
        maps, goals = maps.transpose(1, 2), goals.flip(1)
    for _ in range(turns):
        maps = torch.rot90(maps, 1, (1, 2))
        goals = torch.stack([m - 1 - goals[:, 1], goals[:, 0]], 1)
    return maps, goals


def from_view(values: torch.Tensor, turns: int, transpose: bool) -> torch.Tensor:
    """(B, M, M) values of a view put back on the original map (``to_view`` undone)."""
    values = torch.rot90(values, -turns, (1, 2))
    return values.transpose(1, 2) if transpose else values


class Symmetrized(nn.Module):
    """``model`` averaged over ``views`` symmetries of the square (see the module docstring).

    Unreachable cells stay negative where the model says so on the mean; the values are the
    plain mean of the views' values."""

    def __init__(self, model: nn.Module, views: int = 8):
        super().__init__()
        if views not in VIEWS:
            raise ValueError(f"views must be one of {sorted(VIEWS)}, got {views}")
        self.model, self.views = model, views
        self.label = getattr(model, "label", "?")
        self.config = getattr(model, "config", {})

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        if maps.shape[-1] != maps.shape[-2]:
            raise ValueError(f"symmetry averaging needs square maps, got {tuple(maps.shape)}")
        if self.views == 1:
            return self.model(maps, goals)
        seen = [to_view(maps, goals, k, t) for k, t in VIEWS[self.views]]
        out = self.model(torch.cat([s[0].contiguous() for s in seen]),
                         torch.cat([s[1] for s in seen]))
        parts = out.float().chunk(len(seen))
        back = [from_view(p, k, t) for p, (k, t) in zip(parts, VIEWS[self.views], strict=True)]
        return torch.stack(back).mean(0)


def symmetrized(model: nn.Module, views: int) -> nn.Module:
    """``model`` itself for one view, else ``Symmetrized(model, views)``."""
    return model if views == 1 else Symmetrized(model, views)

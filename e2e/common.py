"""What the rooms of ``e2e`` share: how a predicted map is handed to the frozen planner."""

from __future__ import annotations

import torch


def planner_input(maps: torch.Tensor, binary: bool) -> torch.Tensor:
    """The map the planner is given: ``maps`` itself, or thresholded at 0.5 with a
    straight-through gradient (forward: 0 / 1; backward: d/dmaps = identity)."""
    if not binary:
        return maps
    return maps + ((maps >= 0.5).to(maps.dtype) - maps).detach()

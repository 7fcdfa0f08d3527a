"""The one interface every learned planner implements."""

from __future__ import annotations

import torch
from torch import nn


class GridPlanner(nn.Module):
    """``forward(maps, goals) -> (B, M, M)`` predicted action distances, for any M.

    ``maps`` (B,M,M), 1 = obstacle; ``goals`` (B,2) long (row, col). Subclasses set
    ``config`` (the keyword arguments they were built with) so checkpoints can rebuild them.
    """

    config: dict
    label: str = "?"  # the name reports print

    @staticmethod
    def inputs(maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        """x = [m, g] stacked as (B, 2, M, M) floats."""
        maps = maps.float()
        g = torch.zeros_like(maps)
        g[torch.arange(len(goals), device=maps.device), goals[:, 0], goals[:, 1]] = 1.0
        return torch.stack([maps, g], dim=1)

"""Value Iteration Network (Tamar et al. 2016), predicting the action-distance map.

A 3x3 convolution embeds x = [m, g] into ``hidden`` channels and a 1x1 convolution
turns them into a reward map r. Each of the K iterations convolves [r, v] into
``q_channels`` Q maps and takes v = max over them. A 1x1 convolution of the last Q
maps gives the distance. With ``torus=True`` every convolution pads circularly.
"""

from __future__ import annotations

import torch
from torch import nn

from planners.models.base import GridPlanner


class VIN(GridPlanner):
    label = "VIN"

    def __init__(self, k: int = 20, kernel: int = 3, hidden: int = 150, q_channels: int = 10,
                 torus: bool = False) -> None:
        super().__init__()
        self.config = dict(k=k, kernel=kernel, hidden=hidden, q_channels=q_channels,
                           torus=torus)
        pad = "circular" if torus else "zeros"
        self.embed = nn.Conv2d(2, hidden, 3, padding=1, padding_mode=pad)
        self.reward = nn.Conv2d(hidden, 1, 1, bias=False)
        self.q = nn.Conv2d(2, q_channels, kernel, padding=kernel // 2, padding_mode=pad,
                           bias=False)
        self.decoder = nn.Conv2d(q_channels, 1, 1)

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        r = self.reward(self.embed(self.inputs(maps, goals)))
        v = torch.zeros_like(r)
        for _ in range(self.config["k"]):
            q = self.q(torch.cat([r, v], dim=1))
            v = q.amax(dim=1, keepdim=True)
        return self.decoder(q).squeeze(1)

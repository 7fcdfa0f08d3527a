"""Gated Path Planning Network (Lee et al. 2018), predicting the action-distance map.

Value iteration with the max replaced by an LSTM cell shared over positions: x = [m, g]
is embedded by a 3x3 convolution, which also gives the initial hidden and cell maps.
Each of the K iterations feeds every position's LSTM one input, a ``kernel`` x ``kernel``
convolution of [x, h] (the map and the neighbours' hidden states). A 1x1 convolution of
the last hidden map gives the distance. ``torus=True`` pads circularly.
"""

from __future__ import annotations

import torch
from torch import nn

from planners.models.base import GridPlanner


class GPPN(GridPlanner):
    label = "GPPN"

    def __init__(self, k: int = 20, kernel: int = 5, hidden: int = 150,
                 torus: bool = False) -> None:
        super().__init__()
        self.config = dict(k=k, kernel=kernel, hidden=hidden, torus=torus)
        pad = "circular" if torus else "zeros"
        self.embed = nn.Conv2d(2, hidden, 3, padding=1, padding_mode=pad)
        self.h0 = nn.Conv2d(hidden, hidden, 3, padding=1, padding_mode=pad)
        self.c0 = nn.Conv2d(hidden, hidden, 3, padding=1, padding_mode=pad)
        self.step_input = nn.Conv2d(2 + hidden, 1, kernel, padding=kernel // 2,
                                    padding_mode=pad)
        self.lstm = nn.LSTMCell(1, hidden)
        self.decoder = nn.Conv2d(hidden, 1, 1)

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        b, m, _ = maps.shape
        x = self.inputs(maps, goals)
        e = self.embed(x)

        def flat(t: torch.Tensor) -> torch.Tensor:  # (B, n, M, M) -> (B*M*M, n)
            return t.permute(0, 2, 3, 1).reshape(b * m * m, -1)

        def spatial(t: torch.Tensor) -> torch.Tensor:  # (B*M*M, n) -> (B, n, M, M)
            return t.view(b, m, m, -1).permute(0, 3, 1, 2)

        h, c = flat(self.h0(e)), flat(self.c0(e))
        for _ in range(self.config["k"]):
            inp = flat(self.step_input(torch.cat([x, spatial(h)], dim=1)))
            h, c = self.lstm(inp, (h, c))
        return self.decoder(spatial(h)).squeeze(1)

"""Spatial Planning Transformer (paper Section 3.1, Appendix A).

Encoder: two 1x1 convolutions with ReLU (2 -> d -> d), so every obstacle cell embeds the
same way. Transformer: constant sinusoidal positional encoding with C = M^2 added to the
flattened encoding, then N post-LayerNorm layers of multi-head self-attention and a
position-wise feed-forward net. Decoder: one linear layer per position, shared.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from planners.models.base import GridPlanner
from planners.models.spt_cpu import attention_h8, linear, sdpa_attention, use_kernels


def positional_encoding(m: int, d: int) -> torch.Tensor:
    """(M^2, d): p[j, 2i] = sin(j / C^(2i/d)), p[j, 2i+1] = cos(j / C^(2i/d)), C = M^2.

    Positions j run 1..M^2 as in the paper; i runs 0..d/2-1 (the paper's 1..d/2 would
    index past the last channel).
    """
    c = float(m * m)
    j = torch.arange(1, m * m + 1, dtype=torch.float64)[:, None]
    i = torch.arange(d // 2, dtype=torch.float64)[None, :]
    angle = j / c ** (2 * i / d)
    p = torch.zeros(m * m, d, dtype=torch.float64)
    p[:, 0::2] = torch.sin(angle)
    p[:, 1::2] = torch.cos(angle)
    return p.float()


class TransformerLayer(nn.Module):
    """R = LN(SA(X) + X); Y = LN(FC(R) + R), attention by scaled_dot_product_attention; or,
    float32 on the CPU without dropout, by the fast paths of ``planners.models.spt_cpu``
    (the same function to float32 rounding)."""

    def __init__(self, d: int, heads: int, d_fc: int, dropout: float) -> None:
        super().__init__()
        if d % heads:
            raise ValueError(f"embedding size {d} is not divisible by {heads} heads")
        self.heads = heads
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.norm1 = nn.LayerNorm(d)
        self.fc = nn.Sequential(nn.Linear(d, d_fc), nn.ReLU(), nn.Linear(d_fc, d))
        self.norm2 = nn.LayerNorm(d)
        self.dropout = dropout

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = self.dropout if self.training else 0.0
        if use_kernels(x, self.heads, p):
            first, _, second = self.fc
            x = self.norm1(x + linear(attention_h8(linear(x, self.qkv), self.heads), self.proj))
            return self.norm2(x + linear(linear(x, first, relu=True), second))
        a = sdpa_attention(self.qkv(x), self.heads, p)
        x = self.norm1(x + F.dropout(self.proj(a), p, self.training))
        return self.norm2(x + F.dropout(self.fc(x), p, self.training))


class SPT(GridPlanner):
    label = "SPT"

    def __init__(self, d: int = 64, layers: int = 5, heads: int = 8, d_fc: int = 512,
                 dropout: float = 0.0) -> None:
        super().__init__()
        self.config = dict(d=d, layers=layers, heads=heads, d_fc=d_fc, dropout=dropout)
        self.encoder = nn.Sequential(nn.Conv2d(2, d, 1), nn.ReLU(), nn.Conv2d(d, d, 1), nn.ReLU())
        self.layers = nn.ModuleList(TransformerLayer(d, heads, d_fc, dropout)
                                    for _ in range(layers))
        self.decoder = nn.Linear(d, 1)
        self._pe: dict[tuple[int, torch.device], torch.Tensor] = {}

    def encoding(self, m: int, device: torch.device) -> torch.Tensor:
        key = (m, device)
        if key not in self._pe:
            self._pe[key] = positional_encoding(m, self.config["d"]).to(device)
        return self._pe[key]

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        b, m, _ = maps.shape
        x = self.encoder(self.inputs(maps, goals))  # (B, d, M, M)
        z = x.flatten(2).transpose(1, 2)  # (B, M^2, d), position j = row * M + col
        z = z + self.encoding(m, z.device).to(z.dtype)
        for layer in self.layers:
            z = layer(z)
        return self.decoder(z).view(b, m, m)

"""Navigation (paper Section 4.1): 0-5 random rectangles per map, sides uniform in 1..M/2,
either way round."""

from __future__ import annotations

import numpy as np

from planners.domains.base import Domain


def nav_maps(rng: np.random.Generator, n: int, m: int, lo: int, hi: int) -> np.ndarray:
    """n maps (n,m,m) uint8 with lo..hi random rectangles each (1 = obstacle)."""
    k = max(hi, 1)
    side = max(1, m // 2)
    count = rng.integers(lo, hi + 1, n)
    hs = rng.integers(1, side + 1, (n, k))
    ws = rng.integers(1, side + 1, (n, k))
    turn = rng.random((n, k)) < 0.5  # the two orientations: swap height and width
    hs, ws = np.where(turn, ws, hs), np.where(turn, hs, ws)
    r0 = np.floor(rng.random((n, k)) * (m - hs + 1)).astype(np.int64)
    c0 = np.floor(rng.random((n, k)) * (m - ws + 1)).astype(np.int64)
    used = np.arange(k)[None] < count[:, None]
    idx = np.arange(m)
    rows = (idx[None, None] >= r0[..., None]) & (idx[None, None] < (r0 + hs)[..., None])
    cols = (idx[None, None] >= c0[..., None]) & (idx[None, None] < (c0 + ws)[..., None])
    rect = rows[..., :, None] & cols[..., None, :] & used[..., None, None]
    return rect.any(axis=1).astype(np.uint8)


class Navigation(Domain):
    name = "nav"

    def maps(self, spec, rng, n, context):
        lo, hi = spec.obstacles
        return {"maps": nav_maps(rng, n, spec.size, lo, hi)}

"""Random M x M windows of a large grid: the one crop sampler of the real-world planning
sets (``planners.domains.real``) and of the rendered scenes (``scenes.crops``)."""

from __future__ import annotations

import numpy as np

from planners.grid import window_counts


def sample_windows(free: np.ndarray, m: int, count: int, rng: np.random.Generator,
                   free_range: tuple[float, float] = (0.0, 1.0)
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``count`` top-left corners (count, 2) of m x m windows whose free fraction lies in
    ``free_range``, uniform among such windows, and a rotation k in 0..3 for each (the crop
    is ``np.rot90(window, k)``). ValueError when the grid is smaller than m or no window
    qualifies."""
    h, w = free.shape
    if h < m or w < m:
        raise ValueError(f"the grid is {h}x{w}, smaller than a {m}x{m} crop")
    counts = window_counts(free, m)
    lo, hi = free_range
    corners = np.argwhere((counts >= lo * m * m) & (counts <= hi * m * m))
    if len(corners) == 0:
        raise ValueError(f"no {m}x{m} window has a free fraction in [{lo:g}, {hi:g}]")
    pick = corners[rng.integers(len(corners), size=count)]
    return pick, rng.integers(4, size=count)


def cut(grid: np.ndarray, corners: np.ndarray, rotations: np.ndarray, m: int) -> np.ndarray:
    """The rotated m x m windows (len(corners), m, m) of ``grid``."""
    return np.stack([np.rot90(grid[r: r + m, c: c + m], k) for (r, c), k in
                     zip(corners, rotations, strict=True)]) if len(corners) else \
        np.zeros((0, m, m), grid.dtype)

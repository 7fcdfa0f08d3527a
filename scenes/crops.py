"""MxM crops of a scene's navigable grid, rotated, with goals and exact action distances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planners.crops import cut, sample_windows
from planners.exact import action_distances
from planners.grid import ACTIONS


def rotated_view_order(k: int) -> np.ndarray:
    """For a crop rotated by ``np.rot90(., k)``: entry v is the original view index whose
    direction is the rotated crop's action v (views are indexed like ``ACTIONS``)."""
    order = []
    for dr, dc in ACTIONS:
        for _ in range(k % 4):  # one np.rot90 takes rotated (dr, dc) to original (dc, -dr)
            dr, dc = dc, -dr
        order.append(ACTIONS.index((dr, dc)))
    return np.array(order)


@dataclass
class Crops:
    maps: np.ndarray  # uint8 (N, M, M), 1 = not navigable
    goals: np.ndarray  # int64 (N, 2)
    dist: np.ndarray  # float32 (N, M, M)
    cell_index: np.ndarray  # int32 (N, M, M): index into the scene's navigable cells, -1 if none
    window: np.ndarray  # int32 (N, 2): (row, col) of the window's corner in the scene grid
    rotation: np.ndarray  # int8 (N,): the window was rotated by np.rot90(., k)


def sample_crops(navigable: np.ndarray, m: int, count: int, rng: np.random.Generator,
                 min_navigable: float = 0.3) -> Crops:
    """``count`` random MxM windows with at least ``min_navigable`` of their cells
    navigable, each rotated by a random multiple of 90 degrees, with a random navigable
    goal. Cells are numbered in row-major order of ``np.argwhere(navigable)``."""
    index = np.full(navigable.shape, -1, np.int32)
    index[navigable] = np.arange(int(navigable.sum()), dtype=np.int32)
    try:
        pick, rot = sample_windows(navigable, m, count, rng, (min_navigable, 1.0))
    except ValueError as e:
        raise ValueError(f"scene grid: {e}") from e
    cell_index = cut(index, pick, rot, m)
    maps = (cell_index < 0).astype(np.uint8)
    goals = np.empty((count, 2), np.int64)
    for i, mp in enumerate(maps):
        free = np.argwhere(mp == 0)
        goals[i] = free[rng.integers(len(free))]
    dist = action_distances(maps, goals).astype(np.float32)
    return Crops(maps, goals, dist, cell_index, pick.astype(np.int32), rot.astype(np.int8))

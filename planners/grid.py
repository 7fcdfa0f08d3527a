"""Grid conventions shared by every planner: the action set and input checks.

A map is indexed ``[row, col]``; nonzero cells are obstacles. The four actions, in
this order everywhere in the project, move by (-1, 0), (+1, 0), (0, -1), (0, +1).
Navigation treats outside the map as an obstacle; manipulation (``torus=True``)
wraps both axes around.
"""

from __future__ import annotations

import numpy as np

#: Row and column offsets of the four actions: north, south, west, east.
ACTIONS: tuple[tuple[int, int], ...] = ((-1, 0), (1, 0), (0, -1), (0, 1))
ACTION_NAMES: tuple[str, ...] = ("north", "south", "west", "east")


class PlanningInputError(ValueError):
    """A map or goal that no planner can work with; the message names where."""


def as_batch(maps: np.ndarray, goals: np.ndarray, *, where: str = "maps",
             square: bool = False, what: str = "goal") -> tuple[np.ndarray, np.ndarray, bool]:
    """Check maps (H,W) or (B,H,W) and goals (2,) or (B,2); return batched copies.

    Returns ``(obstacle bool (B,H,W), goals int64 (B,2), was_single)``. Raises
    :class:`PlanningInputError` naming ``where`` and the map index on bad input.
    """
    maps = np.asarray(maps)
    goals = np.asarray(goals)
    single = maps.ndim == 2
    if single:
        maps = maps[None]
        goals = goals[None]
    if maps.ndim != 3:
        raise PlanningInputError(
            f"{where}: expected a 2-D map or a (B, H, W) batch, got shape {maps.shape}")
    if square and maps.shape[1] != maps.shape[2]:
        raise PlanningInputError(f"{where}: maps must be square, got {maps.shape[1:]}")
    if maps.shape[1] == 0 or maps.shape[2] == 0:
        raise PlanningInputError(f"{where}: empty map of shape {maps.shape[1:]}")
    if goals.shape != (maps.shape[0], 2):
        raise PlanningInputError(
            f"{where}: expected {what}s of shape ({maps.shape[0]}, 2), got {goals.shape}")
    if not np.issubdtype(goals.dtype, np.integer):
        raise PlanningInputError(f"{where}: {what}s must be integer (row, col), got {goals.dtype}")
    obstacle = maps != 0
    goals = goals.astype(np.int64)
    h, w = obstacle.shape[1:]
    outside = (goals[:, 0] < 0) | (goals[:, 0] >= h) | (goals[:, 1] < 0) | (goals[:, 1] >= w)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        raise PlanningInputError(
            f"{where}[{i}]: {what} {tuple(goals[i].tolist())} is outside the {h}x{w} map")
    on_obstacle = obstacle[np.arange(len(goals)), goals[:, 0], goals[:, 1]]
    if on_obstacle.any():
        i = int(np.flatnonzero(on_obstacle)[0])
        raise PlanningInputError(
            f"{where}[{i}]: {what} {tuple(goals[i].tolist())} is on an obstacle")
    return obstacle, goals, single


def goal_map(goals: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """One-hot goal maps (B,H,W) float32 for goals (B,2)."""
    g = np.zeros((len(goals), *shape), np.float32)
    g[np.arange(len(goals)), goals[:, 0], goals[:, 1]] = 1.0
    return g


def window_counts(mask: np.ndarray, m: int) -> np.ndarray:
    """Number of True cells in every m x m window of ``mask``, indexed by the window's
    top-left corner: shape (H - m + 1, W - m + 1), from a summed-area table."""
    s = np.pad(np.asarray(mask, np.int64).cumsum(0).cumsum(1), ((1, 0), (1, 0)))
    return s[m:, m:] - s[:-m, m:] - s[m:, :-m] + s[:-m, :-m]

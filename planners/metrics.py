"""Planning metrics of the paper (Section 4.1): action accuracy, MSE, MSE per distance."""

from __future__ import annotations

import numpy as np

from planners.grid import ACTIONS


def _neighbours(a: np.ndarray, fill: float, torus: bool) -> np.ndarray:
    """Stack (4, B, H, W): the value of each cell's neighbour along each action."""
    out = []
    for dr, dc in ACTIONS:
        if torus:
            out.append(np.roll(a, (-dr, -dc), axis=(1, 2)))
        else:
            p = np.pad(a, ((0, 0), (1, 1), (1, 1)), constant_values=fill)
            h, w = a.shape[1:]
            out.append(p[:, 1 + dr: 1 + dr + h, 1 + dc: 1 + dc + w])
    return np.stack(out)


def greedy_actions(pred: np.ndarray, maps: np.ndarray, torus: bool = False) -> np.ndarray:
    """Index into ``ACTIONS`` of the free neighbour with the smallest predicted distance.

    Ties in the prediction go to the first action in ``ACTIONS`` order; -1 where no
    free neighbour has a finite prediction. Arrays are (B,H,W).
    """
    pred = np.where(np.isfinite(pred), pred, np.inf).astype(np.float64)
    free_nb = _neighbours(np.asarray(maps) == 0, False, torus)
    vals = np.where(free_nb, _neighbours(pred, np.inf, torus), np.inf)
    act = vals.argmin(axis=0)
    act[~np.isfinite(vals.min(axis=0))] = -1
    return act


def action_correct(pred: np.ndarray, dist: np.ndarray, maps: np.ndarray,
                   torus: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Per-cell correctness of the greedy action, and the mask of cells counted.

    Counted: every reachable free cell other than the goal (``dist > 0``). Correct:
    the chosen neighbour has the smallest ground-truth distance of the cell's neighbours,
    and it is smaller than the cell's, so any of several optimal actions counts. With action
    distances that is "one step closer" (dist - 1); it holds for continuous targets (Fast
    Marching) too, to 1e-4.
    """
    dist = np.asarray(dist)
    act = greedy_actions(pred, maps, torus)
    nb_dist = _neighbours(dist, -1, torus)
    chosen = np.take_along_axis(nb_dist, np.maximum(act, 0)[None], axis=0)[0]
    best = np.where(nb_dist >= 0, nb_dist, np.inf).min(axis=0)
    counted = dist > 0
    correct = counted & (act >= 0) & (chosen >= 0) & (best < dist) & \
        (np.abs(chosen - best) <= 1e-4 * np.maximum(best, 1.0))
    return correct, counted


def action_accuracy(pred: np.ndarray, dist: np.ndarray, maps: np.ndarray,
                    torus: bool = False) -> tuple[float, int]:
    """Action accuracy over all counted cells of all maps, and how many cells were counted."""
    correct, counted = action_correct(pred, dist, maps, torus)
    n = int(counted.sum())
    return (float(correct.sum()) / n if n else float("nan")), n


def mse(pred: np.ndarray, dist: np.ndarray) -> float:
    """Mean squared error over all cells, against targets with -1 on obstacles/unreachable."""
    return float(np.mean((np.asarray(pred, np.float64) - dist) ** 2))


def mse_by_distance(pred: np.ndarray, dist: np.ndarray) -> dict[int, tuple[float, int]]:
    """MSE of reachable cells grouped by ground-truth action distance (the paper's Figure 6).

    Returns ``{distance: (mse, cells)}`` for every distance >= 0 present.
    """
    dist = np.asarray(dist).astype(np.int64)
    reach = dist >= 0
    d = dist[reach]
    err = (np.asarray(pred, np.float64)[reach] - d) ** 2
    counts = np.bincount(d)
    sums = np.bincount(d, weights=err, minlength=len(counts))
    return {int(k): (float(sums[k] / counts[k]), int(counts[k]))
            for k in np.flatnonzero(counts)}

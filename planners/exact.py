"""Exact grid planners: batched BFS action distances, A*, Fast Marching, scipy baseline.

``action_distances`` is the ground truth of every dataset: the minimum number of
4-connected moves from each cell to the goal, -1 on obstacles and unreachable
cells. It is a breadth-first search compiled with numba, run over the maps of a
batch in parallel.
"""

from __future__ import annotations

import heapq
import os

import numba
import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
import skfmm

from planners.grid import ACTIONS, as_batch

# The parallel BFS runs on numba's own thread pool, not OpenMP: numba's OpenMP layer loads the
# system's libgomp, and a torch imported after that runs on it instead of its own, where bf16
# autocast was 10-20x slower than fp32 (SPT at M = 15: 303 against 17 ms a map, AMD EPYC).
# NUMBA_THREADING_LAYER still chooses another layer.
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"

_DR = np.array([a[0] for a in ACTIONS], np.int64)
_DC = np.array([a[1] for a in ACTIONS], np.int64)


@numba.njit(cache=True, inline="always")
def _neighbour(r, c, k, h, w, torus):
    """Cell one action k away from (r, c), wrapped on a torus; and whether it is on the map."""
    nr, nc = r + _DR[k], c + _DC[k]
    if torus:
        return nr % h, nc % w, True
    return nr, nc, 0 <= nr < h and 0 <= nc < w


@numba.njit(cache=True, nogil=True)
def _bfs_into(obstacle, gr, gc, torus, out, queue):
    h, w = obstacle.shape
    out[:, :] = -1
    out[gr, gc] = 0
    queue[0] = gr * w + gc
    head, tail = 0, 1
    while head < tail:
        idx = queue[head]
        head += 1
        r, c = idx // w, idx % w
        d = out[r, c] + 1
        for k in range(4):
            nr, nc, inside = _neighbour(r, c, k, h, w, torus)
            if inside and out[nr, nc] < 0 and not obstacle[nr, nc]:
                out[nr, nc] = d
                queue[tail] = nr * w + nc
                tail += 1


@numba.njit(cache=True, parallel=True)
def _bfs_batch(obstacle, goals, torus, out):
    n, h, w = obstacle.shape
    for b in numba.prange(n):
        queue = np.empty(h * w, np.int64)
        _bfs_into(obstacle[b], goals[b, 0], goals[b, 1], torus, out[b], queue)


@numba.njit(cache=True, nogil=True)
def _bfs_serial(obstacle, goals, torus, out):
    queue = np.empty(obstacle.shape[1] * obstacle.shape[2], np.int64)
    for b in range(obstacle.shape[0]):
        _bfs_into(obstacle[b], goals[b, 0], goals[b, 1], torus, out[b], queue)


def action_distances(maps: np.ndarray, goals: np.ndarray, torus: bool = False,
                     parallel: bool = True) -> np.ndarray:
    """4-connected action distance from every cell to the goal.

    ``maps`` (H,W) or (B,H,W), nonzero = obstacle; ``goals`` (2,) or (B,2) as (row, col).
    Returns int32 of the maps' shape: distances, -1 on obstacles and unreachable cells.
    ``torus=True`` wraps both axes (the arm's configuration space). ``parallel=False`` keeps
    to the calling thread (numba's pool would spin beside a training loop's own threads).
    """
    obstacle, goals, single = as_batch(maps, goals)
    out = np.empty(obstacle.shape, np.int32)
    if len(obstacle) == 1 or not parallel:  # no thread pool
        _bfs_serial(np.ascontiguousarray(obstacle), goals, torus, out)
    else:
        _bfs_batch(np.ascontiguousarray(obstacle), goals, torus, out)
    return out[0] if single else out


@numba.njit(cache=True, nogil=True)
def _astar(obstacle, sr, sc, gr, gc, torus):
    h, w = obstacle.shape
    n = h * w
    g = np.full(n, -1, np.int64)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    start, goal = sr * w + sc, gr * w + gc
    g[start] = 0
    # (f, -g, cell): lowest f first, ties broken towards the deeper node
    heap = [(_manhattan(sr, sc, gr, gc, h, w, torus), 0, start)]
    while len(heap) > 0:
        _, neg_g, idx = heapq.heappop(heap)
        if closed[idx]:
            continue
        closed[idx] = True
        if idx == goal:
            break
        r, c = idx // w, idx % w
        for k in range(4):
            nr, nc, inside = _neighbour(r, c, k, h, w, torus)
            nidx = nr * w + nc
            if not inside or obstacle[nr, nc] or closed[nidx]:
                continue
            ng = -neg_g + 1
            if g[nidx] < 0 or ng < g[nidx]:
                g[nidx] = ng
                parent[nidx] = idx
                f = ng + _manhattan(nr, nc, gr, gc, h, w, torus)
                heapq.heappush(heap, (f, -ng, nidx))
    if not closed[goal]:
        return np.empty(0, np.int64)
    length = g[goal] + 1
    path = np.empty(length, np.int64)
    idx = goal
    for i in range(length - 1, -1, -1):
        path[i] = idx
        idx = parent[idx]
    return path


@numba.njit(cache=True, inline="always")
def _manhattan(r, c, gr, gc, h, w, torus):
    dr, dc = abs(r - gr), abs(c - gc)
    if torus:
        dr, dc = min(dr, h - dr), min(dc, w - dc)
    return dr + dc


def astar(map_: np.ndarray, start: tuple[int, int], goal: tuple[int, int],
          torus: bool = False) -> np.ndarray | None:
    """Shortest 4-connected path from ``start`` to ``goal`` with A* (Manhattan heuristic).

    Returns the path as an (L+1, 2) array of (row, col) cells, start first, or None
    when the goal cannot be reached.
    """
    obstacle, goals, _ = as_batch(map_, np.asarray(goal), where="astar")
    _, starts, _ = as_batch(map_, np.asarray(start), where="astar", what="start")
    h, w = obstacle.shape[1:]
    path = _astar(obstacle[0], starts[0, 0], starts[0, 1], goals[0, 0], goals[0, 1], torus)
    if len(path) == 0:
        return None
    return np.stack([path // w, path % w], axis=1)


#: Fast Marching runs on cells split UPSAMPLE x UPSAMPLE, started from the exact distance
#: on a disc of GOAL_RADIUS cells around the goal's centre: on an empty map within 2.3% of
#: the straight line everywhere (one point source on the plain grid: 21% at the diagonal
#: neighbour, the first-order front's error near a point).
UPSAMPLE = 3
GOAL_RADIUS = 0.75


def fmm_distance(map_: np.ndarray, goal: tuple[int, int], cell: float = 1.0,
                 upsample: int = UPSAMPLE) -> np.ndarray:
    """Continuous geodesic distance to ``goal`` by Fast Marching (scikit-fmm).

    Obstacles are masked out, so the front goes around them (it passes between cells by
    their sides, as the 4-connected moves do, not through corners). Distances are in
    units of ``cell`` (metres for a 0.25 m scene grid) between cell centres; -1 on obstacles
    and unreachable cells. Outside the map is an obstacle. ``upsample``: sub-cells per cell
    side (1 for a grid already much finer than the distances that matter).
    """
    obstacle, goals, _ = as_batch(map_, np.asarray(goal), where="fmm")
    obstacle, (gr, gc) = obstacle[0], goals[0]
    k = upsample
    reach = action_distances(obstacle, goals[0]) >= 0
    if reach.sum() == 1:  # a goal walled in on all four sides: nothing else reaches it
        out = np.full(obstacle.shape, -1.0, np.float32)
        out[gr, gc] = 0.0
        return out
    fine = np.kron(obstacle, np.ones((k, k), bool))
    rows, cols = np.mgrid[: fine.shape[0], : fine.shape[1]]
    centre = ((gr + 0.5) * k - 0.5, (gc + 0.5) * k - 0.5)  # the goal centre, sub-cell units
    euclid = np.hypot(rows - centre[0], cols - centre[1]) / k  # in cells
    phi = np.ma.MaskedArray(euclid - GOAL_RADIUS, mask=fine)
    d = np.ma.getdata(skfmm.distance(phi, dx=1.0 / k)) + GOAL_RADIUS
    d = np.where(euclid <= GOAL_RADIUS, euclid, d)[k // 2:: k, k // 2:: k]
    out = np.where(reach, d * cell, -1.0).astype(np.float32)
    out[gr, gc] = 0.0
    return out


def grid_graph(map_: np.ndarray, torus: bool = False) -> scipy.sparse.csr_matrix:
    """The 4-connected graph of a map's free cells as a scipy sparse matrix (unit weights)."""
    free = ~(np.asarray(map_) != 0)
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    for dr, dc in ((1, 0), (0, 1)):
        if torus:
            a, b = idx, np.roll(idx, (-dr, -dc), axis=(0, 1))
            ok = free & np.roll(free, (-dr, -dc), axis=(0, 1))
        else:
            a, b = idx[: h - dr, : w - dc], idx[dr:, dc:]
            ok = free[: h - dr, : w - dc] & free[dr:, dc:]
        rows.append(a[ok])
        cols.append(b[ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    return scipy.sparse.csr_matrix((np.ones(len(r)), (r, c)), shape=(h * w, h * w))


def scipy_dijkstra(graph: scipy.sparse.csr_matrix, goal: tuple[int, int], width: int,
                   obstacle: np.ndarray) -> np.ndarray:
    """Baseline: scipy's csgraph Dijkstra from the goal over a prebuilt ``grid_graph``."""
    d = scipy.sparse.csgraph.dijkstra(graph, directed=False, indices=goal[0] * width + goal[1])
    d = d.reshape(obstacle.shape)
    d[~np.isfinite(d) | obstacle] = -1
    return d.astype(np.int32)


def bfs_distance(map_: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """4-connected action distance of one map to ``goal`` (float32; -1 unreachable)."""
    return action_distances(map_, np.asarray(goal)).astype(np.float32)


#: The exact planners as distance fields over one bounded map (``planners.windowed``).
EXACT_DISTANCES = {"bfs": bfs_distance, "fmm": fmm_distance}

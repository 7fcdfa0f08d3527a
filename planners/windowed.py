"""Planning on a map of any size with a planner of fixed size M: a window around the agent.

A learned planner is trained at one map size (SPT plans well only at its M). On a larger map
the agent plans in the M x M window centred on its cell, makes one move, and plans again:
the paper's "greedy planning in a window around the agent". The rules, in one place:

- **Map**: (H, W) int, 0 free, 1 obstacle, -1 unknown (planned as free); outside is obstacle.
- **Window**: the M x M cells centred on the agent (the agent at (M // 2, M // 2)); cells
  outside the map are obstacles. ``m=None`` plans on the whole map.
- **Goal in the window**: the goal itself when the agent can reach it inside the window,
  else a subgoal: among
  the free window cells 4-connected to the agent inside the window, the one nearest the goal
  (ties to the lowest row, then column), and the rest from there to the goal is added to
  every value of that window. "Nearest" is the straight line between cell centres
  (``guide=None``, the paper's greedy window: nothing beyond the window is used). With a
  ``guide``, a distance field over the whole map (e.g. the exact distance on a known map,
  which keeps the agent out of dead ends the window cannot see past), the subgoal is the
  cell within M // 2 moves of the agent (4-connected, inside the window) with the smallest
  such distance plus guide, the farthest from the agent among ties: with an exact guide, a
  cell M // 2 moves along a shortest path. Then the exact guide does the global routing
  and the learned planner the moves; without one, the learned planner does both.
- **Moves** (``reach``): 1, the four actions; R > 1, every cell (dr, dc) with |dr|, |dc| <= R
  but the agent's own: with R = 5 the 120 cells of the 11 x 11 square, the paper's "10x10
  grid around the agent" made symmetric. A move is allowed when its straight line keeps 0.2
  cells clear of obstacles (and unknown cells, when ``unknown_blocks``), on the map and in
  the window.
- **Choice**: the move t minimising length(agent -> t) + H(t), where H(t) is the window's
  planned distance at t, raised to what earlier decisions learnt of t (LRTA*: after each
  decision the agent's cell keeps the best value it saw, so the agent never loops forever in
  a dead end the window cannot see out of).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planners.exact import action_distances
from planners.grid import ACTIONS

#: A planner over one map: (obstacle (h, w) uint8, goal (row, col)) -> (h, w) distances,
#: negative where the goal cannot be reached.
DistanceFn = Callable[[np.ndarray, tuple[int, int]], np.ndarray]

CLEARANCE = 0.2  # cells kept free on either side of a move's straight line


def move_offsets(reach: int) -> np.ndarray:
    """(K, 2) int (dr, dc): the four actions for ``reach`` 1, else the (2R+1)^2 - 1 cells."""
    if reach < 1:
        raise ValueError(f"reach must be at least 1, got {reach}")
    if reach == 1:
        return np.array(ACTIONS)
    d = np.arange(-reach, reach + 1)
    grid = np.stack(np.meshgrid(d, d, indexing="ij"), -1).reshape(-1, 2)
    return grid[np.any(grid != 0, axis=1)]


def window(obstacle: np.ndarray, centre: tuple[int, int], m: int, fill: float = 1
           ) -> tuple[np.ndarray, tuple]:
    """The (m, m) window of ``obstacle`` centred on ``centre`` and its top-left cell (which
    may lie outside the map); outside cells are ``fill`` (1: obstacles)."""
    top_left = (centre[0] - m // 2, centre[1] - m // 2)
    out = np.full((m, m), fill, obstacle.dtype)
    on_map, on_window = _overlap(top_left, (m, m), obstacle.shape)
    out[on_window] = obstacle[on_map]
    return out, top_left


def _overlap(top_left: tuple[int, int], size: tuple[int, int], shape: tuple[int, int]
             ) -> tuple[tuple[slice, slice], tuple[slice, slice]]:
    """Slices of a map of ``shape`` and of a window of ``size`` at ``top_left`` (which may
    reach past the map) that cover the cells they share (empty when none)."""
    (r0, c0), (m, n), (h, w) = top_left, size, shape
    rs, cs = min(max(r0, 0), h), min(max(c0, 0), w)
    re, ce = max(min(r0 + m, h), rs), max(min(c0 + n, w), cs)
    return (slice(rs, re), slice(cs, ce)), (slice(rs - r0, re - r0), slice(cs - c0, ce - c0))


def project_goal(win: np.ndarray, agent: tuple[int, int], goal: tuple[int, int],
                 guide: np.ndarray | None = None, horizon: int | None = None
                 ) -> tuple[tuple[int, int], float]:
    """Subgoal for a window (coordinates in the window, the goal possibly outside it) and
    the rest from it to the goal: see the module docstring. ``guide`` is the (m, m) window of
    the guide field (negative where it does not reach); ``horizon`` bounds the subgoal's
    distance from the agent in guided mode (default m // 2)."""
    m = win.shape[0]
    inside = action_distances(win, np.array(agent))
    if 0 <= goal[0] < m and 0 <= goal[1] < m and inside[goal] >= 0:
        return (int(goal[0]), int(goal[1])), 0.0
    if guide is None:
        r, c = np.nonzero(inside >= 0)
        rest = np.hypot(r - goal[0], c - goal[1])
        i = int(np.argmin(rest))  # np.nonzero is row-major: ties to the lowest row, column
        return (int(r[i]), int(c[i])), float(rest[i])
    horizon = m // 2 if horizon is None else horizon
    r, c = np.nonzero((inside >= 0) & (guide >= 0) & (inside <= horizon))
    # on a shortest way out (inside + guide smallest), the farthest along it
    order = np.lexsort((-inside[r, c], inside[r, c] + guide[r, c]))
    i = int(order[0])
    return (int(r[i]), int(c[i])), float(guide[r[i], c[i]])


def segment_free(blocked: np.ndarray, a: tuple[int, int], b: tuple[int, int],
                 clearance: float = CLEARANCE) -> bool:
    """Whether the straight line between the centres of cells a and b, widened by
    ``clearance`` cells either side, crosses only unblocked cells of the map."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    n = max(2, int(math.ceil(np.abs(d).max() * 10)) + 1)
    p = a + np.linspace(0.0, 1.0, n)[:, None] * d
    normal = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-12)
    pts = np.concatenate([p, p + clearance * normal, p - clearance * normal])
    cells = np.floor(pts + 0.5).astype(np.int64)
    h, w = blocked.shape
    if (cells < 0).any() or (cells[:, 0] >= h).any() or (cells[:, 1] >= w).any():
        return False
    return not blocked[cells[:, 0], cells[:, 1]].any()


@dataclass
class Walk:
    """A walk's visited cells (start first), whether it reached the goal, its length in
    cells (sum of straight moves) and the first decision's planned distances over the map
    (NaN outside the window)."""

    cells: list[tuple[int, int]]
    reached: bool
    length: float
    first_field: np.ndarray | None = None
    decisions: int = 0
    reason: str = ""
    seconds_planning: float = field(default=0.0, repr=False)


@dataclass
class WindowedPlanner:
    """A planner of size ``m`` (None: the whole map) driving an agent over any map."""

    distance: DistanceFn
    m: int | None = None
    reach: int = 1
    unknown_blocks: bool = False
    guide: np.ndarray | None = None

    def plan(self, grid: np.ndarray, agent: tuple[int, int], goal: tuple[int, int]
             ) -> tuple[np.ndarray, tuple[int, int]]:
        """Planned distances to the goal over the window (whole map when m is None), and
        the window's top-left cell. Unknown cells are planned as free."""
        planned = (np.asarray(grid) == 1).astype(np.uint8)
        if self.m is None:
            return np.asarray(self.distance(planned, goal), np.float64), (0, 0)
        win, (r0, c0) = window(planned, agent, self.m)
        local_agent = (agent[0] - r0, agent[1] - c0)
        local_goal = (goal[0] - r0, goal[1] - c0)
        guide = None
        if self.guide is not None:
            guide = window(self.guide, agent, self.m, fill=-1.0)[0]
        g, rest = project_goal(win, local_agent, local_goal, guide)
        d = np.asarray(self.distance(win, g), np.float64)
        return np.where(d >= -0.5, np.maximum(d, 0.0) + rest, -1.0), (r0, c0)

    def walk(self, grid: np.ndarray, start: tuple[int, int], goal: tuple[int, int],
             max_steps: int = 1000) -> Walk:
        """Move from ``start`` until the goal, no allowed move, or ``max_steps`` moves."""
        grid = np.asarray(grid)
        blocked = (grid == 1) | ((grid == -1) if self.unknown_blocks else False)
        moves = move_offsets(self.reach)
        learnt = np.full(grid.shape, -np.inf)  # LRTA*: what earlier decisions learnt
        agent, cells, length, first, t_plan = tuple(start), [tuple(start)], 0.0, None, 0.0
        whole = None  # the whole map's plan does not move with the agent: made once
        for step in range(max_steps):
            if agent == tuple(goal):
                return Walk(cells, True, length, first, step, "goal", t_plan)
            t0 = time.perf_counter()
            d, top_left = whole or self.plan(grid, agent, goal)
            if self.m is None:
                whole = d, top_left
            t_plan += time.perf_counter() - t0
            if first is None:
                first = spread(d, top_left, grid.shape)
            best, best_f = choose(d, top_left, agent, blocked, learnt, moves)
            if best is None:
                return Walk(cells, False, length, first, step, "no allowed move", t_plan)
            learnt[agent] = max(learnt[agent], best_f)
            length += math.hypot(best[0] - agent[0], best[1] - agent[1])
            agent = best
            cells.append(agent)
        reached = agent == tuple(goal)
        return Walk(cells, reached, length, first, max_steps,
                    "goal" if reached else f"step budget ({max_steps}) spent", t_plan)


def choose(d: np.ndarray, top_left: tuple[int, int], agent: tuple[int, int],
           blocked: np.ndarray, learnt: np.ndarray, moves: np.ndarray
           ) -> tuple[tuple[int, int] | None, float]:
    """The allowed move t minimising length + max(planned d(t), learnt(t)), and that value
    (first in ``moves`` order among ties); (None, inf) when no move is allowed. Moves are
    scored at once and their straight lines checked best first, so only the lines of moves
    better than the chosen one are ever traced."""
    t = np.asarray(agent)[None] + moves
    local = t - np.asarray(top_left)[None]
    h, w = d.shape
    on = (local[:, 0] >= 0) & (local[:, 0] < h) & (local[:, 1] >= 0) & (local[:, 1] < w)
    on &= (t[:, 0] >= 0) & (t[:, 0] < learnt.shape[0]) & (t[:, 1] >= 0) & \
        (t[:, 1] < learnt.shape[1])
    idx = np.flatnonzero(on)
    planned = d[local[idx, 0], local[idx, 1]]
    idx, planned = idx[planned >= 0], planned[planned >= 0]
    f = np.hypot(moves[idx, 0], moves[idx, 1]) + np.maximum(planned, learnt[t[idx, 0], t[idx, 1]])
    for k in np.argsort(f, kind="stable"):
        cell = (int(t[idx[k], 0]), int(t[idx[k], 1]))
        if segment_free(blocked, agent, cell):
            return cell, float(f[k])
    return None, np.inf


def spread(d: np.ndarray, top_left: tuple[int, int], shape: tuple[int, int]) -> np.ndarray:
    """A window's values placed on a map of ``shape`` (NaN elsewhere)."""
    out = np.full(shape, np.nan)
    on_map, on_window = _overlap(top_left, d.shape, shape)
    out[on_map] = d[on_window]
    return out

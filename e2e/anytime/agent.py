"""The anytime agent (paper Section 5, "Scalability"): a point moving in continuous space on
the navigable slice of a scene, planning on the partial map it has seen so far.

Each decision the agent

1. **observes**: ``oracle`` reveals the true 0.25 m map (navigable = free, anything else =
   obstacle) of every cell whose centre lies within ``SENSE_RADIUS`` (3 m) of the agent and
   in its line of sight (the straight line from the agent to the cell centre crosses no
   cell with geometry in the slicer's height band before it; the blocking cell itself is
   seen), all around (360 degrees); ``depth`` (:class:`DepthObserver`) renders four
   64x64 depth images (90 degrees each, so all around; the rendered datasets' camera:
   1.25 m up, 30 degrees down), back-projects them with open3d into a point cloud and,
   within 3 m of the agent, marks cells holding points in the slicer's height band
   obstacles and cells holding floor points (within 5 cm of the floor) and no such point
   free; ``rgb`` (:class:`RGBObserver`) renders no depth: the four RGB views of the rendered
   datasets' camera (128 px) go through a depth network (the shipped
   ``checkpoints/depth_nav64``, given by ``e2e.anytime_eval``), whose predicted depth is
   back-projected and marked the same way, up to ``max_range`` m along the camera axis and
   with ``min_points`` band points to call a cell an obstacle (chosen on the validation
   scenes); with a view mapper (``e2e.anytime_eval --rgb-observer mapper`` or ``both``) the
   same four views also go through the navigation mapper (``checkpoints/e2e_spt_nav15``),
   and each of the agent's four neighbours whose view it calls an obstacle is marked one
   (``mapper``: those calls alone, no depth);
2. **plans** with a :class:`planners.windowed.WindowedPlanner` on the partial map (unknown
   cells planned as free; the agent's and the goal's cells always free): a learned planner
   of size M in the M x M window around the agent, the goal projected into the window by the
   straight line when outside it (the paper's greedy window), or an exact planner;
3. **chooses** one of the 120 moves (every cell (dr, dc), |dr|, |dc| <= 5, but its own: the
   paper's "10x10 grid around the agent" made symmetric) by ``planners.windowed.choose``:
   the move t whose straight line keeps 0.2 cells clear of known obstacles, minimising
   length + planned distance at t (raised by what earlier decisions learnt, LRTA*);
4. **moves**: a low-level controller drives it straight toward the centre of t in steps of at
   most 0.25 m, checking each step every 0.025 m against the 0.05 m slice of the true scene
   (a point is free when its cells of the fine and of the 0.25 m slice are navigable); a
   collision stops the
   move at the last free point and marks the 0.25 m cell it bumped into as an obstacle
   (a bump sensor); that target is not chosen again from the same cell.

An episode succeeds when the agent comes within ``SUCCESS_RADIUS`` (0.5 m) of the goal within
``BUDGET`` decisions. Start and goal are centres of navigable cells, free on the fine slice,
whose geodesic distance (Fast Marching on the fine slice) is 3-15 m (``GEODESIC``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planners.exact import action_distances, fmm_distance
from planners.grid import ACTIONS
from planners.windowed import WindowedPlanner, choose, move_offsets
from scenes.slice import SceneSlice

SENSE_RADIUS = 3.0  # m, oracle observation
STEP = 0.25  # m, the controller's largest step
CHECK = 0.025  # m, collision checks along a step (half a fine cell)
SUCCESS_RADIUS = 0.5  # m
BUDGET = 150  # decisions per episode
REACH = 5  # moves: the (2 REACH + 1)^2 - 1 cells around the agent
GEODESIC = (3.0, 15.0)  # m, start-goal geodesic distance of an episode
FINE = 0.05  # m, the collision slice's cell
DEPTH_IMAGE_SIZE = 64  # px, depth observation (128 senses ~5% more cells at 1.5x the time)
UNKNOWN, FREE, OBSTACLE = -1, 0, 1


@dataclass
class AnytimeScene:
    """A scene's planning slice (``coarse``, 0.25 m) and collision slice (``fine``)."""

    name: str
    coarse: SceneSlice
    fine: SceneSlice
    mesh: str = ""  # the mesh file (depth observation renders it)

    @property
    def true_map(self) -> np.ndarray:
        """int8 (H, W): 0 navigable, 1 anything else (the planners' obstacle map)."""
        return np.where(self.coarse.navigable, FREE, OBSTACLE).astype(np.int8)

    def cell(self, p: np.ndarray) -> tuple[int, int]:
        """The coarse (row, col) under a point (x, y)."""
        rows, cols = self.coarse.cells_at(p)
        return int(rows[0]), int(cols[0])

    def centre(self, cell: tuple[int, int]) -> np.ndarray:
        """The (x, y) centre of a coarse cell."""
        return np.array(self.coarse.cell_centre(cell[0], cell[1], 0.0)[:2])

    def free_at(self, pts: np.ndarray) -> np.ndarray:
        """Whether points (N, 2) are free: on a navigable cell of the fine slice and of the
        0.25 m slice (a 0.25 m cell that holds geometry stands for the robot's body: the
        point agent does not enter it, so it never leaves the planners' map)."""
        out = np.ones(len(pts), bool)
        for s in (self.fine, self.coarse):
            rows, cols = s.cells_at(pts)
            h, w = s.navigable.shape
            ok = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
            free = np.zeros(len(pts), bool)
            free[ok] = s.navigable[rows[ok], cols[ok]]
            out &= free
        return out


def load_scene(mesh: str | Path, cache: str | Path | None = None) -> AnytimeScene:
    """Slice a mesh at 0.25 m and 0.05 m (kept under ``cache`` as npz when given)."""
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    mesh = Path(mesh)
    name = mesh.parent.name if mesh.stem == "scene" else mesh.stem
    slices = []
    loaded = None
    for cell in (0.25, FINE):
        path = Path(cache) / f"{name}_{int(cell * 1000)}mm.npz" if cache else None
        if path is not None and path.exists():
            slices.append(SceneSlice.load(path))
            continue
        loaded = loaded or load_mesh(mesh)
        s = slice_mesh(loaded, cell)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            s.save(path)
        slices.append(s)
    return AnytimeScene(name, *slices, mesh=str(mesh))


def observe_oracle(scene: AnytimeScene, known: np.ndarray, pos: np.ndarray,
                   radius: float = SENSE_RADIUS) -> None:
    """Reveal into ``known`` (int8, -1 unknown) the true map of the cells in line of sight
    within ``radius`` m of ``pos`` (see the module docstring)."""
    c = scene.coarse
    h, w = known.shape
    r = int(math.ceil(radius / c.cell)) + 1
    ar, ac = scene.cell(pos)
    rows, cols = np.mgrid[max(ar - r, 0): min(ar + r + 1, h), max(ac - r, 0): min(ac + r + 1, w)]
    rows, cols = rows.ravel(), cols.ravel()
    cx, cy, _ = c.cell_centre(rows, cols, 0.0)
    near = np.hypot(cx - pos[0], cy - pos[1]) <= radius
    rows, cols, cx, cy = rows[near], cols[near], cx[near], cy[near]
    # sample each sight line every 0.1 cell; a sample on a blocking cell other than the
    # target hides the target
    n = int(math.ceil(radius / c.cell * 10)) + 1
    t = np.linspace(0.0, 1.0, n)[None]
    px = pos[0] + t * (cx[:, None] - pos[0])
    py = pos[1] + t * (cy[:, None] - pos[1])
    sr, sc = c.cells_at(np.stack([px, py], -1))
    sr = np.clip(sr.reshape(px.shape), 0, h - 1)
    sc = np.clip(sc.reshape(px.shape), 0, w - 1)
    blocking = c.obstacle[sr, sc] & ~((sr == rows[:, None]) & (sc == cols[:, None]))
    seen = ~blocking.any(1)
    known[rows[seen], cols[seen]] = np.where(c.navigable[rows[seen], cols[seen]], FREE,
                                             OBSTACLE)


class DepthObserver:
    """``--observe depth``: the real mapping pipeline, from rendered depth to a partial map
    (see the module docstring). Call it as ``observer(known, pos)``; ``close()`` frees the
    offscreen context."""

    FLOOR_TOLERANCE = 0.05  # m: points this close to the floor are floor
    min_points = 1  # band points (2.5 cm voxels) that make a cell an obstacle

    def __init__(self, scene: AnytimeScene, radius: float = SENSE_RADIUS,
                 settings=None, gl: str = "auto") -> None:
        from renderers.offscreen import ViewRenderer
        from renderers.settings import ViewSettings
        from scenes.mesh import load_mesh
        from scenes.slice import BAND

        self.scene, self.radius, self.band = scene, radius, BAND
        self.settings = settings or ViewSettings(image_size=DEPTH_IMAGE_SIZE)
        self.renderer = ViewRenderer(load_mesh(scene.mesh).parts, gl=gl,
                                     **self.settings.renderer_options())
        self.max_depth = radius / 0.5  # m along the camera axis

    def poses(self, pos: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """The camera position at ``pos`` and the four views' camera poses."""
        from renderers.offscreen import camera_pose
        from renderers.settings import COMPASS

        eye = np.array([pos[0], pos[1], self.scene.coarse.floor_z + self.settings.camera_height])
        return eye, [camera_pose(eye, d, self.settings.pitch) for d in COMPASS]

    def depths(self, pos: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """The four depth images at ``pos`` (rendered) and their camera poses."""
        from renderers.settings import COMPASS

        eye, poses = self.poses(pos)
        return [self.renderer.render(eye, d, depth=True, pitch=self.settings.pitch)[1]
                for d in COMPASS], poses

    def points(self, pos: np.ndarray) -> np.ndarray:
        """World points (K, 3) of the four depth images at ``pos`` (``depths``), up to
        ``max_depth`` m along each camera's axis, voxel-downsampled to 2.5 cm, within
        ``radius`` m of the agent horizontally."""
        import open3d as o3d

        from renderers.offscreen import backproject_open3d

        depths, poses = self.depths(pos)
        parts = [backproject_open3d(d, pose, self.settings.hfov, self.max_depth)
                 for d, pose in zip(depths, poses, strict=True)]
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.concatenate(parts)))
        pts = np.asarray(cloud.voxel_down_sample(0.025).points)
        return pts[np.hypot(pts[:, 0] - pos[0], pts[:, 1] - pos[1]) <= self.radius]

    def __call__(self, known: np.ndarray, pos: np.ndarray) -> None:
        c = self.scene.coarse
        pts = self.points(pos)
        height = pts[:, 2] - c.floor_z
        rows, cols = c.cells_at(pts[:, :2])
        h, w = known.shape
        ok = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
        band = ok & (height >= self.band[0]) & (height <= self.band[1])
        floor = ok & (np.abs(height) <= self.FLOOR_TOLERANCE)
        counts = np.zeros(known.shape, np.int64)
        np.add.at(counts, (rows[band], cols[band]), 1)
        obstacle = counts >= self.min_points
        free = np.zeros(known.shape, bool)
        free[rows[floor], cols[floor]] = True
        known[free & ~obstacle & (known == UNKNOWN)] = FREE
        known[obstacle] = OBSTACLE

    def close(self) -> None:
        self.renderer.close()


class RGBObserver(DepthObserver):
    """``--observe rgb``: the partial map from RGB alone (see the module docstring).
    ``depth_of`` maps the four views, uint8 (4, S, S, 3) at the datasets' camera, to depth in
    metres (4, D, D) (a depth network's prediction); nothing rendered but colour is used.
    ``ahead_of``, where given, maps the same four views to the obstacle probability of the
    cell each faces (4,) (the navigation mapper's head: view k, ``COMPASS[k]``, faces the
    neighbour ``ACTIONS[k]`` of the agent's cell, as in the rendered datasets), and each
    neighbour it calls (p >= 0.5) is marked an obstacle; with ``depth_of`` None the depth
    path is left out and only those calls are made. The four views are rendered once a
    decision for both."""

    def __init__(self, scene: AnytimeScene, depth_of=None, radius: float = SENSE_RADIUS,
                 max_range: float = 2.0, min_points: int = 1, settings=None,
                 gl: str = "auto", ahead_of=None) -> None:
        from renderers.settings import ViewSettings

        if depth_of is None and ahead_of is None:
            raise ValueError("an RGB observer needs a depth network (depth_of), a view "
                             "mapper (ahead_of) or both")
        super().__init__(scene, radius, settings or ViewSettings(), gl)
        self.depth_of, self.max_depth, self.min_points = depth_of, max_range, min_points
        self.ahead_of = ahead_of
        self._views: tuple[tuple[float, float], np.ndarray] | None = None

    def views(self, pos: np.ndarray) -> np.ndarray:
        """The four RGB views at ``pos``, uint8 (4, S, S, 3), rendered once per position."""
        from renderers.settings import COMPASS

        key = (float(pos[0]), float(pos[1]))
        if self._views is None or self._views[0] != key:
            eye, _ = self.poses(pos)
            self._views = (key, np.stack([self.renderer.render(eye, d, pitch=self.settings.pitch)
                                          for d in COMPASS]))
        return self._views[1]

    def depths(self, pos: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """The depth ``depth_of`` predicts from the four RGB views at ``pos``, and their
        camera poses."""
        _, poses = self.poses(pos)
        return list(np.asarray(self.depth_of(self.views(pos)), np.float32)), poses

    def __call__(self, known: np.ndarray, pos: np.ndarray) -> None:
        if self.depth_of is not None:
            super().__call__(known, pos)
        if self.ahead_of is not None:
            probs = np.asarray(self.ahead_of(self.views(pos)), np.float64).reshape(len(ACTIONS))
            r, c = self.scene.cell(pos)
            h, w = known.shape
            for (dr, dc), p in zip(ACTIONS, probs, strict=True):
                if p >= 0.5 and 0 <= r + dr < h and 0 <= c + dc < w:
                    known[r + dr, c + dc] = OBSTACLE


def move_straight(scene: AnytimeScene, pos: np.ndarray, target: np.ndarray,
                  step: float = STEP) -> tuple[np.ndarray, float, np.ndarray | None]:
    """Drive from ``pos`` straight toward ``target`` in steps of at most ``step`` m; returns
    the new position, the distance travelled and the first blocked point (None when the
    target was reached)."""
    d = target - pos
    length = float(np.hypot(*d))
    if length == 0:
        return pos.copy(), 0.0, None
    n = int(math.ceil(length / CHECK))
    s = np.linspace(0.0, 1.0, n + 1)[1:]
    pts = pos[None] + s[:, None] * d[None]
    free = scene.free_at(pts)
    if free.all():
        return target.copy(), length, None
    k = int(np.argmin(free))  # first blocked check point
    # the controller's steps end every ``step`` m: it stops at the last free check point
    last = pts[k - 1] if k > 0 else pos.copy()
    return last, float(np.hypot(*(last - pos))), pts[k]


def geodesic_from(scene: AnytimeScene, goal: np.ndarray) -> np.ndarray:
    """Fast Marching distance (m) over the fine slice from ``goal``; -1 where unreachable."""
    f = scene.fine
    rows, cols = f.cells_at(goal)
    return fmm_distance((~f.navigable).astype(np.uint8), (int(rows[0]), int(cols[0])),
                        cell=f.cell, upsample=1)


def sample_episodes(scene: AnytimeScene, n: int, rng: np.random.Generator,
                    geodesic: tuple[float, float] = GEODESIC, tries: int = 200) -> list[dict]:
    """``n`` (start, goal) pairs of navigable cell centres free on the fine slice, their
    geodesic distance (fine slice) within ``geodesic`` m, connected on the 0.25 m map too
    (the one the planners see; a doorway narrower than its cells may join the fine slice
    only)."""
    cells = np.argwhere(scene.coarse.navigable)
    centres = np.stack(scene.coarse.cell_centre(cells[:, 0], cells[:, 1], 0.0)[:2], 1)
    ok = scene.free_at(centres)
    cells, centres = cells[ok], centres[ok]
    frows, fcols = scene.fine.cells_at(centres)
    obstacle = (~scene.coarse.navigable).astype(np.uint8)
    out: list[dict] = []
    for _ in range(tries):
        if len(out) == n:
            break
        g = int(rng.integers(len(cells)))
        d = geodesic_from(scene, centres[g])[frows, fcols]
        coarse = action_distances(obstacle, cells[g])[cells[:, 0], cells[:, 1]]
        cand = np.flatnonzero((d >= geodesic[0]) & (d <= geodesic[1]) & (coarse >= 0))
        if len(cand) == 0:
            continue
        s = int(rng.choice(cand))
        out.append({"scene": scene.name, "start": centres[s].round(4).tolist(),
                    "goal": centres[g].round(4).tolist(), "geodesic": round(float(d[s]), 4)})
    if len(out) < n:
        raise ValueError(f"{scene.name}: found only {len(out)} of {n} start-goal pairs "
                         f"{geodesic[0]:g}-{geodesic[1]:g} m apart")
    return out


@dataclass
class Result:
    success: bool
    decisions: int
    path_length: float  # m
    seconds: float  # observing, planning and choosing (the controller not counted)
    path: list[list[float]]  # the agent's positions (x, y), one per decision and the last
    targets: list[list[int]]  # chosen cells
    reason: str
    known: np.ndarray | None = None  # the partial map at the end


def run_episode(scene: AnytimeScene, episode: dict, planner: WindowedPlanner,
                full_map: bool = False, budget: int = BUDGET, radius: float = SENSE_RADIUS,
                keep_frames: bool = False, observe=None) -> tuple[Result, list[dict]]:
    """One episode: observe, plan, choose, move, until the goal or ``budget`` decisions.
    ``full_map`` plans on the true map (the classical upper bound) instead of the partial
    one. ``observe(known, pos)`` updates the partial map (default: oracle within
    ``radius``). With ``keep_frames``, returns each decision's partial map, window and
    target."""
    if observe is None:
        def observe(known, pos):
            observe_oracle(scene, known, pos, radius)
    true = scene.true_map
    known = true.copy() if full_map else np.full(true.shape, UNKNOWN, np.int8)
    pos = np.array(episode["start"], float)
    goal = np.array(episode["goal"], float)
    goal_cell = scene.cell(goal)
    moves = move_offsets(REACH)
    learnt = np.full(true.shape, -np.inf)
    failed: dict[tuple[int, int], set] = {}
    path, targets, frames = [pos.tolist()], [], []
    length, seconds, reason = 0.0, 0.0, f"decision budget ({budget}) spent"
    for k in range(budget + 1):
        if np.hypot(*(pos - goal)) <= SUCCESS_RADIUS:
            return Result(True, k, length, seconds, path, targets, "goal", known), frames
        if k == budget:
            break
        t0 = time.perf_counter()
        if not full_map:
            observe(known, pos)
        agent = scene.cell(pos)
        grid = known.copy()
        grid[agent] = FREE
        grid[goal_cell] = FREE
        d, top_left = planner.plan(grid, agent, goal_cell)
        blocked = grid == OBSTACLE
        for t in failed.get(agent, ()):  # targets a collision stopped from this cell
            blocked[t] = True
        target, value = choose(d, top_left, agent, blocked, learnt, moves)
        seconds += time.perf_counter() - t0
        if target is None:
            reason = "no allowed move"
            break
        learnt[agent] = max(learnt[agent], value)  # LRTA*, as planners.windowed.walk
        if keep_frames:
            frames.append({"known": known.copy(), "pos": pos.copy(), "target": target,
                           "top_left": top_left, "m": planner.m})
        pos, moved, bump = move_straight(scene, pos, scene.centre(target))
        length += moved
        if bump is not None:
            failed.setdefault(agent, set()).add(target)
            hit = scene.cell(bump)
            if 0 <= hit[0] < known.shape[0] and 0 <= hit[1] < known.shape[1] and \
                    hit != goal_cell:
                known[hit] = OBSTACLE
        path.append(pos.tolist())
        targets.append(list(target))
    return Result(False, k, length, seconds, path, targets, reason, known), frames


def spl(results: list[Result], episodes: list[dict]) -> float:
    """Success weighted by path length (Anderson et al. 2018): mean of S l / max(p, l)."""
    v = [r.success * e["geodesic"] / max(r.path_length, e["geodesic"])
         for r, e in zip(results, episodes, strict=True)]
    return float(np.mean(v)) if v else float("nan")

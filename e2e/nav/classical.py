"""The Classical baseline of the paper's Table 3: depth -> points -> map -> exact planner.

For each crop, the depth of its own views (its navigable cells' four views: what a mapper
is given; with ``--keep-views P`` the kept cells' views only) is back-projected with open3d
into world points at the dataset's camera; a cell holding at least ``min_points`` points in
the slicer's 0.1-1.5 m height band (within ``max_range`` m of the camera) is an obstacle.
Every other cell follows the same rule as the mapper's ``--unseen`` and the trivial map:
free when a navigable cell of the crop (a kept one) faces it, else the unseen rule (an
obstacle unless ``--unseen free``). The map goes to the exact planner (breadth-first
search, the goal cell taken as free). The depth is either a
:class:`e2e.nav.depth.DepthNet`'s, predicted from the RGB views (``--baseline classical
--depth-checkpoint``), or the renderer's
(``--baseline classical-rendered --depth-data``, an upper bound on what the pipeline can do).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

from e2e.nav.dataset import RenderedDataError, RenderedScenes, scene_grid, used_cells
from e2e.nav.views import VIEW_DIRECTIONS
from planners.exact import action_distances


class ViewEvidence:
    """Per view of a scene, the scene cells holding band points and how many: CSR arrays
    ``ptr`` (4n + 1), ``cell`` (flat row * W + col), ``count``; view 4 i + k is cell i's
    view k (the scene's view order)."""

    def __init__(self, scene_dir: Path, cells: np.ndarray, depth: np.ndarray, info: dict,
                 max_range: float) -> None:
        from renderers.offscreen import backproject_open3d, camera_pose
        from scenes.slice import BAND

        grid, all_cells = scene_grid(scene_dir)
        rc = all_cells[cells]
        self.width = grid.navigable.shape[1]
        ptr, flat, counts = [0], [], []
        for i, (r, c) in enumerate(rc):
            eye = np.array(grid.cell_centre(int(r), int(c), info["camera_height"]))
            for k, d in enumerate(VIEW_DIRECTIONS):
                pts = backproject_open3d(depth[i, k], camera_pose(eye, d, info["pitch"]),
                                         info["hfov"], max_range)
                h = pts[:, 2] - grid.floor_z
                pts = pts[(h >= BAND[0]) & (h <= BAND[1])]
                rows, cols = grid.cells_at(pts[:, :2])
                ok = (rows >= 0) & (cols >= 0) & (cols < self.width)
                u, n = np.unique(rows[ok] * self.width + cols[ok], return_counts=True)
                flat.append(u)
                counts.append(n)
                ptr.append(ptr[-1] + len(u))
        self.ptr = np.array(ptr, np.int64)
        self.cell = np.concatenate(flat) if flat else np.zeros(0, np.int64)
        self.count = np.concatenate(counts) if counts else np.zeros(0, np.int64)

    def crop_counts(self, views: np.ndarray, window: tuple[int, int], rotation: int, m: int
                    ) -> np.ndarray:
        """Band points (M, M) in a crop's frame from the views ``views`` (indices into this
        object's cells) of a crop with corner ``window`` and ``rotation``."""
        out = np.zeros((m, m), np.int64)
        for v in views:
            for j in range(4 * v, 4 * v + 4):
                sl = slice(self.ptr[j], self.ptr[j + 1])
                r, c = np.divmod(self.cell[sl], self.width)
                r, c = r - window[0], c - window[1]
                ok = (r >= 0) & (r < m) & (c >= 0) & (c < m)
                np.add.at(out, (r[ok], c[ok]), self.count[sl][ok])
        return np.rot90(out, rotation)


class ClassicalMapper:
    """Crop maps of band-point obstacles, scene by scene (see the module docstring).
    ``depth`` is a DepthNet (predicted depth) or a depth folder (rendered depth)."""

    def __init__(self, depth: nn.Module | str | Path, min_points: int = 1024,
                 max_range: float = 1.0, chunk: int = 256, bf16: bool = True) -> None:
        self.depth, self.min_points, self.max_range = depth, min_points, max_range
        self.chunk, self.bf16 = chunk, bf16
        self.kind = "predicted" if isinstance(depth, nn.Module) else "rendered"
        self._evidence: dict = {}  # (scene dir, crops, max_range) -> ViewEvidence, for sweeps

    def scene_depth(self, data: RenderedScenes, s: int, cells: np.ndarray) -> np.ndarray:
        """Depth (n, 4, D, D) of the views of ``cells`` of scene s."""
        if isinstance(self.depth, nn.Module):
            net = self.depth
            if data.image_size != net.cfg.image_size:
                raise RenderedDataError(f"{data.dirs[s].parent}: views are read at "
                                        f"{data.image_size} px, the depth network takes "
                                        f"{net.cfg.image_size}")
            images = torch.from_numpy(data.views(s, cells)).flatten(0, 1)
            d = net.predict(images, self.chunk, self.bf16).numpy()
            return d.reshape(len(cells), 4, *d.shape[-2:])
        f = Path(self.depth) / f"{data.names[s]}.npz"
        if not f.exists():
            raise RenderedDataError(f"{f}: missing (no rendered depth for scene {data.names[s]})")
        with np.load(f, allow_pickle=False) as z:
            have, depth = z["cells"], z["depth"]
        row = np.full(int(max(have.max(initial=-1), cells.max(initial=-1))) + 1, -1)
        row[have] = np.arange(len(have))
        if (row[cells] < 0).any():
            raise RenderedDataError(f"{f}: has depth for {len(have)} cells, not all the "
                                    "crops' (render it with --cells larger than the scene)")
        return depth[row[cells]].astype(np.float32)

    def obstacles(self, data: RenderedScenes, s: int, n: int, kept: np.ndarray | None = None
                  ) -> np.ndarray:
        """uint8 (n, M, M): 1 where the first n crops of scene s see band points; with
        ``kept`` (bool over the cells those crops use, ``e2e.nav.scoring.kept_cells``), through
        the views of the kept cells only."""
        crops = data.crops[s]
        cells, local = used_cells(crops["cell_index"][:n])
        key = (str(data.dirs[s]), n, self.max_range)
        if key not in self._evidence:
            self._evidence[key] = ViewEvidence(data.dirs[s], cells,
                                               self.scene_depth(data, s, cells),
                                               data.info[s], self.max_range)
        evidence = self._evidence[key]
        m = crops["maps"].shape[-1]
        out = np.zeros((n, m, m), np.uint8)
        for i in range(n):
            views = np.unique(local[i][local[i] >= 0])
            if kept is not None:
                views = views[kept[views]]
            counts = evidence.crop_counts(views, tuple(crops["window"][i]),
                                          int(crops["rotation"][i]), m)
            out[i] = counts >= self.min_points
        return out

    def record(self) -> dict:
        return {"depth": self.kind, "min_points": self.min_points, "max_range": self.max_range}


def classical_mapper(predicted: bool, depth_checkpoint: str | None, depth_data: str | None,
                     min_points: int, max_range: float) -> tuple[ClassicalMapper, int | None,
                                                                 dict]:
    """The Classical baseline's mapper on the depth network's depth (``predicted``, from
    ``depth_checkpoint``) or on rendered depth (``depth_data``); the image size its views
    are read at (None: as rendered) and its record (settings and depth source)."""
    if predicted:
        from e2e.nav.depth import load_depthnet

        if not depth_checkpoint:
            raise ValueError("--baseline classical needs --depth-checkpoint (e2e.nav.depth train)")
        net, dinfo = load_depthnet(depth_checkpoint)
        source, size = net, net.cfg.image_size
        record = {"depth_checkpoint": str(depth_checkpoint),
                  "depth_validation": dinfo.get("validation")}
    else:
        if not depth_data:
            raise ValueError("--baseline classical-rendered needs --depth-data "
                             "(python -m e2e.nav.depth render)")
        source, size, record = depth_data, None, {"depth_data": str(depth_data)}
    mapper = ClassicalMapper(source, min_points, max_range, bf16=True)
    return mapper, size, {**mapper.record(), **record}


class ExactPlanner(nn.Module):
    """Breadth-first action distances on the map thresholded at 0.5, the goal cell free: the
    Classical pipeline's planner, with a learned planner's call signature."""

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        grid = (maps.detach().cpu().numpy() >= 0.5).astype(np.uint8)
        g = goals.cpu().numpy()
        grid[np.arange(len(g)), g[:, 0], g[:, 1]] = 0
        return torch.from_numpy(action_distances(grid, g).astype(np.float32))


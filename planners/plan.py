"""Plan on your own map: ``python -m planners.plan MAP --start X Y --goal X Y --planner spt``.

MAP is a ROS map_server ``.yaml`` (start and goal in the map's metres, through its ``origin``),
a mesh's navigable slice ``.npz`` (``python -m scenes.slice``: metres of the mesh's own frame,
likewise), a MovingAI ``.map`` (``row col`` cells, row 0 the file's first row) or a plain image
(``--resolution`` metres per pixel; ``row col`` pixels, row 0 at the top; dark pixels, below
128, are obstacles). Metric maps are resampled to ``--cell`` (0.25 m) cells by the rule of the
real-world datasets (:func:`planners.maps_io.resample`: a cell is free when none of its pixels
is occupied and at least half are free). Exact planners (``bfs``, ``astar``: the shortest
4-connected path; ``fmm``: descent of the Fast Marching distance) plan on the whole map;
learned ones (``spt``, ``gppn``, ``vin``) at their trained size through
:mod:`planners.windowed`, walking greedily from the start until the goal or ``--max-steps``;
``--window M`` picks the shipped planner trained at M x M (``checkpoints/NAME_navM``: 15, and
30 / 50 where shipped), 15 by default.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fileio import atomic_write
from planners.datasets import DatasetSpec
from planners.exact import EXACT_DISTANCES, astar, bfs_distance
from planners.maps_io import METRIC_SUFFIXES, MapFileError, OccupancyGrid, load_map, resample
from planners.models import MODELS
from planners.windowed import Walk, WindowedPlanner

IMAGE_SUFFIXES = (".png", ".pgm", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


class PlanError(ValueError):
    """Input a plan cannot start from; the message names the file and the point."""


@dataclass
class UserMap:
    """A map at planning cells: ``free`` (H, W) bool, rows growing with +y, and the user's
    units: ``kind`` "metres" (ROS), "cells" (MovingAI) or "pixels" (image)."""

    free: np.ndarray
    kind: str
    source: str
    cell: float = 1.0  # metres per planning cell (1 for MovingAI)
    origin: tuple[float, float] = (0.0, 0.0)
    pixel: float = 1.0  # image: metres per pixel
    pixel_rows: int = 0  # image: height in pixels

    def to_cell(self, point: tuple[float, float]) -> tuple[int, int]:
        """Planning cell of a user point (x y metres, or row col cells / pixels)."""
        if self.kind == "metres":
            x, y = point
            return (int(np.floor((y - self.origin[1]) / self.cell)),
                    int(np.floor((x - self.origin[0]) / self.cell)))
        row, col = point
        if self.kind == "cells":
            return int(self.free.shape[0] - 1 - np.floor(row)), int(np.floor(col))
        y, x = (self.pixel_rows - row) * self.pixel, col * self.pixel  # metres, +y up
        return int(np.floor(y / self.cell)), int(np.floor(x / self.cell))

    def to_user(self, cell: tuple[int, int]) -> list[float]:
        """A planning cell's centre in the user's units."""
        r, c = cell[0] + 0.5, cell[1] + 0.5
        if self.kind == "metres":
            return [self.origin[0] + c * self.cell, self.origin[1] + r * self.cell]
        if self.kind == "cells":
            return [float(self.free.shape[0] - r), float(c)]
        return [self.pixel_rows - r * self.cell / self.pixel, c * self.cell / self.pixel]

    @property
    def unit(self) -> float:
        """User units per planning cell."""
        return {"metres": self.cell, "cells": 1.0, "pixels": self.cell / self.pixel}[self.kind]


def load_user_map(path: str | Path, cell: float = DatasetSpec.cell,
                  resolution: float | None = None) -> UserMap:
    """Read MAP (see the module docstring) at planning cells; MapFileError on bad input."""
    path = Path(path)
    if not path.exists():
        raise MapFileError(f"{path}: no such map file")
    suffix = path.suffix.lower()
    if suffix in METRIC_SUFFIXES:
        grid = load_map(path)
        return UserMap(resample(grid, cell), "metres", str(path), cell, grid.origin)
    if suffix == ".map":
        return UserMap(load_map(path).free, "cells", str(path))
    if suffix in IMAGE_SUFFIXES:
        if resolution is None or not resolution > 0:
            raise MapFileError(f"{path}: a plain image needs --resolution (metres per pixel)")
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as im:
                pixels = np.asarray(im.convert("L"))
        except (OSError, UnidentifiedImageError) as e:
            raise MapFileError(f"{path}: cannot read map image: {e}") from e
        free = np.flipud(pixels >= 128).copy()
        if not free.any():
            raise MapFileError(f"{path}: map has no free pixel (dark pixels are obstacles)")
        grid = OccupancyGrid(free, ~free, resolution, (0.0, 0.0), str(path))
        return UserMap(resample(grid, cell), "pixels", str(path), cell, pixel=resolution,
                       pixel_rows=pixels.shape[0])
    raise MapFileError(f"{path}: unknown map format '{suffix}' (.yaml, .npz, .map or an image: "
                       f"{', '.join(IMAGE_SUFFIXES)})")


def check_point(umap: UserMap, point: tuple[float, float], what: str) -> tuple[int, int]:
    """The planning cell of a start or goal, or PlanError naming the file and the point."""
    cell = umap.to_cell(point)
    h, w = umap.free.shape
    units = {"metres": "x y metres", "cells": "row col", "pixels": "row col pixels"}[umap.kind]
    shown = f"{what} ({point[0]:g}, {point[1]:g}) [{units}]"
    if not (0 <= cell[0] < h and 0 <= cell[1] < w):
        raise PlanError(f"{umap.source}: {shown} is off the map")
    if not umap.free[cell]:
        raise PlanError(f"{umap.source}: {shown} is on an obstacle (or unknown space)")
    return cell


#: The window sizes a navigation planner may be shipped at (``checkpoints/NAME_navM``).
WINDOWS = (15, 30, 50)


def shipped_windows(planner: str) -> list[int]:
    """The window sizes of ``planner`` in the shipped checkpoints."""
    from planners.checkpoints import shipped_dir

    return [m for m in WINDOWS if (shipped_dir() / f"{planner}_nav{m}.json").exists()]


def window_checkpoint(planner: str, window: int) -> str:
    """The shipped checkpoint of ``planner`` at ``window``; refused, naming the sizes that are
    shipped, where there is none."""
    from planners.checkpoints import shipped_dir

    if planner not in MODELS:
        raise PlanError(f"--window is for the learned planners ({', '.join(MODELS)}); "
                        f"{planner} plans on the whole map")
    have = shipped_windows(planner)
    if window not in have:
        raise PlanError(f"--window {window}: no {planner} planner of that size is shipped "
                        f"(in {shipped_dir()}: {', '.join(map(str, have)) or 'none'}); give "
                        "one trained at that size as --checkpoint (docs/large_maps.md)")
    return str(shipped_dir() / f"{planner}_nav{window}")


def learned_distance(name: str, checkpoint: str | Path | None = None, threads: int = 0,
                     symmetries: int = 1):
    """A learned planner's DistanceFn and its map size M, from a navigation checkpoint;
    ``symmetries`` > 1 averages it over that many symmetries of the square
    (:mod:`planners.symmetry`)."""
    import torch

    from planners.checkpoints import load_navigation_planner
    from planners.symmetry import symmetrized

    model, info, _ = load_navigation_planner(name, checkpoint)
    m = int(info.get("train_meta", {}).get("size", 15))
    if threads:
        torch.set_num_threads(threads)
    model = symmetrized(model.eval(), symmetries)

    def distance(obstacle: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
        with torch.no_grad():
            maps = torch.from_numpy(obstacle[None].astype(np.uint8))
            return model(maps, torch.tensor([goal])).float().numpy()[0]

    return distance, m


def run_plan(obstacle: np.ndarray, start: tuple[int, int], goal: tuple[int, int],
             planner: str, exact: np.ndarray, checkpoint: str | None = None,
             max_steps: int | None = None, subgoal: str = "geodesic"
             ) -> tuple[Walk, float, int | None]:
    """Walk from start to goal with ``planner``; returns the walk, the milliseconds spent and
    the learned planner's window size (None for the exact ones, which see the whole map).
    ``exact`` is the BFS distance to the goal over ``obstacle``; ``subgoal`` picks a learned
    planner's window subgoal (see :mod:`planners.windowed`): "geodesic" by that exact
    distance, "line" by the straight line."""
    t0, m = time.perf_counter(), None
    if planner == "astar":
        path = astar(obstacle, start, goal)
        cells = [] if path is None else [tuple(int(v) for v in p) for p in path]
        walk = Walk(cells or [start], path is not None, float(max(len(cells) - 1, 0)), None,
                    1, "goal" if path is not None else "unreachable")
    else:
        if planner in EXACT_DISTANCES:
            wp = WindowedPlanner(EXACT_DISTANCES[planner], None)
        else:
            distance, m = learned_distance(planner, checkpoint)
            wp = WindowedPlanner(distance, m, guide=None if subgoal == "line" else exact)
        budget = max_steps or 4 * int((obstacle == 0).sum()) + 10
        walk = wp.walk(obstacle, start, goal, budget)
    return walk, (time.perf_counter() - t0) * 1e3, m


def draw(umap: UserMap, walk: Walk, start, goal, planner: str, out: str | Path) -> None:
    """The map (north up), the planned distances where there are, the path, start, goal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h, w = umap.free.shape
    fig, ax = plt.subplots(figsize=(min(12, 2 + w / 12), min(12, 2 + h / 12)))
    ax.imshow(umap.free, cmap="gray", vmin=-0.3, vmax=1, origin="lower", interpolation="none")
    if walk.first_field is not None:
        f = np.where(umap.free & (walk.first_field >= 0), walk.first_field, np.nan)
        im = ax.imshow(f, cmap="viridis", origin="lower", alpha=0.6, interpolation="none")
        fig.colorbar(im, ax=ax, shrink=0.6, label="planned distance (cells), first decision")
    p = np.array(walk.cells)
    ax.plot(p[:, 1], p[:, 0], "-", color="orange", lw=1.5, label="path")
    ax.plot(start[1], start[0], "o", color="lime", ms=8, label="start")
    ax.plot(goal[1], goal[0], "*", color="red", ms=12, label="goal")
    ax.set_title(f"{Path(umap.source).name}: {planner}, "
                 f"{'reached' if walk.reached else 'not reached'}")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])
    fig.tight_layout()
    atomic_write(out, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def plan_command(args: argparse.Namespace) -> dict:
    """Everything ``main`` does but printing: returns the plan JSON."""
    umap = load_user_map(args.map, args.cell, args.resolution)
    start = check_point(umap, tuple(args.start), "start")
    goal = check_point(umap, tuple(args.goal), "goal")
    obstacle = (~umap.free).astype(np.uint8)
    exact = bfs_distance(obstacle, goal)
    if exact[start] < 0:
        raise PlanError(f"{umap.source}: start ({args.start[0]:g}, {args.start[1]:g}) cannot "
                        f"reach goal ({args.goal[0]:g}, {args.goal[1]:g}): no free path joins "
                        "them")
    checkpoint = args.checkpoint
    if getattr(args, "window", None) is not None:
        if checkpoint:
            raise PlanError("give --window (a shipped size) or --checkpoint, not both")
        checkpoint = window_checkpoint(args.planner, args.window)
    walk, ms, window = run_plan(obstacle, start, goal, args.planner, exact, checkpoint,
                                args.max_steps, args.subgoal)
    result = {"reached": bool(walk.reached), "path": [umap.to_user(c) for c in walk.cells],
              "length": walk.length * umap.unit, "planner": args.planner, "ms": ms,
              "subgoal": args.subgoal if args.planner in MODELS else None,
              "window": window, "checkpoint": checkpoint,
              "units": umap.kind, "cell": umap.cell if umap.kind != "cells" else None,
              "map": umap.source, "decisions": walk.decisions, "stopped": walk.reason,
              "start_cell": list(start), "goal_cell": list(goal)}
    if args.json:
        atomic_write(args.json, lambda tmp: Path(tmp).write_text(json.dumps(result, indent=2)))
    if args.out:
        draw(umap, walk, start, goal, args.planner, args.out)
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.plan", description=__doc__.split(
        "\n\n")[0], epilog=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map", help="ROS .yaml, mesh slice .npz, MovingAI .map, or an image "
                    "with --resolution")
    ap.add_argument("--start", type=float, nargs=2, required=True, metavar=("A", "B"),
                    help="x y metres (ROS, slice) or row col (MovingAI cells, image pixels)")
    ap.add_argument("--goal", type=float, nargs=2, required=True, metavar=("A", "B"))
    ap.add_argument("--planner", default="spt",
                    choices=[*MODELS, *EXACT_DISTANCES, "astar"])
    ap.add_argument("--checkpoint", help="learned planner checkpoint (checkpoints/NAME_nav15)")
    ap.add_argument("--window", type=int, choices=WINDOWS, default=None,
                    help="learned planners: the shipped planner trained at this size "
                    "(checkpoints/NAME_navM; 15 unless a checkpoint is given)")
    ap.add_argument("--resolution", type=float, help="image maps: metres per pixel")
    ap.add_argument("--cell", type=float, default=DatasetSpec.cell,
                    help=f"planning cell, metres ({DatasetSpec.cell})")
    ap.add_argument("--subgoal", choices=("geodesic", "line"), default="geodesic",
                    help="learned planners: the window's subgoal is the cell nearest the goal "
                    "by the exact distance on the map (geodesic, default) or in a straight "
                    "line (the paper's greedy window; dead ends cost detours)")
    ap.add_argument("--max-steps", type=int, help="move budget (4 x free cells + 10)")
    ap.add_argument("--out", help="PNG of the map, distances and path")
    ap.add_argument("--json", help="plan JSON: reached, path, length, planner, ms")
    args = ap.parse_args(argv)
    from planners.checkpoints import CheckpointError

    try:
        r = plan_command(args)
    except (MapFileError, PlanError, CheckpointError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{args.planner}: {'reached' if r['reached'] else 'did not reach'} the goal, "
          f"length {r['length']:.2f} {r['units']}, {len(r['path'])} points, {r['ms']:.0f} ms"
          + (f", {r['window']}x{r['window']} window" if r["window"] else "")
          + ("" if r["reached"] else f" ({r['stopped']})"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

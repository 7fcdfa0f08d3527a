"""Top-down navigable maps of indoor meshes: ``python -m scenes.slice MESH --out OUT.npz``.

The floor is the lowest large horizontal upward-facing surface (``--floor K`` picks
another level; ``--floor all`` slices every storey, see ``storeys``). A cell is an obstacle
when any geometry lies 0.1-1.5 m above the floor (``--band``), and navigable when floor
lies under its centre and it is no obstacle.
Cell (i, j) covers x in [x0 + j*cell, x0 + (j+1)*cell), y in [y0 + i*cell, y0 + (i+1)*cell).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fileio import save_npz
from scenes.mesh import MeshFileError, SceneMesh, load_mesh

HORIZONTAL = 0.985  # |cos| of the angle to vertical under which a face counts as flat (10 deg)


#: Heights above the floor (m) where geometry makes a cell an obstacle.
BAND = (0.1, 1.5)

#: A floor level above the lowest is a storey when at least this many cells are navigable on
#: it (14 m^2 at 0.25 m: one 15x15 crop's area), and it lies at least MIN_STOREY_HEIGHT (m)
#: above the storey below (a raised platform is no storey).
MIN_STOREY_CELLS = 225
MIN_STOREY_HEIGHT = 2.0


class NoFloorError(MeshFileError):
    """No large horizontal surface to stand on; ``--assume-floor Z`` is the way out."""


@dataclass
class SceneSlice:
    navigable: np.ndarray  # bool (H, W)
    obstacle: np.ndarray  # bool (H, W)
    origin: tuple[float, float]  # (x0, y0) of cell (0, 0)'s corner
    cell: float
    floor_z: float

    def cell_centre(self, row: int, col: int, height: float) -> tuple[float, float, float]:
        """World (x, y, z) above the centre of cell (row, col), ``height`` m over the floor."""
        return (self.origin[0] + (col + 0.5) * self.cell, self.origin[1] + (row + 0.5) * self.cell,
                self.floor_z + height)

    def cells_at(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) int64 of the cells under world points (N, 2) of (x, y): the inverse of
        :meth:`cell_centre` (the cells may lie off the grid)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        return (np.floor((xy[:, 1] - self.origin[1]) / self.cell).astype(np.int64),
                np.floor((xy[:, 0] - self.origin[0]) / self.cell).astype(np.int64))

    def save(self, path: str | Path) -> None:
        save_npz(path, {"navigable": self.navigable, "obstacle": self.obstacle,
                        "origin": np.array(self.origin, np.float64),
                        "cell": np.float64(self.cell), "floor_z": np.float64(self.floor_z)})

    @classmethod
    def load(cls, path: str | Path) -> SceneSlice:
        with np.load(path, allow_pickle=False) as z:
            return cls.from_arrays(z)

    @classmethod
    def from_arrays(cls, z) -> SceneSlice:
        """From the entries of a slice file (or any mapping holding them, e.g. an open
        ``np.load`` of a rendered scene's ``grid.npz``)."""
        return cls(z["navigable"], z["obstacle"], tuple(z["origin"].tolist()),
                   float(z["cell"]), float(z["floor_z"]))


def _face_geometry(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    double_area = np.linalg.norm(n, axis=1)
    return double_area / 2, n[:, 2] / np.maximum(double_area, 1e-12)


def floor_levels(tris: np.ndarray, min_fraction: float = 0.2,
                 bin_size: float = 0.05) -> list[tuple[float, float]]:
    """Candidate floors, lowest first: (height, area) of upward horizontal surfaces whose
    area is at least ``min_fraction`` of the scene's footprint (its x-y bounding box)."""
    area, nz = _face_geometry(tris)
    up = nz > HORIZONTAL
    if not up.any():
        return []
    z = tris[up][:, :, 2].mean(axis=1)
    a = area[up]
    lo = tris[:, :, :2].reshape(-1, 2).min(0)
    hi = tris[:, :, :2].reshape(-1, 2).max(0)
    footprint = float(np.prod(hi - lo))
    bins = np.floor(z / bin_size).astype(np.int64)
    first = bins.min()
    hist = np.bincount(bins - first, weights=a)
    window = np.convolve(hist, np.ones(3), mode="same")  # a floor may straddle two bins
    levels = []
    for b in np.flatnonzero(window >= min_fraction * footprint):
        if window[b] < window[max(b - 1, 0): b + 2].max() or (b > 0 and
                                                             window[b - 1] == window[b]):
            continue  # keep local maxima only, the first bin of a plateau
        near = np.abs(bins - first - b) <= 1
        levels.append((float(np.average(z[near], weights=a[near])), float(window[b])))
    return levels


def _sample_points(tris: np.ndarray, spacing: float) -> np.ndarray:
    """Points (P, 3) on the triangles, no farther than ``spacing`` apart along each edge."""
    edge = np.max(np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2), axis=1)
    steps = np.maximum(np.ceil(edge / spacing).astype(np.int64), 1)
    out = []
    for n in np.unique(steps):
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        keep = i + j <= n
        w = np.stack([i[keep], j[keep], n - i[keep] - j[keep]], axis=1) / n  # (P, 3)
        sel = tris[steps == n]
        step = max(1, 200_000 // len(w))  # bound the memory of one einsum
        for c in range(0, len(sel), step):
            out.append(np.einsum("pk,tkd->tpd", w, sel[c: c + step]).reshape(-1, 3))
    return np.concatenate(out) if out else np.zeros((0, 3))


def _mark(points: np.ndarray, origin: np.ndarray, cell: float, shape: tuple[int, int]):
    grid = np.zeros(shape, bool)
    rc = np.floor((points[:, [1, 0]] - origin[[1, 0]]) / cell).astype(np.int64)
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < shape[1])
    grid[rc[ok, 0], rc[ok, 1]] = True
    return grid


def _floor_under_centres(tris: np.ndarray, origin: np.ndarray, cell: float,
                         shape: tuple[int, int]) -> np.ndarray:
    """Cells whose centre lies inside one of the (horizontal) triangles, seen from above."""
    grid = np.zeros(shape, bool)
    for t in tris[:, :, :2]:
        lo = np.floor((t.min(0) - origin) / cell - 0.5).astype(int)
        hi = np.ceil((t.max(0) - origin) / cell - 0.5).astype(int)
        c0, r0 = np.maximum(lo, 0)
        c1, r1 = np.minimum(hi, [shape[1] - 1, shape[0] - 1])
        if c1 < c0 or r1 < r0:
            continue
        cols, rows = np.meshgrid(np.arange(c0, c1 + 1), np.arange(r0, r1 + 1))
        px = origin[0] + (cols + 0.5) * cell
        py = origin[1] + (rows + 0.5) * cell
        (ax, ay), (bx, by), (cx, cy) = t
        d1 = (px - bx) * (ay - by) - (ax - bx) * (py - by)
        d2 = (px - cx) * (by - cy) - (bx - cx) * (py - cy)
        d3 = (px - ax) * (cy - ay) - (cx - ax) * (py - ay)
        neg = (d1 < 0) | (d2 < 0) | (d3 < 0)
        pos = (d1 > 0) | (d2 > 0) | (d3 > 0)
        grid[rows, cols] |= ~(neg & pos)
    return grid


def slice_mesh(mesh: SceneMesh, cell: float = 0.25, band: tuple[float, float] = BAND,
               floor: int = 0, assume_floor: float | None = None,
               min_floor_fraction: float = 0.2) -> SceneSlice:
    """Navigable and obstacle grids of a mesh at ``cell`` metres."""
    tris = mesh.triangles
    bounds = mesh.bounds
    origin = np.floor(bounds[0, :2] / cell) * cell
    w, h = np.maximum(np.ceil((bounds[1, :2] - origin) / cell).astype(int), 1)
    area, nz = _face_geometry(tris)
    if assume_floor is None:
        levels = floor_levels(tris, min_floor_fraction)
        if not levels:
            raise NoFloorError(
                f"{mesh.path}: no floor found (no upward horizontal surface covers "
                f"{min_floor_fraction:.0%} of the footprint); pass --assume-floor Z to slice "
                "above a given height")
        if not 0 <= floor < len(levels):
            raise MeshFileError(f"{mesh.path}: --floor {floor} asked, but only {len(levels)} "
                                f"floor level(s) found at z = "
                                f"{', '.join(f'{z:.2f}' for z, _ in levels)}")
        floor_z = levels[floor][0]
        on_floor = (nz > HORIZONTAL) & (np.abs(tris[:, :, 2].mean(1) - floor_z) <= 0.1)
        has_floor = _floor_under_centres(tris[on_floor & (area > 0)], origin, cell, (h, w))
    else:
        floor_z = float(assume_floor)
        has_floor = np.ones((h, w), bool)
    lo, hi = floor_z + band[0], floor_z + band[1]
    zmin, zmax = tris[:, :, 2].min(1), tris[:, :, 2].max(1)
    crossing = tris[(zmax >= lo) & (zmin <= hi) & (area > 0)]
    points = _sample_points(crossing, cell / 3)
    points = points[(points[:, 2] >= lo) & (points[:, 2] <= hi)]
    obstacle = _mark(points, origin, cell, (h, w))
    return SceneSlice(has_floor & ~obstacle, obstacle, (float(origin[0]), float(origin[1])),
                      float(cell), float(floor_z))


def storeys(mesh: SceneMesh, cell: float = 0.25, band: tuple[float, float] = BAND,
            min_floor_fraction: float = 0.2,
            min_cells: int = MIN_STOREY_CELLS) -> list[tuple[int, SceneSlice]]:
    """The floor levels of a building one can stand and walk on, each as (level index for
    ``slice_mesh(floor=)``, its slice), lowest first. The lowest level is always one; a
    level above it counts when it lies MIN_STOREY_HEIGHT or more above the storey below, the
    mesh rises at least ``band[1]`` above it (so it is not a roof or the top of a ceiling
    slab) and at least ``min_cells`` of its cells are navigable.
    Raises NoFloorError where the mesh has no floor level at all."""
    levels = floor_levels(mesh.triangles, min_floor_fraction)
    if not levels:
        return [(0, slice_mesh(mesh, cell, band, 0, None, min_floor_fraction))]  # raises
    top = float(mesh.bounds[1, 2])
    out = []
    for k, (z, _) in enumerate(levels):
        if k > 0 and (top < z + band[1] or z < out[-1][1].floor_z + MIN_STOREY_HEIGHT):
            continue
        s = slice_mesh(mesh, cell, band, k, None, min_floor_fraction)
        if k == 0 or int(s.navigable.sum()) >= min_cells:
            out.append((k, s))
    return out


def storey_name(name: str, s: SceneSlice) -> str:
    """The scene name of one storey of a building of several: ``NAME_z<floor height>``."""
    return f"{name}_z{s.floor_z:.2f}"


def save_png(s: SceneSlice, path: str | Path, title: str = "") -> None:
    """Navigable white, obstacle dark, no floor grey; +y up, metres on the axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img = np.full(s.navigable.shape, 0.6)
    img[s.obstacle] = 0.15
    img[s.navigable] = 1.0
    h, w = img.shape
    x0, y0 = s.origin
    fig, ax = plt.subplots(figsize=(max(3, w / 12), max(3, h / 12)))
    ax.imshow(img, cmap="gray", vmin=0, vmax=1, origin="lower", interpolation="nearest",
              extent=(x0, x0 + w * s.cell, y0, y0 + h * s.cell))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"navigable {s.navigable.mean():.0%}, floor z = {s.floor_z:.2f} m",
                 fontsize=9)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def floor_arg(text: str) -> int | str:
    """``--floor``'s value: a level index (0 = lowest) or 'all'."""
    if text == "all":
        return text
    try:
        k = int(text)
        assert k >= 0
    except (ValueError, AssertionError):
        raise argparse.ArgumentTypeError(
            f"expected a level index >= 0 or 'all', got '{text}'") from None
    return k


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m scenes.slice", description=__doc__)
    ap.add_argument("mesh", help="a .glb, .gltf, .obj or .ply file")
    ap.add_argument("--out", required=True, help="output .npz")
    ap.add_argument("--png", help="also draw the map here")
    ap.add_argument("--cell", type=float, default=0.25, help="metres per cell (0.25)")
    ap.add_argument("--band", type=float, nargs=2, default=BAND, metavar=("LO", "HI"),
                    help="obstacle heights above the floor, metres (0.1 1.5)")
    ap.add_argument("--up", choices=("z", "y"), default="z",
                    help="the file's up axis (default z, as the project's meshes are)")
    ap.add_argument("--floor", type=floor_arg, default=0, metavar="K|all",
                    help="floor level, 0 = the lowest large one; 'all': every storey "
                    "(see storeys()), each written as OUT_z<height>.npz")
    ap.add_argument("--assume-floor", type=float, metavar="Z",
                    help="for meshes without a floor: take the floor at height Z everywhere")
    ap.add_argument("--min-floor-fraction", type=float, default=0.2,
                    help="a floor covers at least this share of the footprint (0.2)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        mesh = load_mesh(args.mesh, up=args.up)
        if args.floor == "all" and args.assume_floor is None:
            found = [s for _, s in storeys(mesh, args.cell, tuple(args.band),
                                           args.min_floor_fraction)]
        else:
            found = [slice_mesh(mesh, args.cell, tuple(args.band),
                                0 if args.floor == "all" else args.floor, args.assume_floor,
                                args.min_floor_fraction)]
    except MeshFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out, png = Path(args.out), args.png and Path(args.png)
    for s in found:
        if len(found) > 1:  # one file per storey, named by its height
            out = Path(args.out).with_name(storey_name(Path(args.out).stem, s) + ".npz")
            png = args.png and Path(args.png).with_name(
                storey_name(Path(args.png).stem, s) + Path(args.png).suffix)
        s.save(out)
        if png:
            save_png(s, png, f"{Path(args.mesh).parent.name}: navigable "
                             f"{s.navigable.mean():.0%}, floor z = {s.floor_z:.2f} m")
        print(f"wrote {out}: {s.navigable.shape[0]}x{s.navigable.shape[1]} cells of "
              f"{args.cell} m, {int(s.navigable.sum())} navigable, floor z = {s.floor_z:.2f} m")
    print(f"{len(found)} floor(s) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Readers for real building maps: ROS map_server (yaml + pgm/png), MovingAI ``.map``, and the
navigable slices of meshes (``.npz``, as ``python -m scenes.slice`` and ``e2e.render_dataset``'s
``grid.npz`` write them).

Both give an :class:`OccupancyGrid` whose ``free`` array has rows growing with +y
(the image is flipped, since image row 0 is the top). Unknown cells are not free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

MOVINGAI_PASSABLE = frozenset(".GS")
MOVINGAI_BLOCKED = frozenset("@OTW")


class MapFileError(ValueError):
    """A map file that cannot be read; the message names the file."""


@dataclass
class OccupancyGrid:
    """A top-down map: ``free`` and ``occupied`` bool (H,W) (neither = unknown), rows
    grow with +y; ``resolution`` metres per cell (None where cells have no metric
    size, as in MovingAI)."""

    free: np.ndarray
    occupied: np.ndarray
    resolution: float | None
    origin: tuple[float, float]
    source: str


#: The suffixes :func:`load_map` reads, and those of them whose cells have a size in metres.
METRIC_SUFFIXES = (".yaml", ".yml", ".npz")
MAP_SUFFIXES = (*METRIC_SUFFIXES, ".map")


def load_map(path: str | Path) -> OccupancyGrid:
    """Load a ``.yaml`` (ROS map_server), ``.map`` (MovingAI) or ``.npz`` (mesh slice) file."""
    path = Path(path)
    if path.suffix == ".yaml" or path.suffix == ".yml":
        return load_ros_map(path)
    if path.suffix == ".map":
        return load_movingai(path)
    if path.suffix == ".npz":
        return load_slice(path)
    raise MapFileError(f"{path}: unknown map format (expected .yaml, .map or .npz)")


def load_slice(path: str | Path) -> OccupancyGrid:
    """A mesh's navigable slice: ``navigable`` bool (H, W), rows growing with +y (the layout
    of ``scenes.slice``), ``cell`` metres, optional ``obstacle`` and ``origin``. Cells neither
    navigable nor obstacle (no floor under them) are unknown, so not free."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.asarray(z[k]) for k in ("navigable", "obstacle", "cell", "origin")
                      if k in z.files}
            files = sorted(z.files)
    except (OSError, ValueError, EOFError) as e:
        raise MapFileError(f"{path}: cannot read slice npz: {e}") from e
    if "navigable" not in arrays or "cell" not in arrays:
        raise MapFileError(f"{path}: a slice file needs 'navigable' and 'cell' "
                           f"(has {', '.join(files) or 'nothing'})")
    free = arrays["navigable"]
    occupied = arrays.get("obstacle", ~free.astype(bool))
    try:
        cell = float(arrays["cell"])
        origin = tuple(float(v) for v in arrays.get("origin", np.zeros(2)))[:2]
    except (TypeError, ValueError) as e:
        raise MapFileError(f"{path}: bad 'cell' or 'origin' in slice npz: {e}") from e
    if free.ndim != 2 or free.dtype != bool or occupied.shape != free.shape:
        raise MapFileError(f"{path}: 'navigable' (and 'obstacle') must be 2-D bool arrays of one "
                           f"shape, got {free.dtype} {free.shape}")
    if not cell > 0:
        raise MapFileError(f"{path}: cell must be positive, got {cell}")
    if not free.any():
        raise MapFileError(f"{path}: map has no free cell")
    return OccupancyGrid(free.copy(), occupied.astype(bool), cell, origin, str(path))


def load_ros_map(path: str | Path) -> OccupancyGrid:
    """ROS map_server yaml: ``p = (255 - pixel) / 255`` (``pixel / 255`` with negate),
    occupied where ``p > occupied_thresh``, free where ``p < free_thresh``."""
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise MapFileError(f"{path}: cannot read map yaml: {e}") from e
    if not isinstance(spec, dict):
        raise MapFileError(f"{path}: map yaml is not a mapping")
    for key in ("image", "resolution", "occupied_thresh", "free_thresh"):
        if key not in spec:
            raise MapFileError(f"{path}: map yaml lacks '{key}'")
    mode = spec.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise MapFileError(f"{path}: map mode '{mode}' is not supported (trinary or scale)")
    try:
        resolution = float(spec["resolution"])
        occ_t, free_t = float(spec["occupied_thresh"]), float(spec["free_thresh"])
        origin = spec.get("origin", [0.0, 0.0, 0.0])
        origin_xy = (float(origin[0]), float(origin[1]))
    except (TypeError, ValueError, IndexError) as e:
        raise MapFileError(f"{path}: bad number in map yaml: {e}") from e
    if not resolution > 0:
        raise MapFileError(f"{path}: resolution must be positive, got {resolution}")
    image_path = path.parent / str(spec["image"])
    try:
        with Image.open(image_path) as im:
            im.load()
            if im.mode in ("RGB", "RGBA", "LA", "P"):
                pixels = np.asarray(im.convert("RGB"), np.float64).mean(axis=2)
            else:
                pixels = np.asarray(im.convert("L"), np.float64)
    except (OSError, UnidentifiedImageError) as e:
        raise MapFileError(f"{path}: cannot read map image {image_path}: {e}") from e
    p = pixels / 255.0 if spec.get("negate", 0) else (255.0 - pixels) / 255.0
    free, occupied = np.flipud(p < free_t).copy(), np.flipud(p > occ_t).copy()
    if not free.any():
        raise MapFileError(f"{path}: map has no free cell")
    return OccupancyGrid(free, occupied, resolution, origin_xy, str(path))


def load_movingai(path: str | Path) -> OccupancyGrid:
    """MovingAI grid map: header ``type/height/width/map``, then one character per cell."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise MapFileError(f"{path}: cannot read MovingAI map: {e}") from e
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0]] = parts[1]
        i += 1
    try:
        h, w = int(header["height"]), int(header["width"])
    except (KeyError, ValueError) as e:
        raise MapFileError(f"{path}: MovingAI header lacks height/width") from e
    rows = lines[i + 1: i + 1 + h]
    if i >= len(lines) or len(rows) != h or any(len(r) < w for r in rows):
        raise MapFileError(f"{path}: expected {h} rows of {w} cells after 'map'")
    grid = np.array([list(r[:w]) for r in rows])
    unknown = set(np.unique(grid)) - MOVINGAI_PASSABLE - MOVINGAI_BLOCKED
    if unknown:
        raise MapFileError(f"{path}: unknown cell characters {sorted(unknown)}")
    free = np.isin(grid, list(MOVINGAI_PASSABLE))
    if not free.any():
        raise MapFileError(f"{path}: map has no free cell")
    free = np.flipud(free).copy()
    return OccupancyGrid(free, ~free, None, (0.0, 0.0), str(path))


def resample(grid: OccupancyGrid, cell: float) -> np.ndarray:
    """Free mask at ``cell`` metres.

    A coarse cell is free when none of its pixels is occupied and at least half are
    free (the rest unknown), so thin walls survive and unknown space stays blocked.
    Grids without a metric size (MovingAI) are returned as they are.
    """
    if grid.resolution is None:
        return grid.free.copy()
    f = cell / grid.resolution
    h, w = grid.free.shape
    if f <= 1.0:  # finer than the source: nearest pixel
        rows = np.minimum((np.arange(math.ceil(h / f)) + 0.5) * f, h - 1).astype(int)
        cols = np.minimum((np.arange(math.ceil(w / f)) + 0.5) * f, w - 1).astype(int)
        return grid.free[np.ix_(rows, cols)]
    rb = np.unique(np.minimum(np.round(np.arange(0, h + f, f)).astype(int), h))
    cb = np.unique(np.minimum(np.round(np.arange(0, w + f, f)).astype(int), w))

    def block_sum(a: np.ndarray) -> np.ndarray:
        a = a.astype(np.int64)
        return np.add.reduceat(np.add.reduceat(a, rb[:-1], axis=0), cb[:-1], axis=1)

    area = np.diff(rb)[:, None] * np.diff(cb)[None, :]
    return (block_sum(grid.occupied) == 0) & (block_sum(grid.free) * 2 >= area)

"""Real-world maps: M x M crops of building maps (ROS map_server yaml or MovingAI ``.map``)
at 0.25 m cells, randomly rotated; windows from ``planners.crops`` (the scenes' sampler)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fileio import sha256
from planners.crops import cut, sample_windows
from planners.domains.base import DatasetError, Domain
from planners.maps_io import load_map, resample


@dataclass
class RealSource:
    path: str
    free: np.ndarray  # at the dataset's cell size


def real_crops(rng: np.random.Generator, n: int, sources: list[RealSource], m: int,
               free_range: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """n crops (n,m,m) uint8 and the index of the source file each came from: a source
    uniformly (so one large map does not crowd out the others), then for each source its
    crops' windows uniformly among those with a free fraction in ``free_range``."""
    src = rng.integers(0, len(sources), n)
    maps = np.empty((n, m, m), np.uint8)
    for s, source in enumerate(sources):
        rows = np.flatnonzero(src == s)
        corners, rot = sample_windows(source.free, m, len(rows), rng, free_range)
        maps[rows] = cut(~source.free, corners, rot, m)
    return maps, src


class RealWorld(Domain):
    name = "real"

    def check(self, spec):
        if not spec.sources:
            raise DatasetError("--domain real needs --source map files (.yaml or .map)")

    def prepare(self, spec):
        out = []
        for path in spec.sources:
            free = resample(load_map(path), spec.cell)
            try:  # every source must give windows, whichever the seed draws
                sample_windows(free, spec.size, 0, np.random.default_rng(0), spec.free_range)
            except ValueError as e:
                raise DatasetError(f"{path}: at {spec.cell} m, {e}") from e
            out.append(RealSource(str(path), free))
        return out

    def maps(self, spec, rng, n, context):
        maps, src = real_crops(rng, n, context, spec.size, spec.free_range)
        return {"maps": maps, "source_index": src.astype(np.int16)}

    def meta(self, spec):
        return {"sources": [{"path": p, "sha256_16": sha256(p)[:16]} for p in spec.sources]}

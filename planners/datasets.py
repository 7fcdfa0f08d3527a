"""The paper's planning datasets (Section 4.1, Appendix B): the shared ``.npz`` format, its
I/O, and generation in fixed-size chunks so that one seed gives the same file whatever the
number of workers.

The domains (``nav`` rectangles, ``manip`` arm configuration spaces, ``real`` building-map
crops) are :mod:`planners.domains`, one module each. In every domain the goal is a uniformly
random free cell and ``dist`` the exact action distance.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from fileio import save_npz
from planners.domains import DOMAINS, DatasetError
from planners.exact import action_distances, fmm_distance
from planners.grid import PlanningInputError, as_batch

FORMAT_VERSION = 2  # 2: real crops drawn by planners.crops (the scenes' sampler)
CHUNK = 1000  # maps per chunk; each chunk has its own seed, spawned from the run's seed

__all__ = ["CHUNK", "DOMAINS", "TARGETS", "DatasetError", "DatasetSpec", "generate", "load_dataset",
           "save_dataset"]


@dataclass
class DatasetSpec:
    """Everything that decides a dataset's content (recorded in its ``meta``)."""

    domain: str
    size: int = 15  # map side M
    count: int = 1000  # maps
    obstacles: tuple[int, int] = (0, 5)
    seed: int = 0
    workspace_size: int = 90  # manip: P, pixels per side of the workspace image
    arm_angles: str = "relative"  # manip: theta2 relative to link 1, or "absolute"
    cell: float = 0.25  # real: metres per cell
    free_range: tuple[float, float] = (0.25, 0.95)  # real: free fraction of a crop
    sources: list[str] = field(default_factory=list)  # real: map files
    target: str = "action"  # dist: action distances (BFS) | fmm (Fast Marching, in cells)

    def check(self) -> None:
        if self.domain not in DOMAINS:
            raise DatasetError(f"unknown domain '{self.domain}' (expected one of "
                               f"{tuple(DOMAINS)})")
        if self.size < 2:
            raise DatasetError(f"map size must be at least 2, got {self.size}")
        if self.count < 1:
            raise DatasetError(f"count must be at least 1, got {self.count}")
        lo, hi = self.obstacles
        if not 0 <= lo <= hi:
            raise DatasetError(f"obstacle range must satisfy 0 <= LO <= HI, got {lo} {hi}")
        if self.target not in TARGETS:
            raise DatasetError(f"unknown target '{self.target}' (expected one of {TARGETS})")
        if self.target == "fmm" and DOMAINS[self.domain].torus:
            raise DatasetError(f"--target fmm is for bounded maps; the {self.domain} domain "
                               "wraps around (use the action distances)")
        DOMAINS[self.domain].check(self)


# ---------------------------------------------------------------- generation

TARGETS = ("action", "fmm")


def target_distances(target: str, maps: np.ndarray, goals: np.ndarray,
                     torus: bool) -> np.ndarray:
    """float32 (n, M, M) ``dist`` of a dataset: 4-connected action distances, or continuous
    Fast Marching distances in cells (scikit-fmm; bounded maps only); -1 on obstacles and
    unreachable cells, 0 at the goal."""
    if target == "action":
        return action_distances(maps, goals, torus=torus).astype(np.float32)
    return np.stack([fmm_distance(m, tuple(g)) for m, g in zip(maps, goals, strict=True)])


def random_goals(rng: np.random.Generator, maps: np.ndarray) -> np.ndarray:
    """A uniformly random free cell per map (every map must have one)."""
    n, m, _ = maps.shape
    score = np.where(maps.reshape(n, -1) == 0, rng.random((n, m * m)), -1.0)
    flat = score.argmax(axis=1)
    return np.stack([flat // m, flat % m], axis=1).astype(np.int64)


def make_chunk(spec: DatasetSpec, seed: np.random.SeedSequence, n: int,
               context: object) -> dict[str, np.ndarray]:
    """Generate n maps with goals and distances from one chunk seed."""
    domain = DOMAINS[spec.domain]
    rng = np.random.default_rng(seed)
    out = domain.maps(spec, rng, n, context)
    # maps with no free cell (only possible with many obstacles) are drawn again
    for _ in range(100):
        full = np.flatnonzero(out["maps"].reshape(n, -1).min(axis=1) == 1)
        if len(full) == 0:
            break
        again = domain.maps(spec, rng, len(full), context)
        for key in out:
            out[key][full] = again[key]
    else:
        raise DatasetError(f"{spec.domain} maps with obstacles {spec.obstacles} keep "
                           "filling the whole map; lower the obstacle range")
    out["goals"] = random_goals(rng, out["maps"])
    out["dist"] = target_distances(spec.target, out["maps"], out["goals"], domain.torus)
    domain.finish(spec, out)
    return out


def dataset_meta(spec: DatasetSpec) -> dict:
    domain = DOMAINS[spec.domain]
    meta = asdict(spec)
    meta.update(format_version=FORMAT_VERSION, torus=domain.torus, chunk=CHUNK,
                generator="planners.make_dataset", **domain.meta(spec))
    return meta


_WORKER: dict = {}


def _init_worker(spec: DatasetSpec, context: object) -> None:
    import numba

    numba.set_num_threads(1)  # the pool already uses the cores
    _WORKER.update(spec=spec, context=context)


def _worker_chunk(job: tuple[np.random.SeedSequence, int]) -> dict[str, np.ndarray]:
    return make_chunk(_WORKER["spec"], job[0], job[1], _WORKER["context"])


def generate(spec: DatasetSpec, workers: int = 1, progress: bool = True) -> dict[str, np.ndarray]:
    """All arrays of a dataset (plus ``meta`` as a JSON string)."""
    from tqdm import tqdm

    spec.check()
    context = DOMAINS[spec.domain].prepare(spec)
    n_chunks = -(-spec.count // CHUNK)
    seeds = np.random.SeedSequence(spec.seed).spawn(n_chunks)
    jobs = [(s, min(CHUNK, spec.count - i * CHUNK)) for i, s in enumerate(seeds)]
    bar = tqdm(total=spec.count, unit="map", disable=not progress,
               desc=f"{spec.domain} M={spec.size}")
    parts = []
    if workers > 1:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, _init_worker, (spec, context)) as pool:
            for part in pool.imap(_worker_chunk, jobs):
                parts.append(part)
                bar.update(len(part["goals"]))
    else:
        for seed, n in jobs:
            parts.append(make_chunk(spec, seed, n, context))
            bar.update(n)
    bar.close()
    data = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    data["meta"] = np.array(json.dumps(dataset_meta(spec)))
    return data


# ---------------------------------------------------------------- files

def save_dataset(path: str | Path, data: dict[str, np.ndarray]) -> None:
    """Write a dataset's arrays to a compressed ``.npz`` (see :func:`fileio.save_npz`)."""
    save_npz(path, data)


REQUIRED = ("maps", "goals", "dist", "meta")


def is_torus(meta: dict) -> bool:
    """Whether a dataset's maps wrap around: its ``torus`` flag, else its domain's."""
    if "torus" in meta:
        return bool(meta["torus"])
    domain = DOMAINS.get(meta.get("domain"))
    return bool(domain and domain.torus)


def load_dataset(path: str | Path, check_goals: bool = True) -> dict:
    """Read a dataset ``.npz`` (or a folder of ``.npz`` shards) and check its contract.

    Returns the arrays with ``meta`` parsed to a dict. Raises :class:`DatasetError`
    naming the file (and map index) on anything malformed.
    """
    path = Path(path)
    if path.is_dir():
        shards = sorted(path.glob("*.npz"))
        if not shards:
            raise DatasetError(f"{path}: folder holds no .npz shards")
        parts = [load_dataset(s, check_goals) for s in shards]
        data = {k: np.concatenate([p[k] for p in parts]) for k in parts[0] if k != "meta"}
        data["meta"] = parts[0]["meta"]
        return data
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in REQUIRED if k not in z.files]
            if missing:
                raise DatasetError(f"{path}: not a planner dataset, lacks {missing}")
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        if isinstance(e, DatasetError):
            raise
        raise DatasetError(f"{path}: cannot read dataset: {e}") from e
    try:
        data["meta"] = json.loads(str(data["meta"]))
    except json.JSONDecodeError as e:
        raise DatasetError(f"{path}: meta is not JSON: {e}") from e
    maps, goals, dist = data["maps"], data["goals"], data["dist"]
    if maps.ndim != 3 or maps.shape[1] != maps.shape[2]:
        raise DatasetError(f"{path}: maps must be (N, M, M), got {maps.shape}")
    if dist.shape != maps.shape:
        raise DatasetError(f"{path}: dist {dist.shape} does not match maps {maps.shape}")
    if not np.isin(maps, (0, 1)).all():
        raise DatasetError(f"{path}: maps must hold only 0 (free) and 1 (obstacle)")
    no_free = np.flatnonzero(maps.reshape(len(maps), -1).min(axis=1) == 1)
    if len(no_free):
        raise DatasetError(f"{path}: map {int(no_free[0])} has no free cell")
    if check_goals:
        try:
            as_batch(maps, goals, where=str(path), square=True)
        except PlanningInputError as e:
            raise DatasetError(str(e)) from e
    return data

"""The paper's planning datasets (Section 4.1, Appendix B) and their ``.npz`` format.

Three domains, each generated in fixed-size chunks so that one seed gives the same
file whatever the number of workers:

- ``nav``: 0-5 random rectangles per map, sides uniform in 1..M/2, either way round.
- ``manip``: the configuration space of a 2-link planar arm among 0-5 circles; both
  axes wrap around.
- ``real``: MxM crops of real building maps at 0.25 m cells, randomly rotated.

The goal is a uniformly random free cell; ``dist`` is the exact action distance.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from fileio import save_npz
from planners.exact import action_distances
from planners.grid import PlanningInputError, as_batch, window_counts
from planners.maps_io import load_map, resample

FORMAT_VERSION = 1
CHUNK = 1000  # maps per chunk; each chunk has its own seed, spawned from the run's seed
DOMAINS = ("nav", "manip", "real")

# 2-link arm of Appendix B, in the unit workspace
ARM_BASE = (0.5, 0.5)
ARM_LINK = 0.25


class DatasetError(ValueError):
    """A dataset file or request that cannot be used; the message names the file."""


@dataclass
class DatasetSpec:
    """Everything that decides a dataset's content (recorded in its ``meta``)."""

    domain: str
    size: int
    count: int
    obstacles: tuple[int, int] = (0, 5)
    seed: int = 0
    workspace_size: int = 90  # manip: P, pixels per side of the workspace image
    cell: float = 0.25  # real: metres per cell
    free_range: tuple[float, float] = (0.25, 0.95)  # real: free fraction of a crop
    sources: list[str] = field(default_factory=list)  # real: map files

    def check(self) -> None:
        if self.domain not in DOMAINS:
            raise DatasetError(f"unknown domain '{self.domain}' (expected one of {DOMAINS})")
        if self.size < 2:
            raise DatasetError(f"map size must be at least 2, got {self.size}")
        if self.count < 1:
            raise DatasetError(f"count must be at least 1, got {self.count}")
        lo, hi = self.obstacles
        if not 0 <= lo <= hi:
            raise DatasetError(f"obstacle range must satisfy 0 <= LO <= HI, got {lo} {hi}")
        if self.domain == "real" and not self.sources:
            raise DatasetError("--domain real needs --source map files (.yaml or .map)")


# ---------------------------------------------------------------- navigation

def nav_maps(rng: np.random.Generator, n: int, m: int, lo: int, hi: int) -> np.ndarray:
    """n maps (n,m,m) uint8 with lo..hi random rectangles each (1 = obstacle)."""
    k = max(hi, 1)
    side = max(1, m // 2)
    count = rng.integers(lo, hi + 1, n)
    hs = rng.integers(1, side + 1, (n, k))
    ws = rng.integers(1, side + 1, (n, k))
    turn = rng.random((n, k)) < 0.5  # the two orientations: swap height and width
    hs, ws = np.where(turn, ws, hs), np.where(turn, hs, ws)
    r0 = np.floor(rng.random((n, k)) * (m - hs + 1)).astype(np.int64)
    c0 = np.floor(rng.random((n, k)) * (m - ws + 1)).astype(np.int64)
    used = np.arange(k)[None] < count[:, None]
    idx = np.arange(m)
    rows = (idx[None, None] >= r0[..., None]) & (idx[None, None] < (r0 + hs)[..., None])
    cols = (idx[None, None] >= c0[..., None]) & (idx[None, None] < (c0 + ws)[..., None])
    rect = rows[..., :, None] & cols[..., None, :] & used[..., None, None]
    return rect.any(axis=1).astype(np.uint8)


# ---------------------------------------------------------------- manipulation

def arm_joints(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Base, elbow and tip positions (m,m,2) of the arm for cell (i, j):
    theta1 = 2*pi*i/m, theta2 = 2*pi*j/m relative to link 1."""
    t = 2 * np.pi * np.arange(m) / m
    t1, t2 = np.meshgrid(t, t, indexing="ij")
    base = np.broadcast_to(np.array(ARM_BASE), (m, m, 2))
    elbow = base + ARM_LINK * np.stack([np.cos(t1), np.sin(t1)], -1)
    tip = elbow + ARM_LINK * np.stack([np.cos(t1 + t2), np.sin(t1 + t2)], -1)
    return base, elbow, tip


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p (...,2) to segments a-b (...,2), broadcast."""
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def random_circles(rng: np.random.Generator, n: int, lo: int, hi: int) -> np.ndarray:
    """(n, max(hi,1), 3) circles (cx, cy, r); rows past each map's count are NaN."""
    k = max(hi, 1)
    count = rng.integers(lo, hi + 1, n)
    dist = rng.uniform(0.25, 0.75, (n, k))
    angle = rng.uniform(0.0, 2 * np.pi, (n, k))
    radius = 0.05 + rng.random((n, k)) * (dist - 0.15 - 0.05)
    c = np.stack([ARM_BASE[0] + dist * np.cos(angle), ARM_BASE[1] + dist * np.sin(angle),
                  radius], -1).astype(np.float32)
    c[np.arange(k)[None] >= count[:, None]] = np.nan
    return c


def configuration_space(circles: np.ndarray, m: int) -> np.ndarray:
    """(n,m,m) uint8: 1 where a link comes within a circle (centre-to-segment <= r)."""
    base, elbow, tip = arm_joints(m)
    hit = np.zeros((len(circles), m, m), bool)
    for c in circles.astype(np.float64).transpose(1, 0, 2)[:, :, None, None, :]:  # (n,1,1,3)
        centre, r = c[..., :2], c[..., 2]
        d = np.minimum(_segment_distance(centre, base, elbow),
                       _segment_distance(centre, elbow, tip))
        hit |= d <= r  # NaN rows compare False
    return hit.astype(np.uint8)


def workspace_image(circles: np.ndarray, p: int) -> np.ndarray:
    """(n,p,p) uint8: pixel (row, col) at x=(col+.5)/p, y=(row+.5)/p is 1 inside a circle."""
    xs = (np.arange(p) + 0.5) / p
    inside = np.zeros((len(circles), p, p), bool)
    for c in circles.astype(np.float64).transpose(1, 0, 2)[:, :, None, None, :]:
        dx, dy = xs[None, None, :] - c[..., 0], xs[None, :, None] - c[..., 1]
        inside |= dx * dx + dy * dy <= c[..., 2] ** 2
    return inside.astype(np.uint8)


# ---------------------------------------------------------------- real-world maps

@dataclass
class _RealSource:
    path: str
    free: np.ndarray  # at the dataset's cell size
    windows: np.ndarray  # (K,2) top-left corners of windows with a sensible free fraction


def _real_sources(spec: DatasetSpec) -> list[_RealSource]:
    out = []
    m = spec.size
    lo, hi = spec.free_range
    for path in spec.sources:
        free = resample(load_map(path), spec.cell)
        if min(free.shape) < m:
            raise DatasetError(f"{path}: map is {free.shape} cells at {spec.cell} m, "
                               f"smaller than a {m}x{m} crop")
        frac = window_counts(free, m) / (m * m)
        windows = np.argwhere((frac >= lo) & (frac <= hi))
        if len(windows) == 0:
            raise DatasetError(f"{path}: no {m}x{m} window has a free fraction in [{lo}, {hi}]")
        out.append(_RealSource(str(path), free, windows))
    return out


def real_crops(rng: np.random.Generator, n: int, sources: list[_RealSource],
               m: int) -> tuple[np.ndarray, np.ndarray]:
    """n crops (n,m,m) uint8 and the index of the source file each came from.

    A source is chosen uniformly (so one large map does not crowd out the others),
    then a window uniformly among its windows, then a random multiple of 90 degrees.
    """
    src = rng.integers(0, len(sources), n)
    maps = np.empty((n, m, m), np.uint8)
    for i, s in enumerate(src):
        r, c = sources[s].windows[rng.integers(len(sources[s].windows))]
        crop = ~sources[s].free[r: r + m, c: c + m]
        maps[i] = np.rot90(crop, rng.integers(4)).astype(np.uint8)
    return maps, src


# ---------------------------------------------------------------- generation

def random_goals(rng: np.random.Generator, maps: np.ndarray) -> np.ndarray:
    """A uniformly random free cell per map (every map must have one)."""
    n, m, _ = maps.shape
    score = np.where(maps.reshape(n, -1) == 0, rng.random((n, m * m)), -1.0)
    flat = score.argmax(axis=1)
    return np.stack([flat // m, flat % m], axis=1).astype(np.int64)


def _generate_maps(spec: DatasetSpec, rng: np.random.Generator, n: int,
                   sources: list[_RealSource]) -> dict[str, np.ndarray]:
    lo, hi = spec.obstacles
    if spec.domain == "nav":
        return {"maps": nav_maps(rng, n, spec.size, lo, hi)}
    if spec.domain == "manip":
        circles = random_circles(rng, n, lo, hi)
        return {"maps": configuration_space(circles, spec.size), "circles": circles}
    maps, src = real_crops(rng, n, sources, spec.size)
    return {"maps": maps, "source_index": src.astype(np.int16)}


def make_chunk(spec: DatasetSpec, seed: np.random.SeedSequence, n: int,
               sources: list[_RealSource]) -> dict[str, np.ndarray]:
    """Generate n maps with goals and distances from one chunk seed."""
    rng = np.random.default_rng(seed)
    out = _generate_maps(spec, rng, n, sources)
    # maps with no free cell (only possible with many obstacles) are drawn again
    for _ in range(100):
        full = np.flatnonzero(out["maps"].reshape(n, -1).min(axis=1) == 1)
        if len(full) == 0:
            break
        again = _generate_maps(spec, rng, len(full), sources)
        for key in out:
            out[key][full] = again[key]
    else:
        raise DatasetError(f"{spec.domain} maps with obstacles {spec.obstacles} keep "
                           "filling the whole map; lower the obstacle range")
    goals = random_goals(rng, out["maps"])
    torus = spec.domain == "manip"
    out["goals"] = goals
    out["dist"] = action_distances(out["maps"], goals, torus=torus).astype(np.float32)
    if spec.domain == "manip":
        out["workspace"] = workspace_image(out["circles"], spec.workspace_size)
    return out


def _file_digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def dataset_meta(spec: DatasetSpec) -> dict:
    meta = asdict(spec)
    meta.update(format_version=FORMAT_VERSION, torus=spec.domain == "manip",
                chunk=CHUNK, generator="planners.make_dataset")
    if spec.domain == "real":
        meta["sources"] = [{"path": p, "sha256_16": _file_digest(p)} for p in spec.sources]
    if spec.domain == "manip":
        meta["arm"] = {"base": ARM_BASE, "link": ARM_LINK, "workspace": "unit square",
                       "theta": "theta1 = 2*pi*i/M, theta2 = 2*pi*j/M relative to link 1"}
    return meta


_WORKER: dict = {}


def _init_worker(spec: DatasetSpec, sources: list[_RealSource]) -> None:
    import numba

    numba.set_num_threads(1)  # the pool already uses the cores
    _WORKER.update(spec=spec, sources=sources)


def _worker_chunk(job: tuple[np.random.SeedSequence, int]) -> dict[str, np.ndarray]:
    return make_chunk(_WORKER["spec"], job[0], job[1], _WORKER["sources"])


def generate(spec: DatasetSpec, workers: int = 1, progress: bool = True) -> dict[str, np.ndarray]:
    """All arrays of a dataset (plus ``meta`` as a JSON string)."""
    from tqdm import tqdm

    spec.check()
    sources = _real_sources(spec) if spec.domain == "real" else []
    n_chunks = -(-spec.count // CHUNK)
    seeds = np.random.SeedSequence(spec.seed).spawn(n_chunks)
    jobs = [(s, min(CHUNK, spec.count - i * CHUNK)) for i, s in enumerate(seeds)]
    bar = tqdm(total=spec.count, unit="map", disable=not progress,
               desc=f"{spec.domain} M={spec.size}")
    parts = []
    if workers > 1:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, _init_worker, (spec, sources)) as pool:
            for part in pool.imap(_worker_chunk, jobs):
                parts.append(part)
                bar.update(len(part["goals"]))
    else:
        for seed, n in jobs:
            parts.append(make_chunk(spec, seed, n, sources))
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
    """Whether a dataset's maps wrap around: its ``torus`` flag, else manipulation domain."""
    return bool(meta.get("torus", meta.get("domain") == "manip"))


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

"""Render a four-view dataset of scenes: ``python -m e2e.render_dataset scenes/``.

The dataset goes to ``--out`` (default ``data/rendered``, where ``python -m e2e.train`` looks
for it).

For every mesh under the folder: slice it, render the four views of every navigable
cell once (view k faces the neighbour along action k; see ``renderers.offscreen``), and
sample ``--maps-per-scene`` rotated MxM crops that index into those views. A scene is
written to a hidden temporary folder and renamed when complete, so a killed run never
leaves a half-written scene, and a rerun skips the finished ones. ``--shard i/n`` takes
every n-th scene (sorted by path) starting at i, to split scenes over machines; ``--only``
renders the named scenes alone, each with the seed it has in the whole folder.

``--workers N`` processes render (default: one per core, at most four): scenes in parallel
where there are at least N to render, else one scene after another with each scene's views
files split over the N, so a lone scene uses every core too. Views are the same bytes
whatever N. A process that dies (killed for memory) ends the run with an error; a rerun
renders what is not finished.

Layout: ``DIR/<scene>/grid.npz`` (the slice and ``cells``, the navigable cells in view
order; with ``--only-crop-cells`` only those some crop uses), ``views_NNN.npz`` (``views``
uint8 (n, 4, S, S, 3) for up to ``--chunk`` cells), ``crops.npz`` (maps, goals, dist,
cell_index, window, rotation), ``scene.json``; and ``DIR/summary.json`` over all finished
scenes. Views are stored PNG-encoded by default (``--encoding png|jpeg|raw``; the layout of a
views file is in ``e2e.nav.views``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from e2e.nav.pool import AUTO_WORKERS, auto_workers, iter_jobs, pool_map
from e2e.nav.views import ENCODINGS, VIEW_DIRECTIONS, encode_views, finished_scenes
from fileio import atomic_write, save_npz
from renderers.settings import ViewSettings
from scenes.crops import sample_crops
from scenes.mesh import MESH_SUFFIXES, MeshFileError, floor_part, load_mesh
from scenes.slice import MIN_STOREY_CELLS, NoFloorError, floor_arg, slice_mesh, storey_name, storeys

#: Where the dataset goes by default, and where ``e2e.train`` reads it by default.
DEFAULT_OUT = "data/rendered"


FORMAT_VERSION = 4  # 4: light strengths recorded; 3: camera pitch recorded; 2: views
# encoded image by image (e2e.nav.views); 1: raw arrays


#: A folder below the one rendered that holds this file is not looked into: models that are
#: not scenes (scenes/furniture) and held-out scenes (scenes/test, scenes/unseen), which are
#: rendered by naming their folder. The file says what the folder is for.
SKIP_MARK = "SKIP.md"
#: A folder that holds this file is a split (scenes/train, scenes/val): its scenes render into
#: the same sub-folder of --out, with its settings ("maps_per_scene", "seed") where the flags
#: are not given.
SPLIT_FILE = "render.json"
SPLIT_KEYS = {"maps_per_scene": int, "seed": int}


def skipped_folders(root: str | Path) -> list[Path]:
    """The folders below ``root`` that discovery does not look into (``SKIP_MARK``)."""
    root = Path(root)
    if root.is_file():
        return []
    return sorted(p.parent for p in root.rglob(SKIP_MARK) if p.parent != root)


def find_meshes(root: str | Path) -> list[Path]:
    """Mesh files under a folder (or the file itself), sorted; one scene per file. A
    folder's OBJ/PLY copies of a GLB with the same stem are skipped, and so is every folder
    below ``root`` that holds a ``SKIP.md`` (``skipped_folders``)."""
    root = Path(root)
    if root.is_file():
        return [root]
    skip = skipped_folders(root)
    found = sorted(p for p in root.rglob("*") if p.suffix.lower() in MESH_SUFFIXES
                   and not any(p.is_relative_to(d) for d in skip))
    stems = {(p.parent, p.stem) for p in found if p.suffix.lower() in (".glb", ".gltf")}
    return [p for p in found if p.suffix.lower() in (".glb", ".gltf")
            or (p.parent, p.stem) not in stems]


def split_of(mesh: Path, root: Path) -> Path:
    """The split folder a mesh belongs to: its nearest folder (``root`` or below) holding a
    ``render.json``; ``root`` itself when none does."""
    if root.is_file():
        return root.parent if (root.parent / SPLIT_FILE).exists() else root
    for folder in mesh.parents:
        if (folder / SPLIT_FILE).exists():
            return folder
        if folder == root:
            break
    return root


def split_settings(folder: Path) -> dict:
    """A split's ``render.json``: ``maps_per_scene`` and ``seed``, checked."""
    path = folder / SPLIT_FILE
    if not path.exists():
        return {}
    try:
        settings = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a JSON object of render settings: {e}") from e
    if not isinstance(settings, dict) or set(settings) - set(SPLIT_KEYS) or not all(
            isinstance(v, SPLIT_KEYS[k]) and not isinstance(v, bool) and v >= 0
            for k, v in settings.items()):
        raise ValueError(f"{path}: expected an object with {' and '.join(SPLIT_KEYS)} "
                         f"(integers >= 0), got {settings}")
    return settings


def scene_name(path: Path, root: Path) -> str:
    """A scene's folder name: the mesh's path under ``root``, ``__`` for ``/``; a mesh named
    ``scene`` (the bundled layout, ``NAME/scene.glb``) takes its folder's name."""
    rel = path.relative_to(root) if root.is_dir() else Path(path.name)
    parts = rel.with_suffix("").parts
    if parts[-1] == "scene":
        parts = parts[:-1] or (path.parent.name,)
    return "__".join(parts)


def plan_scenes(root: Path, out: Path, meshes: list[Path],
                args: argparse.Namespace) -> list[tuple[Path, Path, argparse.Namespace, int]]:
    """Every scene to render: (mesh, its output folder, its split's settings, its crop seed).
    A split (a folder with ``render.json``) renders into the same sub-folder of ``out`` with
    its crops and seed where ``args`` leaves them ``None``; each scene's seed is drawn from its
    split's seed by its place in the split's sorted meshes."""
    splits: dict[Path, list[Path]] = {}  # split folder -> its meshes, sorted
    for mesh in meshes:
        splits.setdefault(split_of(mesh, root), []).append(mesh)
    scenes = []
    for split, group in splits.items():
        settings = split_settings(split)
        sargs = argparse.Namespace(**vars(args))
        sargs.maps_per_scene = args.maps_per_scene if args.maps_per_scene is not None \
            else settings.get("maps_per_scene", 500)
        sargs.seed = args.seed if args.seed is not None else settings.get("seed", 0)
        sout = out if split == root or root.is_file() else out / split.relative_to(root)
        seeds = np.random.SeedSequence(sargs.seed).generate_state(len(group))
        if len(splits) > 1 or split != root:
            print(f"{split}/: {len(group)} scene(s) into {sout}/ ({sargs.maps_per_scene} "
                  f"crops each, seed {sargs.seed})")
        base = split if split.is_dir() and not root.is_file() else root
        scenes += [(mesh, sout / scene_name(mesh, base), sargs, int(seed))
                   for mesh, seed in zip(group, seeds, strict=True)]
    return scenes


def scene_light(view: ViewSettings, jitter: float, seed: int) -> ViewSettings:
    """``view`` with its ambient and headlight strengths each scaled by a factor drawn
    log-uniformly in [1/jitter, jitter] from the scene's seed (``jitter`` 1: unchanged).
    The draw has its own stream, so a scene's crops do not depend on it."""
    if jitter < 1:
        raise ValueError(f"--light-jitter must be >= 1, got {jitter}")
    if jitter == 1:
        return view
    f = np.exp(np.random.default_rng([seed, 1]).uniform(-math.log(jitter), math.log(jitter), 2))
    return dataclasses.replace(view, ambient=float(view.ambient * f[0]),
                               light=float(view.light * f[1]))


def crop_cells(cells: np.ndarray, crops):
    """The navigable ``cells`` that some crop uses, in their order, and ``crops`` with its
    ``cell_index`` renumbered to index them (the same crops, maps and goals otherwise)."""
    used = np.unique(crops.cell_index[crops.cell_index >= 0])
    renumber = np.full(len(cells) + 1, -1, np.int32)  # the last entry maps -1 to -1
    renumber[used] = np.arange(len(used), dtype=np.int32)
    return cells[used], dataclasses.replace(crops, cell_index=renumber[crops.cell_index])


def render_scene(mesh_path: Path, out_dir: Path, args: argparse.Namespace, seed: int,
                 progress: bool = True, level: int = 0, mesh=None, grid=None,
                 building: str | None = None) -> dict:
    """Slice, render and crop one scene into ``out_dir`` (which must not exist yet): the
    floor ``level`` of the mesh (0 = the lowest; ``mesh`` and its slice ``grid`` when the
    caller has them already). ``building`` names the mesh's scene where it has several
    storeys (recorded, so that a split by scene can keep a building's storeys together)."""
    from tqdm import tqdm

    from renderers.offscreen import select_gl

    t0 = time.perf_counter()
    mesh = mesh if mesh is not None else load_mesh(mesh_path, up=args.up)
    parts = list(mesh.parts)
    assumed = args.assume_floor
    if grid is None:
        try:
            grid = slice_mesh(mesh, cell=args.cell, floor=level, assume_floor=assumed)
        except NoFloorError:  # walls and furniture only: stand at the mesh's lowest point
            assumed = float(mesh.bounds[0, 2])
            print(f"{mesh_path}: no floor found; assuming one at z = {assumed:.2f} (the "
                  f"mesh's lowest point){', drawn in the views' if args.draw_floor else ''} "
                  "(--assume-floor Z to choose)", flush=True)
            grid = slice_mesh(mesh, cell=args.cell, assume_floor=assumed)
    floor = "mesh"
    if assumed is not None:
        floor = f"assumed at z = {grid.floor_z:.3f}"
        if args.draw_floor:  # just under the assumed height: a real floor there still wins
            parts.append(floor_part(mesh.bounds, grid.floor_z - 0.002))
            floor += ", drawn"
    cells = np.argwhere(grid.navigable).astype(np.int32)
    rng = np.random.default_rng(seed)
    crops = sample_crops(grid.navigable, args.size, args.maps_per_scene, rng)
    if args.only_crop_cells:  # render only the cells some crop uses, renumbered in order
        cells, crops = crop_cells(cells, crops)
    tmp = out_dir.parent / f".{out_dir.name}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    save_npz(tmp / "grid.npz", {"navigable": grid.navigable, "obstacle": grid.obstacle,
                                "origin": np.array(grid.origin), "cell": np.float64(grid.cell),
                                "floor_z": np.float64(grid.floor_z), "cells": cells})
    view = scene_light(ViewSettings.from_args(args), args.light_jitter, seed)
    gl = select_gl(args.gl)
    starts = list(range(0, len(cells), args.chunk))
    bar = tqdm(total=len(cells), unit="cell", disable=not progress,
               desc=f"{out_dir.name} ({gl})", leave=False,
               mininterval=0.1 if sys.stderr.isatty() else 30)
    work = (parts, view, grid, cells, args, tmp)
    split = min(getattr(args, "split", 1), len(starts))
    if split > 1:  # the scene's views files over processes of their own
        for _, n in pool_map(_render_chunk, starts, split, work, init=_chunk_worker):
            bar.update(n)
    else:
        _chunk_worker(*work)
        try:
            for start in starts:
                _render_chunk(start, bar)
        finally:
            _close_chunk_worker()
    bar.close()
    save_npz(tmp / "crops.npz", {"maps": crops.maps, "goals": crops.goals, "dist": crops.dist,
                                 "cell_index": crops.cell_index, "window": crops.window,
                                 "rotation": crops.rotation})
    info = {"scene": out_dir.name, "mesh": str(mesh_path), "navigable_cells": int(len(cells)),
            "views": int(4 * len(cells)), "maps": int(len(crops.maps)), "size": args.size,
            **view.record(), "light_jitter": args.light_jitter, "cell": args.cell,
            "chunk": args.chunk, "renderer": f"pyrender/{gl}", "seed": seed,
            "encoding": args.encoding, "jpeg_quality": args.jpeg_quality,
            "only_crop_cells": bool(args.only_crop_cells), "floor": floor,
            "floor_z": grid.floor_z, "floor_level": level, "up": args.up,
            "building": building or out_dir.name, "seconds": time.perf_counter() - t0,
            "format_version": FORMAT_VERSION}
    (tmp / "scene.json").write_text(json.dumps(info, indent=2))
    tmp.rename(out_dir)
    return info


#: what this process renders views files of (``_chunk_worker``): the scene's parts, view
#: settings, slice, cells, arguments and temporary folder, and its renderer once made
_CHUNKS: dict = {}


def _chunk_worker(parts: list, view: ViewSettings, grid, cells: np.ndarray,
                  args: argparse.Namespace, tmp: Path) -> None:
    """Make this process the renderer of one scene's views files (``_render_chunk``): in a
    worker of the pool that splits a scene, or in the process that renders it alone."""
    _CHUNKS.clear()
    _CHUNKS.update(parts=parts, view=view, grid=grid, cells=cells, args=args, tmp=tmp)


def _render_chunk(start: int, bar=None) -> tuple[str, int]:
    """Render the views file of the cells from ``start`` (``--chunk`` of them) into the
    scene's temporary folder; the GL platform used and the number of cells."""
    from renderers.offscreen import ViewRenderer

    c = _CHUNKS
    view, grid, args = c["view"], c["grid"], c["args"]
    if "renderer" not in c:
        c["renderer"] = ViewRenderer(c["parts"], gl=args.gl, **view.renderer_options())
    renderer = c["renderer"]
    block = c["cells"][start: start + args.chunk]
    views = np.empty((len(block), 4, args.image_size, args.image_size, 3), np.uint8)
    for i, (r, col) in enumerate(block):
        pos = grid.cell_centre(r, col, view.camera_height)
        for k, d in enumerate(VIEW_DIRECTIONS):
            views[i, k] = renderer.render(pos, d, pitch=view.pitch)
        if bar is not None:
            bar.update(1)
    save_npz(c["tmp"] / f"views_{start // args.chunk:03d}.npz",
             encode_views(views, args.encoding, args.jpeg_quality))
    return renderer.gl, len(block)


def _close_chunk_worker() -> None:
    renderer = _CHUNKS.pop("renderer", None)
    if renderer is not None:
        renderer.close()
    _CHUNKS.clear()


def storey_seed(seed: int, level: int) -> int:
    """The crop seed of floor ``level`` of a scene whose seed is ``seed``: the lowest floor
    keeps the scene's own, so a one-storey mesh renders the same whatever ``--floor``."""
    return seed if level == 0 else int(np.random.SeedSequence([seed, level]).generate_state(1)[0])


def render_mesh(mesh_path: Path, out_dir: Path, args: argparse.Namespace, seed: int,
                progress: bool = True) -> list[tuple[str, dict | str]]:
    """Render a mesh as one scene (``out_dir``), or with ``--floor all`` each of its
    storeys as a scene of its own, ``<out_dir>_z<floor height>`` (those already rendered are
    skipped); (scene name, scene.json or 'skip') for each."""
    if args.floor != "all" or args.assume_floor is not None:
        level = 0 if args.floor == "all" else args.floor
        return [(out_dir.name, render_scene(mesh_path, out_dir, args, storey_seed(seed, level),
                                            progress, level))]
    mesh = load_mesh(mesh_path, up=args.up)
    try:
        found = storeys(mesh, args.cell, min_cells=args.min_floor_cells)
    except NoFloorError:
        found = []
    if len(found) <= 1:  # one storey (or none found: render_scene assumes a floor)
        return [(out_dir.name, render_scene(mesh_path, out_dir, args, seed, progress, 0,
                                            mesh, found[0][1] if found else None))]
    print(f"{mesh_path}: {len(found)} storeys, floors at z = "
          f"{', '.join(f'{s.floor_z:.2f}' for _, s in found)} m", flush=True)
    done = []
    for level, grid in found:
        d = out_dir.parent / storey_name(out_dir.name, grid)
        if (d / "scene.json").exists():
            done.append((d.name, "skip"))
            continue
        done.append((d.name, render_scene(mesh_path, d, args, storey_seed(seed, level),
                                          progress, level, mesh, grid, out_dir.name)))
    return done


def write_summary(out: Path) -> dict:
    scenes = [json.loads((d / "scene.json").read_text()) for d in finished_scenes(out)]
    summary = {
        "scenes": len(scenes),
        "navigable_cells": sum(s["navigable_cells"] for s in scenes),
        "views": sum(s["views"] for s in scenes),
        "maps": sum(s["maps"] for s in scenes),
        "image_size": sorted({s["image_size"] for s in scenes}),
        "renderer": sorted({s["renderer"] for s in scenes}),
        "seconds": sum(s["seconds"] for s in scenes),
        "per_scene": scenes,
    }
    if len(summary["image_size"]) == 1:
        summary["image_size"] = summary["image_size"][0]
    if len(summary["renderer"]) == 1:
        summary["renderer"] = summary["renderer"][0]
    atomic_write(out / "summary.json", lambda t: Path(t).write_text(json.dumps(summary,
                                                                              indent=2)))
    return summary


def _job(job: tuple) -> list[tuple[str, dict | str]]:
    import multiprocessing as mp

    mesh, out_dir, args, seed = job
    try:
        return render_mesh(mesh, out_dir, args, seed, progress=mp.parent_process() is None)
    except (MeshFileError, ValueError, RuntimeError) as e:
        for tmp in out_dir.parent.glob(f".{out_dir.name}*.tmp"):
            shutil.rmtree(tmp, ignore_errors=True)
        return [(out_dir.name, f"{mesh}: {e}" if str(mesh) not in str(e) else str(e))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m e2e.render_dataset", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenes", help="a folder of meshes (searched recursively) or one mesh")
    ap.add_argument("--out", default=DEFAULT_OUT, help=f"dataset folder ({DEFAULT_OUT})")
    ap.add_argument("--size", type=int, default=15, help="crop side M (15)")
    ap.add_argument("--maps-per-scene", type=int, default=None,
                    help="crops per scene (500, or the split's render.json)")
    ViewSettings.add_arguments(ap, ("image_size", "hfov", "camera_height", "pitch"))
    ap.add_argument("--cell", type=float, default=0.25, help="metres per cell (0.25)")
    ap.add_argument("--up", choices=("z", "y"), default="z", help="the meshes' up axis (z)")
    ap.add_argument("--assume-floor", type=float, default=None, metavar="Z",
                    help="floor height for meshes without a floor (default: found in the "
                    "mesh; where none is, the mesh's lowest point, said)")
    ap.add_argument("--floor", type=floor_arg, default="all", metavar="K|all",
                    help="which floor of each mesh: 'all' (default) renders every storey "
                    "of a building of several as its own scene, NAME_z<floor height>; K "
                    "the K-th floor level from the bottom (0 = the lowest)")
    ap.add_argument("--min-floor-cells", type=int, default=MIN_STOREY_CELLS, metavar="N",
                    help="with --floor all, a floor above the lowest is a storey when at "
                    f"least N of its cells are navigable ({MIN_STOREY_CELLS})")
    ap.add_argument("--draw-floor", action=argparse.BooleanOptionalAction, default=True,
                    help="where the floor is assumed, draw one in the views (a flat "
                    "rectangle under the whole mesh), as a mesh with a floor would show")
    ap.add_argument("--gl", choices=("auto", "egl", "osmesa"), default="auto")
    ap.add_argument("--workers", type=int, default=0, metavar="N",
                    help="processes that render: scenes in parallel where there are at least "
                    "N to render, else one scene after another, each scene's views files "
                    f"split over the N (default 0: one per core, at most {AUTO_WORKERS})")
    ap.add_argument("--shard", default="0/1", help="i/n: this machine's share of the scenes")
    ap.add_argument("--only", default="", metavar="NAME[,NAME...]",
                    help="render only these scenes (folder names), with the crop seeds they "
                    "get in a run over the whole folder (to render some scenes first)")
    ap.add_argument("--chunk", type=int, default=256, help="cells per views file (256)")
    ViewSettings.add_arguments(ap, ("cluster", "msaa", "shading", "ambient", "light"))
    ap.add_argument("--light-jitter", type=float, default=1.0, metavar="F",
                    help="vary the light per scene: ambient and headlight strengths each "
                         "times a factor log-uniform in [1/F, F], drawn from the scene's "
                         "seed (1 = the same light everywhere)")
    ap.add_argument("--encoding", choices=ENCODINGS, default="png",
                    help="how views are stored: png (lossless, default), jpeg, raw arrays")
    ap.add_argument("--jpeg-quality", type=int, default=90, help="with --encoding jpeg (90)")
    ap.add_argument("--only-crop-cells", action="store_true",
                    help="render only the cells the crops use (a quick look at a large "
                    "scene; the views of other cells are not in the dataset)")
    ap.add_argument("--seed", type=int, default=None,
                    help="crop seed (0, or the split's render.json)")
    args = ap.parse_args(argv)
    try:
        i, n = (int(x) for x in args.shard.split("/"))
        assert 0 <= i < n
    except (ValueError, AssertionError):
        ap.error(f"--shard must be i/n with 0 <= i < n, got {args.shard}")
    if args.light_jitter < 1:
        ap.error(f"--light-jitter must be >= 1, got {args.light_jitter}")
    root, out = Path(args.scenes), Path(args.out)
    if not root.exists():
        print(f"error: {root}: no such folder or mesh", file=sys.stderr)
        return 2
    meshes = find_meshes(root)
    for folder in skipped_folders(root):
        print(f"not looked into: {folder}/ ({SKIP_MARK} there says why; render it by name)")
    if not meshes:
        print(f"error: {root}: no {', '.join(MESH_SUFFIXES)} files found", file=sys.stderr)
        return 2
    try:
        scenes = plan_scenes(root, out, meshes, args)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    only = {name for name in args.only.split(",") if name}
    unknown = only - {d.name for _, d, _, _ in scenes}
    if unknown:
        print(f"error: --only: no scene {', '.join(sorted(unknown))} under {root}",
              file=sys.stderr)
        return 2
    jobs = []
    for k, (mesh, out_dir, sargs, seed) in enumerate(scenes):
        if k % n != i or (only and out_dir.name not in only):
            continue
        if (out_dir / "scene.json").exists():
            print(f"skip {out_dir.name}: already rendered")
            continue
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        jobs.append((mesh, out_dir, sargs, seed))
    failed = []
    if args.workers < 0:
        ap.error(f"--workers must be >= 0, got {args.workers}")
    workers = args.workers or auto_workers()
    # fewer scenes than processes: one scene at a time, its views files split over them
    args.split = workers if len(jobs) < workers else 1
    for job in jobs:
        job[2].split = args.split
    if jobs:
        how = (f"{min(workers, len(jobs))} at a time" if args.split == 1 and workers > 1
               else f"each over {workers} processes" if args.split > 1 else "one process")
        print(f"rendering {len(jobs)} scene(s) into {out}/, {how} (a rerun skips finished "
              "scenes)", flush=True)
    try:
        for k, results in enumerate(iter_jobs(_job, jobs, workers if args.split == 1 else 1),
                                    1):
            for name, res in results:
                if res == "skip":
                    print(f"[{k}/{len(jobs)}] skip {name}: already rendered", flush=True)
                elif isinstance(res, str):
                    failed.append(res)
                    print(f"[{k}/{len(jobs)}] error: {res}", file=sys.stderr, flush=True)
                else:
                    print(f"[{k}/{len(jobs)}] {name}: {res['navigable_cells']} cells, "
                          f"{res['views']} views, {res['maps']} maps in "
                          f"{res['seconds']:.1f} s ({res['renderer']})", flush=True)
    except RuntimeError as e:  # the pool of scenes broke: the scenes finished stay
        failed.append(str(e))
        print(f"error: {e}", file=sys.stderr, flush=True)
    outs = sorted({d.parent for _, d, _, _ in scenes})
    total = 0
    for folder in outs:
        summary = write_summary(folder)
        total += summary["scenes"]
        print(f"{folder}/summary.json: {summary['scenes']} scenes, {summary['views']} views, "
              f"{summary['maps']} maps")
    if failed:
        print(f"{len(failed)} scene(s) failed")
    if total:
        data = "" if Path(args.out) == Path(DEFAULT_OUT) else f" --data {out}"
        print(f"the dataset is in {out}/; next, train a mapper on it through the frozen "
              f"shipped SPT:\n  python -m e2e.train --planner spt --freeze{data}")
    return 1 if failed else 0  # the other scenes are rendered all the same


if __name__ == "__main__":
    sys.exit(main())

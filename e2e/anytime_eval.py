"""Anytime navigation on scene meshes: ``python -m e2e.anytime_eval``.

    python -m e2e.anytime_eval --scenes DIR --episodes 34 --planner spt gppn vin fmm --seed 0 \\
        --json runs/anytime/anytime.json

With no flags: the bundled scenes no planner was trained on (bookstore, cafe,
clearpath_office), 34 episodes each, every planner, results under ``runs/anytime/``. The agent,
its observation, moves, controller, budget and success rule are in :mod:`e2e.anytime.agent`.

Planners: ``spt``, ``gppn``, ``vin`` (learned, size M, in the M x M window on the partial map;
checkpoints ``--checkpoint-pattern``, default ``checkpoints/{name}_nav15_fmm``, the planners
trained on Fast Marching distances), ``fmm-window`` (exact Fast Marching in the same window:
what a perfect planner of size M does with the same information), ``fmm`` (exact Fast
Marching on the whole partial map, unknown as free: the classical planner) and ``fmm-true``
(on the whole true map: the upper bound). The episodes (start, goal, geodesic distance) are
drawn once from ``--seed`` and kept in ``--episodes-file``, so every planner runs the same
ones; each planner's results are kept too, and a rerun skips planners already done.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from e2e.anytime.agent import (
    BUDGET,
    GEODESIC,
    REACH,
    SENSE_RADIUS,
    SUCCESS_RADIUS,
    AnytimeScene,
    DepthObserver,
    Result,
    RGBObserver,
    load_scene,
    run_episode,
    sample_episodes,
    spl,
)
from fileio import atomic_write
from planners.allocator import keep_freed_memory
from planners.checkpoints import locate
from planners.exact import fmm_distance
from planners.windowed import WindowedPlanner

LEARNED = ("spt", "gppn", "vin")
#: The checkout, where the bundled ``scenes/`` are.
CHECKOUT = Path(__file__).resolve().parents[1]
DEFAULT_SCENES = ("scenes/test/bookstore", "scenes/test/cafe", "scenes/unseen/clearpath_office")
WINDOW = 15  # M of the exact window planner (the shipped learned planners' size)
#: ``--observe rgb``'s defaults (experiments/anytime_rgb_choice.sh, on scenes/val)
RGB_MAX_RANGE = 0.5
RGB_MIN_POINTS = 4


def scene_meshes(paths: list[str]) -> list[Path]:
    """Scene meshes: mesh files, folders holding ``scene.glb`` (the bundled scenes) or one
    ``.glb`` (``../shared/data/meshes/<name>/<name>.glb``), or folders of such folders."""
    out: list[Path] = []
    for p in map(Path, paths):
        if not p.exists() and not p.is_absolute() and (CHECKOUT / p).exists():
            p = CHECKOUT / p  # the bundled scenes/, from any working folder
        if p.is_file():
            out.append(p)
        elif (p / "scene.glb").exists():
            out.append(p / "scene.glb")
        elif p.is_dir():
            found = sorted(p.glob("*.glb")) or sorted(
                q / "scene.glb" if (q / "scene.glb").exists() else q / f"{q.name}.glb"
                for q in p.iterdir() if q.is_dir())
            found = [f for f in found if f.exists()]
            if not found:
                raise ValueError(f"{p}: no .glb mesh in it or its sub-folders")
            out += found
        else:
            raise ValueError(f"{p}: no such scene folder or mesh")
    return out


#: The exact planners: (plans in the study's window, else the whole map; plans on the true
#: map; kind).
EXACT_SETTINGS = {
    "fmm-window": (True, False, "exact, {m}x{m} window"),
    "fmm": (False, False, "exact, whole partial map"),
    "fmm-true": (False, True, "exact, whole true map"),
}


def default_pattern(window: int) -> str:
    """The learned planners trained on Fast Marching distances at ``window``:
    ``checkpoints/{name}_nav15_fmm`` and so on (``scripts/train_fmm.sh``; at 30 the queue's
    ``spt_nav30_fmm``, ``scripts/large_maps.py``)."""
    return f"checkpoints/{{name}}_nav{window}_fmm"


PLANNERS = LEARNED + tuple(EXACT_SETTINGS)


def make_planner(name: str, pattern: str, window: int = WINDOW, symmetries: int = 1
                 ) -> tuple[WindowedPlanner, bool, dict]:
    """A planner of the study: (windowed planner, plans on the true map, provenance); the
    window is ``window`` x ``window`` cells, and a learned planner must be of that size; it
    is averaged over ``symmetries`` symmetries of the square (``planners.symmetry``)."""
    if name in EXACT_SETTINGS:
        windowed, full, kind = EXACT_SETTINGS[name]
        return (WindowedPlanner(fmm_distance, window if windowed else None), full,
                {"kind": kind.format(m=window)})
    from planners.plan import learned_distance

    checkpoint = locate(pattern.format(name=name))  # checkpoints/... : the shipped folder's
    if not checkpoint.with_suffix(".safetensors").exists():
        raise ValueError(f"{checkpoint}.safetensors: no such checkpoint (train it as the "
                         "README says, or pass --checkpoint-pattern, e.g. "
                         "'checkpoints/{name}_nav15' for the action-distance planners)")
    distance, m = learned_distance(name, checkpoint, symmetries=symmetries)
    if m != window:
        raise ValueError(f"{checkpoint}: a {m}x{m} planner, but the window is {window}x{window} "
                         f"(--window {m}, or a checkpoint of size {window})")
    kind = f"learned, {m}x{m} window" + (f", mean of {symmetries} symmetries"
                                         if symmetries > 1 else "")
    return WindowedPlanner(distance, m), False, {"kind": kind, "checkpoint": str(checkpoint),
                                                 "symmetries": symmetries}


def episodes_for(scenes: list[AnytimeScene], n: int, seed: int, path: Path) -> list[dict]:
    """The study's episodes: read from ``path`` when it holds the same request, else drawn
    (scene k from seed [seed, k]) and written there."""
    request = {"scenes": [s.name for s in scenes], "per_scene": n, "seed": seed,
               "geodesic": list(GEODESIC)}
    if path.exists():
        saved = json.loads(path.read_text())
        if saved.get("request") == request:
            return saved["episodes"]
    episodes = []
    for k, s in enumerate(scenes):
        episodes += sample_episodes(s, n, np.random.default_rng([seed, k]))
    atomic_write(path, lambda t: Path(t).write_text(json.dumps(
        {"request": request, "episodes": episodes}, indent=1)))
    return episodes


def summarise(results: list[Result], episodes: list[dict]) -> dict:
    decisions = sum(r.decisions for r in results)
    return {"success": float(np.mean([r.success for r in results])),
            "spl": spl(results, episodes), "episodes": len(results),
            "decisions": float(np.mean([r.decisions for r in results])),
            "path_length": float(np.mean([r.path_length for r in results])),
            "ms_per_decision": 1000 * sum(r.seconds for r in results) / max(decisions, 1)}


@functools.cache
def depth_network(path: str):
    """``RGBObserver``'s ``depth_of`` from a depth checkpoint (``e2e.nav.depth``): the views
    resized to the network's input as the datasets' loader does, then its predicted depth;
    and its record. Loaded once a process (every planner and the GIF share it)."""
    import torch

    from e2e.nav.dataset import resize_views
    from e2e.nav.depth import load_depthnet

    net, info = load_depthnet(path)
    net.eval()

    def depth_of(images: np.ndarray) -> np.ndarray:
        views = resize_views(images, net.cfg.image_size)
        with torch.no_grad():
            return net.predict(torch.from_numpy(views), bf16=False).numpy()

    return depth_of, {"depth_checkpoint": str(path), "depth_validation": info.get("validation")}


@functools.cache
def view_mapper(path: str):
    """``RGBObserver``'s ``ahead_of`` from a navigation mapper checkpoint (``e2e.train``):
    the four views resized to the mapper's input as the datasets' loader does, then the
    obstacle probability of the cell each faces (at the checkpoint's threshold; the nearest
    cell's for a mapper of longer reach); and its record. Loaded once a process."""
    import torch

    from e2e.model import load_e2e
    from e2e.nav.dataset import resize_views
    from planners.checkpoints import weights_sha256

    mapper, _, _ = load_e2e(path, kind="e2e_nav")
    mapper.eval()

    def ahead_of(images: np.ndarray) -> np.ndarray:
        views = torch.from_numpy(resize_views(images, mapper.cfg.image_size))
        with torch.no_grad():
            logits = mapper.encode(views).reshape(len(views), -1)[:, 0]
        return torch.sigmoid(logits).numpy()

    return ahead_of, {"mapper_checkpoint": str(path), "mapper_sha256": weights_sha256(path)}


def make_observer(observe: str, scene: AnytimeScene, rgb: dict | None = None):
    """The observer of ``--observe`` for a scene (None: the oracle, run_episode's default);
    ``rgb``: ``rgb_settings``'s, for ``--observe rgb``."""
    if observe == "depth":
        return DepthObserver(scene)
    if observe == "rgb":
        how = rgb.get("observer", "depth")
        return RGBObserver(
            scene, None if how == "mapper" else depth_network(rgb["depth_checkpoint"])[0],
            max_range=rgb["max_range"], min_points=rgb["min_points"],
            ahead_of=None if how == "depth" else view_mapper(rgb["mapper_checkpoint"])[0])
    if observe == "none":
        return Blind(scene)
    return None


class Blind:
    """``--observe none``: nothing sensed; the agent learns of an obstacle only by bumping
    into it (the controller marks the cell): the row every sensor must beat."""

    def __init__(self, scene: AnytimeScene) -> None:
        self.scene = scene

    def __call__(self, known: np.ndarray, pos: np.ndarray) -> None:
        return None

    def close(self) -> None:
        return None


def run_planner(name: str, scenes: dict[str, AnytimeScene], episodes: list[dict],
                pattern: str, budget: int, observe: str = "oracle", progress: bool = True,
                rgb: dict | None = None, window: int = WINDOW, symmetries: int = 1
                ) -> tuple[dict, list[Result]]:
    from tqdm import tqdm

    planner, full, info = make_planner(name, pattern, window, symmetries)
    results, observer = [], None  # depth / rgb: one renderer at a time, the current scene's
    try:
        for e in tqdm(episodes, desc=name, unit="episode", disable=not progress):
            scene = scenes[e["scene"]]
            if observe != "oracle" and not full and (observer is None or
                                                    observer.scene is not scene):
                if observer is not None:
                    observer.close()
                observer = make_observer(observe, scene, rgb)
            results.append(run_episode(scene, e, planner, full, budget,
                                       observe=None if full else observer)[0])
    finally:
        if observer is not None:
            observer.close()
    out = {**summarise(results, episodes), **info, "by_scene": {}}
    for s in scenes:
        pick = [i for i, e in enumerate(episodes) if e["scene"] == s]
        out["by_scene"][s] = summarise([results[i] for i in pick], [episodes[i] for i in pick])
    out["results"] = [{"success": r.success, "decisions": r.decisions,
                       "path_length": round(r.path_length, 4), "reason": r.reason,
                       "path": np.round(r.path, 3).tolist()} for r in results]
    return out, results


def plot_trajectories(scenes: dict[str, AnytimeScene], episodes: list[dict],
                      runs: dict[str, dict], out: Path, per_scene: int = 1) -> None:
    """Top-down paths of the same episodes, one row per episode (per scene the first one
    that some planner failed), one column per planner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(runs)
    rows = []
    for s in scenes:  # per scene, the first episodes some planner failed, else the first
        mine = [j for j, e in enumerate(episodes) if e["scene"] == s]
        failed = [j for j in mine if not all(runs[n]["results"][j]["success"] for n in names)]
        rows += (failed + [j for j in mine if j not in failed])[:per_scene]
    fig, axes = plt.subplots(len(rows), len(names), squeeze=False,
                             figsize=(2.6 * len(names), 2.6 * len(rows)))
    for r, i in enumerate(rows):
        e = episodes[i]
        s = scenes[e["scene"]]
        c = s.coarse
        h, w = c.navigable.shape
        extent = (c.origin[0], c.origin[0] + w * c.cell, c.origin[1], c.origin[1] + h * c.cell)
        for k, name in enumerate(names):
            ax = axes[r, k]
            ax.imshow(c.navigable, cmap="gray", vmin=-0.5, vmax=1, origin="lower",
                      extent=extent, interpolation="none")
            res = runs[name]["results"][i]
            p = np.array(res["path"])
            ax.plot(p[:, 0], p[:, 1], "-", color="orange", lw=1.2)
            ax.plot(*e["start"], "o", color="lime", ms=5)
            ax.plot(*e["goal"], "*", color="red", ms=9)
            ax.set_xticks([]), ax.set_yticks([])
            ax.set_title(f"{name}: {'ok' if res['success'] else 'fail'} "
                         f"{res['path_length']:.1f} m", fontsize=8)
            if k == 0:
                ax.set_ylabel(f"{e['scene']} ({e['geodesic']:.1f} m)", fontsize=8)
    fig.tight_layout()
    atomic_write(out, lambda t: fig.savefig(t, dpi=90, format="png"))
    plt.close(fig)


def write_gif(scene: AnytimeScene, episode: dict, planner: WindowedPlanner, out: Path,
              budget: int, observe=None) -> Result:
    """An animated GIF of one episode: the partial map growing, the window, each target;
    ``observe``: the observer (default the oracle)."""
    import cv2
    from PIL import Image

    result, frames = run_episode(scene, episode, planner, False, budget, keep_frames=True,
                                 observe=observe)
    c = scene.coarse
    scale = max(2, 360 // max(c.navigable.shape))
    goal = scene.cell(np.array(episode["goal"]))
    images = []
    for f in frames:
        known = f["known"]
        img = np.full((*known.shape, 3), 128, np.uint8)  # unknown grey
        img[known == 0] = (235, 235, 235)
        img[known == 1] = (40, 40, 40)
        img = np.flipud(img)  # north up
        img = cv2.resize(img, (img.shape[1] * scale, img.shape[0] * scale),
                         interpolation=cv2.INTER_NEAREST)
        h = known.shape[0]

        def px(cell, h=h):
            return (int((cell[1] + 0.5) * scale), int((h - 1 - cell[0] + 0.5) * scale))

        if f["m"]:
            r0, c0 = f["top_left"]
            m = f["m"]
            cv2.rectangle(img, (c0 * scale, (h - r0 - m) * scale),
                          ((c0 + m) * scale, (h - r0) * scale), (60, 120, 255), 1)
        agent = scene.cell(f["pos"])
        cv2.line(img, px(agent), px(f["target"]), (255, 150, 0), 1)
        cv2.circle(img, px(agent), max(2, scale), (0, 170, 0), -1)
        cv2.drawMarker(img, px(goal), (220, 0, 0), cv2.MARKER_STAR, 3 * scale, 1)
        images.append(Image.fromarray(img))
    if images:
        def save(tmp):
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=250, loop=0)
        atomic_write(out, save)
    return result


def episodes_hash(episodes: list[dict]) -> str:
    return hashlib.sha256(json.dumps(episodes, sort_keys=True).encode()).hexdigest()[:16]


def planner_run(name: str, args: argparse.Namespace, scenes: dict, episodes: list[dict],
                key: str, out_dir: Path) -> dict:
    """One planner's result on the episodes: read back from OUT_DIR/results/NAME.json when
    that was written for the same episodes, budget, checkpoints and observation, else run."""
    cache = out_dir / "results" / f"{name}.json"
    rgb = rgb_settings(args)
    symmetries = args.symmetries if name in LEARNED else 1
    if cache.exists():
        saved = json.loads(cache.read_text())
        if saved.get("episodes_hash") == key and saved.get("budget") == args.budget and \
                saved.get("checkpoint_pattern") == args.checkpoint_pattern and \
                saved.get("observe", "oracle") == args.observe and saved.get("rgb") == rgb \
                and saved.get("window", WINDOW) == args.window and \
                saved.get("symmetries", 1) == symmetries:
            return saved["result"]
    res, _ = run_planner(name, scenes, episodes, args.checkpoint_pattern, args.budget,
                         args.observe, rgb=rgb, window=args.window, symmetries=symmetries)
    if rgb is not None:
        res["rgb"] = {**rgb, **depth_network(rgb["depth_checkpoint"])[1]}
        if rgb.get("observer", "depth") != "depth":
            res["rgb"].update(view_mapper(rgb["mapper_checkpoint"])[1])
    atomic_write(cache, lambda t: Path(t).write_text(json.dumps(
        {"episodes_hash": key, "budget": args.budget, "observe": args.observe,
         "checkpoint_pattern": args.checkpoint_pattern, "rgb": rgb, "window": args.window,
         **({"symmetries": symmetries} if symmetries > 1 else {}), "result": res})))
    print(f"{name}: success {res['success']:.3f}, spl {res['spl']:.3f}, "
          f"{res['decisions']:.1f} decisions, {res['ms_per_decision']:.2f} ms/decision")
    return res


def rgb_settings(args: argparse.Namespace) -> dict | None:
    """The settings of ``--observe rgb`` (None for another observation): what a cached
    result must share."""
    if args.observe != "rgb":
        return None
    out = {"depth_checkpoint": args.depth_checkpoint, "max_range": args.rgb_max_range,
           "min_points": args.rgb_min_points}
    if args.rgb_observer != "depth":  # the depth-only records before the option read the same
        out.update(observer=args.rgb_observer, mapper_checkpoint=args.mapper_checkpoint)
    return out


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="python -m e2e.anytime_eval", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=list(DEFAULT_SCENES),
                    help="scene folders (with scene.glb), folders of them, or meshes")
    ap.add_argument("--episodes", type=int, default=34, help="episodes per scene")
    ap.add_argument("--planner", nargs="+", choices=PLANNERS, default=list(PLANNERS))
    ap.add_argument("--window", type=int, default=WINDOW,
                    help="the window's side in cells, for fmm-window and the learned planners "
                    f"(their size; default {WINDOW}, the shipped planners'; 30: the queue's "
                    "spt_nav30_fmm)")
    ap.add_argument("--checkpoint-pattern", default=None,
                    help="learned planners' checkpoints ({name}: spt, gppn, vin; default "
                    "checkpoints/{name}_nav<WINDOW>_fmm)")
    ap.add_argument("--symmetries", type=int, choices=(1, 2, 4, 8), default=1,
                    help="the learned planners averaged over this many symmetries of the "
                    "square, each decision (planners.symmetry; 1: the planner alone)")
    ap.add_argument("--budget", type=int, default=BUDGET, help="decisions per episode")
    ap.add_argument("--observe", choices=("oracle", "depth", "rgb", "none"), default="oracle",
                    help="oracle: the true map in line of sight within 3 m; depth: four "
                    "rendered depth images back-projected with open3d; rgb: four RGB views, "
                    "their depth predicted by --depth-checkpoint, back-projected likewise "
                    "(e2e.anytime.agent); none: nothing sensed, only the bump sensor")
    ap.add_argument("--depth-checkpoint", default="checkpoints/depth_nav64",
                    help="--observe rgb: the depth network (e2e.nav.depth)")
    ap.add_argument("--rgb-max-range", type=float, default=RGB_MAX_RANGE,
                    help="--observe rgb: predicted depth used up to this many metres along "
                    f"the camera axis ({RGB_MAX_RANGE}, chosen on the validation scenes)")
    ap.add_argument("--rgb-min-points", type=int, default=RGB_MIN_POINTS,
                    help="--observe rgb: band points (2.5 cm voxels) that make a cell an "
                    f"obstacle ({RGB_MIN_POINTS}, chosen on the validation scenes)")
    ap.add_argument("--rgb-observer", choices=("depth", "mapper", "both"), default="depth",
                    help="--observe rgb: what turns the views into the map: depth (the depth "
                    "network's points, back-projected), mapper (the navigation mapper's call "
                    "of the cell each view faces: the agent's four neighbours) or both")
    ap.add_argument("--mapper-checkpoint", default="checkpoints/e2e_spt_nav15",
                    help="--rgb-observer mapper / both: the navigation mapper (e2e.train)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out-dir", default="runs/anytime",
                    help="episodes, per-planner results, slices, plots")
    ap.add_argument("--episodes-file", default=None, help="default OUT_DIR/episodes.json")
    ap.add_argument("--json", default=None, help="default OUT_DIR/anytime.json")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--gif", action=argparse.BooleanOptionalAction, default=True,
                    help="an animated GIF (the --observe observation) of the first learned "
                    "planner's longest success among the first 20 episodes")
    args = ap.parse_args(argv)
    if args.window < 3:
        ap.error(f"--window {args.window}: a window has at least 3 cells a side")
    if args.rgb_observer != "depth" and args.observe != "rgb":
        ap.error(f"--rgb-observer {args.rgb_observer} is for --observe rgb")
    if args.checkpoint_pattern is None:
        args.checkpoint_pattern = default_pattern(args.window)
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    keep_freed_memory()
    out_dir = Path(args.out_dir)
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    try:
        meshes = scene_meshes(args.scenes)
        for name in args.planner:  # refuse a missing checkpoint before any work
            if name in LEARNED:
                make_planner(name, args.checkpoint_pattern, args.window, args.symmetries)
        if args.observe == "rgb" and args.rgb_observer != "depth":
            view_mapper(args.mapper_checkpoint)
        t0 = time.perf_counter()
        scenes = {}
        for mesh in meshes:
            s = load_scene(mesh, out_dir / "slices")
            scenes[s.name] = s
        episodes = episodes_for(list(scenes.values()), args.episodes, args.seed,
                                Path(args.episodes_file or out_dir / "episodes.json"))
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    key = episodes_hash(episodes)
    runs = {name: planner_run(name, args, scenes, episodes, key, out_dir)
            for name in args.planner}
    plot_trajectories(scenes, episodes, runs, out_dir / "trajectories.png")
    gif = next((n for n in args.planner if n in LEARNED), None)
    if args.gif and gif:  # the planner's longest success among the first 20 episodes
        planner, _, _ = make_planner(gif, args.checkpoint_pattern, args.window)
        res = runs[gif]["results"][:20]
        i = max(range(len(res)), key=lambda j: (res[j]["success"], res[j]["decisions"]))
        scene = scenes[episodes[i]["scene"]]
        observer = make_observer(args.observe, scene, rgb_settings(args))
        name = f"{gif}_episode.gif" if args.observe == "oracle" else \
            f"{gif}_{args.observe}_episode.gif"
        try:
            write_gif(scene, episodes[i], planner, out_dir / name, args.budget, observer)
        finally:
            if observer is not None:
                observer.close()
    report = {
        "episodes": episodes, "episodes_hash": key, "seed": args.seed, "budget": args.budget,
        "observe": args.observe, "rgb": rgb_settings(args), "sense_radius_m": SENSE_RADIUS,
        "success_radius_m": SUCCESS_RADIUS,
        "reach": REACH, "moves": (2 * REACH + 1) ** 2 - 1, "geodesic_m": list(GEODESIC),
        "checkpoint_pattern": args.checkpoint_pattern, "window": args.window,
        "symmetries": args.symmetries,
        "planners": {n: {k: v for k, v in r.items() if k != "results"} for n, r in runs.items()},
        "by_scene": {s: {n: r["by_scene"][s] for n, r in runs.items()} for s in scenes},
        "seconds": time.perf_counter() - t0,
    }
    path = Path(args.json or out_dir / "anytime.json")
    atomic_write(path, lambda t: Path(t).write_text(json.dumps(report, indent=1)))
    base = next((n for n in ("fmm-window", "fmm") if n in runs), None)
    print(f"{len(episodes)} episodes; ms per decision (observe + plan + choose)"
          + (f" and its ratio to {base}'s" if base else ""))
    for n, r in runs.items():
        ratio = f" ({r['ms_per_decision'] / runs[base]['ms_per_decision']:.2f}x)" if base else ""
        print(f"  {n:10s} success {r['success']:.3f}  spl {r['spl']:.3f}  decisions "
              f"{r['decisions']:6.1f}  {r['ms_per_decision']:7.2f} ms{ratio}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

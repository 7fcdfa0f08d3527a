"""Score an end-to-end model (or a baseline) on rendered crops or on a manipulation set.

    python -m e2e.evaluate --checkpoint checkpoints/e2e_spt_nav15 --data DIR --json OUT.json
    python -m e2e.evaluate --baseline oracle --planner spt --data DIR --json OUT.json
    python -m e2e.evaluate --baseline trivial --planner spt --data DIR --json OUT.json
    python -m e2e.evaluate --checkpoint checkpoints/e2e_spt_manip18 --data data/manip18_test.npz
    python -m e2e.evaluate --baseline oracle --planner spt --data data/manip18_test.npz
    python -m e2e.evaluate --checkpoint checkpoints/e2e_spt_manip18_polar \
        --data data/manip18_val.npz --max-maps 1000 --choose-views 1 1m 3m 6m

Manipulation (``--data`` a planner ``.npz`` with ``workspace``, see ``e2e.arm.mapper``): the fields
are ``map_accuracy`` over all M^2 configurations, ``plan_accuracy`` (wrap-around), ``mse``,
``maps``, ``cells``, ``ms_per_map``; baselines ``oracle`` (the true configuration space),
``free`` (every configuration free: what the planner does knowing only the goal) and
``geometric`` (classical, no learning: a configuration collides when a pixel under one of its
links is an obstacle pixel; it knows the arm, ``e2e.arm.mapper.geometric_maps``).
A manipulation mapper may average its prediction over symmetries of the workspace (turns
about the arm's base, mirror images; ``e2e.arm.mapper.ArmMapper.views``): ``--turns`` / ``--mirror``
override the checkpoint's setting, ``--choose-views`` picks it on the run's validation set.

Navigation:

Fields: ``map_accuracy`` (per crop, the fraction of its M^2 cells whose prediction, obstacle
iff p >= 0.5, matches the true map; averaged over crops), ``plan_accuracy`` (the paper's
action metric of the planner's distances from the predicted map against the true distances,
counted as ``planners.evaluate`` counts them, over all cells of all crops), ``mse``, ``maps``,
``cells``, ``ms_per_map`` (wall time per crop, decoding and encoding views included),
``map_accuracy_faced`` (over the cells some navigable cell of the crop faces: the ones a
mapper can see), on those cells ``obstacle_recall_faced`` and ``false_obstacle_rate_faced``
(free cells called obstacles, the errors that close paths), and ``by_scene``. Baselines:
``oracle``, the planner given the true map; ``trivial``, a cell is free when a navigable
cell of the crop faces it, else an obstacle (no learning); ``views``, free exactly where a
cell has views (the rendered crops have views at every navigable cell and nowhere else, so
this is the true map unless ``--keep-views P`` < 1 hides the views of the other cells; every
mapper is then given the same fraction, ``e2e.model.kept_cells``). A rendered folder whose view
settings (image size, cell, field of view, camera height, crop size) differ from the
checkpoint's training data is refused.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch

from e2e.arm.mapper import (
    ARM_BASELINES,
    ArmData,
    evaluate_arm,
    is_arm_data,
    predict_maps,
    score_maps,
)
from e2e.model import load_e2e, load_planner
from e2e.nav.dataset import RenderedDataError, RenderedScenes
from e2e.nav.mapper import UNSEEN, logit_shift, mapper_bf16
from e2e.nav.scoring import EncodedViews, evaluate_scenes, recorded_unseen, share_kept
from fileio import atomic_write
from planners.allocator import keep_freed_memory
from planners.checkpoints import CheckpointError, stem, weights_sha256
from planners.precision import use_bf16


def classical(args: argparse.Namespace) -> tuple:
    """The Classical baseline's mapper, planner, data and record (``e2e.nav.classical``)."""
    from e2e.nav.classical import ExactPlanner, classical_mapper

    mapper, size, record = classical_mapper(args.baseline == "classical",
                                            args.depth_checkpoint, args.depth_data,
                                            args.min_points, args.max_range)
    data = RenderedScenes(args.data, scenes=args.scenes, image_size=size, cache_gb=args.cache_gb)
    what = {"baseline": args.baseline, "planner": "exact BFS", **record}
    return mapper, ExactPlanner(), data, what


def run_arm(args: argparse.Namespace) -> dict:
    """A manipulation checkpoint or baseline on a manipulation planner dataset."""
    if args.baseline not in (None, *ARM_BASELINES):
        raise ValueError(f"--baseline {args.baseline} is for navigation; a manipulation set "
                         f"takes {', '.join(ARM_BASELINES)}")
    if getattr(args, "keep_views", 1.0) != 1.0:
        raise ValueError("--keep-views is for navigation: a manipulation set has no views")
    data = ArmData(args.data[0], args.max_maps)
    if args.checkpoint:
        mapper, planner, info = load_e2e(args.checkpoint, args.device, kind="e2e_manip")
        override(mapper, args)
        if (mapper.cfg.workspace, mapper.cfg.size) != (data.workspace_size, data.size):
            raise ValueError(f"{args.data[0]}: workspace {data.workspace_size} px, M = "
                             f"{data.size}; the checkpoint {args.checkpoint} takes "
                             f"{mapper.cfg.workspace} px, M = {mapper.cfg.size}")
        what = {"checkpoint": str(args.checkpoint),
                "checkpoint_sha256": weights_sha256(args.checkpoint), "planner": info["planner"],
                "mapper": info["mapper"], "supervision": info["training"]["supervision"]}
    else:
        planner, pinfo = load_planner(args.planner, args.planner_checkpoint, torus=True)
        planner = planner.to(args.device)
        mapper = args.baseline
        what = {"baseline": args.baseline, "planner": pinfo}
    t0 = time.perf_counter()
    out = evaluate_arm(mapper, planner, data, batch=args.batch_size, bf16=args.bf16,
                       progress=True)
    return {**out, **what, "data": data.summary(), "seconds": time.perf_counter() - t0,
            "threads": torch.get_num_threads(), "bf16": args.bf16,
            "binary": mapper.cfg.binary if args.checkpoint else True,
            **({"turns": mapper.cfg.turns, "mirror": mapper.cfg.mirror} if args.checkpoint
               else {})}


def run(args: argparse.Namespace) -> dict:
    if args.threads:
        torch.set_num_threads(args.threads)
    if getattr(args, "int8", None) is not None and (not args.checkpoint or is_arm_data(args.data)):
        raise ValueError("--int8 is for a navigation --checkpoint (the mapper's ResNet18 trunk)")
    if is_arm_data(args.data):
        return run_arm(args)
    if args.baseline in ARM_BASELINES and args.baseline != "oracle":
        raise ValueError(f"--baseline {args.baseline} is for manipulation sets; navigation "
                         "has trivial")
    if getattr(args, "turns", None) is not None:
        raise ValueError("--turns are the arm's test-time views: manipulation only")
    if args.checkpoint:
        mapper, planner, info = load_e2e(args.checkpoint, args.device, kind="e2e_nav")
        for key in ("binary", "mirror", "threshold"):
            if getattr(args, key, None) is not None:
                setattr(mapper.cfg, key, getattr(args, key))
        logit_shift(mapper.cfg.threshold)  # refuses a threshold outside (0, 1)
        int8 = None
        if getattr(args, "int8", None) is not None:
            from e2e.nav.quantize import load_int8, sidecar

            if args.device != "cpu":
                raise ValueError("--int8 runs on the CPU only")
            rec = load_int8(mapper, args.checkpoint, args.int8 or None)
            int8 = {"record": str(args.int8 or sidecar(args.checkpoint)),
                    "engine": rec["engine"], "calibration_views": rec["views"],
                    "calibration_scenes": rec["scenes"]}
            args.bf16 = False
        args.bf16 = mapper_bf16(args.bf16, mapper, torch.device(args.device))
        expect = dict(info["view_settings"])
        data = RenderedScenes(args.data, scenes=args.scenes, expect=expect,
                              image_size=mapper.cfg.image_size, cache_gb=args.cache_gb)
        what = {"checkpoint": str(args.checkpoint),
                "checkpoint_sha256": weights_sha256(args.checkpoint), "planner": info["planner"],
                "mapper": info["mapper"]}
        what["test_time"] = {"threshold": mapper.cfg.threshold, "mirror": mapper.cfg.mirror}
        what["int8"] = int8
        unseen, why = args.unseen, "--unseen"
        if unseen is None:
            unseen, why = recorded_unseen(info, args.keep_views)
        what["unseen_rule"] = {"rule": unseen or mapper.cfg.unseen, "from": why}
        if args.keep_views < 1:
            print(f"cells no kept view faces: {unseen or mapper.cfg.unseen} ({why})")
    elif args.baseline.startswith("classical"):
        mapper, planner, data, what = classical(args)
    else:
        planner, pinfo = load_planner(args.planner, args.planner_checkpoint)
        planner = planner.to(args.device)
        mapper = args.baseline
        data = RenderedScenes(args.data, scenes=args.scenes, cache_gb=args.cache_gb)
        what = {"baseline": args.baseline, "planner": pinfo}
    if not args.checkpoint:
        unseen = args.unseen
        what["unseen_rule"] = {"rule": unseen or "obstacle",
                               "from": "--unseen" if unseen else "the baselines' default"}
    t0 = time.perf_counter()
    out = evaluate_scenes(mapper, planner, data, args.max_maps, args.batch_size,
                          bf16=args.bf16, progress=True, unseen=unseen,
                          keep_views=args.keep_views, keep_seed=args.keep_seed)
    return {**out, **what, "data": data.summary(), "seconds": time.perf_counter() - t0,
            "keep_views": args.keep_views, "keep_seed": args.keep_seed,
            "threads": torch.get_num_threads(), "bf16": args.bf16, "unseen": args.unseen,
            "binary": mapper.cfg.binary if args.checkpoint else True}  # baselines: 0 / 1 maps


def choose_binary(args: argparse.Namespace) -> int:
    """Score the checkpoint on its validation set with soft and thresholded maps; write the
    rule with the better plan accuracy (soft on a tie) and both scores into its JSON."""
    path, info = own_validation(args, "--choose-binary")
    scores = {}
    for rule, binary in (("soft", False), ("binary", True)):
        args.binary = binary
        res = run(args)
        scores[rule] = {k: res[k] for k in ("map_accuracy", "plan_accuracy", "mse", "maps")}
        print(f"{rule}: map accuracy {res['map_accuracy']:.4f}, plan accuracy "
              f"{res['plan_accuracy']:.4f} on {res['maps']} validation maps")
    chosen = "binary" if scores["binary"]["plan_accuracy"] > scores["soft"]["plan_accuracy"] \
        else "soft"
    info["mapper"]["binary"] = chosen == "binary"
    info["binary_choice"] = {"data": args.data, **scores, "chosen": chosen}
    atomic_write(path, lambda t: Path(t).write_text(json.dumps(info, indent=2)))
    print(f"{path}: plans on the {'thresholded' if chosen == 'binary' else 'soft'} map")
    return 0


#: The settings ``--calibrate`` scores: these probability thresholds, each without and with
#: the mirror average; and its bound on the free cells called obstacles (faced cells).
THRESHOLDS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
MAX_FALSE_OBSTACLES = 0.01


def calibration_choice(scores: dict, trivial_map_accuracy: float) -> str:
    """The setting ``--calibrate`` keeps, by a rule fixed before any score: among those that
    call at most MAX_FALSE_OBSTACLES of the faced free cells obstacles and map better than
    the trivial map, the highest plan accuracy (on a tie the earlier listed; the trained
    setting, 0.5 without mirror, is listed first); where none qualifies, the trained one."""
    trained = "0.5 plain"
    ok = [k for k, r in scores.items() if r["false_obstacle_rate_faced"] <= MAX_FALSE_OBSTACLES
          and r["map_accuracy"] > trivial_map_accuracy]
    order = [trained] + [k for k in scores if k != trained]
    ranked = [k for k in order if k in ok]
    return max(ranked, key=lambda k: scores[k]["plan_accuracy"]) if ranked else trained


def calibrate(args: argparse.Namespace) -> int:
    """Choose a navigation checkpoint's test-time threshold and mirror averaging on its own
    validation set (``calibration_choice``): every view and its mirror image are encoded
    once, then each setting is scored from those logits; the choice and every score go
    into the checkpoint's JSON (``e2e.evaluate`` follows them from then on)."""
    # raw logits, shifted below
    path, info, mapper, planner, data = own_validation_mapper(args, "--calibrate",
                                                              threshold=0.5, mirror=False)
    trivial = evaluate_scenes("trivial", planner, data, args.max_maps, args.batch_size)
    cache: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}

    def logits(s: int, cells) -> tuple[torch.Tensor, torch.Tensor]:
        if s not in cache:  # the views' logits and their mirror images'
            images = torch.from_numpy(data.views(s, cells)).to(args.device).flatten(0, 1)
            cache[s] = (mapper.by_cell(mapper.encode(images, 256, args.bf16)),
                        mapper.by_cell(mapper.encode(images.flip(-2), 256, args.bf16)))
        return cache[s]

    with torch.no_grad():
        zero = mapper.zero_logit()
    scores = {}
    for mirror in (False, True):
        for t in THRESHOLDS:
            shift = logit_shift(t)

            def probs(s, cells, mirror=mirror, shift=shift):
                a, b = logits(s, cells)
                return (torch.sigmoid(((a + b) / 2 if mirror else a) - shift),
                        torch.sigmoid(zero - shift))

            res = evaluate_scenes(mapper, planner, data, args.max_maps, args.batch_size,
                                  progress=not cache, unseen=args.unseen, view_probs=probs)
            key = f"{t} {'mirror' if mirror else 'plain'}"
            scores[key] = {k: res[k] for k in (
                "map_accuracy", "plan_accuracy", "plan_accuracy_where_map_matters",
                "obstacle_recall_faced", "false_obstacle_rate_faced", "mse", "maps")}
            print(f"{key}: map {res['map_accuracy']:.4f}, plan {res['plan_accuracy']:.4f} "
                  f"(where the map matters {res['plan_accuracy_where_map_matters']:.4f}), "
                  f"faced: recall {res['obstacle_recall_faced']:.4f}, free called obstacle "
                  f"{res['false_obstacle_rate_faced']:.4f}", flush=True)
    chosen = calibration_choice(scores, trivial["map_accuracy"])
    t, how = chosen.split()
    info["mapper"].update(threshold=float(t), mirror=how == "mirror")
    info["calibration"] = {
        "data": args.data, "max_maps": args.max_maps, "scores": scores, "chosen": chosen,
        "trivial": {k: trivial[k] for k in ("map_accuracy", "plan_accuracy")},
        "rule": f"false obstacles (faced) <= {MAX_FALSE_OBSTACLES}, map accuracy above the "
                "trivial map's, then the highest plan accuracy; else 0.5 plain"}
    atomic_write(path, lambda tmp: Path(tmp).write_text(json.dumps(info, indent=2)))
    print(f"{path}: threshold {t}{', mirror-averaged' if how == 'mirror' else ''} (trivial "
          f"map: map {trivial['map_accuracy']:.4f}, plan {trivial['plan_accuracy']:.4f})")
    return 0


#: The shares of views kept that ``--choose-unseen`` decides for by default.
CHOOSE_SHARES = (0.25, 0.5, 0.75)


def unseen_choice(scores: dict, trained: str) -> str:
    """The rule ``--choose-unseen`` keeps for one share: the highest plan accuracy, the
    mapper's trained rule on a tie, then the order of ``UNSEEN``."""
    order = [trained] + [r for r in UNSEEN if r != trained]
    return max(order, key=lambda r: scores[r]["plan_accuracy"])


def choose_unseen(args: argparse.Namespace) -> int:
    """For each share P of views kept (``--choose-unseen P ...``), score a navigation
    checkpoint on its own validation set, views kept by ``--keep-seed``, under each rule for
    the cells no kept view faces (``UNSEEN``); record the best plan accuracy's rule per P
    (``unseen_choice``) and every score in its JSON: ``e2e.evaluate --keep-views P`` follows
    it from then on. Every view is encoded once for all shares and rules."""
    shares = args.choose_unseen or list(CHOOSE_SHARES)
    for p in shares:
        if not 0 < p < 1:
            raise ValueError(f"--choose-unseen {p}: a share of views kept in (0, 1) (all "
                             "views keep the mapper's trained rule)")
    path, info, mapper, planner, data = own_validation_mapper(args, "--choose-unseen")
    probs = EncodedViews(mapper, data, args.max_maps, bf16=args.bf16)
    scores, chosen = {}, {}
    for p in shares:
        key = share_kept(p)
        scores[key] = {}
        for rule in UNSEEN:
            res = evaluate_scenes(mapper, planner, data, args.max_maps, args.batch_size,
                                  progress=not probs.cache, unseen=rule, view_probs=probs,
                                  keep_views=p, keep_seed=args.keep_seed)
            scores[key][rule] = {k: res[k] for k in (
                "map_accuracy", "plan_accuracy", "plan_accuracy_where_map_matters",
                "cells_where_map_matters", "mse", "maps")}
            print(f"P = {key}, unseen {rule}: map {res['map_accuracy']:.4f}, plan "
                  f"{res['plan_accuracy']:.4f} (where the map matters "
                  f"{res['plan_accuracy_where_map_matters']:.4f})", flush=True)
        chosen[key] = unseen_choice(scores[key], mapper.cfg.unseen)
        print(f"P = {key}: {chosen[key]}")
    info["unseen_choice"] = {
        "data": args.data, "max_maps": args.max_maps, "keep_seed": args.keep_seed,
        "scores": scores, "chosen": chosen,
        "rule": "per share, the highest plan accuracy; on a tie the trained rule"}
    atomic_write(path, lambda t: Path(t).write_text(json.dumps(info, indent=2)))
    print(f"{path}: " + ", ".join(f"P = {k}: {v}" for k, v in chosen.items()))
    return 0


def share(text: str) -> float:
    """``--keep-views``'s type: a share in (0, 1]."""
    try:
        p = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not 0 < p <= 1:
        raise argparse.ArgumentTypeError(f"{text}: the share of views kept must be in (0, 1]")
    return p


def override(mapper, args: argparse.Namespace) -> None:
    """The command line's --binary / --turns / --mirror over the checkpoint's settings."""
    for key in ("binary", "turns", "mirror"):
        if getattr(args, key, None) is not None:
            setattr(mapper.cfg, key, getattr(args, key))
    mapper.views()  # refuses turns the encoder cannot take


def parse_views(spec: str) -> tuple[int, bool]:
    """``T`` (T turns) or ``Tm`` (each also mirrored) -> (turns, mirror)."""
    mirror = spec.endswith("m")
    try:
        turns = int(spec[:-1] if mirror else spec)
    except ValueError:
        raise ValueError(f"--choose-views {spec}: expected a number of turns, with m for "
                         "mirrored too (1, 1m, 6m)") from None
    return turns, mirror


def own_validation(args: argparse.Namespace, flag: str) -> tuple[Path, dict]:
    """The checkpoint's JSON path and record; refuses any --data but its validation set."""
    if not args.checkpoint:
        raise ValueError(f"{flag} needs --checkpoint")
    path = stem(args.checkpoint).with_suffix(".json")
    info = json.loads(path.read_text())
    val = info["training"]["val"]
    if [str(Path(d)) for d in args.data] != [str(Path(val))]:
        raise ValueError(f"{flag} decides on the run's validation set ({val}), not "
                         f"{' '.join(args.data)}")
    return path, info


def own_validation_mapper(args: argparse.Namespace, flag: str, **settings) -> tuple:
    """For a choice made on a navigation checkpoint's own validation set: its JSON path and
    record (``own_validation``), its mapper (``settings`` set on its config first) and
    planner, and the validation views at the mapper's size; bf16 kept where it is faster."""
    path, info = own_validation(args, flag)
    if args.threads:
        torch.set_num_threads(args.threads)
    mapper, planner, _ = load_e2e(args.checkpoint, args.device, kind="e2e_nav")
    for key, value in settings.items():
        setattr(mapper.cfg, key, value)
    args.bf16 = mapper_bf16(args.bf16, mapper, torch.device(args.device))
    data = RenderedScenes(args.data, scenes=args.scenes, expect=dict(info["view_settings"]),
                          image_size=mapper.cfg.image_size, cache_gb=args.cache_gb)
    return path, info, mapper, planner, data


def choose_views(args: argparse.Namespace) -> int:
    """Score a manipulation checkpoint on (the first --max-maps of) its validation set with
    each --choose-views setting, soft and thresholded; write the best plan accuracy's
    settings (the earlier listed, then soft, on a tie) and every score into its JSON."""
    path, info = own_validation(args, "--choose-views")
    if args.threads:
        torch.set_num_threads(args.threads)
    if not is_arm_data(args.data):
        raise ValueError("--choose-views is for manipulation checkpoints")
    mapper, planner, _ = load_e2e(args.checkpoint, args.device, kind="e2e_manip")
    data = ArmData(args.data[0], args.max_maps)
    scores, best = {}, None
    for spec in args.choose_views:
        mapper.cfg.turns, mapper.cfg.mirror = parse_views(spec)
        n_views = len(mapper.views())
        maps = predict_maps(mapper, data, len(data), args.batch_size, args.bf16, True,
                            args.device)
        for rule, binary in (("soft", False), ("binary", True)):
            res = score_maps(maps, planner, data, binary, args.batch_size)
            scores[f"{spec} {rule}"] = {**res, "views": n_views}
            print(f"{spec} ({n_views} views) {rule}: map accuracy {res['map_accuracy']:.4f}, "
                  f"plan accuracy {res['plan_accuracy']:.4f} on {res['maps']} maps")
            if best is None or res["plan_accuracy"] > scores[best]["plan_accuracy"]:
                best = f"{spec} {rule}"
    spec, rule = best.split()
    turns, mirror = parse_views(spec)
    info["mapper"].update(turns=turns, mirror=mirror, binary=rule == "binary")
    info["views_choice"] = {"data": args.data, "max_maps": len(data), "scores": scores,
                            "chosen": best}
    atomic_write(path, lambda t: Path(t).write_text(json.dumps(info, indent=2)))
    print(f"{path}: {turns} turns{', mirrored too' if mirror else ''}, plans on the "
          f"{'thresholded' if rule == 'binary' else 'soft'} map")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m e2e.evaluate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--checkpoint", help="an e2e.train checkpoint")
    what.add_argument("--baseline", choices=("oracle", "trivial", "views", "classical",
                                             "classical-rendered", "free", "geometric"))
    ap.add_argument("--planner", choices=("spt", "vin", "gppn"), default="spt",
                    help="with --baseline: the planner (checkpoints/<planner>_nav15, or "
                    "_manip18 on a manipulation set)")
    ap.add_argument("--planner-checkpoint", default=None)
    ap.add_argument("--depth-checkpoint", default=None,
                    help="--baseline classical: the depth network (e2e.nav.depth train)")
    ap.add_argument("--depth-data", default=None,
                    help="--baseline classical-rendered: rendered depth (e2e.nav.depth render)")
    ap.add_argument("--min-points", type=int, default=1024,
                    help="classical: band points that make a cell an obstacle (1024, chosen "
                    "on validation: experiments/select_classical.py)")
    ap.add_argument("--max-range", type=float, default=1.0,
                    help="classical: depth used up to this many metres (1.0, chosen likewise)")
    ap.add_argument("--data", required=True, nargs="+",
                    help="rendered folder(s), or one manipulation .npz")
    ap.add_argument("--scenes", nargs="*", default=None, help="only these scenes")
    ap.add_argument("--keep-views", type=share, default=1.0, metavar="P",
                    help="navigation: give every mapper the views of this share of the "
                    "navigable cells only, in (0, 1] (1 = all, the paper's protocol, where the "
                    "map can be read off where views exist: --baseline views); a checkpoint "
                    "takes the unseen rule its record chose for P (--choose-unseen)")
    ap.add_argument("--keep-seed", type=int, default=0,
                    help="the seed of which cells keep their views (--keep-views < 1)")
    ap.add_argument("--json", default=None, help="write the results here")
    ap.add_argument("--max-maps", type=int, default=0,
                    help="crops per scene; manipulation: the first N maps (0 = all)")
    ap.add_argument("--batch-size", type=int, default=64)
    ap.add_argument("--bf16", action="store_true", help="bf16 autocast for the mapper")
    ap.add_argument("--int8", nargs="?", const="", default=None, metavar="RECORD",
                    help="navigation --checkpoint: the mapper's trunk in int8 on the CPU, its "
                    "activation ranges from RECORD (default the checkpoint's NAME.int8.json, "
                    "made by e2e.nav.quantize); bf16 then does not apply")
    ap.add_argument("--unseen", choices=UNSEEN, default=None,
                    help="override the mapper's rule for cells no navigable neighbour faces")
    ap.add_argument("--binary", action=argparse.BooleanOptionalAction, default=None,
                    help="override the checkpoint's rule: plan on the map thresholded at 0.5 "
                    "(--binary) or on the probabilities (--no-binary)")
    ap.add_argument("--choose-binary", action="store_true",
                    help="with --checkpoint and its own validation set as --data: score the "
                    "soft and the thresholded map, and record the better plan accuracy's rule "
                    "in the checkpoint's JSON (e2e.evaluate follows it from then on)")
    ap.add_argument("--turns", type=int, default=None,
                    help="manipulation: override the checkpoint's test-time views: average over "
                    "this many evenly spaced turns of the workspace about the base (a divisor "
                    "of M for the polar encoder; 1 or 2 for the grid)")
    ap.add_argument("--mirror", action=argparse.BooleanOptionalAction, default=None,
                    help="override the checkpoint's test-time views: navigation, average each "
                    "view with its mirror image; manipulation, each turn also mirrored")
    ap.add_argument("--threshold", type=float, default=None,
                    help="navigation: override the checkpoint's obstacle threshold on a "
                    "view's probability (0.5 unless calibrated)")
    ap.add_argument("--calibrate", action="store_true",
                    help="with a navigation --checkpoint and its own validation set as --data: "
                    "score thresholds 0.3-0.9, each with and without the mirror average, and "
                    "record the choice (calibration_choice) in the checkpoint's JSON")
    ap.add_argument("--choose-unseen", nargs="*", type=share, default=None, metavar="P",
                    help="with a navigation --checkpoint and its own validation set as --data: "
                    "for each share P of views kept (default 0.25 0.5 0.75; cells drawn by "
                    "--keep-seed) score every unseen rule and record the best plan accuracy's "
                    "in the checkpoint's JSON")
    ap.add_argument("--choose-views", nargs="+", default=None, metavar="SPEC",
                    help="with a manipulation --checkpoint and its own validation set as "
                    "--data: score each setting (T turns, Tm mirrored too: 1 1m 3m 6m) soft "
                    "and thresholded on the first --max-maps maps, and record the best plan "
                    "accuracy's in the checkpoint's JSON")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--cache-gb", type=float, default=2.0)
    return ap


def summary(res: dict) -> str:
    """The result's lines for the terminal."""
    if "by_scene" not in res:  # manipulation
        return (f"map accuracy {res['map_accuracy']:.4f}, plan accuracy "
                f"{res['plan_accuracy']:.4f}, mse {res['mse']:.3f} on {res['maps']} maps "
                f"({res['ms_per_map']:.1f} ms/map)")
    lines = [f"map accuracy {res['map_accuracy']:.4f} (faced cells "
             f"{res['map_accuracy_faced']:.4f}), plan accuracy {res['plan_accuracy']:.4f}, "
             f"mse {res['mse']:.3f} on {res['maps']} crops ({res['ms_per_map']:.1f} ms/crop); "
             f"faced cells: obstacle recall {res['obstacle_recall_faced']:.4f}, free cells "
             f"called obstacles {res['false_obstacle_rate_faced']:.4f}"]
    lines += [f"  {name}: map {r['map_accuracy']:.4f}, plan {r['plan_accuracy']:.4f} "
              f"({r['maps']} crops)" for name, r in res["by_scene"].items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    keep_freed_memory()
    args.bf16 = use_bf16(args.bf16, torch.device(args.device).type)
    try:
        if args.choose_binary and args.choose_views:
            raise ValueError("--choose-views also chooses soft or thresholded: give it alone")
        if (args.calibrate + args.choose_binary + bool(args.choose_views)
                + (args.choose_unseen is not None)) > 1:
            raise ValueError("give one of --calibrate, --choose-binary, --choose-views, "
                             "--choose-unseen")
        if args.choose_unseen is not None:
            return choose_unseen(args)
        if args.calibrate:
            return calibrate(args)
        if args.choose_binary:
            return choose_binary(args)
        if args.choose_views:
            return choose_views(args)
        res = run(args)
    except (RenderedDataError, CheckpointError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(summary(res))
    if args.json:
        atomic_write(Path(args.json), lambda t: Path(t).write_text(json.dumps(res, indent=2)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

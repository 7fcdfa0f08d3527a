"""The partial-view benchmark: every row of the navigation table with only a share P of the
navigable cells' views given, where the views no longer give the map away.

    python -m e2e.partial_views --data data/e2e/test --keep-seed 1
    python -m e2e.partial_views --data data/e2e/unseen --keep-seed 1 --readme docs/e2e_navigation.md
    python -m e2e.partial_views --table results/e2e/partial/test_s1

In the paper's protocol (P = 1) a crop's views exist at every navigable cell and nowhere else,
so the map read off where the views are is the true map. With ``--keep P`` each navigable
cell keeps its views or not by a seeded draw of its own (``e2e.nav.scoring.kept_cells``, the
same cells for every row); the true map is unchanged. Rows:

- no learning, each under every rule in ``--rules`` for the cells no kept view faces
  (``obstacle``, ``free``): the trivial map (free where a kept view faces a cell), the views
  map (free exactly where a cell has views), Classical with the depth network
  (``--depth-checkpoint``) and on rendered depth (``--depth-data``, where given), the maps
  planned through the first mapper's planner (Classical: breadth-first search);
- each ``--mappers`` checkpoint through its own frozen planner, under every rule too, the one
  its record chose on validation for that P (``e2e.evaluate --choose-unseen``; the trained
  rule where it has none) marked: that is the mapper's row, what ``e2e.evaluate
  --keep-views P`` gives without flags;
- the true map through the first mapper's planner.

One ``e2e.evaluate``-style JSON a row, share and rule in ``--out/<split>_s<seed>/``
(``<row>_p<P>[_<rule>].json``); a rerun scores only what is missing, and a mapper's views are
encoded once for all shares. Then the tables (``--table DIR``, or ``--readme PAGE``, which
rewrites the page's ``<!-- partial_<split>:start -->`` ... ``:end -->`` and
``partial_<split>_scenes`` and ``partial_<split>_target`` markers): map / plan accuracy and
plan accuracy where the map matters (cells where exact planning on that share's trivial map
steps wrong) per share, pooled, and per scene at P = 0.5; and at P = 0.5, per scene, whether
each mapper that plans through the no-learning rows' planner is above the best of them in plan
accuracy and above the trivial map in map accuracy (``target_table``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch

from e2e.model import load_e2e, load_planner
from e2e.nav.dataset import RenderedDataError, RenderedScenes
from e2e.nav.mapper import mapper_bf16
from e2e.nav.scoring import EncodedViews, evaluate_scenes, recorded_unseen, share_kept
from fileio import atomic_write
from planners.checkpoints import CheckpointError, weights_sha256
from planners.report import rewrite_readme

#: The shares of views kept scored by default (1: the paper's protocol).
KEEPS = (1.0, 0.75, 0.5, 0.25)
RULES = ("obstacle", "free")
MAPPERS = ("checkpoints/e2e_spt_nav15", "checkpoints/e2e_gppn_nav15",
           "checkpoints/e2e_vin_nav15")
#: (row stem, label) of the rows that learn nothing, in table order
BASELINES = (("trivial", "Trivial map (free where a kept view faces a cell)"),
             ("views", "Where the views are (free exactly at cells with views)"),
             ("classical", "Classical (depth network -> map -> BFS)"),
             ("classical_rendered", "Classical on rendered depth (upper bound)"))


def tag(p: float) -> str:
    """A share's part of a file name: 1 -> p1, 0.5 -> p05, 0.25 -> p025."""
    return "p" + share_kept(p).replace(".", "")


def result_path(out: Path, row: str, p: float, rule: str | None = None) -> Path:
    return out / f"{row}_{tag(p)}{'_' + rule if rule else ''}.json"


def write(path: Path, res: dict) -> None:
    atomic_write(path, lambda t: Path(t).write_text(json.dumps(res, indent=2)))
    print(f"{path.name}: map {res['map_accuracy']:.4f}, plan {res['plan_accuracy']:.4f}, "
          f"where the map matters {res['plan_accuracy_where_map_matters']:.4f}", flush=True)


def score(mapper, planner, data, p: float, args, **kw) -> dict:
    t0 = time.perf_counter()
    res = evaluate_scenes(mapper, planner, data, args.max_maps, args.batch_size,
                          keep_views=p, keep_seed=args.keep_seed, **kw)
    return {**res, "keep_views": p, "keep_seed": args.keep_seed, "data": data.summary(),
            "seconds": time.perf_counter() - t0, "threads": torch.get_num_threads()}


def run(args: argparse.Namespace) -> Path:
    """Score every missing row of the benchmark; returns the results folder."""
    out = Path(args.out) / f"{args.split or Path(args.data).name}_s{args.keep_seed}"
    out.mkdir(parents=True, exist_ok=True)
    if args.threads:
        torch.set_num_threads(args.threads)
    mappers = [load_e2e(ck, args.device, kind="e2e_nav") + (ck,) for ck in args.mappers]
    if not mappers and not args.planner_checkpoint:
        raise ValueError("give --mappers or --planner-checkpoint (the baselines' planner)")
    through = args.planner_checkpoint or mappers[0][2]["planner"]["checkpoint"]
    planner, pinfo = load_planner("spt", through)
    planner = planner.to(args.device)
    plain = RenderedScenes(args.data, cache_gb=args.cache_gb)
    classical = [stem for stem, given in (("classical", args.depth_checkpoint),
                                          ("classical_rendered", args.depth_data)) if given]
    for p in args.keep:
        for rule in args.rules:
            for row in ("trivial", "views"):
                f = result_path(out, row, p, rule)
                if not f.exists():
                    write(f, {**score(row, planner, plain, p, args, unseen=rule),
                              "baseline": row, "planner": pinfo, "unseen_rule": rule})
        f = result_path(out, "oracle", p)
        if not f.exists():
            write(f, {**score("oracle", planner, plain, p, args), "baseline": "oracle",
                      "planner": pinfo})
    for stem in classical:
        from e2e.nav.classical import ExactPlanner, classical_mapper

        todo = [(p, r) for p in args.keep for r in args.rules
                if not result_path(out, stem, p, r).exists()]
        if not todo:
            continue
        mapper, size, record = classical_mapper(stem == "classical", args.depth_checkpoint,
                                                args.depth_data, args.min_points,
                                                args.max_range)
        data = RenderedScenes(args.data, image_size=size, cache_gb=args.cache_gb)
        for p, rule in todo:  # the views' points are found once, then read per share
            write(result_path(out, stem, p, rule),
                  {**score(mapper, ExactPlanner(), data, p, args, unseen=rule),
                   "baseline": stem, "planner": "exact BFS", **record, "unseen_rule": rule})
    for mapper, mplanner, info, ck in mappers:
        row = Path(ck).name
        todo = []
        for p in args.keep:
            rule, why = recorded_unseen(info, p)
            chosen = rule or mapper.cfg.unseen
            todo += [(p, r, r == chosen, why) for r in dict.fromkeys([chosen, *args.rules])
                     if not result_path(out, row, p, r).exists()]
        if not todo:
            continue
        bf16 = mapper_bf16(args.bf16, mapper, torch.device(args.device))
        data = RenderedScenes(args.data, expect=dict(info["view_settings"]),
                              image_size=mapper.cfg.image_size, cache_gb=args.cache_gb)
        probs = EncodedViews(mapper, data, args.max_maps, bf16=bf16)
        for p, rule, chosen, why in todo:
            res = score(mapper, mplanner, data, p, args, unseen=rule, view_probs=probs)
            write(result_path(out, row, p, rule),
                  {**res, "checkpoint": str(ck), "checkpoint_sha256": weights_sha256(ck),
                   "planner": info["planner"], "mapper": info["mapper"], "bf16": bf16,
                   "unseen_rule": {"rule": rule, "chosen": chosen,
                                   "from": why if chosen else "--rules"},
                   "note": "views encoded once for all shares and rules: the first "
                           "result's seconds hold the encoding"})
    return out


def load(folder: Path) -> dict:
    """Every result in a benchmark folder, by (row, share, rule): row a baseline's stem,
    ``oracle`` or a mapper checkpoint's name; rule None for the true map."""
    found = {}
    for f in sorted(Path(folder).glob("*.json")):
        r = json.loads(f.read_text())
        if "checkpoint" in r:
            key = (Path(r["checkpoint"]).name, share_kept(r["keep_views"]),
                   r["unseen_rule"]["rule"])
        elif r.get("baseline") == "oracle":
            key = ("oracle", share_kept(r["keep_views"]), None)
        else:
            key = (r["baseline"], share_kept(r["keep_views"]), r["unseen_rule"])
        found[key] = r
    return found


def mapper_rows(found: dict) -> list[str]:
    """The mapper rows' names, VIN, GPPN, then SPT (the paper's order), then any others."""
    model = {k[0]: r["planner"]["model"] for k, r in found.items() if "checkpoint" in r}
    order = {"vin": 0, "gppn": 1, "spt": 2}
    return sorted(model, key=lambda n: (order.get(model[n], 3), n))


def cell(r: dict | None) -> str:
    if r is None:
        return "-"
    return (f"{100 * r['map_accuracy']:.2f} / {100 * r['plan_accuracy']:.2f} / "
            f"{100 * r['plan_accuracy_where_map_matters']:.2f}")


def shares(found: dict) -> tuple[str, ...]:
    return tuple(sorted({k[1] for k in found}, key=float, reverse=True))


def table(found: dict) -> str:
    """Rows by shares kept: map / plan / plan where the map matters (%), pooled over the
    folder's scenes (``found``: ``load``'s); the best no-learning plan accuracy of each
    share in bold."""
    keeps = shares(found)
    rules = sorted({k[2] for k in found if k[2]}, key=lambda r: (r != "obstacle", r))
    planner = next((r["planner"] for k, r in found.items() if k[0] == "trivial"), {})
    lines = ["| Method | cells no kept view faces | " + " | ".join(
        f"P = {p}{' (the paper)' if p == '1' else ''}" for p in keeps) + " |",
        "|---|---|" + "---|" * len(keeps)]
    best = {p: max((r["plan_accuracy"] for k, r in found.items() if k[1] == p and k[2]
                    and "checkpoint" not in r), default=None) for p in keeps}
    for stem, label in BASELINES:
        for rule in rules:
            rs = [found.get((stem, p, rule)) for p in keeps]
            if not any(rs):
                continue
            via = "" if stem.startswith("classical") else \
                f" + {str(planner.get('model', 'spt')).upper()}"
            cells = [f"**{cell(r)}**" if r is not None and r["plan_accuracy"] == best[p]
                     else cell(r) for r, p in zip(rs, keeps, strict=True)]
            lines.append(f"| {label}{via}; no learning | {rule} | " + " | ".join(cells) + " |")
    for name in mapper_rows(found):
        for rule in rules:
            rs = [found.get((name, p, rule)) for p in keeps]
            if not any(rs):
                continue
            r0 = next(r for r in rs if r)
            model = r0["planner"]["model"].upper()
            cells = [cell(r) + (" †" if r and r["unseen_rule"]["chosen"] else "") for r in rs]
            lines.append(f"| {model} mapper (`{name}`, {r0['mapper']['image_size']} px) + "
                         f"frozen {model} | {rule} | " + " | ".join(cells) + " |")
    rs = [found.get(("oracle", p, None)) for p in keeps]
    if any(rs):
        lines.append(f"| True map + {str(planner.get('model', 'spt')).upper()} | - | "
                     + " | ".join(cell(r) for r in rs) + " |")
    lines.append("")
    lines.append("Each cell: map / plan / plan where the map matters (%). Bold: the best "
                 "no-learning plan accuracy of the column. †: the rule the mapper's record "
                 "chose on validation for that share (`e2e.evaluate --choose-unseen`; at P = 1 "
                 "its trained rule), its row in `e2e.evaluate --keep-views P`.")
    return "\n".join(lines)


def chosen_row(found: dict, name: str, p: str) -> dict | None:
    return next((r for k, r in found.items() if k[:2] == (name, p)
                 and r["unseen_rule"]["chosen"]), None)


def scene_table(found: dict, p: str = "0.5") -> str:
    """Per scene at share ``p``: map / plan accuracy (%) of the best no-learning row (by
    pooled plan accuracy), of each mapper and of the true map."""
    base = {k: r for k, r in found.items() if k[1] == p and k[2] and "checkpoint" not in r}
    rows = []
    if base:
        k = max(base, key=lambda k: base[k]["plan_accuracy"])
        rows.append((f"best no learning ({k[0]}, unseen {k[2]})", base[k]))
    for n in mapper_rows(found):
        r = chosen_row(found, n, p)
        if r is not None:
            rows.append((f"{r['planner']['model'].upper()} mapper (unseen "
                         f"{r['unseen_rule']['rule']})", r))
    if ("oracle", p, None) in found:
        rows.append(("true map", found[("oracle", p, None)]))
    if not rows:
        return ""
    scenes = sorted({s for _, r in rows for s in r["by_scene"]})
    lines = [f"| P = {p}: map / plan (%) | " + " | ".join(scenes) + " |",
             "|---|" + "---|" * len(scenes)]
    for label, r in rows:
        lines.append(f"| {label} | " + " | ".join(
            f"{100 * r['by_scene'][s]['map_accuracy']:.2f} / "
            f"{100 * r['by_scene'][s]['plan_accuracy']:.2f}" if s in r["by_scene"] else "-"
            for s in scenes) + " |")
    return "\n".join(lines)


#: The no-learning rows issue 62's target at P = 0.5 names ("every no-learning map, either
#: unseen rule, the views rule, and Classical"): Classical on rendered depth reads rendered
#: depth, an upper bound, not a map the mapper has to beat.
TARGET_BASELINES = ("trivial", "views", "classical")


def target_row(label: str, mine: dict, base: dict, trivial: dict) -> tuple[str, bool]:
    """``target_table``'s line for one scene (or pooled) and whether the mapper's ``mine`` is
    strictly above the best plan accuracy of ``base`` (row key -> result) and the trivial
    map's map accuracy."""
    (name, _, rule), best = max(base.items(), key=lambda kv: kv[1]["plan_accuracy"])
    ok = mine["plan_accuracy"] > best["plan_accuracy"] and \
        mine["map_accuracy"] > trivial["map_accuracy"]
    return (f"| {label} | {100 * mine['plan_accuracy']:.2f} | "
            f"{100 * best['plan_accuracy']:.2f} ({name}, unseen {rule}) | "
            f"{100 * mine['map_accuracy']:.2f} | {100 * trivial['map_accuracy']:.2f} | "
            f"{'yes' if ok else 'no'} |", ok)


def target_table(found: dict, p: str = "0.5") -> str:
    """Per scene and pooled at share ``p``, for each mapper whose planner the no-learning rows
    plan through (theirs is the first mapper's): its plan accuracy against the best of
    ``TARGET_BASELINES`` under every rule, and its map accuracy against the trivial map's under
    the mapper's own rule; a scene counts where both are strictly above. The count of such
    scenes is the issue's "on at least 8 of the 10" figure."""
    base = {k: r for k, r in found.items()
            if k[1] == p and k[2] and k[0] in TARGET_BASELINES and "checkpoint" not in r}
    if not base:
        return ""
    planner = next((b["planner"]["sha256"] for b in base.values()
                    if isinstance(b["planner"], dict)), None)  # Classical's is BFS
    blocks: list[str] = []
    for n in mapper_rows(found):
        r = chosen_row(found, n, p)
        if r is None or r["planner"].get("sha256") != planner:
            continue
        rule = r["unseen_rule"]["rule"]
        trivial = found.get(("trivial", p, rule))
        if trivial is None:
            continue
        lines = [f"| P = {p}: {n} (unseen {rule}) | plan (%) | best no-learning plan (%) | "
                 "map (%) | trivial map's (%) | above both |", "|---|---|---|---|---|---|"]
        scenes = sorted(r["by_scene"])
        met = 0
        for s in scenes:
            per = {k: b["by_scene"][s] for k, b in base.items() if s in b["by_scene"]}
            line, ok = target_row(s, r["by_scene"][s], per, trivial["by_scene"][s])
            lines.append(line)
            met += ok
        lines.append(target_row("**pooled**", r, base, trivial)[0])
        lines.append(f"| **scenes above both** | {met} of {len(scenes)} | | | | |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m e2e.partial_views", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", help="a rendered folder (e2e.render_dataset)")
    ap.add_argument("--table", default=None, metavar="DIR",
                    help="only print the tables of a results folder")
    ap.add_argument("--split", default=None, help="the results' name (default: the folder's)")
    ap.add_argument("--out", default="results/e2e/partial")
    ap.add_argument("--keep", nargs="+", type=float, default=list(KEEPS), metavar="P",
                    help="shares of the navigable cells whose views are given")
    ap.add_argument("--keep-seed", type=int, default=1,
                    help="which cells keep their views (validation choices use 0)")
    ap.add_argument("--rules", nargs="+", choices=("obstacle", "free", "zero_view"),
                    default=list(RULES), help="the no-learning rows' unseen rules")
    ap.add_argument("--mappers", nargs="*", default=list(MAPPERS))
    ap.add_argument("--planner-checkpoint", default=None,
                    help="the no-learning rows' planner (default: the first mapper's)")
    ap.add_argument("--depth-checkpoint", default="checkpoints/depth_nav64",
                    help="Classical's depth network ('' for no Classical row)")
    ap.add_argument("--depth-data", default=None,
                    help="rendered depth of --data (e2e.nav.depth render) for Classical on "
                    "rendered depth")
    ap.add_argument("--min-points", type=int, default=1024)
    ap.add_argument("--max-range", type=float, default=1.0)
    ap.add_argument("--max-maps", type=int, default=0, help="crops per scene (0 = all)")
    ap.add_argument("--batch-size", type=int, default=64)
    ap.add_argument("--bf16", action=argparse.BooleanOptionalAction, default=True,
                    help="bf16 autocast for the mappers where measured faster")
    ap.add_argument("--readme", default=None, help="rewrite this page's partial_<split> tables")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--cache-gb", type=float, default=2.0)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        for p in args.keep:
            if not 0 < p <= 1:
                raise ValueError(f"--keep {p}: a share of views kept must be in (0, 1]")
        if args.table:
            folder = Path(args.table)
        elif args.data:
            folder = run(args)
        else:
            raise ValueError("give --data (score) or --table DIR (print)")
    except (RenderedDataError, CheckpointError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    found = load(folder)
    text, scenes, target = table(found), scene_table(found), target_table(found)
    print(text + "\n\n" + scenes + "\n\n" + target)
    if args.readme:
        name = folder.name
        for marker, body in ((f"partial_{name}", text), (f"partial_{name}_scenes", scenes),
                             (f"partial_{name}_target", target)):
            if not rewrite_readme(Path(args.readme), body, marker):
                print(f"{args.readme}: no <!-- {marker}:start --> marker", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

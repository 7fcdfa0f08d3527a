"""Windowed learned planners against the exact BFS on the bundled building maps.

    .venv/bin/python scripts/plan_bench.py --planners spt gppn vin --pairs 5 \
        --json results/plan_geodesic.json
    .venv/bin/python scripts/plan_bench.py --planners spt --windows 15 30 --pairs 1 \
        --threads 2 --json results/plan_window.json         # the shipped sizes, one run
    .venv/bin/python scripts/plan_bench.py --readme docs        # the table from results/plan_*

For each map, ``--pairs`` random (start, goal) pairs at least 30 moves apart (the seed fixes
them); prints, per planner, the share of walks that reach the goal and the median and mean
path length over the BFS length and the seconds a walk takes (decisions at the window's
size, on ``--threads``), and writes them to ``--json`` with every walk (map, start, goal,
BFS length, reached, length, seconds). ``--windows`` plans each planner at
each shipped size (``checkpoints/NAME_navM``, as ``planners.plan --window M``) on the same
pairs: a result is keyed ``NAME`` at 15 and ``NAME_wM`` otherwise.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from planners.exact import bfs_distance
from planners.machine import machine_info
from planners.models import MODELS
from planners.plan import learned_distance, load_user_map, window_checkpoint
from planners.windowed import WindowedPlanner

#: The three building maps the table was made on (planners/real_maps holds more since 1.1)
MAPS = sorted(str(Path(__file__).resolve().parents[1] / "planners" / "real_maps" / m) for m in (
    "mit_building_31/building_31.yaml", "s3dis_area_3/area_3.yaml",
    "strands_tum_kitchen/tum_kitchen.yaml"))


def readme_table(results: Path) -> str:
    rows = ["| planner | window | subgoal | walks | reached | path / BFS, median | "
            "mean (reached) | s a walk |", "|---|---|---|---|---|---|---|---|"]
    for f in sorted(results.glob("plan_*.json")):
        r = json.loads(f.read_text())
        walks = r["pairs"] * len(r["maps"])
        for name, cls in MODELS.items():
            for key in sorted((k for k in r if k == name or k.startswith(f"{name}_w")),
                              key=lambda k: int(k.split("_w")[1]) if "_w" in k else 15):
                x = r[key]
                window = int(key.split("_w")[1]) if "_w" in key else 15
                median = f"{x['median_ratio']:.2f}" if np.isfinite(x["median_ratio"]) else \
                    "- (most not reached)"
                per_walk = f"{x['seconds_per_walk']:.2f}" if "seconds_per_walk" in x else "-"
                rows.append(f"| {cls.label} | {window} | {r['subgoal']} | {walks} | "
                            f"{100 * x['reached']:.0f}% | {median} | "
                            f"{x['mean_ratio_reached']:.2f} | {per_walk} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--planners", nargs="+", default=["spt"])
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--subgoal", choices=("geodesic", "line"), default="geodesic")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (1)")
    ap.add_argument("--windows", type=int, nargs="+", default=[15],
                    help="the window sizes (shipped checkpoints NAME_navM) to plan with")
    ap.add_argument("--json")
    ap.add_argument("--readme", help="only rewrite this README's plan table from results/")
    args = ap.parse_args()
    if args.readme:
        from planners.report import rewrite_readme

        root = Path(__file__).resolve().parents[1]
        rewrite_readme(Path(args.readme), readme_table(root / "results"), marker="plan")
        return
    result = {"maps": MAPS, "pairs": args.pairs, "seed": args.seed, "subgoal": args.subgoal,
              "threads": args.threads, "machine": machine_info()}
    for name, window in ((n, w) for n in args.planners for w in args.windows):
        key = name if window == 15 else f"{name}_w{window}"
        distance, m = learned_distance(name, window_checkpoint(name, window),
                                       threads=args.threads)
        rng = np.random.default_rng(args.seed)
        ratios, walks, t0 = [], [], time.perf_counter()
        for path in MAPS:
            obstacle = (~load_user_map(path).free).astype(np.uint8)
            free = np.argwhere(obstacle == 0)
            for _ in range(args.pairs):
                while True:
                    s, g = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2))
                    guide = bfs_distance(obstacle, g)
                    if guide[s] >= 30:
                        break
                wp = WindowedPlanner(distance, m, guide=guide if args.subgoal == "geodesic"
                                     else None)
                t = time.perf_counter()
                w = wp.walk(obstacle, s, g, 20 * int(guide[s]))
                ratios.append(w.length / guide[s] if w.reached else np.inf)
                walks.append({"map": Path(path).name, "start": s, "goal": g,
                              "bfs": int(guide[s]), "reached": bool(w.reached),
                              "length": float(w.length),
                              "seconds": time.perf_counter() - t})
        r = np.array(ratios)
        seconds = time.perf_counter() - t0
        result[key] = {"reached": float(np.isfinite(r).mean()),
                       "median_ratio": float(np.median(r)),
                       "mean_ratio_reached": float(r[np.isfinite(r)].mean()),
                       "seconds": seconds, "seconds_per_walk": seconds / len(r),
                       "window": m, "walks": walks}
        print(key, {k: v for k, v in result[key].items() if k != "walks"}, flush=True)
        for w in walks:
            print(f"  {w['map']}: BFS {w['bfs']} moves, "
                  f"{'reached in ' if w['reached'] else 'not reached after '}"
                  f"{w['length']:.0f}, {w['seconds']:.2f} s", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()

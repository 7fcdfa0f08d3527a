"""Planner speed: ``python -m planners.benchmark`` prints ms per map beside the paper's Table 5.

Every timing is taken in this process on the same random navigation maps (0-5
rectangles): the batched BFS over all maps at once, the BFS one map per call, A*
from a random reachable start, and scipy's csgraph Dijkstra (graph built before the
clock starts) as the baseline. Each figure is the median of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from planners.datasets import DatasetSpec, generate
from planners.exact import action_distances, astar, grid_graph, scipy_dijkstra

#: The paper's Table 5, ms per map (averaged over 10000 maps, their machine).
PAPER_TABLE5 = {
    "Dijkstra": {15: 4.17, 30: 43.82, 50: 371.05},
    "A*": {15: 3.02, 30: 35.38, 50: 294.70},
    "SPT": {15: 2.44, 30: 4.72, 50: 18.35},
}
DEFAULT_MAPS = {15: 2000, 30: 1000, 50: 500}


def median_seconds(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_size(m: int, n: int, n_single: int, repeats: int, seed: int) -> dict[str, float]:
    """ms per map of each exact planner on n (batched) / n_single (per map) maps of size m."""
    data = generate(DatasetSpec("nav", m, n, seed=seed), progress=False)
    maps, goals, dist = data["maps"], data["goals"], data["dist"]
    rng = np.random.default_rng(seed)
    starts = []
    for d in dist[:n_single]:
        cand = np.argwhere(d > 0)
        starts.append(cand[rng.integers(len(cand))] if len(cand) else np.argwhere(d == 0)[0])
    graphs = []
    t0 = time.perf_counter()
    for mp in maps[:n_single]:
        graphs.append(grid_graph(mp))
    build = (time.perf_counter() - t0) / n_single
    obst = maps[:n_single] != 0
    action_distances(maps[:4], goals[:4])  # compile outside the clock
    astar(maps[0], starts[0], goals[0])

    def single() -> None:
        for i in range(n_single):
            action_distances(maps[i], goals[i])

    def run_astar() -> None:
        for i in range(n_single):
            astar(maps[i], starts[i], goals[i])

    def run_scipy() -> None:
        for i in range(n_single):
            scipy_dijkstra(graphs[i], goals[i], m, obst[i])

    return {
        "bfs_batched": 1e3 * median_seconds(lambda: action_distances(maps, goals), repeats) / n,
        "bfs_single": 1e3 * median_seconds(single, repeats) / n_single,
        "astar": 1e3 * median_seconds(run_astar, repeats) / n_single,
        "scipy_dijkstra": 1e3 * median_seconds(run_scipy, repeats) / n_single,
        "scipy_graph_build": 1e3 * build,
    }


def format_table(results: dict[int, dict[str, float]]) -> str:
    """A Markdown table of ms per map with ratios and the paper's figures."""
    head = ("| M | BFS batched | BFS one map | A* | scipy Dijkstra (baseline) | "
            "batched vs scipy | batched vs paper Dijkstra | paper Dijkstra | paper A* |")
    lines = [head, "|" + "---|" * 9]
    for m, r in results.items():
        pd, pa = PAPER_TABLE5["Dijkstra"].get(m), PAPER_TABLE5["A*"].get(m)
        lines.append(
            f"| {m} | {r['bfs_batched']:.4f} | {r['bfs_single']:.4f} | {r['astar']:.4f} | "
            f"{r['scipy_dijkstra']:.4f} | {r['scipy_dijkstra'] / r['bfs_batched']:.0f}x | "
            + (f"{pd / r['bfs_batched']:.0f}x | {pd} | {pa} |" if pd else "- | - | - |"))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.benchmark", description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[15, 30, 50])
    ap.add_argument("--maps", type=int, default=None,
                    help="maps per size for the batched BFS (default 2000/1000/500)")
    ap.add_argument("--single-maps", type=int, default=200,
                    help="maps per size for the one-map-at-a-time planners (default 200)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args(argv)
    results = {}
    for m in args.sizes:
        n = args.maps or DEFAULT_MAPS.get(m, 200)
        results[m] = bench_size(m, n, min(args.single_maps, n), args.repeats, args.seed)
    print(f"ms per map, median of {args.repeats}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores; scipy graph built beforehand "
          + ", ".join(f"(M={m}: {r['scipy_graph_build']:.3f} ms)" for m, r in results.items()))
    print(format_table(results))
    if args.json:
        Path(args.json).write_text(json.dumps({"ms_per_map": results, "paper": PAPER_TABLE5,
                                               "args": vars(args)}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

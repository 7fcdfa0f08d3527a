"""How many distinct crops the bundled building maps allow at each size (issue 61, item 1):
for every map of a real-world set, the M x M windows whose free fraction lies in the sets'
range (planners.crops.sample_windows' rule) times the four rotations, and how many distinct
(source, corner, rotation) triples a set of 5,000 crops drew.

    python experiments/real_crop_count.py [--sizes 15 30 50] [--json results/large/real_crops.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from planners.datasets import DatasetSpec, load_dataset
from planners.grid import window_counts
from planners.make_dataset import expand_sources
from planners.maps_io import load_map, resample

REPO = Path(__file__).resolve().parents[1]
SETS = {15: "nav15_real", 30: "nav30_real", 50: "nav50_real"}


def windows(free: np.ndarray, m: int, free_range: tuple[float, float]) -> int:
    if min(free.shape) < m:
        return 0
    counts = window_counts(free, m)
    lo, hi = free_range
    return int(((counts >= lo * m * m) & (counts <= hi * m * m)).sum())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[15, 30, 50])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    spec = DatasetSpec("real", 15, 1)
    sources = expand_sources([str(REPO / "planners" / "real_maps")])
    free = {s: resample(load_map(s), spec.cell) for s in sources}
    out = {}
    print("| M | maps with a window | windows x 4 rotations | distinct maps in the 5,000-map "
          "set |")
    print("|---|---|---|---|")
    for m in args.sizes:
        per = {Path(s).relative_to(REPO / "planners" / "real_maps").as_posix():
               windows(f, m, spec.free_range) for s, f in free.items()}
        drawn = None
        path = REPO / "data" / f"{SETS.get(m, '')}.npz"
        if m in SETS and path.exists():
            maps = load_dataset(path)["maps"]
            drawn = len({m_.tobytes() for m_ in maps})
        out[m] = {"windows": per, "crops": 4 * sum(per.values()), "distinct_in_set": drawn}
        print(f"| {m} | {sum(1 for v in per.values() if v)} of {len(per)} | "
              f"{4 * sum(per.values()):,} | {drawn if drawn is not None else '-'} |")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

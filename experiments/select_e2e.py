"""Choose the navigation mapper to ship among candidate runs, on the validation scenes only
(every crop of each, not the 30 per scene the runs validated on), and copy it to OUT.

    python experiments/select_e2e.py CANDIDATE... [--val data/e2e/val] \
        [--out checkpoints/e2e_spt_nav15]

The rule, fixed before any candidate was scored on all validation crops: among the candidates
whose map accuracy is above the trivial map's (free wherever a navigable cell faces it; no
learning), the one with the highest plan accuracy; if none is, nothing is shipped. Scores and
the choice go to results/e2e/selection_val.json; the shipped JSON records them as
``selected_on``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from e2e.model import load_e2e
from e2e.nav.dataset import RenderedScenes  # noqa: E402
from e2e.nav.scoring import evaluate_scenes  # noqa: E402

KEYS = ("map_accuracy", "plan_accuracy", "mse", "maps", "map_accuracy_faced",
        "obstacle_recall_faced", "false_obstacle_rate_faced")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("candidates", nargs="+", help="e2e.train checkpoints (path without suffix)")
    ap.add_argument("--val", default="data/e2e/val")
    ap.add_argument("--out", default="checkpoints/e2e_spt_nav15")
    ap.add_argument("--json", default="results/e2e/selection_val.json")
    args = ap.parse_args()
    loaded = {c: load_e2e(c) for c in args.candidates}  # (mapper, planner, record)
    first, planner, info = loaded[args.candidates[0]]
    for name, (_, _, other) in loaded.items():
        if other["planner"]["sha256"] != info["planner"]["sha256"]:
            raise SystemExit(f"{name}: trained through another planner than "
                             f"{args.candidates[0]}")
    sizes = {m.cfg.image_size for m, _, _ in loaded.values()}  # candidates may differ
    data = {s: RenderedScenes(args.val, image_size=s, cache_gb=2.0) for s in sizes}
    rows = {}
    for name in ["trivial", *args.candidates]:
        mapper = "trivial" if name == "trivial" else loaded[name][0]
        size = first.cfg.image_size if name == "trivial" else mapper.cfg.image_size
        res = evaluate_scenes(mapper, planner, data[size], bf16=True, progress=True)
        rows[name] = {k: res[k] for k in KEYS}
        print(name, json.dumps(rows[name]), flush=True)
    floor = rows["trivial"]["map_accuracy"]
    above = [c for c in args.candidates if rows[c]["map_accuracy"] > floor]
    best = max(above, key=lambda c: rows[c]["plan_accuracy"]) if above else None
    rule = ("highest validation plan accuracy among the candidates above the trivial map's "
            "validation map accuracy (every crop of every validation scene)")
    Path(args.json).write_text(json.dumps({"val": args.val, "rule": rule, "rows": rows,
                                           "chosen": best}, indent=2))
    if best is None:
        print("no candidate is above the trivial map: nothing shipped")
        return 1
    out = Path(args.out)
    info = json.loads(Path(best).with_suffix(".json").read_text())
    info["selected_on"] = {"rule": rule, "candidate": best, "validation_all_crops": rows[best],
                           "trivial": rows["trivial"], "others": {c: rows[c] for c in
                                                                  args.candidates if c != best}}
    tmp = out.with_suffix(".safetensors.tmp")
    shutil.copyfile(Path(best).with_suffix(".safetensors"), tmp)
    os.replace(tmp, out.with_suffix(".safetensors"))
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(info, indent=2))
    os.replace(tmp, out.with_suffix(".json"))
    print(f"shipped {best} as {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

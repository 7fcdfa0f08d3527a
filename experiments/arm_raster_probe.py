"""How much does the arm mappers' score depend on how the workspace image was drawn?
A diagnostic, not a model.

    python experiments/arm_raster_probe.py --checkpoint checkpoints/e2e_spt_manip18_polar \
        --maps 300 --seed 7201 --json results/e2e_manip/raster_probe.json

The datasets draw a pixel as obstacle when its centre is inside a circle. A generator
written elsewhere may draw it otherwise: from the pixel's corner (half a pixel off), when
any of the pixel touches a circle, or only when all of it is inside
(``planners.domains.manip.RASTER_RULES``). This makes ``--maps`` fresh maps (0-5 circles,
``--seed``, never used elsewhere; the configuration spaces and distances do not depend on the
image), draws each image by every rule, and scores each checkpoint as shipped (its views and
thresholding) and the classical geometric map with ``e2e.evaluate``'s functions.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from e2e.arm.mapper import ArmData, evaluate_arm  # noqa: E402
from e2e.model import load_e2e, load_planner  # noqa: E402
from fileio import atomic_write  # noqa: E402
from planners.datasets import DatasetSpec, generate, save_dataset  # noqa: E402
from planners.domains.manip import RASTER_RULES, workspace_image  # noqa: E402


def drawn_sets(maps: int, seed: int, folder: Path) -> dict[str, Path]:
    """One dataset per raster rule: the same maps, goals and distances, other images."""
    data = generate(DatasetSpec(domain="manip", size=18, count=maps, seed=seed),
                    progress=False)
    p = data["workspace"].shape[-1]
    out = {}
    for rule in RASTER_RULES:
        path = folder / f"{rule}.npz"
        save_dataset(path, {**data, "workspace": workspace_image(data["circles"], p, rule)})
        out[rule] = path
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", nargs="+", default=["checkpoints/e2e_spt_manip18_polar"])
    ap.add_argument("--maps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=7201)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    rows: dict = {"maps": args.maps, "seed": args.seed, "rules": {}}
    with tempfile.TemporaryDirectory() as tmp:
        sets = drawn_sets(args.maps, args.seed, Path(tmp))
        ref = ArmData(sets["centre"]).workspace
        scored = [(ck, *load_e2e(ck, kind="e2e_manip")[:2]) for ck in args.checkpoint]
        scored.append(("geometric + spt", "geometric", load_planner("spt", None, torus=True)[0]))
        for rule, path in sets.items():
            data = ArmData(path)
            row = {"pixels_changed": float((data.workspace != ref).float().mean())}
            for name, mapper, planner in scored:
                with torch.no_grad():
                    res = evaluate_arm(mapper, planner, data)
                row[str(name)] = {k: res[k] for k in ("map_accuracy", "plan_accuracy")}
                print(f"{rule:7s} {name}: map {res['map_accuracy']:.4f}, plan "
                      f"{res['plan_accuracy']:.4f} ({row['pixels_changed']:.4f} of pixels "
                      "changed)", flush=True)
            rows["rules"][rule] = row
    if args.json:
        atomic_write(Path(args.json), lambda t: Path(t).write_text(json.dumps(rows, indent=2)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

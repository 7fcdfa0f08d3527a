"""Learned arm planners on configuration spaces drawn by other generators' conventions.

Appendix B fixes the arm but not how its configuration space is laid out: which axis is
theta1, which way each angle turns, and whether theta2 is link 2's angle from link 1 or its
own orientation. Each choice gives the same planning problems in another form: a symmetry of
the wrap-around grid (exact, distances moved along) or, for absolute theta2, a shear with the
distances searched again (``planners.train.convention``, the transforms ``--augment
conventions`` trains with). This scores checkpoints on the first maps of validation or
selection sets (never test sets) in each form and writes a JSON and a markdown table.

    python experiments/arm_conventions.py \\
        --checkpoints checkpoints/archive/race/spt_manip18_base_s1 \\
        --data data/manip18_val.npz data/manip18_more_val.npz --json results/selection/X.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fileio import atomic_write  # noqa: E402
from planners.datasets import is_torus, load_dataset  # noqa: E402
from planners.evaluate import checkpoint_planner, evaluate  # noqa: E402
from planners.train import convention  # noqa: E402

IDENTITY = (False, False, False)
#: name: (absolute theta2, rows rolled, columns rolled, (transpose, flip rows, flip columns))
CONVENTIONS = {
    "as generated": (False, 0, 0, IDENTITY),
    "theta1 on columns": (False, 0, 0, (True, False, False)),
    "theta2 clockwise": (False, 0, 1, (False, False, True)),  # j -> -j mod M
    "theta2 absolute": (True, 0, 0, IDENTITY),
    "theta2 absolute, theta1 on columns": (True, 0, 0, (True, False, False)),
}


def transformed(data: dict, which: tuple, maps: int) -> dict:
    """The first ``maps`` maps of a wrap-around dataset in another convention."""
    m, g, d = (torch.from_numpy(data[k][:maps]) for k in ("maps", "goals", "dist"))
    m, g, d = convention(m, g.long(), d, which)
    return {"maps": m.numpy(), "goals": g.numpy(), "dist": d.numpy(), "meta": data["meta"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoints", nargs="+", required=True, help="NAME (no suffix) each")
    ap.add_argument("--data", nargs="+", required=True, help="wrap-around validation sets")
    ap.add_argument("--maps", type=int, default=1000, help="first maps of each set")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", required=True, help="results, rewritten after each row")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    names = [str(Path(c)).removeprefix("checkpoints/") for c in args.checkpoints]
    if len(set(names)) < len(names):
        ap.error(f"a checkpoint is named twice: {names}")
    out: dict = {"maps": args.maps, "rows": []}
    for path in args.data:
        data = load_dataset(path)
        if not is_torus(data["meta"]):
            ap.error(f"{path}: not a wrap-around (manipulation) dataset")
        if "test" in Path(path).stem:
            ap.error(f"{path}: a test set; choose and compare on validation sets")
        planners = {n: checkpoint_planner(c, data["meta"])[0]
                    for n, c in zip(names, args.checkpoints, strict=True)}
        for name, which in CONVENTIONS.items():
            view = transformed(data, which, args.maps)
            row = {"data": path, "convention": name}
            for n, planner in planners.items():
                row[n] = 100 * evaluate(planner, view)["accuracy"]
            out["rows"].append(row)
            print(json.dumps(row), flush=True)
            atomic_write(Path(args.json), lambda t: Path(t).write_text(json.dumps(out, indent=1)))
    print("| set | convention | " + " | ".join(f"`{n}`" for n in names) + " |")
    print("|---|---|" + "---|" * len(names))
    for row in out["rows"]:
        cells = " | ".join(f"{row[n]:.2f}" for n in names)
        print(f"| `{Path(row['data']).stem}` | {row['convention']} | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

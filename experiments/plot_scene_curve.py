"""Plot the learning curve over the number of training buildings (experiments/scene_curve.sh).

    python experiments/plot_scene_curve.py --out docs/e2e_scene_curve.png

Reads ``results/e2e/scene_curve/N_val.json`` (``e2e.evaluate`` of each run on every
validation crop) and ``trivial_val.json`` there (the trivial map through the same planner),
and draws, against N on a log axis: map and plan accuracy, plan accuracy where a map can
matter, and obstacle recall / false obstacle rate on faced cells, with the trivial map as a
dashed line. ``--extra N=FILE`` adds a point scored elsewhere (its label says so).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

PANELS = (("map_accuracy", "map accuracy (%)"), ("plan_accuracy", "plan accuracy (%)"),
          ("plan_accuracy_where_map_matters", "plan accuracy where the map matters (%)"),
          ("obstacle_recall_faced", "obstacle recall, faced cells (%)"),
          ("false_obstacle_rate_faced", "false obstacle rate, faced cells (%)"))


def load_points(folder: Path, extra: list[str]) -> dict[int, tuple[dict, str]]:
    points = {}
    for f in sorted(folder.glob("*_val.json")):
        head = f.name.split("_")[0]
        if head.isdigit():
            points[int(head)] = (json.loads(f.read_text()), "")
    for spec in extra:
        n, _, path = spec.partition("=")
        points[int(n)] = (json.loads(Path(path).read_text()), Path(path).name)
    return dict(sorted(points.items()))


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default="results/e2e/scene_curve")
    ap.add_argument("--out", default="docs/e2e_scene_curve.png")
    ap.add_argument("--extra", nargs="*", default=[], metavar="N=FILE")
    args = ap.parse_args(argv)
    folder = Path(args.results)
    points = load_points(folder, args.extra)
    if not points:
        print(f"error: {folder}: no N_val.json files", file=sys.stderr)
        return 2
    trivial_path = folder / "trivial_val.json"
    trivial = json.loads(trivial_path.read_text()) if trivial_path.exists() else {}
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.4))
    for ax, (key, label) in zip(axes, PANELS, strict=True):
        xs = [n for n, (d, _) in points.items() if key in d]
        ys = [100 * points[n][0][key] for n in xs]
        ax.plot(xs, ys, "o-", color="C0", label="SPT mapper, 64 px")
        for n in xs:
            if points[n][1]:
                ax.annotate(points[n][1], (n, 100 * points[n][0][key]), fontsize=6,
                            xytext=(3, -9), textcoords="offset points")
        if key in trivial:
            ax.axhline(100 * trivial[key], ls="--", color="grey", label="trivial map")
        ax.set_xscale("log")
        ax.set_xticks(list(points), [str(n) for n in points])
        ax.minorticks_off()
        ax.set_xlabel("training buildings")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Validation scenes (7, 700 crops) against the number of training buildings "
                 "(216 steps of 32 crops each)", fontsize=10)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    for n, (d, src) in points.items():
        print(f"N={n:3d}: " + ", ".join(f"{k} {100 * d[k]:.2f}" for k, _ in PANELS if k in d)
              + (f" ({src})" if src else ""))
    if trivial:
        print("trivial: " + ", ".join(f"{k} {100 * trivial[k]:.2f}" for k, _ in PANELS
                                      if k in trivial))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

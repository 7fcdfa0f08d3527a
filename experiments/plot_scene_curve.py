"""Plot the learning curve over the number of training buildings (experiments/scene_curve.sh).

    python experiments/plot_scene_curve.py --out docs/e2e_scene_curve.png

Reads ``results/e2e/scene_curve/N_val.json`` (``e2e.evaluate`` of each run on every
validation crop) and ``trivial_val.json`` there (the trivial map through the same planner),
and ``N_last_val.json`` (the run's final weights), and draws, against N on a log axis: map
and plan accuracy, plan accuracy where a map can matter, and obstacle recall / false obstacle
rate on faced cells, for the kept checkpoint and the final weights, circling the one the
selection rule takes (``*`` in the printout), with the trivial map as a dotted line.
``--extra N=FILE`` / ``--extra-last N=FILE`` add points scored elsewhere (labelled).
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


def load_points(folder: Path, pattern: str, extra: list[str]) -> dict[int, tuple[dict, str]]:
    """{N: (scores, source)} from ``folder``'s files named ``pattern`` (N in place of {n})."""
    points = {}
    head, tail = pattern.split("{n}")
    for f in sorted(folder.glob(f"{head}*{tail}")):
        n = f.name[len(head): len(f.name) - len(tail)]
        if n.isdigit():
            points[int(n)] = (json.loads(f.read_text()), "")
    for spec in extra:
        n, _, path = spec.partition("=")
        points[int(n)] = (json.loads(Path(path).read_text()), Path(path).name)
    return dict(sorted(points.items()))


def chosen(kept: dict, last: dict, trivial: dict) -> dict[int, str]:
    """Per N, "kept" or "last": the higher plan accuracy among those above the trivial map's
    map accuracy (experiments/select_e2e.py's rule; "kept" where there is no final score)."""
    out = {}
    for n, (k, _) in kept.items():
        cands = [("kept", k)] + ([("last", last[n][0])] if n in last else [])
        above = [c for c in cands if c[1]["map_accuracy"] > trivial.get("map_accuracy", 0)]
        out[n] = max(above or cands, key=lambda c: c[1]["plan_accuracy"])[0]
    return out


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default="results/e2e/scene_curve")
    ap.add_argument("--out", default="docs/e2e_scene_curve.png")
    ap.add_argument("--extra", nargs="*", default=[], metavar="N=FILE",
                    help="a kept checkpoint's scores from elsewhere")
    ap.add_argument("--extra-last", nargs="*", default=[], metavar="N=FILE",
                    help="a run's final weights' scores from elsewhere")
    args = ap.parse_args(argv)
    folder = Path(args.results)
    kept = load_points(folder, "{n}_val.json", args.extra)
    last = load_points(folder, "{n}_last_val.json", args.extra_last)
    if not kept:
        print(f"error: {folder}: no N_val.json files", file=sys.stderr)
        return 2
    trivial_path = folder / "trivial_val.json"
    trivial = json.loads(trivial_path.read_text()) if trivial_path.exists() else {}
    pick = chosen(kept, last, trivial)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4 * len(PANELS), 3.4))
    for ax, (key, label) in zip(axes, PANELS, strict=True):
        for series, style, name in ((kept, "o-", "kept on validation (step)"),
                                    (last, "s--", "final weights (216 steps)")):
            xs = [n for n, (d, _) in series.items() if key in d]
            ax.plot(xs, [100 * series[n][0][key] for n in xs], style, label=name, ms=4)
            for n in xs:
                if series[n][1]:
                    ax.annotate(series[n][1], (n, 100 * series[n][0][key]), fontsize=6,
                                xytext=(3, -9), textcoords="offset points")
        xs = [n for n in pick if key in (kept if pick[n] == "kept" else last)[n][0]]
        ax.plot(xs, [100 * (kept if pick[n] == "kept" else last)[n][0][key] for n in xs],
                "o", mfc="none", mec="k", ms=10, label="chosen by the rule")
        if key in trivial:
            ax.axhline(100 * trivial[key], ls=":", color="grey", label="trivial map")
        ax.set_xscale("log")
        ax.set_xticks(list(kept), [str(n) for n in kept])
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
    for n in kept:
        for tag, series in (("kept", kept), ("last", last)):
            if n in series:
                e, src = series[n]
                print(f"N={n:3d} {tag}{' *' if pick[n] == tag else '  '}: " + ", ".join(
                    f"{k} {100 * e[k]:.2f}" for k, _ in PANELS if k in e)
                    + (f" ({src})" if src else ""))
    if trivial:
        print("trivial: " + ", ".join(f"{k} {100 * trivial[k]:.2f}" for k, _ in PANELS
                                      if k in trivial))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

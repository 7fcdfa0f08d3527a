"""The end-to-end tables and figures: ``python -m e2e.report``.

Manipulation: ``--arm results/e2e_manip`` writes the table between ``<!-- e2e_manip:start -->``
markers (the paper's Tables 3 and 4, manipulation); ``--arm-figure CHECKPOINT DATA PNG`` draws
examples like the paper's Appendix E; ``--arm-bars PNG`` (with ``--arm``) map and plan accuracy
by supervision; ``--arm-errors CHECKPOINT DATA PNG`` where a mapper's
configuration space is wrong, beside the classical geometric map's. Navigation:

Reads ``RESULTS/<row>_<split>.json`` (written by ``e2e.evaluate --json``; rows ``trivial``,
``views``, ``classical``, ``classical_rendered``, ``vin``, ``gppn``, ``spt``, ``oracle_spt``),
rewrites the README's table between ``<!-- e2e:start -->`` and ``<!-- e2e:end -->`` (map / plan
accuracy in %, all test crops and per scene, the paper's Table 3 navigation numbers in
brackets), and with ``--figure`` draws
three test crops through a checkpoint: a strip of views, true map, predicted map, the
planner's distances and the ground truth.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from planners.report import DOCS, rewrite_readme

#: (file stem, label, paper's (map, plan) accuracy % from Table 3, navigation)
ROWS = (
    ("trivial", "Trivial map (free where a navigable cell faces it; no learning) + SPT", None),
    ("views", "Where the views are (free exactly at the cells that have views; no learning) "
     "+ SPT", None),
    ("classical", "Classical (depth network -> map -> BFS)", (64.43, 45.20)),
    ("classical_rendered", "Classical on rendered depth (upper bound of the pipeline)", None),
    ("trivial_vin", "Trivial map + VIN", None),
    ("vin", "VIN (mapper through frozen VIN; 64 px)", (60.92, 47.77)),
    ("oracle_vin", "Oracle: true map + VIN", None),
    ("trivial_gppn", "Trivial map + GPPN", None),
    ("gppn", "GPPN (mapper through frozen GPPN; 64 px)", (69.06, 45.70)),
    ("oracle_gppn", "Oracle: true map + GPPN", None),
    ("spt64", "SPT at 64 px (`_64l`, the VIN and GPPN mappers' size)", None),
    ("spt128v", "SPT at 128 px, trained on views of varied light (`_128v`; not shipped)",
     None),
    ("spt64w", "SPT at 64 px on 69 training buildings (24 more generated, half floorless; "
     "not shipped)", None),
    ("spt", "SPT (mapper through frozen SPT; shipped, 128 px)", (82.58, 66.16)),
    ("oracle_spt", "Oracle: true map + SPT", None),
)


#: The rows whose maps do not read the colour views (no mapper, or rendered depth): scenes
#: rendered again leave them as they were.
VIEWLESS = frozenset({"trivial", "views", "classical_rendered", "trivial_vin", "oracle_vin",
                      "trivial_gppn", "oracle_gppn", "oracle_spt"})
#: The totals over faced cells, which results written without per-scene counts cannot pool.
FACED = ("map_accuracy_faced", "obstacle_recall_faced", "false_obstacle_rate_faced")


def rescore(row: dict, new: dict) -> dict:
    """``row`` (an ``e2e.evaluate`` result) with the scenes that ``new`` scored again in
    place of its own, and its totals pooled again over the scenes: map accuracy and MSE over
    crops, plan accuracy over counted cells, plan accuracy where the map matters over those
    cells (exact, as each scene records its crops and cells). The faced-cell totals are left
    out. ``rescored`` lists the scenes replaced."""
    scenes = {**row["by_scene"], **new["by_scene"]}

    def pool(key: str, weight: str) -> float:
        parts = [(r[key], r[weight]) for r in scenes.values() if r.get(weight)]
        total = sum(w for _, w in parts)
        return sum(v * w for v, w in parts) / total if total else float("nan")

    out = {k: v for k, v in row.items() if k not in FACED}
    out.update(by_scene=scenes, map_accuracy=pool("map_accuracy", "maps"),
               plan_accuracy=pool("plan_accuracy", "cells"), mse=pool("mse", "maps"),
               maps=sum(r["maps"] for r in scenes.values()),
               cells=sum(r["cells"] for r in scenes.values()), rescored=sorted(new["by_scene"]))
    if all("cells_where_map_matters" in r for r in scenes.values()):
        out["plan_accuracy_where_map_matters"] = pool("plan_accuracy_where_map_matters",
                                                      "cells_where_map_matters")
        out["cells_where_map_matters"] = sum(r["cells_where_map_matters"]
                                             for r in scenes.values())
    return out


def load_rows(results: Path, split: str, rescored: tuple[Path, str] | None = None) -> dict:
    """The rows of ``split`` found in ``results``, by file stem. With ``rescored`` (DIR,
    SPLIT2): each row that DIR scored again (``<row>_<SPLIT2>.json``, some of the scenes) has
    those scenes replaced (``rescore``); a row that reads the colour views and was not scored
    again is left out (said on stderr), the others (``VIEWLESS``) are kept as they are."""
    found = {}
    for stem, _, _ in ROWS:
        path = results / f"{stem}_{split}.json"
        if not path.exists():
            continue
        row = json.loads(path.read_text())
        if rescored is not None:
            again = rescored[0] / f"{stem}_{rescored[1]}.json"
            if again.exists():
                row = rescore(row, json.loads(again.read_text()))
            elif stem not in VIEWLESS:
                print(f"{stem}: not scored again in {rescored[0]}; left out", file=sys.stderr)
                continue
        found[stem] = row
    return found


def table(results: Path, split: str, rescored: tuple[Path, str] | None = None) -> str:
    found = load_rows(results, split, rescored)
    scenes = sorted({s for r in found.values() for s in r["by_scene"]})
    # plan accuracy where exact planning on the trivial map steps wrong (e2e.model), in the
    # JSONs of e2e.evaluate since 1.0: a column once a row has it
    matters = any("plan_accuracy_where_map_matters" in r for r in found.values())
    head = "| Method | map / plan accuracy (%) | " + (
        "plan % where the map matters | " if matters else "") + " | ".join(scenes) + " | paper |"
    lines = [head, "|---" * (len(scenes) + 3 + matters) + "|"]
    for stem, label, paper in ROWS:
        r = found.get(stem)
        if r is None:
            continue
        cells = [f"{100 * r['map_accuracy']:.2f} / {100 * r['plan_accuracy']:.2f}"]
        if matters:
            m = r.get("plan_accuracy_where_map_matters")
            cells.append("-" if m is None else f"{100 * m:.2f} ({r['cells_where_map_matters']} "
                         "cells)")
        cells += [f"{100 * r['by_scene'][s]['map_accuracy']:.2f} / "
                  f"{100 * r['by_scene'][s]['plan_accuracy']:.2f}" if s in r["by_scene"]
                  else "-" for s in scenes]
        cells.append(f"{paper[0]:.2f} / {paper[1]:.2f}" if paper else "-")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: The rows of ``gain_figure``: (file stem, the trivial map's row through the same planner,
#: label).
GAIN_ROWS = (("spt", "trivial", "SPT mapper"), ("gppn", "trivial_gppn", "GPPN mapper"),
             ("vin", "trivial_vin", "VIN mapper"), ("classical", "trivial", "Classical"))


def gain_figure(results: Path, split: str, out: Path,
                rescored: tuple[Path, str] | None = None) -> list[str]:
    """Per scene of a split, each mapper's map accuracy, plan accuracy and plan accuracy where
    the map matters minus the trivial map's through the same planner (points; above 0: the
    learned map pays). Returns the rows drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    found = load_rows(results, split, rescored)
    rows = [(found.get(a), found.get(b), label) for a, b, label in GAIN_ROWS]
    rows = [r for r in rows if r[0] and r[1]]
    if not rows:
        raise FileNotFoundError(f"{results}: no mapper and trivial-map results for {split}")
    scenes = sorted({s for r, _, _ in rows for s in r["by_scene"]})
    keys = ("map_accuracy", "plan_accuracy", "plan_accuracy_where_map_matters")
    fig, axes = plt.subplots(3, 1, figsize=(max(6.0, 0.9 * len(scenes) + 2), 8.4), sharex=True)
    width = 0.8 / len(rows)
    x = np.arange(len(scenes))
    for k, (r, t, label) in enumerate(rows):
        for ax, key in zip(axes, keys, strict=True):
            gain = [100 * (r["by_scene"][s].get(key, np.nan) - t["by_scene"][s].get(key, np.nan))
                    if s in r["by_scene"] and s in t["by_scene"] else np.nan for s in scenes]
            ax.bar(x + (k - (len(rows) - 1) / 2) * width, gain, width, label=label)
    for ax, what in zip(axes, ("map accuracy", "plan accuracy", "plan accuracy\nwhere the map "
                                "matters"), strict=True):
        ax.axhline(0, color="k", lw=0.8)
        ax.set_ylabel(f"{what}\nminus the trivial map's (points)", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8, ncol=len(rows))
    axes[-1].set_xticks(x, scenes, rotation=30, ha="right", fontsize=8)
    fig.suptitle(f"What a learned map adds to the trivial one ({split} scenes)", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return [label for _, _, label in rows]


#: The anytime study's rows: (planner, label, paper's success rate %).
ANYTIME_ROWS = (
    ("spt", "SPT", 78.0), ("gppn", "GPPN", 47.2), ("vin", "VIN", 43.5),
    ("fmm-window", "FMM in the same {m}x{m} window (exact)", None),
    ("fmm", "FMM on the whole partial map (classical)", None),
    ("fmm-true", "FMM on the whole true map (upper bound)", None),
)


def anytime_table(files: list[tuple[str, Path]]) -> str:
    """Success / SPL (%) per planner and scene from ``e2e.anytime_eval`` JSONs, each given as
    (what its learned planners were trained on, path); exact planners once per observation."""
    found = [(what, json.loads(p.read_text())) for what, p in files if p.exists()]
    if not found:
        return "(no results yet)"
    scenes = sorted({s for _, r in found for s in r["by_scene"]})
    lines = ["| planner | trained on | observation | success / SPL (%) | decisions | "
             "ms / decision | " + " | ".join(f"{s} success" for s in scenes)
             + " | paper success |", "|---" * (len(scenes) + 7) + "|"]
    done = set()
    for what, r in found:
        m = r.get("window", 15)  # results before --window: the 15x15 window
        views = r.get("symmetries", 1)  # before --symmetries: the planner alone
        for name, label, paper in ANYTIME_ROWS:
            p = r["planners"].get(name)
            learned = name in ("spt", "gppn", "vin")
            key = (name, r["observe"], what if learned else "", m, views if learned else 1)
            if p is None or key in done:
                continue
            done.add(key)
            label = label.format(m=m)
            if learned and m != 15:
                label = f"{label}, {m}x{m} window"
            if learned and views > 1:
                label = f"{label}, mean of {views} symmetries"
            cells = [label, what if learned else "-", r["observe"],
                     f"{100 * p['success']:.1f} / {100 * p['spl']:.1f}",
                     f"{p['decisions']:.1f}", f"{p['ms_per_decision']:.1f}"]
            cells += [f"{100 * r['by_scene'][s][name]['success']:.1f}"
                      if name in r["by_scene"].get(s, {}) else "-" for s in scenes]
            cells.append(f"{paper:.1f}" if paper else "-")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def fmm_table(results: Path) -> str:
    """Action accuracy and MSE of the FMM-trained and action-distance checkpoints on the FMM
    test set (``results/fmm/<checkpoint>_on_fmm_test.json``, from
    ``scripts/train_fmm.sh eval``)."""
    lines = ["  | planner | trained on | accuracy (%) | mse | ms / map |",
             "  |---|---|---|---|---|"]
    for m, label in (("spt", "SPT"), ("gppn", "GPPN"), ("vin", "VIN")):
        for suffix, what in (("_fmm", "FMM distances"), ("", "action distances")):
            f = results / f"{m}_nav15{suffix}_on_fmm_test.json"
            if f.exists():
                r = json.loads(f.read_text())
                lines.append(f"  | {label} | {what} | {100 * r['accuracy']:.2f} | "
                             f"{r['mse']:.3f} | {r['ms_per_map']:.2f} |")
    return "\n".join(lines)


#: Manipulation (issue 10): planners and supervisions of the rows, the paper's map / plan %
#: (Table 3 for dense, Table 4 for the others).
ARM_PAPER = {
    "dense": {"vin": (81.25, 66.45), "gppn": (85.57, 82.13), "spt": (98.96, 98.42)},
    "noisy": {"vin": (75.68, 60.78), "gppn": (80.13, 76.11), "spt": (96.35, 95.83)},
    "sparse": {"vin": (70.16, 60.23), "gppn": (72.73, 75.13), "spt": (80.15, 97.18)},
    "noisy-sparse": {"vin": (70.22, 58.97), "gppn": (70.08, 72.85), "spt": (77.17, 94.34)},
}
ARM_LABELS = {"spt": "SPT", "gppn": "GPPN", "vin": "VIN"}


#: The arm mapper's encoders (``e2e.arm.mapper``) and the suffix of their runs' names.
ARM_ENCODERS = {"grid": "", "polar": "_polar"}


def arm_stem(planner: str, supervision: str, encoder: str = "grid") -> str:
    """The checkpoint (and result) name of a manipulation mapper."""
    tail = "" if supervision == "dense" else "_" + supervision.replace("-", "_")
    return f"e2e_{planner}_manip18{tail}{ARM_ENCODERS[encoder]}"


def arm_result(results: Path, stem: str, split: str) -> dict | None:
    """``RESULTS/<stem>_<split>.json`` (``e2e.evaluate --json``), or None without it."""
    f = results / f"{stem}_{split}.json"
    return json.loads(f.read_text()) if f.exists() else None


def arm_table(results: Path, splits: tuple[str, ...] = ("test", "more")) -> str:
    """Map / plan accuracy (%) of the manipulation mappers and the planner-only baselines on
    each split (``RESULTS/<stem>_<split>.json``, ``e2e.evaluate --json``; the first split is
    the paper's test set), ours beside the paper's."""
    def load(stem: str, split: str) -> dict | None:
        return arm_result(results, stem, split)

    def cell(stem: str, split: str, planner: str | None = None) -> str:
        r = load(stem, split)
        if r is None:
            return "-"
        text = f"{100 * r['map_accuracy']:.2f} / {100 * r['plan_accuracy']:.2f}"
        views = r.get("turns", 1) * (2 if r.get("mirror") else 1)
        if views > 1:  # test-time views (e2e.arm.mapper.ArmMapper.views)
            text += f" ({views} views)"
        free = load(f"free_{planner}", split) if planner else None
        if free and abs(r["map_accuracy"] - free["map_accuracy"]) < 0.001:
            text += " (= the all-free map: nothing learned)"
        return text

    heads = {"test": "test (0-5 circles)", "more": "More Obstacles (15-20)"}
    lines = ["| Mapper | encoder | supervision | " + " | ".join(
        f"ours, {heads.get(s, s)}: map / plan %" for s in splits) + " | paper (test) |",
        "|---|---|---|" + "---|" * len(splits) + "---|"]
    for stem, label in (("free", "none: every configuration free"),
                        ("oracle", "none: true configuration space"),
                        ("geometric", "classical: a link over an obstacle pixel (knows the arm; "
                         "no learning)")):
        for planner, name in ARM_LABELS.items():
            cells = [cell(f"{stem}_{planner}", s) for s in splits]
            if any(c != "-" for c in cells):
                lines.append(f"| {label} + {name} | - | - | " + " | ".join(cells) + " | - |")
    for sup, rows in ARM_PAPER.items():
        for planner, paper in rows.items():
            for encoder in ARM_ENCODERS:
                cells = [cell(arm_stem(planner, sup, encoder), s, planner) for s in splits]
                if all(c == "-" for c in cells):
                    if encoder != "grid":  # other encoders: rows once they have results
                        continue
                    cells = ["not trained yet"] + ["-"] * (len(splits) - 1)
                lines.append(f"| {ARM_LABELS[planner]} (through frozen {ARM_LABELS[planner]})"
                             f" | {encoder} | {sup} | " + " | ".join(cells) +
                             f" | {paper[0]:.2f} / {paper[1]:.2f} |")
    return "\n".join(lines)


def arm_supervision_values(results: Path, split: str = "test") -> dict:
    """For each supervision and planner: ours (map, plan %, encoder; the polar encoder's run
    where it has a result, else the grid's, else None), the paper's (map, plan %) and the
    all-free map's plan % through that planner and its map % (None without its result)."""
    def load(stem: str) -> dict | None:
        return arm_result(results, stem, split)

    values = {}
    for sup, rows in ARM_PAPER.items():
        for planner, paper in rows.items():
            ours = None
            for encoder in ("polar", "grid"):
                r = load(arm_stem(planner, sup, encoder))
                if r is not None:
                    ours = (100 * r["map_accuracy"], 100 * r["plan_accuracy"], encoder)
                    break
            free = load(f"free_{planner}")
            values[sup, planner] = {
                "ours": ours, "paper": paper,
                "free": None if free is None else 100 * free["plan_accuracy"],
                "free_map": None if free is None else 100 * free["map_accuracy"]}
    return values


def arm_supervision_figure(results: Path, out: Path, split: str = "test") -> dict:
    """Map and plan accuracy by supervision (the paper's Tables 3 and 4), one bar per planner:
    ours (hatched where only the grid encoder's run has a result), the paper's as a black tick,
    the all-free map as a dashed line (map) and through each planner as a cross (plan)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = arm_supervision_values(results, split)
    sups, planners = list(ARM_PAPER), list(ARM_LABELS)
    colours = {"spt": "tab:blue", "gppn": "tab:orange", "vin": "tab:green"}
    width = 0.8 / len(planners)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    for k, (ax, what) in enumerate(zip(axes, ("map", "plan"), strict=True)):
        for j, planner in enumerate(planners):
            for i, sup in enumerate(sups):
                v, x = values[sup, planner], i + (j - (len(planners) - 1) / 2) * width
                if v["ours"] is not None:
                    ax.bar(x, v["ours"][k], width * 0.9, color=colours[planner],
                           hatch="//" if v["ours"][2] == "grid" else None)
                else:
                    ax.text(x, 51, "not trained", rotation=90, fontsize=6, ha="center")
                ax.plot([x - width / 2, x + width / 2], [v["paper"][k]] * 2, "k-", lw=2)
                if what == "plan" and v["free"] is not None:
                    ax.plot(x, v["free"], "x", color="0.3", ms=5)
        ax.set_xticks(range(len(sups)), sups)
        ax.set_ylim(50, 100)
        ax.set_title(f"{what} accuracy % ({split})", fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    free_map = [v["free_map"] for v in values.values() if v["free_map"] is not None]
    if free_map:  # the same all-configurations-free map whatever the planner
        axes[0].axhline(free_map[0], color="0.3", ls="--", lw=1)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Patch(color=colours[p], label=ARM_LABELS[p]) for p in planners] + [
        Patch(facecolor="white", edgecolor="k", hatch="//", label="grid encoder (else polar)"),
        Line2D([], [], color="k", lw=2, label="paper"),
        Line2D([], [], color="0.3", ls="--", lw=1, label="all-free map"),
        Line2D([], [], color="0.3", marker="x", ls="", label="all-free map + planner")]
    fig.legend(handles=handles, loc="center right", fontsize=7)
    fig.suptitle("Manipulation mappers through their frozen planners, by supervision", fontsize=9)
    fig.tight_layout(rect=(0, 0, 0.84, 1))
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return values


def save_examples(fig, axes, title: str, out: Path) -> None:
    """Finish an examples figure: no ticks, the title, saved to ``out`` (folders made)."""
    import matplotlib.pyplot as plt

    for ax in np.ravel(axes):
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)


def arm_figure(checkpoint: Path, data: Path, out: Path, maps: int = 3, seed: int = 0) -> None:
    """The paper's Appendix E examples: workspace, true and predicted configuration space,
    the planner's distances from the prediction and the true distances."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import torch

    from e2e.arm.mapper import ArmData
    from e2e.model import load_e2e

    mapper, planner, info = load_e2e(checkpoint, kind="e2e_manip")
    ds = ArmData(data)
    pick = np.random.default_rng(seed).choice(len(ds), size=maps, replace=False)
    fig, axes = plt.subplots(maps, 5, figsize=(11, 2.3 * maps))
    for row, i in zip(np.atleast_2d(axes), pick, strict=True):
        with torch.no_grad():
            pred_map = mapper(ds.workspace[i: i + 1])
            pred = planner(pred_map, ds.goals[i: i + 1])[0].numpy()
        g, dist = ds.goals[i].numpy(), ds.dist[i].numpy()
        vmax = float(dist.max())
        row[0].imshow(ds.workspace[i].numpy(), cmap="gray_r", origin="lower")
        row[0].set_title("workspace", fontsize=8)
        for ax, img, title, kw in (
                (row[1], ds.maps[i], "true configuration space", dict(cmap="gray_r", vmin=0,
                                                                      vmax=1)),
                (row[2], pred_map[0].numpy(), "predicted (p collision)",
                 dict(cmap="gray_r", vmin=0, vmax=1)),
                (row[3], pred, "planner distances", dict(cmap="viridis", vmin=-1, vmax=vmax)),
                (row[4], dist, "ground truth", dict(cmap="viridis", vmin=-1, vmax=vmax))):
            ax.imshow(img, **kw)
            ax.plot(g[1], g[0], "r*", ms=9)
            ax.set_title(title, fontsize=8)
    sup = info["training"]["supervision"]
    save_examples(fig, axes, f"{Path(checkpoint).stem} ({sup} supervision) on "
                  f"{Path(data).name}; rows: theta1, columns: theta2; red star: goal", out)


ERROR_COLOURS = np.array([[1.0, 1.0, 1.0], [0.7, 0.7, 0.7], [0.85, 0.1, 0.1],
                          [0.1, 0.3, 0.9]])  # right free, right colliding, missed, false


def arm_errors(checkpoint: Path, data: Path, out: Path, maps: int = 4, count: int = 200,
               seed: int = 0) -> dict:
    """Where a mapper's configuration space is wrong, beside the classical geometric map's
    (``--baseline geometric``): per configuration missed collisions (red) and false ones
    (blue), for ``maps`` of the first ``count`` maps of ``data``; the rates over all
    ``count``, and the share of the errors on the bands' edges (``e2e.arm.mapper.edge_cells``),
    in the title and returned."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from e2e.arm.mapper import ArmData, edge_cells, predict_maps
    from e2e.model import load_e2e

    mapper, _, _ = load_e2e(checkpoint, kind="e2e_manip")
    ds = ArmData(data, count)
    true = ds.maps.astype(bool)
    preds = {name: predict_maps(m, ds, len(ds)).numpy() >= 0.5
             for name, m in (("mapper", mapper), ("geometric", "geometric"))}
    edge = edge_cells(ds.maps)
    stats = {}
    for name, pred in preds.items():
        wrong = pred != true
        stats[name] = {"wrong": float(wrong.mean()), "missed": float((wrong & true).mean()),
                       "false": float((wrong & ~true).mean()),
                       "on_edges": float((wrong & edge).sum() / max(wrong.sum(), 1))}
    labels = {"mapper": f"{Path(checkpoint).name} ({len(mapper.views())} views)",
              "geometric": "geometric"}
    pick = np.random.default_rng(seed).choice(len(ds), size=min(maps, len(ds)), replace=False)
    fig, axes = plt.subplots(len(pick), 3, figsize=(7.5, 2.5 * len(pick)), squeeze=False)
    for row, i in zip(axes, pick, strict=True):
        row[0].imshow(ds.workspace[i].numpy(), cmap="gray_r", origin="lower")
        row[0].set_title("workspace", fontsize=8)
        for ax, name in zip(row[1:], preds, strict=True):
            pred, t = preds[name][i], true[i]
            kind = np.where(pred == t, t.astype(int), np.where(t, 2, 3))
            ax.imshow(ERROR_COLOURS[kind])
            ax.set_title(f"{labels[name]}: {100 * (pred == t).mean():.1f}% right", fontsize=8)
    text = "\n".join(f"{labels[k]} {100 * v['wrong']:.2f}% wrong ({100 * v['missed']:.2f} "
                     f"missed, {100 * v['false']:.2f} false; {100 * v['on_edges']:.0f}% of "
                     f"them on edges)" for k, v in stats.items())
    save_examples(fig, axes, f"red: missed collision, blue: false collision, gray: colliding\n"
                  f"first {len(ds)} maps of {Path(data).name}:\n{text}", out)
    return stats


def figure(checkpoint: Path, data: Path, out: Path, crops: int = 3, seed: int = 0) -> None:
    """Three crops: four views of one cell, true map, predicted map, the planner's distances
    from the predicted map, and the true distances."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import torch

    from e2e.model import load_e2e
    from e2e.nav.dataset import RenderedDataset

    mapper, planner, info = load_e2e(checkpoint)
    ds = RenderedDataset(data, image_size=mapper.cfg.image_size)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(ds), size=crops, replace=False)
    fig, axes = plt.subplots(crops, 8, figsize=(16, 2.2 * crops))
    for row, i in zip(np.atleast_2d(axes), pick, strict=True):
        item = ds[int(i)]
        with torch.no_grad():
            pred_map = mapper(item["views"][None], item["observed"][None])
            pred = planner(pred_map, item["goals"][None])[0].numpy()
        obs = np.argwhere(item["observed"].numpy())
        r, c = obs[len(obs) // 2]
        for k in range(4):
            row[k].imshow(item["views"][r, c, k].numpy())
            row[k].set_title(f"cell ({r},{c}) view {k}", fontsize=8)
        g = item["goals"].numpy()
        vmax = float(item["dist"].max())
        for ax, img, title, kw in (
                (row[4], item["maps"].numpy(), "true map", dict(cmap="gray_r", vmin=0, vmax=1)),
                (row[5], pred_map[0].numpy(), "predicted map", dict(cmap="gray_r", vmin=0,
                                                                     vmax=1)),
                (row[6], pred, "planner distances", dict(cmap="viridis", vmin=-1, vmax=vmax)),
                (row[7], item["dist"].numpy(), "ground truth", dict(cmap="viridis", vmin=-1,
                                                                      vmax=vmax))):
            ax.imshow(img, **kw)
            ax.plot(g[1], g[0], "r*", ms=10)
            if ax in (row[4], row[5]):
                ax.plot(c, r, "bs", ms=4, mfc="none")
            ax.set_title(title, fontsize=8)
    save_examples(fig, axes, f"{Path(checkpoint).stem} on {Path(data).name} (red star: goal; "
                  "blue square: the cell whose views are shown)", out)


def curves(logs: list[Path], out: Path) -> None:
    """Learning curves, one line per ``e2e.train`` log (``log.csv``; named by its file, less
    ``_log`` / ``log``): the training loss at each logged step (the steps' own crops: what
    moves first, and what a short run shows), then validation map and plan accuracy and
    loss against the step."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6))
    keys = (("train_loss", "training loss (MSE, its crops)", 1),
            ("val_map_accuracy", "validation map accuracy (%)", 100),
            ("val_plan_accuracy", "validation plan accuracy (%)", 100),
            ("val_loss", "validation MSE", 1))
    for log in logs:
        with log.open() as f:
            every = list(csv.DictReader(f))
        if not any(r.get("val_map_accuracy") for r in every):
            raise ValueError(f"{log}: no validation rows (an e2e.train log.csv?)")
        name = log.stem.removesuffix("_log") if log.stem != "log" else log.parent.name
        for ax, (key, label, scale) in zip(axes, keys, strict=True):
            rows = [r for r in every if r.get(key)]
            ax.plot([int(r["step"]) for r in rows], [scale * float(r[key]) for r in rows],
                    marker=".", label=name)
            ax.set_xlabel("step")
            ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)


def write_table(readme: str, text: str, marker: str) -> None:
    """Print ``text`` and write it into ``readme`` between its ``marker`` comments, saying
    on stderr when the README or its markers are missing (the table is then only printed)."""
    print(text)
    path = Path(readme)
    if not path.exists():
        print(f"{readme}: not found; table not written", file=sys.stderr)
    elif not rewrite_readme(path, text, marker=marker):
        print(f"{readme}: no <!-- {marker}:start --> / <!-- {marker}:end --> markers; "
              "table not written", file=sys.stderr)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m e2e.report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", default="results/e2e")
    ap.add_argument("--split", default="test")
    ap.add_argument("--rescored", nargs=2, metavar=("DIR", "SPLIT2"), default=None,
                    help="some scenes of --split scored again: DIR/<row>_SPLIT2.json replace "
                    "those scenes of each row and its totals are pooled again; rows that read "
                    "the views and were not scored again are left out")
    ap.add_argument("--readme", default=DOCS, help="the page (or folder of pages) whose "
                    "table markers are rewritten (docs: the page that has them)")
    ap.add_argument("--figure", nargs=2, metavar=("CHECKPOINT", "DATA"), default=None)
    ap.add_argument("--figure-crops", type=int, default=3, help="crops in --figure (3)")
    ap.add_argument("--figure-out", default=None,
                    help="the PNG of --figure (docs/e2e_examples.png) or --curves "
                    "(docs/e2e_curves.png)")
    ap.add_argument("--anytime", nargs="*", metavar="WHAT=JSON", default=None,
                    help="write the anytime table instead (between anytime markers), from "
                    "e2e.anytime_eval JSONs, e.g. 'FMM distances=results/anytime/anytime.json'")
    ap.add_argument("--marker", default="anytime",
                    help="with --anytime: the README markers to write between")
    ap.add_argument("--fmm", default=None, metavar="DIR",
                    help="write the FMM-target table (between fmm markers) from DIR")
    ap.add_argument("--arm", default=None, metavar="DIR",
                    help="write the manipulation table (between e2e_manip markers) from DIR")
    ap.add_argument("--arm-bars", default=None, metavar="PNG",
                    help="with --arm: also draw map / plan accuracy by supervision to PNG")
    ap.add_argument("--arm-figure", nargs=3, metavar=("CHECKPOINT", "DATA", "PNG"),
                    action="append", default=[], help="draw manipulation examples")
    ap.add_argument("--arm-errors", nargs=3, metavar=("CHECKPOINT", "DATA", "PNG"),
                    default=None, help="draw where a manipulation mapper's configuration "
                    "space is wrong, beside the geometric map's")
    ap.add_argument("--gain-figure", default=None, metavar="PNG",
                    help="with the table of --split: also draw each mapper's gain over the "
                    "trivial map per scene to PNG")
    ap.add_argument("--curves", nargs="+", metavar="LOG", default=None,
                    help="draw learning curves of e2e.train logs (to --figure-out)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.curves:
        out = Path(args.figure_out or "docs/e2e_curves.png")  # never the examples' file
        curves([Path(p) for p in args.curves], out)
        print(f"wrote {out}")
    elif args.arm_errors:
        ck, data, png = args.arm_errors
        stats = arm_errors(Path(ck), Path(data), Path(png))
        print(json.dumps(stats, indent=1))
        print(f"wrote {png}")
    elif args.arm or args.arm_figure:
        if args.arm:
            write_table(args.readme, arm_table(Path(args.arm)), "e2e_manip")
            if args.arm_bars:
                arm_supervision_figure(Path(args.arm), Path(args.arm_bars))
                print(f"wrote {args.arm_bars}")
        for ck, data, png in args.arm_figure:
            arm_figure(Path(ck), Path(data), Path(png))
            print(f"wrote {png}")
    elif args.fmm:
        write_table(args.readme, fmm_table(Path(args.fmm)), "fmm")
    elif args.anytime is not None:
        files = [(a.split("=", 1)[0], Path(a.split("=", 1)[1])) for a in args.anytime]
        write_table(args.readme, anytime_table(files), args.marker)
    else:
        marker = "e2e" if args.split == "test" else f"e2e_{args.split}"  # a table per split
        rescored = (Path(args.rescored[0]), args.rescored[1]) if args.rescored else None
        write_table(args.readme, table(Path(args.results), args.split, rescored), marker)
        if args.gain_figure:
            drawn = gain_figure(Path(args.results), args.split, Path(args.gain_figure),
                                rescored)
            print(f"wrote {args.gain_figure} ({', '.join(drawn)})")
        if args.figure:
            out = Path(args.figure_out or "docs/e2e_examples.png")
            figure(Path(args.figure[0]), Path(args.figure[1]), out, crops=args.figure_crops)
            print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

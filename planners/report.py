"""Results tables and figures from evaluation JSONs: ``python -m planners.report``.

Reads ``RESULTS/<planner>_<set>.json`` (written by ``planners.evaluate --json``) and rewrites,
between their ``<!-- MARKER:start -->`` and ``<!-- MARKER:end -->`` markers, the paper's Table 1
(in distribution, ``results``) and Table 2 (out of distribution, ``results_ood``) with our
accuracy beside the paper's, every size (M = 15 / 30 / 50, manipulation 18 / 36; a cell not
evaluated yet shows ``-``), and the runtime table (``runtime``: ms a map on the navigation test
sets, BFS beside the models). Draws Figure 6 (MSE against action distance, a
panel per in-distribution set: ``docs/fig6_mse_by_distance.png``; the out-of-distribution sets:
``docs/fig6_ood_mse_by_distance.png``) and Figure 5 at each size with shipped checkpoints
(input, each model's prediction, ground truth: :data:`FIG5`).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from planners.models import MODELS as REGISTRY

MODELS = tuple(REGISTRY)
LABELS = {name: cls.label for name, cls in REGISTRY.items()}

#: The paper's Table 1 (in distribution) and Table 2 (out of distribution) as our evaluation
#: sets: (file stem, column title, paper key). ``RESULTS/<model>_<stem>.json`` is a cell.
TABLE1 = (
    ("nav15_test", "Nav M=15", "nav15"),
    ("nav30_test", "Nav M=30", "nav30"),
    ("nav50_test", "Nav M=50", "nav50"),
    ("manip18_test", "Manip M=18", "manip18"),
    ("manip36_test", "Manip M=36", "manip36"),
)
TABLE2 = (
    ("nav15_more", "Nav M=15 More Obstacles", "nav15_more"),
    ("nav30_more", "Nav M=30 More Obstacles", "nav30_more"),
    ("nav50_more", "Nav M=50 More Obstacles", "nav50_more"),
    ("nav15_real", "Nav M=15 Real-World", "nav15_real"),
    ("nav30_real", "Nav M=30 Real-World", "nav30_real"),
    ("nav50_real", "Nav M=50 Real-World", "nav50_real"),
    ("manip18_more", "Manip M=18 More Obstacles", "manip18_more"),
    ("manip36_more", "Manip M=36 More Obstacles", "manip36_more"),
)
SETS = TABLE1 + TABLE2
#: The exact planner whose ``planners.evaluate`` JSONs the runtime table reads: batched BFS,
#: which on these unit-cost grids is Dijkstra (``planners.evaluate --planner dijkstra`` runs it).
EXACT = ("bfs",)

#: The paper's accuracy (%), Table 1 (in distribution) and Table 2 (out of distribution).
PAPER = {
    "vin": {"nav15": 86.19, "nav30": 83.62, "nav50": 80.84, "manip18": 75.06, "manip36": 74.27,
            "nav15_more": 49.05, "nav30_more": 62.05, "nav50_more": 70.64,
            "nav15_real": 49.91, "nav30_real": 56.67, "nav50_real": 71.16,
            "manip18_more": 65.27, "manip36_more": 59.81},
    "gppn": {"nav15": 97.10, "nav30": 96.17, "nav50": 91.97, "manip18": 89.06,
             "manip36": 87.23, "nav15_more": 90.68, "nav30_more": 89.93, "nav50_more": 84.86,
             "nav15_real": 90.11, "nav30_real": 91.07, "nav50_real": 88.32,
             "manip18_more": 79.86, "manip36_more": 80.79},
    "spt": {"nav15": 99.07, "nav30": 99.56, "nav50": 99.42, "manip18": 99.24, "manip36": 99.78,
            "nav15_more": 93.34, "nav30_more": 92.71, "nav50_more": 92.03,
            "nav15_real": 95.96, "nav30_real": 94.70, "nav50_real": 95.39,
            "manip18_more": 98.16, "manip36_more": 99.18},
}


#: The paper's runtime table (ms a map, 10,000 maps, their machine; SPT on a GPU): its
#: Dijkstra row stands beside our BFS (the same distances on unit-cost grids). Its A* row
#: (3.02 / 35.38 / 294.70) has no row of ours here (``docs/speed.md`` times A*).
PAPER_MS = {"bfs": {15: 4.17, 30: 43.82, 50: 371.05}, "spt": {15: 2.44, 30: 4.72, 50: 18.35}}


#: ``RESULTS/<model>_<set>_sym8.json``: the model averaged over the eight symmetries of the
#: square (``planners.evaluate --symmetries 8``, :mod:`planners.symmetry`), a row of its own
#: under the model's, with no paper figure (the paper plans with one pass)
SYM = "_sym8"


def load_results(results: Path) -> dict[tuple[str, str], dict]:
    """``(planner, set stem) -> planners.evaluate JSON`` for every file of the tables found;
    the symmetry averages under ``(model + SYM, stem)``."""
    out = {}
    for model in MODELS + EXACT + tuple(m + SYM for m in MODELS):
        for stem, _, _ in SETS:
            base, sym = (model[:-len(SYM)], SYM) if model.endswith(SYM) else (model, "")
            f = results / f"{base}_{stem}{sym}.json"
            if f.exists():
                out[model, stem] = json.loads(f.read_text())
    return out


def results_table(found: dict[tuple[str, str], dict], sets: tuple = TABLE1) -> str:
    """Markdown: one row per model, a column per set, each cell 'ours (paper)' in percent;
    a set not evaluated yet shows ``-`` beside the paper's figure. Under a model with
    symmetry averages in ``found`` (``SYM``), a row of them, without paper figures."""
    head = "| Method | " + " | ".join(title for _, title, _ in sets) + " |"
    lines = [head, "|---" * (len(sets) + 1) + "|"]
    for model in MODELS:
        cells = []
        for stem, _, key in sets:
            r = found.get((model, stem))
            ours = f"**{100 * r['accuracy']:.2f}**" if r else "-"
            cells.append(f"{ours} ({PAPER[model][key]:.2f})")
        lines.append(f"| {LABELS[model]} | " + " | ".join(cells) + " |")
        if any((model + SYM, stem) in found for stem, _, _ in sets):
            cells = [f"{100 * found[model + SYM, stem]['accuracy']:.2f}"
                     if (model + SYM, stem) in found else "-" for stem, _, _ in sets]
            lines.append(f"| {LABELS[model]}, mean of 8 symmetries (not the paper's) | "
                         + " | ".join(cells) + " |")
    return "\n".join(lines)


def runtime_table(found: dict[tuple[str, str], dict]) -> str:
    """Markdown: the paper's runtime table with our planners: ms a map on the navigation test
    set of each size (``planners.evaluate``'s batched wall time over the set), the paper's
    figure in brackets where it has one, and the machines the times came from."""
    sizes = [(stem, int(key[3:])) for stem, _, key in TABLE1 if key.startswith("nav")]
    rows = [m for m in EXACT + MODELS if any((m, stem) in found for stem, _ in sizes)]
    if not rows:
        raise FileNotFoundError("no planners.evaluate JSONs of the navigation test sets")
    lines = ["| Method | " + " | ".join(f"M={m}" for _, m in sizes) + " |",
             "|---" * (len(sizes) + 1) + "|"]
    machines: list[str] = []
    for model in rows:
        cells = []
        for stem, m in sizes:
            r = found.get((model, stem))
            paper = PAPER_MS.get(model, {}).get(m)
            cell = ms_text(r["ms_per_map"]) if r else "-"
            cells.append(cell + (f" ({paper:.2f})" if paper is not None else ""))
            if r:
                mc = r.get("machine", {})
                where = (f"{mc['cpu']}, {mc.get('threads', '?')} threads" if 'cpu' in mc
                         else "an earlier run that did not record its CPU")
                if r.get("device", "cpu") != "cpu":
                    where = str(r["device"])
                if where not in machines:
                    machines.append(where)
        label = "BFS (exact, batched; paper: Dijkstra)" if model == "bfs" else LABELS[model]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Measured on: " + "; ".join(machines) + ". The paper's figures (in brackets): "
                 "Dijkstra on their CPU, SPT on their GPU.")
    return "\n".join(lines)


def ms_text(ms: float) -> str:
    """Milliseconds to two decimals, or to two significant digits below 0.1 (BFS's 0.0026)."""
    return f"{ms:.2f}" if ms >= 0.1 else f"{ms:.2g}"


def k_rule_table(folder: Path) -> str:
    """Markdown: the K rule's timings (``experiments/k_rule.sh``, ``rule_m<M>_t<threads>.json``)
    as one row per (threads, batch); per size and GPPN width the K chosen and every K tried
    with its time as a multiple of SPT's, and SPT's own ms per map (range over the search)."""
    runs: dict[tuple[int, int], dict[int, dict]] = {}
    for f in sorted(folder.glob("rule_m*_t*.json")):
        threads = int(f.stem.rsplit("_t", 1)[1])
        for m, by_batch in json.loads(f.read_text())["choose_k"].items():
            for batch, entry in by_batch.items():
                runs.setdefault((threads, int(batch)), {})[int(m)] = entry
    if not runs:
        raise FileNotFoundError(f"{folder}: no rule_m<M>_t<threads>.json files")
    sizes = sorted({m for r in runs.values() for m in r})
    widths = sorted({n for r in runs.values() for e in r.values() for n in e if n != "vin"},
                    key=lambda n: int(n.rsplit("h", 1)[1]))
    cols = ["threads, batch", "SPT ms/map"] + [
        f"M={m}, GPPN {n.rsplit('h', 1)[1]} ch" for m in sizes for n in widths] + ["VIN"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for (threads, batch), by_m in sorted(runs.items()):
        spt = []
        for m in sizes:
            t = [x["spt_ms"] for e in by_m.get(m, {}).values() for x in e["times"].values()]
            spt.append(f"M={m} {min(t):.1f}-{max(t):.1f}" if t else f"M={m} -")
        row = [f"{threads}, {batch}", "; ".join(spt)]
        for m in sizes:
            for n in widths:
                e = by_m.get(m, {}).get(n)
                if e is None:
                    row.append("-")
                    continue
                tried = ", ".join(f"{k} {x['ratio']:.2f}x" for k, x in
                                  sorted(e["times"].items(), key=lambda kv: int(kv[0])))
                row.append(f"**K={e['k']}** ({tried})")
        vin = [f"M={m} K={v['k']} ({v['times'][str(v['k'])]['ratio']:.2f}x)" if v["k"] else
               f"M={m} none" for m in sizes if m in by_m for v in [by_m[m]["vin"]]]
        row.append(", ".join(vin))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def race_table(folder: Path) -> str:
    """Markdown: the equal-budget runs (``experiments/race.sh``) from their logs and checkpoint
    records, ``NAME_log.csv`` + ``NAME.json`` in ``folder``: per run its settings, how far it
    got (epochs, wall minutes and threads), the validation accuracy at 1, 2 and 4 epochs of
    its stage (the last validation at or before) and its best."""
    lines = ["| run (_sN: stage N) | settings | epochs run (this stage) | wall min (threads) | "
             "validation % at 1 / 2 / 4 "
             "epochs | best validation % (epoch) |", "|---|---|---|---|---|---|"]
    logs = sorted(folder.glob("*_log.csv"))
    if not logs:
        raise FileNotFoundError(f"{folder}: no NAME_log.csv files")
    for log in logs:
        name = log.name[: -len("_log.csv")]
        info = json.loads((folder / f"{name}.json").read_text())
        rows = [r for r in csv_rows(log) if r["val_accuracy"]]
        last = csv_rows(log)[-1]
        at = []
        for e in (1, 2, 4):
            before = [r for r in rows if float(r["epoch"]) <= e + 1e-9]
            at.append(f"{100 * float(before[-1]['val_accuracy']):.2f}" if before
                      and float(last["epoch"]) >= e - 1e-9 else "-")
        best = info["validation"]
        settings = ", ".join(f"{k}={v}" for k, v in info["config"].items() if k != "torus")
        lines.append(f"| `{name}` | {info['model']} {settings} | {float(last['epoch']):.2f} | "
                     f"{float(last['seconds']) / 60:.0f} ({info['training']['threads']}) | "
                     f"{' / '.join(at)} | {100 * best['val_accuracy']:.2f} "
                     f"({best['epoch']:.2f}) |")
    return "\n".join(lines)


RACE_RUN = re.compile(r"^(?P<chain>(?P<model>[a-z]+)_(?P<domain>nav15|manip18)_[a-z0-9]+)"
                      r"_s(?P<stage>[123])$")


class Curve(NamedTuple):
    """One chain's validation points ``(epochs, wall hours, accuracy)``; ``logged``: from its
    training logs (a line), or only the kept steps of a checkpoint record (points)."""

    points: list[tuple[float, float, float]]
    logged: bool = True


def race_curves(folder: Path, records: tuple[Path, ...] = ()) -> dict[str, dict[str, Curve]]:
    """The race's validation curves for a figure: per domain (``nav15``, ``manip18``), per
    chain (``gppn_nav15_k10h64``: a run's stages) the points ``(epochs, wall hours,
    accuracy)`` from ``folder``'s ``NAME_log.csv`` files, each stage placed after the end
    of the one before (its last logged epoch and second), or, where that one left no log,
    after its record's earlier stages (``init_offset``). ``records``: checkpoint JSONs whose
    logs were not kept (the shipped SPTs), each one point per stage (its kept step; stage 2
    after stage 1's kept step), named by the file."""
    runs = {}
    for log in sorted(folder.glob("*_log.csv")):
        m = RACE_RUN.match(log.name[: -len("_log.csv")])
        if m:
            runs[(m["domain"], m["chain"], int(m["stage"]))] = csv_rows(log)
    curves: dict[str, dict[str, list]] = {}
    ends: dict[tuple[str, str], tuple[int, float, float]] = {}  # a chain's last placed stage
    for (domain, chain, stage), rows in sorted(runs.items()):
        epoch0 = hours0 = 0.0
        if stage > 1:
            last = ends.get((domain, chain))
            if last and last[0] == stage - 1:
                _, epoch0, hours0 = last
            elif (start := init_offset(folder / f"{chain}_s{stage}.json")) is not None:
                epoch0, hours0 = start
            else:
                continue  # neither its last stage's log nor its record: no place on the axis
        ends[(domain, chain)] = (stage, epoch0 + float(rows[-1]["epoch"]),
                                 hours0 + float(rows[-1]["seconds"]) / 3600)
        curves.setdefault(domain, {}).setdefault(chain, Curve([])).points.extend(
            (epoch0 + float(r["epoch"]), hours0 + float(r["seconds"]) / 3600,
             float(r["val_accuracy"])) for r in rows if r["val_accuracy"])
    for path in records:
        stages = record_stages(json.loads(path.read_text()))
        meta = stages[-1]["train_meta"]
        domain = f"{meta['domain']}{meta['size']}"
        points, epoch0, hours0 = [], 0.0, 0.0
        for st in stages:
            v = st["validation"]
            points.append((epoch0 + v["epoch"], hours0 + v["seconds"] / 3600, v["val_accuracy"]))
            epoch0, hours0 = points[-1][0], points[-1][1]
        curves.setdefault(domain, {})[f"{path.stem} (kept steps)"] = Curve(points, False)
    return curves


def init_offset(record: Path) -> tuple[float, float] | None:
    """Where a stage whose earlier stages left no log starts on the race figure's axes: its
    record's earlier stages' epochs in all and their seconds at their kept steps (the shipped
    SPT's, whose logs were not kept), in hours; None without a record or earlier stages."""
    if not record.exists():
        return None
    earlier = record_stages(json.loads(record.read_text()))[:-1]
    if not earlier:
        return None
    return (sum(float(stage_epochs(st)) for st in earlier),
            sum(st["validation"]["seconds"] for st in earlier) / 3600)


def plot_race_curves(curves: dict[str, dict[str, Curve]], out: Path) -> None:
    """Validation error (log scale) against epochs and against wall hours, a row per domain:
    the race's comparison at equal epochs and at equal CPU time in one picture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    domains = [d for d in ("nav15", "manip18") if d in curves]
    if not domains:
        raise FileNotFoundError("no race logs (NAME_log.csv of experiments/race.sh runs) to draw")
    fig, axes = plt.subplots(len(domains), 2, figsize=(11, 3.6 * len(domains)), squeeze=False)
    colours = {"spt": "C0", "gppn": "C1", "vin": "C2"}
    for row, domain in zip(axes, domains, strict=True):
        for i, (chain, curve) in enumerate(sorted(curves[domain].items())):
            model = chain.split("_")[0]
            style = {"linestyle": ("-", "--", ":")[i % 3], "marker": "."} if curve.logged \
                else {"marker": "o", "linestyle": "none"}
            for ax, x in zip(row, (0, 1), strict=True):
                ax.plot([p[x] for p in curve.points], [100 * (1 - p[2]) for p in curve.points],
                        color=colours.get(model, "C3"), label=chain, **style)
        for ax, xlabel in zip(row, ("epochs (each stage after the last)",
                                    "wall hours (logged)"), strict=True):
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("validation error %")
            ax.set_title(f"{domain}: validation error against "
                         f"{xlabel.split(' (')[0]}", fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
        reach = max(p[0] for curve in curves[domain].values() for p in curve.points)
        for stage_end in range(4, int(np.ceil(reach)), 4):  # the race's stages: 4 epochs each
            row[0].axvline(stage_end, color="grey", linewidth=0.8)
        row[0].legend(fontsize=7)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)


def record_stages(info: dict) -> list[dict]:
    """The records of each training stage of a checkpoint record, first stage first (a
    stage started with ``--init`` keeps its parent's record under ``init``)."""
    stages = []
    while info:
        stages.append(info)
        info = info.get("init")
    return stages[::-1]


def stage_epochs(record: dict) -> float | None:
    """The epochs one training stage ran: ``--epochs``, or for a run of ``--steps`` (the
    larger maps' queue legs) its steps at the epochs a step of its kept validation says."""
    t, v = record["training"], record.get("validation", {})
    if t.get("steps") and v.get("step"):
        return round(t["steps"] * v["epoch"] / v["step"], 2)
    return t.get("epochs")


def chain_epochs(info: dict) -> list[float]:
    """The epochs of each training stage of a checkpoint record, first stage first."""
    return [float(stage_epochs(st)) for st in record_stages(info)]


def validated_on(info: dict) -> tuple[str, int]:
    """The validation maps a checkpoint record was selected on: (file, count; 0 = all). Two
    records' validation accuracies compare only where these are equal."""
    return info["training"]["val"], info["training"].get("val_maps", 0)


def epochs_text(epochs: list[float]) -> str:
    """``8 (4 + 4)``: a chain's epochs in all, then per stage."""
    return f"{sum(epochs):g} ({' + '.join(f'{e:g}' for e in epochs)})"


def race_final_table(folder: Path) -> str:
    """Markdown: the race's final rows (``experiments/race_eval.sh``), one per ``folder/ROW/``
    holding the checkpoint's record (``checkpoint.json``) and a ``planners.evaluate`` JSON
    per test set (``<set stem>.json``): settings, epochs per stage, validation and test
    accuracy, ms per map on the first test set. One table per domain (the sets' prefix,
    nav15 or manip18), navigation first."""
    rows = sorted(d for d in folder.iterdir() if (d / "checkpoint.json").exists()) \
        if folder.is_dir() else []
    if not rows:
        raise FileNotFoundError(f"{folder}: no ROW/checkpoint.json folders")
    domains = {}
    for d in rows:
        found = [s for s in SETS if (d / f"{s[0]}.json").exists()]
        domains.setdefault(found[0][0].split("_")[0] if found else "", []).append(d)
    order = [s[0].split("_")[0] for s in SETS] + [""]
    return "\n\n".join(race_domain_table(domains[k], [s for s in SETS if s[0].startswith(k)])
                       for k in sorted(domains, key=order.index))


def race_domain_table(rows: list[Path], sets: list[tuple]) -> str:
    """The rows of :func:`race_final_table` of one domain, with that domain's test sets."""
    sets = [s for s in sets if any((d / f"{s[0]}.json").exists() for d in rows)]
    lines = ["| model | checkpoint | epochs (stages) | validation % | "
             + " | ".join(f"{title} %" for _, title, _ in sets) + " | ms / map |",
             "|---" * (5 + len(sets)) + "|"]
    for d in rows:
        info = json.loads((d / "checkpoint.json").read_text())
        found = {s: json.loads((d / f"{s}.json").read_text()) for s, _, _ in sets
                 if (d / f"{s}.json").exists()}
        settings = ", ".join(f"{k}={v}" for k, v in info["config"].items() if k != "torus")
        epochs = chain_epochs(info)
        accs = [f"{100 * found[s]['accuracy']:.2f}" if s in found else "-" for s, _, _ in sets]
        first = next(iter(found.values()), {})
        ms = f"{first['ms_per_map']:.2f}" if first else "-"
        lines.append(f"| {info['model']} {settings} | `{d.name}` | {epochs_text(epochs)} | "
                     f"{100 * info['validation']['val_accuracy']:.2f} | "
                     + " | ".join(accs) + f" | {ms} |")
    return "\n".join(lines)


def best_checkpoints_table(folder: Path) -> str:
    """Markdown: per model and validation set, the planner checkpoint of ``folder`` (the
    shipped ones), ``folder/archive/race`` (the equal-budget runs) and ``folder/archive/v1``
    (the first release's) with the highest recorded validation accuracy, its epochs per
    stage, and the others it was compared with. Only records scored on the same validation
    maps (file and count) are compared; a shipped file that is a copy of a race run's is one
    row, both named."""
    groups: dict[tuple, list] = {}
    copies: dict[str, list[str]] = {}  # record text -> its names, the shipped one first
    paths = [p for d in (folder, folder / "archive" / "race", folder / "archive" / "v1")
             for p in sorted(d.glob("*.json"))]
    for path in paths:
        text = path.read_text()
        info = json.loads(text)
        training, validation = info.get("training", {}), info.get("validation", {})
        if "val" not in training or "val_accuracy" not in validation or "model" not in info:
            continue  # not a planner checkpoint (a mapper, a depth network)
        name = path.relative_to(folder).with_suffix("").as_posix()
        if text in copies:
            copies[text].append(name)
            continue
        copies[text] = [name]
        key = (info["model"], *validated_on(info))
        groups.setdefault(key, []).append((validation["val_accuracy"], copies[text], info))
    if not groups:
        raise FileNotFoundError(f"{folder}: no planner checkpoint records")

    def named(names: list[str], prefix: str = "checkpoints/") -> str:
        return f"`{prefix}{names[0]}`" + "".join(f" (= `{n}`)" for n in names[1:])

    lines = ["| model | validation set (maps) | best checkpoint | validation % | epochs (stages) "
             "| kept at epoch (of its stage's) | compared with |", "|---" * 7 + "|"]
    order = ["spt", "gppn", "vin"] + sorted(REGISTRY)
    for model, val, maps in sorted(groups, key=lambda k: (
            k[1].endswith("fmm_val.npz"), not k[1].startswith("data/nav"), k[1],
            order.index(k[0]), -k[2])):  # action distances first, navigation first
        ranked = sorted(groups[model, val, maps], key=lambda r: -r[0])
        acc, names, info = ranked[0]
        epochs = chain_epochs(info)
        others = ", ".join(f"{named(n, '')} {100 * a:.2f}" for a, n, _ in ranked[1:]) or "-"
        lines.append(f"| {model} | `{val}` ({maps or 'all'}) | {named(names)} | "
                     f"{100 * acc:.2f} | {epochs_text(epochs)} | "
                     f"{info['validation']['epoch']:.2f} ({epochs[-1]:g}) | {others} |")
    return "\n".join(lines)


def csv_rows(path: Path) -> list[dict]:
    import csv

    with path.open() as f:
        return list(csv.DictReader(f))


#: Where the tables live: the first page under docs/ (sorted) that holds a table's markers.
DOCS = "docs"


def rewrite_readme(readme: Path, table: str, marker: str = "results") -> bool:
    """Replace what stands between ``<!-- MARKER:start -->`` and ``<!-- MARKER:end -->`` in
    ``readme``, or, when it is a folder, in the first of its ``*.md`` pages that has them."""
    pattern = re.compile(rf"(<!-- {marker}:start -->\n).*?(<!-- {marker}:end -->)", re.S)
    pages = sorted(Path(readme).rglob("*.md")) if Path(readme).is_dir() else [Path(readme)]
    for page in pages:
        text = page.read_text()
        if pattern.search(text):
            page.write_text(pattern.sub(lambda m: m.group(1) + table + "\n" + m.group(2), text))
            return True
    return False


def plot_mse_by_distance(found: dict, out: Path, sets: tuple = TABLE1) -> bool:
    """Figure 6: MSE against action distance, a panel per set of ``sets`` that has results
    (the paper's: navigation at M = 15 / 30 / 50), a line per model; False when none has."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sets = [s for s in sets if any((m, s[0]) in found for m in MODELS)]
    if not sets:
        return False
    fig, axes = plt.subplots(1, len(sets), figsize=(4 * len(sets), 3.2), squeeze=False)
    for ax, (stem, title, _) in zip(axes[0], sets, strict=True):
        for model in MODELS:
            r = found.get((model, stem))
            if not r:
                continue
            by = {int(k): v for k, v in r["mse_by_distance"].items() if int(k) > 0}
            ks = sorted(k for k in by if by[k][1] >= 20)  # skip distances with few cells
            ax.plot(ks, [by[k][0] for k in ks], label=LABELS[model])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("action distance")
        ax.set_ylabel("MSE (log scale)")
        ax.set_yscale("log")  # the short distances, where the models part, and the long tail
        ax.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return True


def plot_examples(checkpoints: dict[str, Path], datasets: list[Path], out: Path,
                  per_set: int = 1) -> None:
    """Figure 5: input, each model's prediction, ground truth, for examples of each set."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from planners.datasets import is_torus, load_dataset
    from planners.evaluate import checkpoint_planner

    rows = []
    for path in datasets:
        data = load_dataset(path)
        torus = is_torus(data["meta"])
        # examples with a long distance range show propagation best
        order = np.argsort(-data["dist"].reshape(len(data["dist"]), -1).max(1))[:per_set]
        preds = {}
        for model, ck in checkpoints.items():
            planner, _ = checkpoint_planner(str(ck), data["meta"])
            preds[model] = planner(data["maps"][order], data["goals"][order], torus)
        for j, i in enumerate(order):
            rows.append((path.stem, data["maps"][i], data["goals"][i], data["dist"][i],
                         {m: p[j] for m, p in preds.items()}))
    cols = 2 + len(checkpoints)
    fig, axes = plt.subplots(len(rows), cols, figsize=(2.2 * cols, 2.3 * len(rows)),
                             squeeze=False)
    for ax_row, (name, m, g, d, preds) in zip(axes, rows, strict=True):
        ax_row[0].imshow(m, cmap="Greys", vmin=0, vmax=1.5)
        ax_row[0].plot(g[1], g[0], "r*", ms=9)
        ax_row[0].set_title(f"input ({name})", fontsize=8)
        vmax = max(d.max(), 1)
        for ax, (model, p) in zip(ax_row[1:], preds.items(), strict=False):
            ax.imshow(np.ma.masked_where(m == 1, p), cmap="viridis", vmin=0, vmax=vmax)
            ax.set_title(LABELS[model], fontsize=9)
        ax_row[-1].imshow(np.ma.masked_less(d, 0), cmap="viridis", vmin=0, vmax=vmax)
        ax_row[-1].set_title("ground truth", fontsize=9)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def write_table(build, folder: Path, readme: Path, marker: str) -> int:
    """Print ``build(folder)`` and put it between the README's ``marker`` markers; 2 (with
    the reason) when the folder holds no usable files."""
    try:
        table = build(folder)
    except (FileNotFoundError, KeyError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(table)
    if not rewrite_readme(readme, table, marker):
        print(f"note: {readme} has no {marker} markers; table not written", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m planners.report", description=__doc__)
    ap.add_argument("--results", default="results", help="folder of evaluation JSONs")
    ap.add_argument("--readme", default=DOCS, help="the page (or folder of pages) whose "
                    "table markers are rewritten (docs: the page that has them)")
    ap.add_argument("--docs", default="docs", help="where the figures go")
    ap.add_argument("--checkpoints", default="checkpoints",
                    help="folder with <model>_nav15 / <model>_manip18 checkpoints (figure 5)")
    ap.add_argument("--data", default="data", help="folder with the test sets (figure 5)")
    ap.add_argument("--k-rule", metavar="DIR",
                    help="only rewrite the README's K-rule table from DIR (experiments/k_rule.sh)")
    ap.add_argument("--race", metavar="DIR",
                    help="only rewrite the README's equal-budget table from DIR (NAME_log.csv "
                    "+ NAME.json of each experiments/race.sh run)")
    ap.add_argument("--race-final", metavar="DIR",
                    help="only rewrite the README's final race table from DIR (a ROW/ folder "
                    "per checkpoint: checkpoint.json + planners.evaluate JSONs, "
                    "experiments/race_eval.sh)")
    ap.add_argument("--best", metavar="DIR",
                    help="only rewrite the README's best-checkpoint table from DIR's planner "
                    "checkpoints and DIR/race's (checkpoints)")
    ap.add_argument("--race-curves", metavar="PNG",
                    help="with --race: also draw validation error against epochs and wall "
                    "time (docs/race_curves.png)")
    ap.add_argument("--race-records", nargs="*", default=[], metavar="JSON",
                    help="with --race-curves: checkpoint records drawn as points (runs whose "
                    "logs were not kept, e.g. checkpoints/spt_nav15.json)")
    args = ap.parse_args(argv)
    if args.race and args.race_curves:
        plot_race_curves(race_curves(Path(args.race), tuple(map(Path, args.race_records))),
                         Path(args.race_curves))
        print(f"wrote {args.race_curves}")
    for folder, build, marker in ((args.race, race_table, "race"),
                                  (args.race_final, race_final_table, "race_final"),
                                  (args.k_rule, k_rule_table, "k_rule"),
                                  (args.best, best_checkpoints_table, "best")):
        if folder:
            return write_table(build, Path(folder), Path(args.readme), marker)
    found = load_results(Path(args.results))
    if not found:
        print(f"error: no <model>_<set>.json files in {args.results}", file=sys.stderr)
        return 2
    for sets, marker in ((TABLE1, "results"), (TABLE2, "results_ood")):
        table = results_table(found, sets)
        print(table)
        if not rewrite_readme(Path(args.readme), table, marker):
            print(f"note: {args.readme} has no {marker} markers; table not written",
                  file=sys.stderr)
    try:
        table = runtime_table(found)
    except FileNotFoundError:
        pass
    else:
        print(table)
        rewrite_readme(Path(args.readme), table, "runtime")
    docs = Path(args.docs)
    docs.mkdir(parents=True, exist_ok=True)
    plot_mse_by_distance(found, docs / "fig6_mse_by_distance.png", TABLE1)
    plot_mse_by_distance(found, docs / "fig6_ood_mse_by_distance.png", TABLE2)
    for task, png in FIG5.items():
        cks = {m: Path(args.checkpoints) / f"{m}_{task}" for m in MODELS
               if (Path(args.checkpoints) / f"{m}_{task}.json").exists()}
        sets = [Path(args.data) / f"{stem}.npz" for stem, _, _ in SETS
                if stem.split("_")[0] == task]
        sets = [s for s in sets if s.exists()]
        if cks and sets:
            plot_examples(cks, sets, docs / png)
    return 0


#: Figure 5 at each size: the shipped checkpoints ``<model>_<task>`` on that size's test sets
#: (one example of each), drawn into ``docs/<png>``. The paper's is M = 30.
FIG5 = {"nav15": "fig5_examples.png", "nav30": "fig5_examples_nav30.png",
        "nav50": "fig5_examples_nav50.png", "manip18": "fig5_manip_examples.png",
        "manip36": "fig5_manip36_examples.png"}


if __name__ == "__main__":
    sys.exit(main())

"""The five-minute demo (``make demo``): the three commands at demo scale and one plan across a
building map, each a command line you can copy, then a one-screen summary and a page of the
pictures, ``runs/demo/index.html``.

    python scripts/demo.py [--out runs/demo] [--fresh]

Each step's command is printed before it runs and its output goes to ``OUT/logs/``; a step
whose outputs are already there is skipped, so a rerun after a failure continues (``--fresh``
starts over). Exit status: 1 if a step failed (its log's tail is printed).
"""

from __future__ import annotations

import argparse
import html
import json
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass
class Step:
    name: str
    title: str
    command: str  # {py}: this Python; {d}: the demo folder
    outputs: list[str]  # relative to the demo folder; all there = the step is done
    figures: list[str] = field(default_factory=list)

    def line(self, d: Path) -> str:
        """One line of what the step showed, read from its outputs."""
        return LINES.get(self.name, lambda d: "")(d)


def read(d: Path, name: str) -> dict:
    return json.loads((d / name).read_text())


def e2e_line(j: dict) -> str:
    where = j.get("plan_accuracy_where_map_matters")
    return (f"map {100 * j['map_accuracy']:.1f}% / plan {100 * j['plan_accuracy']:.1f}%"
            + (f" ({100 * where:.1f}% on the {j['cells_where_map_matters']} cells where the "
               "map matters)" if where is not None and where == where else ""))


STEPS = [
    Step("plan", "planners.plan: the shipped SPT across a building map (S3DIS area 3), "
         "through a 15x15 window around the agent",
         "{py} -m planners.plan planners/real_maps/s3dis_area_3/area_3.yaml --start 3.0 7.7 "
         "--goal 20.0 0.0 --planner spt --out {d}/plan_spt.png --json {d}/plan_spt.json",
         ["plan_spt.json", "plan_spt.png"], ["plan_spt.png"]),
    Step("render", "e2e.render_dataset: a scene no mapper trained on (the bookstore), 10 "
         "crops, four 128 px views of each navigable cell they use",
         "{py} -m e2e.render_dataset scenes/test/bookstore --out {d}/rendered --maps-per-scene 10 "
         "--only-crop-cells --seed 7", ["rendered/summary.json"]),
    Step("mapper", "e2e.evaluate: the shipped mapper (views -> map) through the frozen SPT on "
         "those crops", "{py} -m e2e.evaluate --checkpoint checkpoints/e2e_spt_nav15 --data "
         "{d}/rendered --bf16 --json {d}/e2e_spt.json", ["e2e_spt.json"]),
    Step("trivial", "e2e.evaluate: the trivial map (free where a navigable cell faces it; no "
         "learning) and the true map, on the same crops",
         "{py} -m e2e.evaluate --baseline trivial --data {d}/rendered --json "
         "{d}/e2e_trivial.json && {py} -m e2e.evaluate --baseline oracle --data {d}/rendered "
         "--json {d}/e2e_oracle.json", ["e2e_trivial.json", "e2e_oracle.json"]),
    Step("examples", "e2e.report: views of one cell, the true and the predicted map, the "
         "planner's and the true distances",
         "{py} -m e2e.report --figure checkpoints/e2e_spt_nav15 {d}/rendered --figure-crops 2 "
         "--figure-out {d}/e2e_examples.png", ["e2e_examples.png"], ["e2e_examples.png"]),
    Step("generate", "scenes.generate + e2e.render_dataset: three small generated buildings, "
         "64 px views, 20 crops each",
         "{py} -m scenes.generate --count 3 --seed 0 --size 6 8 --out {d}/generated && {py} -m "
         "e2e.render_dataset {d}/generated --out {d}/rendered_generated --maps-per-scene 20 "
         "--image-size 64 --workers 2", ["rendered_generated/summary.json"]),
    Step("train", "e2e.train: a minute of the shipped recipe through the frozen SPT (two "
         "scenes train, the third validates). Why the validation lines are flat: a minute is "
         "about 16 steps on 2 cores, inside the recipe's 50 warm-up steps, too little to flip "
         "a cell of the thresholded validation map; the training loss (left, every step) "
         "varies with each step's scene and crops. The shipped mapper took 211 steps",
         "{py} -m e2e.train --planner spt --freeze --data {d}/rendered_generated "
         "--image-size 64 --epochs 8 --val-every 4 --log-every 1 --max-minutes 1 --out "
         "{d}/e2e_train/checkpoint --run-dir {d}/e2e_train && {py} -m e2e.report --curves "
         "{d}/e2e_train/log.csv --figure-out {d}/e2e_train_curves.png",
         ["e2e_train/checkpoint.json", "e2e_train_curves.png"], ["e2e_train_curves.png"]),
    Step("anytime", "e2e.anytime_eval: a point agent with 120 moves on the map it has seen so "
         "far (cafe, 2 episodes): SPT, Fast Marching on the partial map, on the true map",
         "{py} -m e2e.anytime_eval --scenes scenes/test/cafe --episodes 2 --planner spt fmm "
         "fmm-true --out-dir {d}/anytime", ["anytime/anytime.json"],
         ["anytime/trajectories.png", "anytime/spt_episode.gif"]),
]


def _plan(d: Path) -> str:
    j = read(d, "plan_spt.json")
    return (f"{'reached' if j['reached'] else 'did not reach'} the goal, {j['length']:.2f} m, "
            f"{j['ms']:.0f} ms")


def _render(d: Path) -> str:
    j = read(d, "rendered/summary.json")
    return f"{j['views']} views, {j['maps']} crops in {j['seconds']:.0f} s ({j['renderer']})"


def _trivial(d: Path) -> str:
    return (f"the trivial map: {e2e_line(read(d, 'e2e_trivial.json'))}; the true map: "
            f"{e2e_line(read(d, 'e2e_oracle.json'))}")


def _generate(d: Path) -> str:
    j = read(d, "rendered_generated/summary.json")
    return f"{j['scenes']} scenes, {j['views']} views"


def _train(d: Path) -> str:
    info = read(d, "e2e_train/checkpoint.json")
    best = info["validation"]
    return (f"best validation {e2e_line(best)} at step {best['step']} (validation scene "
            f"{', '.join(info['val_data']['scenes'])})")


def _anytime(d: Path) -> str:
    p = read(d, "anytime/anytime.json")["planners"]
    return "; ".join(f"{n} reached {100 * r['success']:.0f}%" for n, r in p.items())


LINES = {"plan": _plan, "render": _render,
         "examples": lambda d: "two of the held-out crops, mapped by the shipped mapper",
         "mapper": lambda d: "the shipped mapper: " + e2e_line(read(d, "e2e_spt.json")),
         "trivial": _trivial, "generate": _generate, "train": _train, "anytime": _anytime}


def run_step(step: Step, d: Path, logs: Path) -> tuple[str, float]:
    """Run one step (or skip it when its outputs are there); its status and seconds."""
    if all((d / o).exists() for o in step.outputs):
        return "skipped (done)", 0.0
    cmd = step.command.format(py=sys.executable, d=d.relative_to(REPO) if d.is_relative_to(REPO)
                              else d)
    print(f"\n== {step.name}: {step.title}\n$ {cmd.replace(sys.executable, 'python')}",
          flush=True)
    t0 = time.perf_counter()
    log = logs / f"{step.name}.log"
    with log.open("w") as f:
        proc = subprocess.run(cmd, shell=True, cwd=REPO, stdout=f, stderr=subprocess.STDOUT)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        tail = log.read_text().splitlines()[-15:]
        print("\n".join(tail), file=sys.stderr)
        return f"failed (exit {proc.returncode}; {log})", seconds
    return "ok", seconds


PAGE_CHECK = """<script>
// set by the page itself once loaded: how many of its images decoded (scripts/check_page.py)
window.addEventListener("load", () => {
  const imgs = [...document.images];
  const ok = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  document.body.dataset.images = ok + "/" + imgs.length;
});
</script>"""


def write_page(d: Path, rows: list[dict]) -> Path:
    """``d/index.html``: each step's title, command, one line and pictures."""
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>SPT demo</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
             "code{background:#f3f3f3;padding:2px 4px;display:block;white-space:pre-wrap;"
             "font-size:12px}img{max-width:100%;border:1px solid #ddd;margin:4px 0}"
             "</style></head><body>",
             "<h1>Spatial Planning Transformers: the five-minute demo</h1>",
             f"<p>Made by <tt>make demo</tt> ({html.escape(time.strftime('%Y-%m-%d %H:%M'))}"
             "); every figure below comes from the command above it, run from the checkout."
             "</p>"]
    for r in rows:
        parts.append(f"<h2>{html.escape(r['name'])}</h2><p>{html.escape(r['title'])}</p>")
        parts.append(f"<code>{html.escape(r['command'])}</code>")
        parts.append(f"<p><b>{html.escape(r['line'] or r['status'])}</b> "
                     f"({r['seconds']:.0f} s)</p>")
        for fig in r["figures"]:
            if (d / fig).exists():
                parts.append(f"<img src='{html.escape(fig)}' alt='{html.escape(fig)}'>")
    parts += [PAGE_CHECK, "</body></html>"]
    page = d / "index.html"
    page.write_text("\n".join(parts))
    return page


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python scripts/demo.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/demo")
    ap.add_argument("--fresh", action="store_true", help="remove OUT first")
    args = ap.parse_args(argv)
    d = (REPO / args.out).resolve()
    if args.fresh:
        shutil.rmtree(d, ignore_errors=True)
    logs = d / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    record = d / "steps.json"
    seconds = json.loads(record.read_text()) if record.exists() else {}
    rows, t0 = [], time.perf_counter()
    for step in STEPS:
        status, s = run_step(step, d, logs)
        if status == "ok":
            seconds[step.name] = s
            record.write_text(json.dumps(seconds, indent=1))
        line = ""
        if not status.startswith("failed"):
            try:
                line = step.line(d)
            except (OSError, KeyError, ValueError) as e:
                line = f"(could not read its output: {e})"
        rows.append({"name": step.name, "title": step.title, "status": status,
                     "seconds": seconds.get(step.name, s), "line": line,
                     "command": step.command.format(py="python", d=args.out),
                     "figures": [f for f in step.figures if (d / f).exists()]})
        if status.startswith("failed"):
            break
    write_page(d, rows)
    total = sum(r["seconds"] for r in rows)
    print(f"\n{'step':9s} {'s':>5s}  what it showed / its figure")
    for r in rows:
        print(f"{r['name']:9s} {r['seconds']:5.0f}  {r['line'] or r['status']}")
        for fig in r["figures"]:
            print(f"{'':16s}{args.out}/{fig}")
    print(f"{len(rows)} of {len(STEPS)} steps, {total / 60:.1f} min of steps "
          f"({(time.perf_counter() - t0) / 60:.1f} min this run); the page: {args.out}/index.html "
          f"(check it in a browser: python scripts/check_page.py {args.out}/index.html)")
    return 1 if any(r["status"].startswith("failed") for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())

"""Write the model card of the shipped checkpoints, ``checkpoints/README.md``, from their own
records (``checkpoints/NAME.json``) and the test results in ``results/``.

    python scripts/model_card.py [--out checkpoints/README.md]

A row a shipped checkpoint (the files at the top of ``checkpoints/``): what it does, what it
was trained on, its epochs (its stages' summed, following ``init``), its validation and test
figures, its size and SHA-256, and the command that made it.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from fileio import sha256  # noqa: E402
from planners.report import stage_epochs  # noqa: E402

HEADER = """# Shipped checkpoints

Each checkpoint is `NAME.safetensors` (weights) plus `NAME.json` (model class and settings,
training settings, data, seed, validation, git commit); nothing here is unpickled. Load one
with `planners.checkpoints.load_model` (planners), `e2e.model.load_e2e` (mappers) or by name
through the commands (`--planner spt` loads `spt_nav15`). Outside the checkout, point
`SPT_CHECKPOINTS` at this folder. Test figures are action accuracy (planners) or map / plan
accuracy (mappers), %, on the test sets of [docs/](../docs/); `archive/` keeps the first
release's planners (`v1/`), the race's stages (`race/`) and other intermediates that records
name. `e2e_spt_nav15.int8.json` holds the activation ranges that `e2e.evaluate --int8` runs the
mapper's trunk in int8 with (made by `python -m e2e.nav.quantize checkpoints/e2e_spt_nav15 --data
data/e2e/calib`, on training scenes; tied to the weights by their SHA-256).

This table is written by `python scripts/model_card.py`; do not edit it by hand.

"""


def pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.2f}"


def epochs(info: dict) -> str:
    """The epochs of a checkpoint's stages, summed along its ``init`` records."""
    stages, rec = [], info
    while isinstance(rec, dict) and "training" in rec:
        stages.append(stage_epochs(rec))
        rec = rec.get("init")
    stages = [s for s in stages if s is not None][::-1]
    total = sum(stages)
    return f"{total:g}" + (f" ({' + '.join(f'{s:g}' for s in stages)})" if len(stages) > 1
                          else "")


def result(path: Path, *keys: str) -> list[float | None]:
    if not path.exists():
        return [None] * len(keys)
    j = json.loads(path.read_text())
    return [j.get(k) for k in keys]


def describe(name: str, info: dict, results: Path) -> dict:
    """Task, data, validation, test and command of one checkpoint."""
    t = info.get("training", {})
    run = Path(str(t.get("out", name))).name
    if "kind" in info:  # a mapper
        planner = info["planner"]["model"].upper()
        if info["kind"] == "e2e_nav":
            task = (f"navigation mapper (views -> map, {info['mapper']['image_size']} px) "
                    f"through frozen {planner}")
            data = f"{len(info['data']['scenes'])} scenes, {info['data']['maps']} crops"
            # every crop of the validation scenes, as the selection scored them
            val = info.get("selected_on", {}).get("validation_all_crops") or info["validation"]
            test = result(results / "e2e" / f"{info['planner']['model']}_test.json",
                          "map_accuracy", "plan_accuracy")
            command = f"bash scripts/train_e2e.sh {run}, then experiments/select_e2e.py"
        else:
            task = (f"manipulation mapper ({t.get('arm_encoder', 'grid')} encoder, "
                    f"{t.get('supervision', 'dense')}) through frozen {planner}")
            data = t["data"][0]
            val = info["validation"]
            test = result(results / "e2e_manip" / f"{name}_test.json", "map_accuracy",
                          "plan_accuracy")
            command = f"bash scripts/train_e2e_manip.sh {run}"
        return {"task": task, "data": data,
                "val": f"{pct(val.get('map_accuracy'))} / {pct(val.get('plan_accuracy'))}",
                "test": f"{pct(test[0])} / {pct(test[1])}" if test[0] is not None else "-",
                "command": command}
    if "train_meta" in info:  # a planner
        meta = info["train_meta"]
        target = "Fast Marching distances" if meta.get("target") == "fmm" else "action distances"
        task = f"{info['model'].upper()} planner, {meta['domain']} M={meta['size']}, {target}"
        data = f"{meta['count']:,} maps, seed {meta['seed']}"
        tests = [result(results / f"{name}_{s}.json", "accuracy")[0]
                 for s in ("test", "more", "real")]
        test = " / ".join(pct(x) for x in tests if x is not None) or "-"
        leg = re.fullmatch(r"(?P<run>.+)_l(?P<k>\d+)", run)
        if leg:  # a leg of the larger maps' queue, shipped by its ship command
            lane = "spt" if name.startswith("spt_") else "conv"
            command = (f"python scripts/large_maps.py run {lane} (leg {leg['k']} of "
                       f"{leg['run']}), then ship {leg['run']}")
        elif "race/" in str(t.get("out", "")):
            command = f"bash experiments/race.sh {run} (stages: race_queue.sh), race_ship.sh"
        elif name.endswith("_fmm"):
            command = f"bash scripts/train_fmm.sh {name}"
        else:
            command = f"bash scripts/train_checkpoints.sh {name}"
        return {"task": task, "data": data, "val": pct(info["validation"].get("val_accuracy")),
                "test": test, "command": command}
    # the depth network
    v = info.get("validation", {})
    return {"task": f"depth network ({t.get('image_size')} px views; Classical baseline, "
                    "mapper trunk)", "data": str(t.get("views")),
            "val": f"delta<1.25 {pct(v.get('delta_1.25'))}", "test": "-",
            "command": "bash scripts/train_depth.sh " + ("train128" if "128" in name
                                                          else "train")}


def card(folder: Path, results: Path) -> str:
    rows = ["| name | task | trained on | epochs | validation | test | MB | SHA-256 | made by |",
            "|---|---|---|---|---|---|---|---|---|"]
    for config in sorted(folder.glob("*.json")):
        weights = config.with_suffix(".safetensors")
        if not weights.exists():
            continue
        info = json.loads(config.read_text())
        d = describe(config.stem, info, results)
        rows.append(f"| `{config.stem}` | {d['task']} | {d['data']} | {epochs(info)} | "
                    f"{d['val']} | {d['test']} | {weights.stat().st_size / 2**20:.2f} | "
                    f"`{sha256(weights)[:16]}` | `{d['command']}` |")
    return HEADER + "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python scripts/model_card.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoints", default=str(REPO / "checkpoints"))
    ap.add_argument("--results", default=str(REPO / "results"))
    ap.add_argument("--out", default=None, help="default CHECKPOINTS/README.md")
    args = ap.parse_args(argv)
    text = card(Path(args.checkpoints), Path(args.results))
    out = Path(args.out or Path(args.checkpoints) / "README.md")
    out.write_text(text)
    print(f"wrote {out} ({text.count(chr(10)) - HEADER.count(chr(10)) - 2} checkpoints)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env bash
# Issue 13: which GPPN setting of the like-for-like K rule goes on to the race's stage 2 in a
# domain: 32 hidden channels K=20 or 64 channels K=10, the one with the higher validation
# accuracy after stage 1 (nothing else, and no test set, decides). Prints k20h32 or k10h64
# and, on stderr, both figures; refuses while either stage 1 has not run its 4 epochs (by its
# log). Usage: bash experiments/race_winner.sh nav15|manip18. A stage 1 whose weights were lost
# counts by its record and log in results/race/ (kept by race_report.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
domain=${1:?usage: bash experiments/race_winner.sh nav15|manip18}
$PY - "$domain" <<'PYTHON'
import json
import sys
from pathlib import Path

domain, accuracy = sys.argv[1], {}
for variant in ("k20h32", "k10h64"):
    name = f"gppn_{domain}_{variant}_s1.json"
    record = next((p for p in (Path("checkpoints/archive/race") / name, Path("results/race") / name)
                   if p.exists()), None)
    if record is None:
        sys.exit(f"{name}: no record in checkpoints/archive/race/ or results/race/; run "
                 f"experiments/race.sh {name[:-5]} first")
    info = json.loads(record.read_text())
    if info["training"]["epochs"] != 4 or "validation" not in info:
        sys.exit(f"{record}: not a race stage 1 (4 epochs, with validation)")
    logs = [Path("runs/race") / name[:-5] / "log.csv", Path("results/race") / f"{name[:-5]}_log.csv"]
    reached = max((float(p.read_text().split()[-1].split(",")[1]) for p in logs if p.exists()),
                  default=0.0)
    if reached < 4:
        sys.exit(f"{name[:-5]}: stage 1 has reached {reached:.2f} of its 4 epochs "
                 f"({' / '.join(map(str, logs))}); finish it with experiments/race.sh first")
    accuracy[variant] = info["validation"]["val_accuracy"]
    print(f"{record}: {100 * accuracy[variant]:.2f}% validation at step "
          f"{info['validation']['step']}", file=sys.stderr)
print(max(accuracy, key=accuracy.get))
PYTHON

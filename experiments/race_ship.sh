#!/usr/bin/env bash
# Issue 13: ship each model's last race stage (experiments/race_rows.sh: the equal-budget
# checkpoint the final table scores) as checkpoints/<model>_<domain>, so the shipped
# baselines have SPT's epochs; a stage 3 ships only if it beats its stage 2 on validation
# (the same maps; else the stage 2 stays, README "Navigation stage 3"), and the shipped
# record, the chosen run's, says which by its training.out. The first release's file moves
# to checkpoints/archive/v1/ (once; the end-to-end mappers trained through it keep its weights
# inside, and their records are pointed at its new place, sha256 unchanged). Only finished
# runs are shipped (their 4 epochs logged in results/race/, their candidate records the
# logged ones'). Rerun-safe.
# Usage: bash experiments/race_ship.sh nav15|manip18; then commit checkpoints/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source experiments/race_rows.sh
domain=${1:?usage: bash experiments/race_ship.sh nav15|manip18}
race_rows "$domain"
better() {  # the better of two checkpoints on validation (the later one wins only if higher)
    $PY - "$1" "$2" <<'PYTHON'
import json, sys
from planners.report import validated_on
earlier, later = sys.argv[1:]
rec = {p: json.load(open(p + ".json")) for p in (earlier, later)}
val = {p: validated_on(r) for p, r in rec.items()}
if val[earlier] != val[later]:
    sys.exit(f"{earlier} and {later} were validated on different maps: {val}")
acc = {p: r["validation"]["val_accuracy"] for p, r in rec.items()}
pick = later if acc[later] > acc[earlier] else earlier
print(f"{pick}: {100 * acc[later]:.2f}% validation for {later}, "
      f"{100 * acc[earlier]:.2f} for {earlier}", file=sys.stderr)
print(pick)
PYTHON
}
ship=() moved=()
for pair in "${ROWS[@]}"; do  # all finished, or none shipped
    row=${pair%%=*} ck=${pair#*=}
    race_finished "$row" "$ck" || { echo "nothing shipped" >&2; exit 1; }
    if [[ $row == *_s3 ]]; then
        ck=$(better "$(race_previous "$row")" "$ck") || { echo "nothing shipped" >&2; exit 1; }
    fi
    [[ $ck == checkpoints/${row%%_*}_$domain ]] && continue  # the shipped file (spt_nav15)
    ship+=("${row%%_*}=$ck")
done
for pair in "${ship[@]}"; do
    model=${pair%%=*} ck=${pair#*=}
    shipped=checkpoints/${model}_$domain v1=checkpoints/archive/v1/${model}_$domain
    if [[ ! -f $v1.json ]]; then  # the first release's file, kept once
        mkdir -p checkpoints/archive/v1
        for ext in safetensors json; do mv "$shipped.$ext" "$v1.$ext"; done
        echo "moved $shipped to $v1" >&2
    fi
    for ext in safetensors json; do
        cp "$ck.$ext" "$shipped.$ext.tmp" && mv "$shipped.$ext.tmp" "$shipped.$ext"
    done
    echo "shipped $ck as $shipped" >&2
    moved+=("$v1")
done
(( ${#moved[@]} )) || exit 0
$PY - "${moved[@]}" <<'PYTHON'  # the mappers trained through a moved file follow it
import sys
from e2e.model import repoint_planner
for v1 in sys.argv[1:]:
    for path in repoint_planner(v1, "checkpoints"):
        print(f"{path}: planner now at {v1}")
PYTHON

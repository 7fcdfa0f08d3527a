#!/usr/bin/env bash
# Issue 13: ship each model's last race stage (scripts/race_rows.sh: the equal-budget
# checkpoint the final table scores) as checkpoints/<model>_<domain>, so the shipped
# baselines have SPT's epochs. The first release's file moves to checkpoints/v1/ (once; the
# end-to-end mappers trained through it keep its weights inside, and their records are
# pointed at its new place, sha256 unchanged). Only a finished run is shipped (its 4 epochs
# logged in results/race/, its candidate record the logged one's). Rerun-safe.
# Usage: bash scripts/race_ship.sh nav15|manip18; then commit checkpoints/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/race_rows.sh
domain=${1:?usage: bash scripts/race_ship.sh nav15|manip18}
race_rows "$domain"
ship=() moved=()
for pair in "${ROWS[@]}"; do  # all finished, or none shipped
    row=${pair%%=*} ck=${pair#*=}
    [[ $ck == checkpoints/${row%%_*}_$domain ]] && continue  # already shipped (spt_nav15)
    race_finished "$row" "$ck" || { echo "nothing shipped" >&2; exit 1; }
    ship+=("$pair")
done
for pair in "${ship[@]}"; do
    row=${pair%%=*} ck=${pair#*=}
    shipped=checkpoints/${row%%_*}_$domain v1=checkpoints/v1/${row%%_*}_$domain
    if [[ ! -f $v1.json ]]; then  # the first release's file, kept once
        mkdir -p checkpoints/v1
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

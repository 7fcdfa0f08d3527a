#!/usr/bin/env bash
# Issue 13, the race's final table: each model's last stage (experiments/race_rows.sh's rows)
# scored on the domain's test sets, which nothing in the race chose on. Writes
# results/race/final/ROW/{checkpoint.json, <set>.json} and the README's final table (python
# -m planners.report --race-final). Usage: bash experiments/race_eval.sh nav15|manip18
# (THREADS=2 default: run it on an idle machine, the ms / map column is wall time).
# Rerun-safe: finished rows are kept, a retrained checkpoint (its JSON changed) is scored
# again.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/datasets.sh
source experiments/race_rows.sh
race_rows "${1:?domain (nav15 or manip18)}"
need "${SETS[@]}"
for pair in "${ROWS[@]}"; do
    row=${pair%%=*} ck=${pair#*=}
    out=results/race/final/$row
    if [[ ! -f $ck.json ]]; then  # weights lost (runs/race/, before checkpoints/archive/race/)
        [[ -f $out/checkpoint.json ]] || { echo "$ck.json: no checkpoint; run experiments/race.sh $row" >&2; exit 2; }
        echo "$ck.json is gone: keeping the row scored from it in $out" >&2
        continue
    fi
    race_finished "$row" "$ck" || { echo "run experiments/race.sh $row to its end first" >&2; exit 1; }
    mkdir -p "$out"
    if ! cmp -s "$ck.json" "$out/checkpoint.json"; then  # retrained: score it again
        rm -f "$out"/*.json
        cp "$ck.json" "$out/checkpoint.json"
    fi
    for s in "${SETS[@]}"; do
        [[ -f $out/$s.json ]] && continue
        $PY -m planners.evaluate --checkpoint "$ck" --data "data/$s.npz" \
            --threads "${THREADS:-2}" --json "$out/$s.json"
    done
done
$PY -m planners.report --race-final results/race/final

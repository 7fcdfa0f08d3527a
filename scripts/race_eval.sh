#!/usr/bin/env bash
# Issue 13, the race's final table: each model's last stage (scripts/race.sh; SPT's is the
# shipped two-stage checkpoint, trained with the same recipe) scored on the domain's test
# sets, which nothing in the race chose on. Writes results/race/final/ROW/{checkpoint.json,
# <set>.json} and the README's final table (python -m planners.report --race-final).
# Usage: bash scripts/race_eval.sh nav15|manip18 (THREADS=2 default: run it on an idle
# machine, the ms / map column is wall time). Rerun-safe: finished rows are kept, a retrained checkpoint
# (its JSON changed) is scored again.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/datasets.sh
domain=${1:?domain (nav15 or manip18)}
[[ $domain =~ ^(nav15|manip18)$ ]] || { echo "unknown domain $domain (nav15 or manip18)" >&2; exit 2; }
gppn=gppn_${domain}_$(bash scripts/race_winner.sh "$domain")_s2  # the width better on validation
case $domain in
    # SPT navigation: the shipped two-stage checkpoint, the recipe the race copies
    nav15) sets=(nav15_test nav15_more nav15_real)
           rows=(spt_nav15=checkpoints/spt_nav15 "$gppn=checkpoints/race/$gppn"
                 vin_nav15_k30_s2=checkpoints/race/vin_nav15_k30_s2) ;;
    # SPT manipulation: the race's two stages (the shipped spt_manip18 had one, no symmetries)
    manip18) sets=(manip18_test manip18_more)
             rows=(spt_manip18_base_s2=checkpoints/race/spt_manip18_base_s2
                   "$gppn=checkpoints/race/$gppn"
                   vin_manip18_k30_s2=checkpoints/race/vin_manip18_k30_s2) ;;
esac
need "${sets[@]}"
for pair in "${rows[@]}"; do
    row=${pair%%=*} ck=${pair#*=}
    out=results/race/final/$row
    if [[ ! -f $ck.json ]]; then  # weights lost (runs/race/, before checkpoints/race/)
        [[ -f $out/checkpoint.json ]] || { echo "$ck.json: no checkpoint; run scripts/race.sh $row" >&2; exit 2; }
        echo "$ck.json is gone: keeping the row scored from it in $out" >&2
        continue
    fi
    mkdir -p "$out"
    if ! cmp -s "$ck.json" "$out/checkpoint.json"; then  # retrained: score it again
        rm -f "$out"/*.json
        cp "$ck.json" "$out/checkpoint.json"
    fi
    for s in "${sets[@]}"; do
        [[ -f $out/$s.json ]] && continue
        $PY -m planners.evaluate --checkpoint "$ck" --data "data/$s.npz" \
            --threads "${THREADS:-2}" --json "$out/$s.json"
    done
done
$PY -m planners.report --race-final results/race/final

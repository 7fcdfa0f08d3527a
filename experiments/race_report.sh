#!/usr/bin/env bash
# Issue 13: copy each equal-budget run's log (runs/race/) and candidate record (checkpoints/archive/race/)
# into results/race/, rewrite the README's race table from them and draw docs/race_curves.png
# (validation error against epochs and wall time; the shipped SPTs, whose logs were not kept,
# as points from their records). Rerun any time: runs that are still going show how far they
# got, but a log in results/race/ that reached further (a run whose weights were lost and which
# is being run again) is kept, with its record, until the new run passes it. Last, the
# README's best-checkpoint table (planners.report --best) is rewritten from checkpoints/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
mkdir -p results/race
last_step() { tail -n 1 "$1" | cut -d, -f1; }
for dir in runs/race/*/; do
    name=$(basename "$dir")
    [[ -f $dir/log.csv && -f checkpoints/archive/race/$name.json ]] || continue
    kept=results/race/${name}_log.csv
    if [[ -f $kept ]] && (( $(last_step "$kept") > $(last_step "$dir/log.csv") )); then
        echo "$name: keeping $kept (step $(last_step "$kept"); this run is at" \
             "$(last_step "$dir/log.csv"))" >&2
        continue
    fi
    cp "$dir/log.csv" "$kept"
    cp "checkpoints/archive/race/$name.json" "results/race/$name.json"
done
source experiments/race_rows.sh  # the first releases: their logs were not kept
$PY -m planners.report --race results/race --race-curves docs/race_curves.png \
    --race-records "$(first_release spt_nav15).json" "$(first_release spt_manip18).json"
$PY -m planners.report --best checkpoints  # which checkpoint of each model to use

#!/usr/bin/env bash
# Issue 13: copy each equal-budget run's log (runs/race/) and candidate record (checkpoints/race/)
# into results/race/ and rewrite the README's race table from them. Rerun any time: runs that
# are still going show how far they got.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
mkdir -p results/race
for dir in runs/race/*/; do
    name=$(basename "$dir")
    [[ -f $dir/log.csv && -f checkpoints/race/$name.json ]] || continue
    cp "$dir/log.csv" "results/race/${name}_log.csv"
    cp "checkpoints/race/$name.json" "results/race/$name.json"
done
$PY -m planners.report --race results/race

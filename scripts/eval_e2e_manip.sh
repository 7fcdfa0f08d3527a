#!/usr/bin/env bash
# Score every shipped manipulation mapper (checkpoints/e2e_*_manip18*) and the planner-only
# baselines (every configuration free / the true configuration space / the classical geometric
# map, through each frozen planner) on the test set (seed 202, 0-5 circles) and on More
# Obstacles (seed 203, 15-20 circles: out of distribution, never trained or selected on).
# Rerun-safe: a result newer than its checkpoint is kept. Then the README table:
# python -m e2e.report --arm results/e2e_manip --arm-bars docs/e2e_manip_supervision.png
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=(--threads "${THREADS:-0}")  # THREADS=1 beside a training run
R=results/e2e_manip
mkdir -p "$R"
source scripts/datasets.sh
need manip18_test manip18_more
for split in test more; do
    for ck in checkpoints/e2e_*_manip18*.safetensors; do
        out=$R/$(basename "$ck" .safetensors)_$split.json
        [ -f "$out" ] && [ "$out" -nt "$ck" ] && [ "$out" -nt "${ck%.safetensors}.json" ] && continue
        $PY -m e2e.evaluate --checkpoint "${ck%.safetensors}" --data "data/manip18_$split.npz" \
            --json "$out" "${T[@]}"
    done
    for planner in spt gppn vin; do
        for b in free oracle geometric; do
            out=$R/${b}_${planner}_$split.json
            [ -f "$out" ] || $PY -m e2e.evaluate --baseline $b --planner $planner \
                --data "data/manip18_$split.npz" --json "$out" "${T[@]}"
        done
    done
done
$PY -m e2e.report --arm $R --arm-bars docs/e2e_manip_supervision.png

#!/usr/bin/env bash
# Make the held-out test sets (seeds no training or validation set uses), evaluate every
# shipped checkpoint on them into results/, and redraw the README table and figures.
# `bash scripts/eval_planners.sh NAME...` (e.g. gppn_nav15) evaluates only those.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
source scripts/datasets.sh
need nav15_test nav15_more nav15_real manip18_test manip18_more
mkdir -p results
names=("$@")
[[ $# -gt 0 ]] || names=($(basename -s .json checkpoints/*.json))
for name in "${names[@]}"; do                # e.g. spt_nav15
    [[ -f checkpoints/$name.json ]] || { echo "checkpoints/$name.json: no such checkpoint" >&2; exit 2; }
    model=${name%%_*}; task=${name#*_}       # spt, nav15
    for kind in test more real; do
        set="data/${task}_${kind}.npz"
        [ -f "$set" ] || continue
        stem=$(basename "$set" .npz)
        $PY -m planners.evaluate --checkpoint "checkpoints/$name" --data "$set" \
            --threads "${THREADS:-2}" --json "results/${model}_${stem}.json"
    done
done
$PY -m planners.report

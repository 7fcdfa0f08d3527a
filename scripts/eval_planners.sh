#!/usr/bin/env bash
# Make the held-out test sets (seeds no training or validation set uses), evaluate every
# shipped checkpoint on them into results/, and redraw the README table and figures.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
SHARED_MAPS=${SHARED_MAPS:-../shared/data/maps}
mk() { [ -f "data/$1.npz" ] || $PY -m planners.make_dataset --quiet --out "data/$1.npz" "${@:2}"; }
mk nav15_test    --domain nav   --size 15 --count 5000 --seed 102
mk nav15_more    --domain nav   --size 15 --count 5000 --seed 103 --obstacles 15 20
mk nav15_real    --domain real  --size 15 --count 5000 --seed 104 --source "$SHARED_MAPS"
mk manip18_test  --domain manip --size 18 --count 5000 --seed 202
mk manip18_more  --domain manip --size 18 --count 5000 --seed 203 --obstacles 15 20
mkdir -p results
for ck in checkpoints/*.json; do
    name=$(basename "$ck" .json)            # e.g. spt_nav15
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

#!/usr/bin/env bash
# End-to-end navigation mapper runs (data: scripts/e2e_data.sh). Rerun a line to resume it.
# Usage: bash scripts/train_e2e.sh NAME
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
common=(--data $D/train --val $D/val --image-size 64 --crops-per-step 32 --slack 3
        --lr 5e-4 --val-every 100 --val-maps 40 --seed 0)
case ${1:?name} in
    e2e_spt_nav15_64)  # SPT frozen, 64 px views, 1 epoch (704 steps)
        $PY -m e2e.train --planner spt --freeze "${common[@]}" --epochs 1 --threads ${THREADS:-2} \
            --out runs/cand/e2e_spt_nav15_64 --run-dir runs/e2e_spt_nav15_64 ;;
    *) echo "unknown run $1" >&2; exit 2 ;;
esac

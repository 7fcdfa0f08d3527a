#!/usr/bin/env bash
# The anytime navigation study (README "Anytime navigation"): every planner on the same
# episodes of the bundled scenes no planner was trained on, with the planners trained on Fast
# Marching distances (scripts/train_fmm.sh) and, for comparison, the action-distance ones.
# Rerun to resume: planners already done on the same episodes are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=${THREADS:-2}
$PY -m e2e.anytime_eval --threads $T --json results/anytime/anytime.json "$@"
$PY -m e2e.anytime_eval --threads $T --planner spt gppn vin --no-gif \
    --checkpoint-pattern 'checkpoints/{name}_nav15' --out-dir runs/anytime_action \
    --episodes-file runs/anytime/episodes.json \
    --json results/anytime/anytime_action.json "$@"

#!/usr/bin/env bash
# Planners trained on Fast Marching distances for the anytime agent (e2e.anytime_eval):
# synthetic rectangle maps only, each fine-tuned from the action-distance checkpoint of the
# same model shipped at the time (--init: the first release's, in checkpoints/archive/v1/ once
# the race's equal-budget ones were shipped; race_rows.sh first_release). Rerun a line to
# resume it. Usage: bash scripts/train_fmm.sh [spt|gppn|vin|all|eval] (THREADS=1 by default: it
# runs beside the e2e mapper). eval scores the FMM and the action-distance checkpoints on a
# fresh FMM test set (results/fmm/).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=${THREADS:-1}
source scripts/datasets.sh
source experiments/race_rows.sh  # first_release
need nav15_fmm_train nav15_fmm_val
common=(--data data/nav15_fmm_train.npz --val data/nav15_fmm_val.npz --batch-size 32
        --optimizer adamw --schedule cosine --warmup-steps 200 --grad-clip 1.0
        --val-every 500 --val-maps 2000 --save-every 250 --log-every 100 --threads $T --seed 0)
declare -A init=([spt]=$(first_release spt_nav15) [vin]=$(first_release vin_nav15)
                 [gppn]=$(first_release gppn_nav15))
case "${1:-all}" in
spt|all)
    $PY -m planners.train --model spt --init ${init[spt]} --augment dihedral \
        --epochs 1 --lr 3e-4 "${common[@]}" --out checkpoints/spt_nav15_fmm \
        --run-dir runs/spt_nav15_fmm ;;&
vin|all)
    $PY -m planners.train --model vin --model-arg k=30 --init ${init[vin]} \
        --augment dihedral --epochs 1 --lr 1e-3 "${common[@]}" --out checkpoints/vin_nav15_fmm \
        --run-dir runs/vin_nav15_fmm ;;&
gppn|all)
    $PY -m planners.train --model gppn --model-arg k=40 --model-arg hidden=32 \
        --init ${init[gppn]} --augment dihedral --epochs 1 --lr 5e-4 "${common[@]}" \
        --out checkpoints/gppn_nav15_fmm --run-dir runs/gppn_nav15_fmm ;;&
eval)
    need nav15_fmm_test
    mkdir -p results/fmm
    for m in spt gppn vin; do
        for ck in checkpoints/${m}_nav15_fmm ${init[$m]}; do
            $PY -m planners.evaluate --checkpoint $ck.safetensors --threads $T \
                --data data/nav15_fmm_test.npz --json results/fmm/$(basename $ck)_on_fmm_test.json
        done
    done ;;
esac

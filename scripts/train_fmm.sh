#!/usr/bin/env bash
# Planners trained on Fast Marching distances for the anytime agent (e2e.anytime_eval):
# synthetic rectangle maps only, each fine-tuned from the shipped action-distance checkpoint
# of the same model (--init). Rerun a line to resume it. Usage: bash scripts/train_fmm.sh
# [spt|gppn|vin|all|eval] (THREADS=1 by default: it runs beside the e2e mapper). eval scores
# the FMM and the action-distance checkpoints on a fresh FMM test set (results/fmm/).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=${THREADS:-1}
source scripts/datasets.sh
need nav15_fmm_train nav15_fmm_val
common=(--data data/nav15_fmm_train.npz --val data/nav15_fmm_val.npz --batch-size 32
        --optimizer adamw --schedule cosine --warmup-steps 200 --grad-clip 1.0
        --val-every 500 --val-maps 2000 --save-every 250 --log-every 100 --threads $T --seed 0)
case "${1:-all}" in
spt|all)
    $PY -m planners.train --model spt --init checkpoints/spt_nav15 --augment dihedral \
        --epochs 1 --lr 3e-4 "${common[@]}" --out checkpoints/spt_nav15_fmm \
        --run-dir runs/spt_nav15_fmm ;;&
vin|all)
    $PY -m planners.train --model vin --model-arg k=30 --init checkpoints/vin_nav15 \
        --augment dihedral --epochs 1 --lr 1e-3 "${common[@]}" --out checkpoints/vin_nav15_fmm \
        --run-dir runs/vin_nav15_fmm ;;&
gppn|all)
    $PY -m planners.train --model gppn --model-arg k=40 --model-arg hidden=32 \
        --init checkpoints/gppn_nav15 --augment dihedral --epochs 1 --lr 5e-4 "${common[@]}" \
        --out checkpoints/gppn_nav15_fmm --run-dir runs/gppn_nav15_fmm ;;&
eval)
    need nav15_fmm_test
    mkdir -p results/fmm
    for m in spt gppn vin; do
        for ck in ${m}_nav15_fmm ${m}_nav15; do
            $PY -m planners.evaluate --checkpoint checkpoints/$ck.safetensors --threads $T \
                --data data/nav15_fmm_test.npz --json results/fmm/${ck}_on_fmm_test.json
        done
    done ;;
esac

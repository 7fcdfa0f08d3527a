#!/usr/bin/env bash
# The exact commands behind the shipped checkpoints (CPU, this project's 2-core machine).
# Each run resumes where it stopped if killed: rerun the same line. The navigation GPPN and
# VIN shipped now are the equal-budget race's (experiments/race.sh, then experiments/race_ship.sh
# nav15); the first release's, trained here, are kept in checkpoints/archive/v1/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
source scripts/datasets.sh
need nav15_train nav15_val manip18_train manip18_val

case "${1:-all}" in
spt_nav15|all)
    # AdamW + cosine instead of the paper's SGD lr 1.0, which diverges here (README).
    # Stage 1: 4 epochs (the checkpoint shipped until stage 2 replaced it).
    $PY -m planners.train --model spt --data data/nav15_train.npz --val data/nav15_val.npz \
        --out checkpoints/archive/stages/spt_nav15_stage1 --run-dir runs/spt_nav15 --epochs 4 \
        --batch-size 32 --optimizer adamw --lr 7e-4 --schedule cosine --warmup-steps 500 \
        --grad-clip 1.0 --val-every 1000 --val-maps 2000 --save-every 250 --log-every 100 \
        --threads 2 --seed 0
    # Stage 2: 4 more epochs from stage 1, a second cosine from 4e-4, with and without
    # dihedral augmentation (two 1-thread jobs at once); the one with the better accuracy on a
    # separate More Obstacles *selection* set (seed 105, never a test set) is shipped.
    need nav15_more_val
    for run in long:none aug:dihedral; do
        $PY -m planners.train --model spt --data data/nav15_train.npz --val data/nav15_val.npz \
            --out "runs/cand/spt_nav15_${run%%:*}" --run-dir "runs/spt_nav15_${run%%:*}" \
            --init checkpoints/archive/stages/spt_nav15_stage1 --augment "${run#*:}" --epochs 4 \
            --batch-size 32 --optimizer adamw --lr 4e-4 --schedule cosine --warmup-steps 200 \
            --grad-clip 1.0 --val-every 1000 --val-maps 2000 --save-every 250 --log-every 100 \
            --threads 1 --seed 1 &
    done
    wait
    mkdir -p results/selection
    for run in long aug; do
        $PY -m planners.evaluate --checkpoint "runs/cand/spt_nav15_$run" \
            --data data/nav15_more_val.npz --json "results/selection/spt_nav15_${run}_more_val.json"
    done
    # aug (dihedral) won, 93.94% vs 93.86%:
    cp runs/cand/spt_nav15_aug.safetensors checkpoints/spt_nav15.safetensors
    cp runs/cand/spt_nav15_aug.json checkpoints/spt_nav15.json
    ;;&
vin_nav15|all)
    # K = 30, the better on validation of K = 30 / 60 after the same 2 epochs
    # (experiments/vin_k_search.sh; the shipped file is that search's K = 30 run).
    $PY -m planners.train --model vin --model-arg k=30 --data data/nav15_train.npz \
        --val data/nav15_val.npz --out checkpoints/archive/v1/vin_nav15 --run-dir runs/vin_nav15 \
        --epochs 2 --batch-size 32 --optimizer adamw --lr 3e-3 --schedule cosine \
        --warmup-steps 200 --grad-clip 1.0 --val-every 1000 --val-maps 2000 --threads 1 --seed 0
    ;;&
gppn_nav15|all)
    # 150 hidden channels (the paper) fit no K under the 1.1x-SPT time rule on this CPU;
    # 32 channels allow K = 40 (runs/choose_k_nav15.json, README "Choosing K").
    $PY -m planners.train --model gppn --model-arg k=40 --model-arg hidden=32 \
        --data data/nav15_train.npz --val data/nav15_val.npz --out checkpoints/archive/v1/gppn_nav15 \
        --run-dir runs/gppn_nav15 --epochs 2 --batch-size 32 --optimizer adamw --lr 1e-3 \
        --schedule cosine --warmup-steps 200 --grad-clip 1.0 --val-every 1000 --val-maps 2000 \
        --save-every 250 --threads 1 --seed 0
    ;;&
spt_manip18|all)
    # Circular padding / wrap-around comes from the data's meta (torus); 80k of the 100k maps
    # per epoch to fit the session's CPU time.
    $PY -m planners.train --model spt --data data/manip18_train.npz --val data/manip18_val.npz \
        --out checkpoints/spt_manip18 --run-dir runs/spt_manip18 --epochs 3 \
        --max-train-maps 80000 --batch-size 32 --optimizer adamw --lr 7e-4 --schedule cosine \
        --warmup-steps 500 --grad-clip 1.0 --val-every 1000 --val-maps 2000 --save-every 250 \
        --log-every 100 --threads 1 --seed 0
    ;;&
vin_manip18|all)
    # K = 30 as for navigation (the 1.1x rule admits K up to 400 at M = 18 too).
    $PY -m planners.train --model vin --model-arg k=30 --data data/manip18_train.npz \
        --val data/manip18_val.npz --out checkpoints/vin_manip18 --run-dir runs/vin_manip18 \
        --epochs 2 --batch-size 32 --optimizer adamw --lr 3e-3 --schedule cosine \
        --warmup-steps 200 --grad-clip 1.0 --val-every 1000 --val-maps 2000 --save-every 250 \
        --threads 1 --seed 0
    ;;&
gppn_manip18|all)
    # 32 channels, K = 40: the largest K under the rule at M = 18 with circular padding
    # (runs/choose_k_manip18.json); 80k maps, one epoch, for the session's CPU time.
    $PY -m planners.train --model gppn --model-arg k=40 --model-arg hidden=32 \
        --data data/manip18_train.npz --val data/manip18_val.npz --out checkpoints/gppn_manip18 \
        --run-dir runs/gppn_manip18 --epochs 1 --max-train-maps 80000 --batch-size 32 \
        --optimizer adamw --lr 1e-3 --schedule cosine --warmup-steps 200 --grad-clip 1.0 \
        --val-every 500 --val-maps 2000 --save-every 250 --threads 1 --seed 0
    ;;
esac

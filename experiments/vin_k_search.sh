#!/usr/bin/env bash
# VIN's K for nav M=15, chosen on validation as the paper does: every candidate K fits the
# 1.1x-SPT inference budget on this CPU, so train each for the same 2 epochs and keep the best.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
for k in 30 60 100; do
    $PY -m planners.train --model vin --model-arg k=$k --data data/nav15_train.npz \
        --val data/nav15_val.npz --out runs/vin_k/vin_nav15_k$k --run-dir runs/vin_k/k$k \
        --epochs 2 --batch-size 32 --optimizer adamw --lr 3e-3 --schedule cosine \
        --warmup-steps 200 --grad-clip 1.0 --val-every 1000 --val-maps 2000 --threads 1 \
        --seed 0
done

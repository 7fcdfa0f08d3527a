#!/usr/bin/env bash
# Issue 13, item 3: the paper's K rule (VIN / GPPN K = the largest multiple of 10 within 1.1x
# SPT's inference ms per map), timed like for like: one process per setting, each candidate
# timed in turn with SPT on the same batch, at the benchmark's batch (64) and
# planners.evaluate's (256) on 1 thread, at 256 on 2 threads, M=15 (zero padding) and M=18
# (circular). Then the shipped checkpoints' own
# ms_per_map through planners.evaluate on the validation sets (1 thread, batch 256), the figure
# the earlier "GPPN 2.3x SPT" remark came from. Run it on an IDLE machine (stop training
# first); about 16 minutes on the 2-core machine. Writes results/k_rule/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/datasets.sh
need nav15_val manip18_val
out=results/k_rule
mkdir -p $out
# 1 thread at both batches, 2 threads at evaluate's batch only (CPU time)
for run in 1:"64 256" 2:256; do
    t=${run%%:*}
    $PY -m planners.benchmark --sizes 15 --maps 200 --single-maps 20 --repeats 3 \
        --memory-sizes --threads $t --choose-k 15 --k-batch ${run#*:} --gppn-hidden 64 32 \
        --json $out/rule_m15_t$t.json | sed -n '/K rule/,$p'
    $PY -m planners.benchmark --sizes 15 --maps 200 --single-maps 20 --repeats 3 \
        --memory-sizes --threads $t --choose-k 18 --torus --k-batch ${run#*:} \
        --gppn-hidden 64 32 --json $out/rule_m18_t$t.json | sed -n '/K rule/,$p'
done
for p in spt vin gppn; do
    $PY -m planners.evaluate --checkpoint checkpoints/${p}_nav15.safetensors \
        --data data/nav15_val.npz --threads 1 --json $out/eval_${p}_nav15_val.json | tail -1
    $PY -m planners.evaluate --checkpoint checkpoints/${p}_manip18.safetensors \
        --data data/manip18_val.npz --threads 1 --json $out/eval_${p}_manip18_val.json | tail -1
done

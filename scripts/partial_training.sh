#!/usr/bin/env bash
# Mappers trained for partial views (issue 62; docs/e2e_navigation.md, "Training for partial
# views"): the shipped SPT mapper fine-tuned through the frozen SPT with each training crop's
# cells' views dropped (a share P drawn per crop in [0.25, 1]), the cells no kept view faces
# free, validated in the partial protocol (P = 0.5, keep seed 0, 30 crops a validation scene).
# Runs (one lever each, the rest the shipped recipe):
#   k25      reach 1, the paper's head (the first try)
#   reach3   each view also tells the two cells behind the one in front (--reach 3), those
#            outputs starting at the recipe's --init-logit -3 (free)
#   reach3_05  the same, the farther outputs starting at -0.5, near the threshold (in
#            0.15 epoch at the recipe's rate a logit moves by well under 3; it moved 0.001)
#   reach3_fast  reach3_05 with the head at 10x the rate (1e-3), the trunk at the recipe's
#            (--trunk-lr 0.1)
#   reach3_fast_full  reach3_fast with the cells no kept view faces filled, in training, by the
#            mapper's own map from every view (--train-unseen full), the dropped views'
#            holes closed (flip_label_probe.py --unseen full: the labels hardly change)
#   k25_lowlr  k25 at a tenth of the recipe's rate (peak 1e-5): is the first steps' loss the
#            fresh optimiser's noise, or the partial views' labels (flip_label_probe.py)?
# then `shipped`: the shipped mapper on the same validation crops, the row to beat.
# Rerun to resume (e2e.train's run folders under runs/partial/). Usage:
#   bash scripts/partial_training.sh [k25|k25_lowlr|reach3|reach3_05|reach3_fast|reach3_fast_full|shipped] ...   (default reach3)
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=${THREADS:-1}
OUT=results/e2e/partial_training
mkdir -p $OUT
train() {
    local name=$1
    shift
    $PY -m e2e.train --planner spt --freeze --data data/e2e/train --val data/e2e/val \
        --planner-checkpoint checkpoints/archive/v1/spt_nav15 \
        --init checkpoints/e2e_spt_nav15 --unseen free --keep-views-min 0.25 \
        --keep-views-max 1 --val-keep-views 0.5 --val-unseen free --epochs 0.15 \
        --threads $T --out runs/partial/$name/checkpoint --run-dir runs/partial/$name "$@"
    cp runs/partial/$name/log.csv $OUT/${name}_log.csv
}
for what in "${@:-reach3}"; do
    case $what in
        k25) train spt_k25 ;;
        k25_lowlr) train spt_k25_lowlr --lr 1e-5 ;;
        reach3_fast_full) train spt_k25_reach3_fast_full --reach 3 --init-logit -0.5 \
            --lr 1e-3 --trunk-lr 0.1 --train-unseen full --cache-gb 3 ;;
        reach3) train spt_k25_reach3 --reach 3 ;;
        reach3_05) train spt_k25_reach3_05 --reach 3 --init-logit -0.5 ;;
        reach3_fast) train spt_k25_reach3_fast --reach 3 --init-logit -0.5 --lr 1e-3 \
            --trunk-lr 0.1 ;;
        shipped)
            [[ -f $OUT/shipped_val30_p05_free.json ]] || $PY -m e2e.evaluate \
                --checkpoint checkpoints/e2e_spt_nav15 --data data/e2e/val --max-maps 30 \
                --keep-views 0.5 --unseen free --bf16 --threads $T \
                --json $OUT/shipped_val30_p05_free.json ;;
        *) echo "unknown run '$what' (k25, k25_lowlr, reach3, reach3_05, reach3_fast, reach3_fast_full, shipped)" >&2; exit 2 ;;
    esac
done

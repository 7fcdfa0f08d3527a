#!/usr/bin/env bash
# End-to-end manipulation mapper runs (issue 10): the arm's workspace image -> configuration
# space, trained through a frozen shipped planner from action distances only.
# Usage: bash scripts/train_e2e_manip.sh NAME (rerun to resume; THREADS=1 when two run at once).
# Measured on the 2-core machine: one step of 32 maps, SPT mapper + frozen SPT, fp32,
# 1.3 s at 2 threads, 2.2 s at 1 thread (bf16 autocast is slower here: 2.0 / 3.6 s);
# validating 1,000 maps about 26 s at 2 threads.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/datasets.sh
need manip18_train manip18_val
common=(--recipe none --data data/manip18_train.npz --val data/manip18_val.npz --batch-size 32 --lr 5e-4
        --warmup-steps 200 --val-every 250 --val-maps 1000 --save-every 50 --no-bf16 --seed 0
        --threads ${THREADS:-2})
# Without a logit bound the mapper collapses within 50 steps to "every configuration free"
# (validation 76.09 / 95.85 %, the all-free map's figures to the digit, for 250 steps of both
# runs of the first attempt): near p = 0 the frozen SPT's response to a cell is flat, so the
# gradient no longer points at the obstacles (README). The bound (weight 10, |logit| <= 1.4,
# widening to 4 over the run) keeps the map where it does.
bound=(--logit-penalty 10 --logit-margin 1.4 --logit-margin-final 4)
# The arm mappers plan through the first release's <planner>_manip18 (its SHA-256 is in each
# mapper's record; race_rows.sh's first_release says where it is)
source experiments/race_rows.sh
name=${1:?name}
# NAME = e2e_<planner>_manip18[_<supervision>]: planner spt | gppn | vin (the shipped
# <planner>_manip18, frozen; the same mapper for all three), supervision dense (no suffix) |
# noisy | sparse | noisy_sparse. Every run: 0.8 epoch of the 100k training maps (2,500 steps of
# 32), the same seed, so all planners see exactly the same batches and supervision.
# Measured here, two runs at once, one thread each: VIN 1.1-1.4 s / step (0.8 epoch in 56 min),
# GPPN 2.1-2.6 s (107 min), SPT 2.2 s (about 95 min); alone at 2 threads SPT 1.3 s (62 min).
# A second dense stage of a shipped SPT mapper: lr 3e-4 (100 warm-up steps), the bound's
# margin 4 -> 6, another seed (another order of the maps; the later flags win).
stage2() {  # stage2 INIT EPOCHS [extra flags]
    local init=$1 epochs=$2
    shift 2
    $PY -m e2e.train --planner spt --freeze "${common[@]}" --seed 1 --lr 3e-4 \
        --planner-checkpoint "$(first_release spt_manip18)" \
        --warmup-steps 100 --logit-penalty 10 --logit-margin 4 --logit-margin-final 6 \
        --epochs "$epochs" --init "$init" "$@" --out "runs/cand/$name" --run-dir "runs/$name"
}
case $name in
    # from the grid mapper: 2 epochs (6,250 steps), 1.3 s / step at 2 threads, about 2.5 h;
    # it runs over sessions (rerun to resume)
    e2e_spt_manip18_stage2) stage2 checkpoints/e2e_spt_manip18 2; exit ;;
    # from the polar mapper's stage 1 (its validation loss still fell and its map accuracy
    # still rose when the 0.8-epoch schedule reached lr 0): 0.5 epoch (1,562 steps), sized to
    # one session of the slower 2-core machine (3.7 s a step at 2 threads, about 1.8 h)
    e2e_spt_manip18_polar_stage2)
        stage2 checkpoints/archive/stages/e2e_spt_manip18_polar_stage1 0.5 --arm-encoder polar; exit ;;
    # from stage 2 (its validation map accuracy held at 97.6 as lr fell to 0), with the
    # workspace's symmetries (--arm-augment: a random turn about the base, mirrored or not, per
    # step; averaging over them at test time had lifted stage 2's validation map accuracy by
    # 0.8 point), the margin held at 6, seed 2: 0.25 epoch (781 steps, about 50 min at 2 threads
    # on the slower machine)
    e2e_spt_manip18_polar_stage3)
        stage2 checkpoints/e2e_spt_manip18_polar 0.25 --arm-encoder polar --arm-augment \
            --seed 2 --logit-margin 6 --logit-margin-final 0; exit ;;
    # stage 3 again with the fine windows (--arm-fine: each token also reads its whole 5 x 2
    # pooling window, added at zero to stage 2's weights), everything else as stage 3 (seed,
    # batches, symmetries): the difference between the two is the windows alone
    e2e_spt_manip18_polar_stage3_fine)
        stage2 checkpoints/e2e_spt_manip18_polar 0.25 --arm-encoder polar --arm-augment \
            --arm-fine --seed 2 --logit-margin 6 --logit-margin-final 0; exit ;;
    # stage 3's recipe (from stage 2, seed 2, margin held at 6, 0.25 epoch) with the images
    # redrawn by a random raster rule per map and step (--arm-raster) instead of the
    # symmetries: experiments/arm_raster_probe.py found the shipped mapper 0.3-0.7 map points
    # and up to 1.4 plan points worse on images drawn another way
    e2e_spt_manip18_polar_raster)
        stage2 checkpoints/e2e_spt_manip18_polar 0.25 --arm-encoder polar --arm-raster \
            --seed 2 --logit-margin 6 --logit-margin-final 0; exit ;;
esac
# A _flip suffix trains with the flip estimator (e2e.nav.flips: thresholded maps, 8 single-cell
# flips per map planned without gradient) instead of the soft map's gradient, from p = 0.27
# (logit -1: the all-free base map, where the flips rank the true obstacles best).
# _fliplabel: the same flips, trained on their signs (--flip-rule label, class-balanced).
# _polar: the mapper's polar encoder (e2e.arm.mapper: the image resampled about the arm's base, token
# rows = theta1) instead of the grid's max-pool.
re='^e2e_(spt|gppn|vin)_manip18(_(noisy|sparse|noisy_sparse))?(_polar)?(_flip|_fliplabel)?$'
if [[ $name =~ $re ]]; then
    planner=${BASH_REMATCH[1]}
    sup=${BASH_REMATCH[3]:-dense}
    extra=()
    [[ -n ${BASH_REMATCH[4]} ]] && extra=(--arm-encoder polar)
    [[ -n ${BASH_REMATCH[5]} ]] && extra+=(--estimator flip --flips 8 --init-logit -1)
    [[ ${BASH_REMATCH[5]} == _fliplabel ]] && extra+=(--flip-rule label)
else
    echo "unknown run $name (e2e_<spt|gppn|vin>_manip18[_noisy|_sparse|_noisy_sparse]" \
        "[_polar][_flip|_fliplabel])" >&2
    exit 2
fi
$PY -m e2e.train --planner "$planner" --freeze "${common[@]}" "${bound[@]}" --epochs 0.8 \
    --planner-checkpoint "$(first_release "${planner}_manip18")" \
    --supervision "${sup/_/-}" "${extra[@]}" --out "runs/cand/$name" --run-dir "runs/$name"

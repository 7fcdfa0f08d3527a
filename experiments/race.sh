#!/usr/bin/env bash
# Issue 13: the planner race at equal budgets. Every model gets the shipped spt_nav15's recipe:
# stage 1 = 4 epochs of the 100k training maps (batch 32, AdamW, cosine, 500 warm-up steps,
# clipping 1.0), stage 2 = 4 more epochs from stage 1 with the domain's augmentation
# (dihedral for navigation; conventions for manipulation: half the batches the arm's own
# symmetries, half any torus symmetry with theta2 relative or absolute, since planners trained
# on one generator's axes and angles fail on another's, README) and a second cosine from 4/7
# of stage 1's rate (SPT: 7e-4 then 4e-4); each model keeps its own stage-1 learning rate
# (GPPN 1e-3, VIN 3e-3, SPT 7e-4, as shipped). Stage 3 (both domains) = stage 2's recipe once
# more from stage 2, another seed (SPT navigation's from the first release's spt_nav15, the
# race's SPT navigation stage 2). GPPN's K comes from the like-for-like K rule
# (experiments/k_rule.sh, README "Choosing K"): 32 hidden channels K = 20, or 64 channels K = 10;
# the two are compared on validation after stage 1 and the better one goes on to stage 2.
# Usage: bash experiments/race.sh NAME [THREADS], NAME = <model>_<nav15|manip18>_<variant>_s<1|2|3>,
# e.g. gppn_nav15_k20h32_s1. Rerun the same line to resume. Candidates (the best step on
# validation so far) go to checkpoints/archive/race/, tracked, so a commit keeps them: the first race's
# candidates, in runs/race/cand/, were lost with a move to another machine. Resume states stay
# in runs/race/NAME/; `bash experiments/race_park.sh NAME` copies a cut run's into the tracked
# checkpoints/archive/race/parked/NAME/, from which this script resumes on a machine without them.
# A finished run leaves its log and candidate record in results/race/ (tracked), so this
# script does nothing for it on another machine (experiments/race_queue.sh reruns whole lanes).
# Measured here, two runs at once on one thread each (validation included): GPPN nav K=20 /
# 32 channels 0.42 s / step (4 epochs in 87 min), VIN nav K=30 0.04 s (4 epochs in 8-9 min).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/datasets.sh
need nav15_train nav15_val manip18_train manip18_val
name=${1:?name}
threads=${2:-1}
if [[ ! $name =~ ^(spt|gppn|vin)_(nav15|manip18)_([a-z0-9]+)_s([123])$ ]]; then
    echo "unknown run $name (<spt|gppn|vin>_<nav15|manip18>_<variant>_s<1|2|3>)" >&2
    exit 2
fi
model=${BASH_REMATCH[1]} domain=${BASH_REMATCH[2]} variant=${BASH_REMATCH[3]}
stage=${BASH_REMATCH[4]}
case $variant in  # the model's settings
    k20h32) args=(--model-arg k=20 --model-arg hidden=32) ;;
    k10h64) args=(--model-arg k=10 --model-arg hidden=64) ;;
    k30) args=(--model-arg k=30) ;;
    base) args=() ;;
    *) echo "unknown variant $variant" >&2; exit 2 ;;
esac
case $model in spt) lr1=7e-4 lr2=4e-4 ;; gppn) lr1=1e-3 lr2=5.7e-4 ;; vin) lr1=3e-3 lr2=1.7e-3 ;; esac
aug=dihedral  # manipulation: half the arm's symmetries, half other generators' conventions
[[ $domain == manip18 ]] && aug=conventions
common=(--model "$model" "${args[@]}" --data "data/${domain}_train.npz"
        --val "data/${domain}_val.npz" --epochs 4 --batch-size 32 --optimizer adamw
        --schedule cosine --grad-clip 1.0 --val-every 1000 --val-maps 2000 --save-every 250
        --log-every 100 --threads "$threads")
bash experiments/race_park.sh --restore "$name"  # a cut run kept across machines
kept=results/race/$name.json log=results/race/${name}_log.csv
source experiments/race_rows.sh  # race_finished: its 4 epochs logged, its candidate the logged one
if [[ ! -f runs/race/$name/resume.json ]] \
    && race_finished "$name" "checkpoints/archive/race/$name" 2>/dev/null; then  # on another machine
    echo "$name: finished (its 4 epochs logged in $log, its candidate $kept)" >&2
    exit 0
fi
if [[ $stage == 1 ]]; then
    $PY -m planners.train "${common[@]}" --lr $lr1 --warmup-steps 500 --seed 0 \
        --out "checkpoints/archive/race/$name" --run-dir "runs/race/$name"
else
    init=$(race_previous "$name")  # the stage before (race_rows.sh)
    $PY -m planners.train "${common[@]}" --lr $lr2 --warmup-steps 200 --seed $((stage - 1)) \
        --augment $aug --init "$init" --out "checkpoints/archive/race/$name" --run-dir "runs/race/$name"
fi
mkdir -p results/race  # finished: its log and candidate's record say so on any machine
cp "runs/race/$name/log.csv" "$log.tmp" && mv "$log.tmp" "$log"
cp "checkpoints/archive/race/$name.json" "$kept.tmp" && mv "$kept.tmp" "$kept"
rm -rf "checkpoints/archive/race/parked/$name"  # a parked state would only restart it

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
# depth observation (the real mapping pipeline) on the same episodes
$PY -m e2e.anytime_eval --threads $T --observe depth --planner spt gppn vin fmm-window fmm \
    --no-gif --out-dir runs/anytime_depth --episodes-file runs/anytime/episodes.json \
    --json results/anytime/anytime_depth.json "$@"
# RGB alone (no rendered depth): depth predicted from the colour views by the shipped depth
# network (settings chosen on the validation scenes: experiments/anytime_rgb_choice.sh)
$PY -m e2e.anytime_eval --threads $T --observe rgb --planner spt gppn vin fmm-window fmm \
    --out-dir runs/anytime_rgb --episodes-file runs/anytime/episodes.json \
    --json results/anytime/anytime_rgb.json "$@"
# nothing sensed, only the bump sensor: the row every observation must beat
$PY -m e2e.anytime_eval --threads $T --observe none --planner spt fmm --no-gif \
    --out-dir runs/anytime_none --episodes-file runs/anytime/episodes.json \
    --json results/anytime/anytime_none.json "$@"
# generated buildings no planner was trained on
[ -d data/anytime_generated ] || $PY -m scenes.generate --count 3 --seed 3000 \
    --out data/anytime_generated
$PY -m e2e.anytime_eval --threads $T --scenes data/anytime_generated --no-gif \
    --out-dir runs/anytime_generated --json results/anytime/anytime_generated.json "$@"
$PY -m e2e.anytime_eval --threads $T --scenes data/anytime_generated --observe rgb --no-gif \
    --planner spt gppn vin fmm-window fmm --out-dir runs/anytime_rgb_generated \
    --episodes-file runs/anytime_generated/episodes.json \
    --json results/anytime/anytime_rgb_generated.json "$@"
$PY -m e2e.anytime_eval --threads $T --scenes data/anytime_generated --observe none --no-gif \
    --planner spt fmm --out-dir runs/anytime_none_generated \
    --episodes-file runs/anytime_generated/episodes.json \
    --json results/anytime/anytime_none_generated.json "$@"
# the 30x30 window (issue 61): the M = 30 SPT fine-tuned on Fast Marching distances
# (scripts/large_maps.py run spt --only spt_nav30_fmm; ship spt_nav30_fmm), on the same episodes
if [ -f checkpoints/spt_nav30_fmm.json ]; then
    $PY -m e2e.anytime_eval --threads $T --window 30 --planner spt fmm-window --no-gif \
        --out-dir runs/anytime_w30 --episodes-file runs/anytime/episodes.json \
        --json results/anytime/anytime_w30.json "$@"
    $PY -m e2e.anytime_eval --threads $T --window 30 --planner spt fmm-window --no-gif \
        --scenes data/anytime_generated --out-dir runs/anytime_w30_generated \
        --episodes-file runs/anytime_generated/episodes.json \
        --json results/anytime/anytime_w30_generated.json "$@"
    # averaged over the 4 rotations of the square (planners.symmetry), the setting
    # experiments/anytime_w30_choice.sh chose on the validation scenes
    $PY -m e2e.anytime_eval --threads $T --window 30 --symmetries 4 --planner spt --no-gif \
        --out-dir runs/anytime_w30_sym4 --episodes-file runs/anytime/episodes.json \
        --json results/anytime/anytime_w30_sym4.json "$@"
fi
# the README tables
$PY -m e2e.report --anytime 'FMM distances=results/anytime/anytime.json' \
    'FMM distances=results/anytime/anytime_w30.json' \
    'FMM distances=results/anytime/anytime_w30_sym4.json' \
    'FMM distances=results/anytime/anytime_depth.json' \
    'FMM distances=results/anytime/anytime_rgb.json' \
    'FMM distances=results/anytime/anytime_none.json' \
    'action distances=results/anytime/anytime_action.json'
$PY -m e2e.report --anytime 'FMM distances=results/anytime/anytime_generated.json' \
    'FMM distances=results/anytime/anytime_w30_generated.json' \
    'FMM distances=results/anytime/anytime_rgb_generated.json' \
    'FMM distances=results/anytime/anytime_none_generated.json' \
    --marker anytime_generated

#!/usr/bin/env bash
# Does public furniture in the generated training scenes make a better mapper on validation?
# The same 12 generated layouts (scenes.generate --seed 4000: the first 12 scenes of
# scripts/e2e_data.sh train_furnished) twice: with boxes only (--furniture 0) and with each
# furniture and clutter box replaced by a public Gazebo model with probability 0.6
# (--furniture 0.6, scenes/furniture); the layout, and every box not replaced, are the same
# (scenes.generate draws the swaps on a stream of their own). Each set is rendered with the
# same crop seeds and trained with experiments/scene_curve.sh's recipe (216 steps of 32 crops
# at 64 px, through the frozen SPT), then scored on every validation crop; only the
# furniture differs. Data: bash scripts/e2e_data.sh val first.
# Usage: bash experiments/furniture_lever.sh [render|train|all] (default all; rerun to resume).
# Budget (2-core AMD EPYC, one thread a job): 20 scenes to render at about 2 min each (the
# 4 furnished ones rendered by train_furnished are reused), then two runs of about 45 min,
# one thread each, side by side. Output: results/e2e/scene_curve/{plain12,furnished12}_val.json.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
what=${1:-all}
N=12
names=$(for ((k = 0; k < N; k++)); do printf "furnished_generated_%04d," $k; done)
if [[ $what == render || $what == all ]]; then
    $PY -m scenes.generate --count $N --seed 4000 --out $D/generated_plain >/dev/null
    mkdir -p $D/scenes_plain
    for g in $D/generated_plain/generated_*/; do
        ln -sfn "$(realpath "$g/scene.glb")" "$D/scenes_plain/plain_$(basename "$g").glb"
    done
    if [[ ! -d $D/scenes_furnished ]]; then  # as scripts/e2e_data.sh train_furnished links
        # them (its first 12 of 24: the same scenes and crop seeds, as seeds are drawn in order)
        $PY -m scenes.generate --count $N --seed 4000 --furniture 0.6 \
            --out $D/generated_furnished >/dev/null
        mkdir -p $D/scenes_furnished
        for g in $D/generated_furnished/generated_*/; do
            ln -sfn "$(realpath "$g/scene.glb")" "$D/scenes_furnished/furnished_$(basename "$g").glb"
        done
    fi
    # crop seed 16 for both, as scripts/e2e_data.sh train_furnished renders its scenes
    $PY -m e2e.render_dataset $D/scenes_plain --out $D/train_plain --maps-per-scene 500 \
        --seed 16 --workers "${WORKERS:-1}"
    $PY -m e2e.render_dataset $D/scenes_furnished --out $D/train_furnished \
        --maps-per-scene 500 --seed 16 --workers "${WORKERS:-1}" --only "${names%,}"
fi
if [[ $what == train || $what == all ]]; then
    for set in plain furnished; do
        pick=runs/curve/data_${set}$N
        [[ -d $pick ]] && continue
        mkdir -p "$pick"
        for ((k = 0; k < N; k++)); do
            s=$(printf "%s_generated_%04d" $set $k)
            [[ -f $D/train_$set/$s/scene.json ]] || { echo "error: $D/train_$set/$s not rendered (run: bash $0 render)" >&2; exit 2; }
            ln -sfn "$(realpath $D/train_$set/$s)" "$pick/$s"
        done
    done
    bash experiments/scene_curve.sh plain$N furnished$N
fi

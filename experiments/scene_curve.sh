#!/usr/bin/env bash
# Does the navigation mapper generalise better with more training scenes? The shipped recipe at
# 64 px (_64l: the VIN and GPPN mappers' size, 2-3x cheaper than 128 px) trained on N of the
# training buildings for N in 6, 12, 24, 45 (nested, drawn once with a fixed seed from
# data/e2e/train) and on all 69 with train_wide added, each for the same 216 steps of 32
# crops (so only the variety changes), then scored on every validation crop.
# Data: bash scripts/e2e_data.sh train && bash scripts/e2e_data.sh train_wide && bash
# scripts/e2e_data.sh val. Usage: bash experiments/scene_curve.sh [N...] (default all; rerun to
# resume: finished runs and scores are skipped); a name in place of N trains on the pick
# runs/curve/data_NAME made beforehand (experiments/furniture_lever.sh). Budget (to be measured before the first run:
# one step of _64l took 10-12 s on one thread of the 2-core AMD EPYC): about 40 min a run on
# one thread, plus 5 min of validation scoring; two runs at once, one thread each.
# Output: runs/curve/N/ (run), results/e2e/scene_curve/N_val.json and N_last_val.json (the
# kept checkpoint's and the final weights' scores on validation; plot:
# python experiments/plot_scene_curve.py).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
sizes=("${@:-6 12 24 45 69}")
read -r -a sizes <<< "${sizes[*]}"
mkdir -p runs/curve results/e2e/scene_curve
for n in "${sizes[@]}"; do
    out=results/e2e/scene_curve/${n}_val.json
    [[ -f $out ]] && { echo "skip $n: $out exists"; continue; }
    pick=runs/curve/data_$n
    if [[ ! -d $pick && ! $n =~ ^[0-9]+$ ]]; then  # a named pick (experiments/furniture_lever.sh)
        echo "error: $pick: no such pick of training scenes" >&2; exit 2
    fi
    if [[ ! -d $pick ]]; then  # N buildings: the first N of one seeded shuffle (nested sets)
        if [[ $n == 69 ]]; then
            have=$(ls -d $D/train/*/scene.json $D/train_wide/*/scene.json 2>/dev/null | wc -l)
            [[ $have == 69 ]] || { echo "error: $have of the 69 training scenes rendered" >&2; exit 2; }
            mkdir -p "$pick"
            for s in $D/train/*/ $D/train_wide/*/; do ln -sfn "$(realpath "$s")" "$pick/"; done
        else
            $PY - "$n" "$pick" <<'EOF'
import os, sys
from pathlib import Path
import numpy as np
n, pick = int(sys.argv[1]), Path(sys.argv[2])
# drawn from the training buildings (the meshes scripts/e2e_data.sh links), not from the
# scenes rendered so far, so a pick does not depend on how far rendering got
names = sorted(p.stem for p in Path("data/e2e/scenes_train").glob("*.glb"))
order = np.random.default_rng(2026).permutation(len(names))
chosen = [names[i] for i in sorted(order[:n])]
missing = [s for s in chosen if not (Path("data/e2e/train") / s / "scene.json").exists()]
if missing:
    sys.exit(f"error: not rendered yet in data/e2e/train: {', '.join(missing)} (render them "
             f"first: python -m e2e.render_dataset data/e2e/scenes_train --out data/e2e/train "
             f"--maps-per-scene 500 --seed 10 --only {','.join(missing)})")
pick.mkdir(parents=True)
for s in chosen:
    os.symlink((Path("data/e2e/train") / s).resolve(), pick / s)
EOF
        fi
    fi
    crops=$($PY -c "import sys; from e2e.nav.dataset import RenderedScenes; print(RenderedScenes(sys.argv[1]).maps)" "$pick")
    epochs=$($PY -c "import sys; print(216 * 32 / int(sys.argv[1]))" "$crops")
    $PY -m e2e.train --planner spt --freeze --recipe none --data "$pick" --val $D/val \
        --image-size 64 --crops-per-step 32 --slack 3 --seed 0 --lr 1e-4 --epochs "$epochs" \
        --norm frozen --estimator flip --flips 16 --flip-rule label --no-flip-balance \
        --flip-pos-weight 0.5 --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
        --val-every 25 --val-maps 30 --select plan_accuracy \
        --init-trunk checkpoints/depth_nav64 --planner-checkpoint checkpoints/archive/v1/spt_nav15 \
        --threads "${THREADS:-1}" --out runs/curve/$n/checkpoint --run-dir runs/curve/$n
    # the kept checkpoint and the final weights, each on every validation crop; as for the
    # shipped mappers (experiments/select_e2e.py), a point of the curve is the one of the two
    # with the higher plan accuracy among those above the trivial map's map accuracy
    $PY -m e2e.evaluate --checkpoint runs/curve/$n/checkpoint_last --data $D/val --bf16 \
        --threads "${THREADS:-1}" --json "results/e2e/scene_curve/${n}_last_val.json"
    $PY -m e2e.evaluate --checkpoint runs/curve/$n/checkpoint --data $D/val --bf16 \
        --threads "${THREADS:-1}" --json "$out"
done

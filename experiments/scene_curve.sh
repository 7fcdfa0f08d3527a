#!/usr/bin/env bash
# Does the navigation mapper generalise better with more training scenes? The shipped recipe at
# 64 px (_64l: the VIN and GPPN mappers' size, 2-3x cheaper than 128 px) trained on N of the
# training buildings for N in 6, 12, 24, 45 (nested, drawn once with a fixed seed from
# data/e2e/train) and on all 69 with train_wide added, each for the same 216 steps of 32
# crops (so only the variety changes), then scored on every validation crop.
# Data: bash scripts/e2e_data.sh train && bash scripts/e2e_data.sh train_wide && bash
# scripts/e2e_data.sh val. Usage: bash experiments/scene_curve.sh [N...] (default all; rerun to
# resume: finished runs and scores are skipped). Budget (to be measured before the first run:
# one step of _64l took 10-12 s on one thread of the 2-core AMD EPYC): about 40 min a run on
# one thread, plus 5 min of validation scoring; two runs at once, one thread each.
# Output: runs/curve/N/ (run), results/e2e/scene_curve/N_val.json (scores on validation).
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
    if [[ ! -d $pick ]]; then  # N buildings: the first N of one seeded shuffle (nested sets)
        mkdir -p "$pick"
        if [[ $n == 69 ]]; then
            for s in $D/train/*/ $D/train_wide/*/; do ln -sfn "$(realpath "$s")" "$pick/"; done
        else
            $PY - "$n" "$pick" <<'EOF'
import os, sys
from pathlib import Path
import numpy as np
n, pick = int(sys.argv[1]), Path(sys.argv[2])
scenes = sorted(p.parent for p in Path("data/e2e/train").glob("*/scene.json"))
order = np.random.default_rng(2026).permutation(len(scenes))
for i in sorted(order[:n]):
    os.symlink(scenes[i].resolve(), pick / scenes[i].name)
EOF
        fi
    fi
    crops=$($PY -c "import sys; from e2e.dataset import RenderedScenes; print(RenderedScenes(sys.argv[1]).maps)" "$pick")
    epochs=$($PY -c "import sys; print(216 * 32 / int(sys.argv[1]))" "$crops")
    $PY -m e2e.train --planner spt --freeze --recipe none --data "$pick" --val $D/val \
        --image-size 64 --crops-per-step 32 --slack 3 --seed 0 --lr 1e-4 --epochs "$epochs" \
        --norm frozen --estimator flip --flips 16 --flip-rule label --no-flip-balance \
        --flip-pos-weight 0.5 --eval-binary --unseen obstacle --init-logit -3 --logit-margin 4 \
        --val-every 25 --val-maps 30 --select plan_accuracy \
        --init-trunk checkpoints/depth_nav64 --planner-checkpoint checkpoints/archive/v1/spt_nav15 \
        --threads "${THREADS:-1}" --out runs/curve/$n/checkpoint --run-dir runs/curve/$n
    $PY -m e2e.evaluate --checkpoint runs/curve/$n/checkpoint --data $D/val --bf16 \
        --threads "${THREADS:-1}" --json "$out"
done

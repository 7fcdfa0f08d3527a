#!/usr/bin/env bash
# The monocular depth network (e2e.nav.depth): depth targets for 600 cells of every training
# scene and every cell of the validation / test scenes, then training on the training
# scenes only (validated on 100 cells of each validation scene). Rerun to resume.
# Usage: bash scripts/train_depth.sh [render|train|train128|all] (default all); train128: the
# 128 px network for the 128 px mapper, started from the 64 px one (the network does not
# depend on the image size) and fine-tuned for half an epoch.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
what=${1:-all}
if [[ $what == render || $what == all ]]; then
    $PY -m e2e.nav.depth render $D/train --out $D/depth_train --cells 600 --workers 2
    $PY -m e2e.nav.depth render $D/val --out $D/depth_val --cells 100000 --workers 2
    $PY -m e2e.nav.depth render $D/test --out $D/depth_test --cells 100000 --workers 2
fi
if [[ $what == train || $what == all ]]; then
    $PY -m e2e.nav.depth train --depth $D/depth_train --views $D/train --val-depth $D/depth_val \
        --val-views $D/val --out checkpoints/depth_nav64 --run-dir runs/depth_nav64 \
        --image-size 64 --epochs 4 --val-every 500 --threads ${THREADS:-2}
fi
if [[ $what == train128 ]]; then
    $PY -m e2e.nav.depth train --depth $D/depth_train --views $D/train --val-depth $D/depth_val \
        --val-views $D/val --out checkpoints/depth_nav128 --run-dir runs/depth_nav128 \
        --image-size 128 --epochs 0.5 --lr 3e-4 --val-every 200 --init checkpoints/depth_nav64 \
        --threads ${THREADS:-2}
fi

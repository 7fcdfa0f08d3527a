#!/usr/bin/env bash
# The partial-view benchmark (issue 62; docs/e2e_navigation.md, "With a share of the views"):
# 1. each shipped navigation mapper's rule for the cells no kept view faces, chosen on its
#    validation set (data/e2e/val, keep seed 0) for P = 0.25, 0.5, 0.75 and written into its
#    JSON (e2e.evaluate --choose-unseen);
# 2. the rendered depth of the held-out scenes (Classical on rendered depth);
# 3. python -m e2e.partial_views on the held-out test scenes and the unseen buildings, keep
#    seed 1 (never used for a choice), P = 1, 0.75, 0.5, 0.25: every row, the tables into
#    docs/e2e_navigation.md.
# The data: bash scripts/e2e_data.sh val test unseen. Rerun to resume: a finished choice, depth
# folder or row is not redone. Usage: bash scripts/partial_views.sh [choose|depth|score|all]
# (default all). Budget (2-core AMD EPYC, one thread beside two training jobs): see
# docs/e2e_navigation.md.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=${THREADS:-1}
what=${1:-all}
if [[ $what == choose || $what == all ]]; then
    for m in spt gppn vin; do
        ck=checkpoints/e2e_${m}_nav15
        $PY -c "import json, sys; sys.exit('unseen_choice' in json.load(open(sys.argv[1])))" \
            $ck.json || continue  # chosen already
        $PY -m e2e.evaluate --checkpoint $ck --data data/e2e/val --choose-unseen --bf16 \
            --threads $T
    done
fi
for s in test unseen; do
    if [[ $what == depth || $what == all ]]; then
        [[ -f data/e2e/depth_$s/summary.json ]] || $PY -m e2e.nav.depth render data/e2e/$s \
            --out data/e2e/depth_$s --cells 100000 --workers 1
    fi
    if [[ $what == score || $what == all ]]; then
        OMP_NUM_THREADS=$T $PY -m e2e.partial_views --data data/e2e/$s --keep-seed 1 \
            --depth-data data/e2e/depth_$s --threads $T --readme docs/e2e_navigation.md
    fi
done

#!/usr/bin/env bash
# The airport terminal's column of the unseen table again, on views rendered since
# renderers.meshprep.MIN_TILE_PX (its floor textures were squeezed to a flat colour before):
# the scene re-rendered alone with the crop seed it has in the whole folder (--only), then
# every row whose map reads the views scored on it: the SPT, GPPN and VIN mappers and
# Classical (the trivial and true maps, and Classical on rendered depth, do not read the
# colour views; the trivial map is scored again to check the crops are the same).
# Data: the Open-RMF meshes of bash scripts/e2e_data.sh unseen (built here if missing).
# Budget (2-core AMD EPYC, one thread): 9 min rendering, about 15 min scoring.
# Output: results/e2e/airport_rerender/<row>_unseen_airport.json; the table:
# python -m e2e.report --results results/e2e/airport_rerender --split unseen_airport
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
R=results/e2e/airport_rerender
mkdir -p $R
bash scripts/e2e_data.sh unseen_meshes  # every mesh of the folder: the scenes' seeds follow it
$PY -m e2e.render_dataset $D/scenes_unseen_rmf --out $D/unseen --maps-per-scene 50 --seed 14 \
    --workers 1 --only-crop-cells --only airport_terminal
a=(--data $D/unseen --scenes airport_terminal --threads "${THREADS:-1}")
through() { $PY -c "import json, sys; print(json.load(open(sys.argv[1] + '.json'))['planner']['checkpoint'])" "$1"; }
[[ -f $R/trivial_unseen_airport.json ]] || $PY -m e2e.evaluate --baseline trivial \
    --planner-checkpoint "$(through checkpoints/e2e_spt_nav15)" "${a[@]}" --json $R/trivial_unseen_airport.json
for p in spt gppn vin; do
    [[ -f $R/${p}_unseen_airport.json ]] || $PY -m e2e.evaluate --checkpoint checkpoints/e2e_${p}_nav15 \
        --bf16 "${a[@]}" --json $R/${p}_unseen_airport.json
done
[[ -f $R/classical_unseen_airport.json ]] || $PY -m e2e.evaluate --baseline classical \
    --depth-checkpoint checkpoints/depth_nav64 --min-points 1024 --max-range 1 "${a[@]}" \
    --json $R/classical_unseen_airport.json

#!/usr/bin/env bash
# Score the end-to-end checkpoints and the baselines on the held-out test scenes, then
# rewrite the README's table. Usage: [SPLIT=unseen] bash scripts/eval_e2e.sh [CHECKPOINT]
# (default checkpoints/e2e_spt_nav15). The test set (data/e2e/test) and the unseen buildings
# (data/e2e/unseen; its table has its own README markers) come from scripts/e2e_data.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
CK=${1:-checkpoints/e2e_spt_nav15}
R=results/e2e
S=${SPLIT:-test}
T=data/e2e/$S
mkdir -p $R
through() {  # the planner checkpoint a mapper checkpoint plans through (its record)
    $PY -c "import json, sys; print(json.load(open(sys.argv[1] + '.json'))['planner']['checkpoint'])" "$1"
}
[[ -f data/e2e/depth_$S/summary.json ]] ||
    $PY -m e2e.nav.depth render $T --out data/e2e/depth_$S --cells 100000 --workers ${WORKERS:-1}
# the trivial and true maps through the very planner the mapper plans through
$PY -m e2e.evaluate --baseline trivial --planner-checkpoint "$(through "$CK")" --data $T \
    --json $R/trivial_$S.json
$PY -m e2e.evaluate --baseline oracle --planner-checkpoint "$(through "$CK")" --data $T \
    --json $R/oracle_spt_$S.json
$PY -m e2e.evaluate --baseline classical --depth-checkpoint ${DEPTH:-checkpoints/depth_nav64} \
    --min-points ${MIN_POINTS:-1024} --max-range ${MAX_RANGE:-1} --data $T --json $R/classical_$S.json
$PY -m e2e.evaluate --baseline classical-rendered --depth-data data/e2e/depth_$S \
    --min-points ${MIN_POINTS:-1024} --max-range ${MAX_RANGE:-1} --data $T --json $R/classical_rendered_$S.json
$PY -m e2e.evaluate --checkpoint "$CK" --data $T --bf16 --json $R/spt_$S.json
for p in vin gppn; do  # the e2e baselines, each beside its planner on the trivial and true maps
    [[ -f checkpoints/e2e_${p}_nav15.json ]] || continue
    $PY -m e2e.evaluate --checkpoint checkpoints/e2e_${p}_nav15 --data $T --bf16 --json $R/${p}_$S.json
    pk=$(through checkpoints/e2e_${p}_nav15)
    $PY -m e2e.evaluate --baseline trivial --planner $p --planner-checkpoint "$pk" --data $T \
        --json $R/trivial_${p}_$S.json
    $PY -m e2e.evaluate --baseline oracle --planner $p --planner-checkpoint "$pk" --data $T \
        --json $R/oracle_${p}_$S.json
done
# ablation rows, where their runs are here: SPT at 64 px (_64l), SPT on varied light (_128v),
# SPT at 64 px on 69 buildings (experiments/scene_curve.sh 69)
for pair in spt64=runs/cand/e2e_spt_nav15_64l spt128v=runs/cand/e2e_spt_nav15_128v \
        spt64w=runs/curve/69/checkpoint; do
    [[ -f ${pair#*=}.json ]] || continue
    $PY -m e2e.evaluate --checkpoint "${pair#*=}" --data $T --bf16 --json $R/${pair%%=*}_$S.json
done
if [[ $S == test ]]; then
    $PY -m e2e.report --results $R --split test --figure "$CK" $T
else
    $PY -m e2e.report --results $R --split $S --gain-figure docs/e2e_${S}_gain.png
fi

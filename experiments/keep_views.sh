#!/usr/bin/env bash
# The paper's protocol gives a mapper the views of every navigable cell and of no other, so the
# map can be read off where the views are (e2e.evaluate --baseline views: the true map). With
# only a fraction P of the cells' views given (--keep-views P, cells drawn once per scene with
# --keep-seed), where the views are no longer tells the map and a mapper has to read the cells
# it is not given from its neighbours' images. This scores the trivial map, the views map and
# the shipped SPT mapper (through the SPT it was trained through) at P = 1 and 0.5 on the
# validation scenes (bash scripts/e2e_data.sh val), and at P = 0.5 again with the cells no kept
# view faces free (--unseen free). Usage: bash experiments/keep_views.sh
# [SPLIT] (default val). Budget (2-core AMD EPYC, one thread beside other jobs): about 35 min.
# Output: results/e2e/keep_views/{trivial,views,spt,oracle_spt}_SPLIT_keepP.json (P = 1 or 05) and
# {trivial,spt}_free_SPLIT_keep05.json; the tables:
# python -m e2e.report --results results/e2e/keep_views --split SPLIT_keep1 (and _keep05).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
S=${1:-val}
CK=checkpoints/e2e_spt_nav15
R=results/e2e/keep_views
mkdir -p $R
pk=$($PY -c "import json, sys; print(json.load(open(sys.argv[1] + '.json'))['planner']['checkpoint'])" $CK)
for p in 1 0.5; do
    a=(--data data/e2e/$S --keep-views $p --threads "${THREADS:-1}")
    tag=${S}_keep${p/./}
    for b in trivial views; do
        [[ -f $R/${b}_$tag.json ]] || $PY -m e2e.evaluate --baseline $b --planner-checkpoint "$pk" \
            "${a[@]}" --json $R/${b}_$tag.json
    done
    [[ -f $R/spt_$tag.json ]] || $PY -m e2e.evaluate --checkpoint $CK --bf16 "${a[@]}" \
        --json $R/spt_$tag.json
    [[ -f $R/oracle_spt_$tag.json ]] || $PY -m e2e.evaluate --baseline oracle \
        --planner-checkpoint "$pk" "${a[@]}" --json $R/oracle_spt_$tag.json
done
# with half the views, cells no kept view faces may well be free: the trivial map and the
# mapper again with those cells free (--unseen free) instead of obstacles
a=(--data data/e2e/$S --keep-views 0.5 --unseen free --threads "${THREADS:-1}")
[[ -f $R/trivial_free_${S}_keep05.json ]] || $PY -m e2e.evaluate --baseline trivial \
    --planner-checkpoint "$pk" "${a[@]}" --json $R/trivial_free_${S}_keep05.json
[[ -f $R/spt_free_${S}_keep05.json ]] || $PY -m e2e.evaluate --checkpoint $CK --bf16 "${a[@]}" \
    --json $R/spt_free_${S}_keep05.json

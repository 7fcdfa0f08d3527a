#!/usr/bin/env bash
# The anytime agent on buildings no anytime run or choice has seen (issue 62: "the RGB-only
# agent ... on buildings the project never saw"): four Open-RMF buildings of the e2e unseen
# table (home_world, triple_H, the clinic, battle_royale; built from scenes/rmf_maps by
# `bash scripts/e2e_data.sh unseen_meshes`), scored blind with the settings chosen on the
# validation scenes. The same episodes for every row: the oracle, RGB alone, nothing sensed
# (the bump sensor only: the row every observation must beat). The TurtleBot3 house is not
# here: it has no floor mesh, and the anytime slicer needs one (--assume-floor is not an
# anytime_eval option). Rerun to resume: rows already done on the same episodes are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
T=${THREADS:-1}
R=data/e2e/scenes_unseen_rmf
OUT=results/anytime
bash scripts/e2e_data.sh unseen_meshes  # builds only the meshes not there yet
SCENES=("$R/home_world.glb" "$R/triple_H.glb" "$R/clinic.glb" "$R/battle_royale.glb")
$PY -m e2e.anytime_eval --threads $T --scenes "${SCENES[@]}" --planner spt fmm --no-gif \
    --out-dir runs/anytime_unseen --json $OUT/anytime_unseen.json "$@"
$PY -m e2e.anytime_eval --threads $T --scenes "${SCENES[@]}" --observe rgb --planner spt fmm \
    --no-gif --out-dir runs/anytime_rgb_unseen --episodes-file runs/anytime_unseen/episodes.json \
    --json $OUT/anytime_rgb_unseen.json "$@"
$PY -m e2e.anytime_eval --threads $T --scenes "${SCENES[@]}" --observe none --planner spt fmm \
    --no-gif --out-dir runs/anytime_none_unseen --episodes-file runs/anytime_unseen/episodes.json \
    --json $OUT/anytime_none_unseen.json "$@"
$PY -m e2e.report --readme docs/anytime.md --marker anytime_unseen --anytime \
    "FMM distances=$OUT/anytime_unseen.json" "FMM distances=$OUT/anytime_rgb_unseen.json" \
    "FMM distances=$OUT/anytime_none_unseen.json"

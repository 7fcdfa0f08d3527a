#!/usr/bin/env bash
# Make the held-out test sets (seeds no training or validation set uses), evaluate every
# shipped planner checkpoint (<model>_<task>: spt / gppn / vin at nav15, nav30, nav50,
# manip18, manip36) on its task's sets into results/, time BFS (Dijkstra's distances) on the navigation
# test set of each shipped size (the runtime table), and redraw the tables and figures
# (planners.report). `bash scripts/eval_planners.sh NAME...` (e.g. gppn_nav15) evaluates only
# those. Touch the test sets only for the final tables: every choice is made on validation.
# SYMMETRIES=8 evaluates the planners averaged over the eight symmetries of the square
# (planners.symmetry) into results/<model>_<set>_sym8.json: a row of their own in the tables.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
source scripts/datasets.sh
mkdir -p results
planner='^(spt|gppn|vin)_((nav|manip)[0-9]+)$'   # a shipped planner: spt_nav30, vin_manip18
names=("$@")
if [[ $# -eq 0 ]]; then
    for f in checkpoints/*.json; do
        n=$(basename "$f" .json)
        [[ $n =~ $planner ]] && names+=("$n")
    done
fi
S=${SYMMETRIES:-1}
case $S in 1) sym=() sfx="" ;; 8) sym=(--symmetries 8) sfx=_sym8 ;;
    *) echo "SYMMETRIES=$S: 1 or 8 (the tables' rows)" >&2; exit 2 ;; esac
tasks=()
for name in "${names[@]}"; do                # e.g. spt_nav30
    if [[ ! $name =~ $planner ]]; then
        echo "$name: not a planner checkpoint name (<spt|gppn|vin>_<nav15|nav30|...>)" >&2
        exit 2
    fi
    [[ -f checkpoints/$name.json ]] || { echo "checkpoints/$name.json: no such checkpoint" >&2; exit 2; }
    model=${BASH_REMATCH[1]} task=${BASH_REMATCH[2]}
    sets=("${task}_test" "${task}_more")
    [[ $task == nav* ]] && sets+=("${task}_real")
    need "${sets[@]}"
    for stem in "${sets[@]}"; do
        out=results/${model}_${stem}${sfx}.json   # the averages take 8x as long: a rerun
        [[ $S != 1 && -f $out ]] && { echo "$out: kept (delete it to redo)"; continue; }  # resumes
        $PY -m planners.evaluate --checkpoint "checkpoints/$name" --data "data/$stem.npz" \
            --threads "${THREADS:-2}" "${sym[@]}" --json "$out"
    done
    [[ " ${tasks[*]} " == *" $task "* ]] || tasks+=("$task")
done
for task in "${tasks[@]}"; do                # BFS's ms a map (= Dijkstra's distances), once a size
    [[ $task == nav* && $S == 1 ]] || continue   # the runtime table times one pass
    $PY -m planners.evaluate --planner bfs --data "data/${task}_test.npz" \
        --json "results/bfs_${task}_test.json"
done
$PY -m planners.report

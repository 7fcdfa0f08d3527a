#!/usr/bin/env bash
# Issue 13: stop race runs for a move to another machine, losing nothing, and park them.
# `bash experiments/race_stop.sh NAME...` sends each run's trainer (the planners.train process of
# --run-dir runs/race/NAME) SIGTERM: it finishes the step it is on, saves its resume state
# there and exits 143, so its experiments/race.sh stops too and keeps the run's parked state. A
# trainer that does not catch SIGTERM (started before planners.train did) is killed right
# after its next resume save instead. Then experiments/race_park.sh NAME... parks them all;
# commit checkpoints/archive/race/ and rerun the same race.sh lines on the next machine.
set -euo pipefail
cd "$(dirname "$0")/.."
[[ $# -gt 0 ]] || { echo "usage: bash experiments/race_stop.sh NAME..." >&2; exit 2; }
step() { grep -o '"step": *[0-9]*' "runs/race/$1/resume.json" 2>/dev/null | head -n 1 \
             | grep -o '[0-9]*$' || true; }
catches_term() {  # SIGTERM (15) is bit 14 of the process's mask of caught signals
    local mask
    mask=$(awk '/^SigCgt/ {print $2}' "/proc/$1/status")
    (( (16#$mask >> 14) & 1 ))
}
alive() {  # exited and not yet reaped (a zombie) counts as gone
    [[ -r /proc/$1/status ]] && ! grep -q '^State:[[:space:]]*Z' "/proc/$1/status" 2>/dev/null
}
for name in "$@"; do
    pids=$(pgrep -f "planners\.train .*--run-dir runs/race/$name\$" || true)
    if [[ -z $pids ]]; then
        echo "$name: no trainer running (parking what it saved)" >&2
        continue
    fi
    for pid in $pids; do
        if catches_term "$pid"; then
            kill -TERM "$pid"
        else  # an older trainer: a kill loses the steps since its last save, so wait for one
            start=$(step "$name")
            while [[ $(step "$name") == "$start" ]] && alive "$pid"; do sleep 2; done
            kill "$pid" 2>/dev/null || true
        fi
        while alive "$pid"; do sleep 1; done
    done
    echo "$name: stopped at step $(step "$name")"
done
bash experiments/race_park.sh "$@"

#!/usr/bin/env bash
# Issue 13: keep a cut race run across a move to another machine. `runs/race/` is not tracked
# and has been lost with every machine change; `bash experiments/race_park.sh NAME...` copies each
# run's resume state and log (runs/race/NAME/{resume.safetensors,resume.json,log.csv,
# config.json}, about 1 MB for GPPN) into the tracked checkpoints/archive/race/parked/NAME/, and
# `--restore NAME` (experiments/race.sh calls it) copies them back when runs/race/NAME has no
# resume state, so rerunning the same race.sh line after a commit resumes where it was cut.
# Stop the run right after a save first: a resume state that changes while it is copied is
# refused. race.sh removes a run's parked state once the run has finished.
set -euo pipefail
cd "$(dirname "$0")/.."
FILES=(resume.safetensors resume.json log.csv config.json)

if [[ ${1:-} == --restore ]]; then
    name=${2:?usage: bash experiments/race_park.sh --restore NAME}
    parked=checkpoints/archive/race/parked/$name run=runs/race/$name
    if [[ -d $parked && ! -f $run/resume.json ]]; then
        mkdir -p "$run"
        for f in "${FILES[@]}"; do cp -p "$parked/$f" "$run/$f"; done
        echo "restored $name from its parked state ($parked)" >&2
    fi
    exit 0
fi
[[ $# -gt 0 ]] || { echo "usage: bash experiments/race_park.sh NAME... | --restore NAME" >&2; exit 2; }
for name in "$@"; do
    src=runs/race/$name dst=checkpoints/archive/race/parked/$name
    for f in "${FILES[@]}"; do
        [[ -f $src/$f ]] || { echo "$src/$f: missing; nothing to park for $name" >&2; exit 2; }
    done
    mkdir -p checkpoints/archive/race
    tmp=$(mktemp -d checkpoints/archive/race/.park.XXXXXX)
    for f in "${FILES[@]}"; do cp -p "$src/$f" "$tmp/$f"; done
    # a save writes resume.safetensors, then resume.json, each by rename: the copied pair is
    # whole when the JSON is not older than the weights and neither changed during the copy
    if [[ $src/resume.safetensors -nt $src/resume.json ]] \
        || ! cmp -s "$src/resume.json" "$tmp/resume.json" \
        || ! cmp -s "$src/resume.safetensors" "$tmp/resume.safetensors"; then
        rm -rf "$tmp"
        echo "$src: its resume state changed while it was copied (is the run still going?)" >&2
        exit 1
    fi
    mkdir -p checkpoints/archive/race/parked
    rm -rf "$dst"
    mv "$tmp" "$dst"
    echo "parked $name ($(grep -o '"step": [0-9]*' "$dst/resume.json" | head -1)) in $dst"
done

#!/usr/bin/env bash
# The 0.25 m navigable slices of the bundled scenes, the maps that scripts/datasets.sh's
# *_scenes sets crop: `bash scripts/scene_slices.sh train` writes data/slices/train/NAME.npz
# (python -m scenes.slice --floor all: a building of several storeys gives NAME_z<height>.npz
# each). An existing slice is kept; a mesh without a floor is left out, and said so.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
split=${1:?usage: scripts/scene_slices.sh SPLIT (train | val)}
case $split in train | val) ;; *) echo "scene_slices.sh: $split: only train and val (held-out scenes stay out of training data)" >&2; exit 2 ;; esac
out=data/slices/$split
mkdir -p "$out"
for mesh in scenes/"$split"/*/scene.glb; do
    name=$(basename "$(dirname "$mesh")")
    compgen -G "$out/$name.npz" > /dev/null || compgen -G "$out/${name}_z*.npz" > /dev/null && continue
    tmp=$(mktemp -d "$out/.tmp.XXXXXX")
    if $PY -m scenes.slice "$mesh" --floor all --out "$tmp/$name.npz" > "$tmp/log" 2>&1; then
        mv "$tmp"/*.npz "$out"/
    else
        echo "scene_slices.sh: $mesh: left out ($(tail -1 "$tmp/log"))" >&2
    fi
    rm -rf "$tmp"
done
echo "$out: $(ls "$out" | wc -l) slices"

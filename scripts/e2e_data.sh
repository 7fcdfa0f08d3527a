#!/usr/bin/env bash
# The end-to-end navigation datasets from the bundled scenes: scenes/train (40 generated + 5
# real buildings), scenes/val (4 + 3) and the held-out scenes/test (bookstore, cafe), each with
# the crops and seed of its render.json; scenes/unseen and the Open-RMF buildings for the
# unseen table. Rerun to resume: finished scenes
# are skipped. Usage: bash scripts/e2e_data.sh [train|train_wide|train_light|val|val_light|test|
# train_furnished|unseen|unseen_meshes|calib|all] (default all). unseen_meshes: only build
# unseen's Open-RMF meshes. calib (not in all): a few crops of the five real training scenes,
# the views e2e.nav.quantize measures int8 activation ranges on. train_wide (not in all): 24 more
# generated training scenes, half of them floorless. train_furnished (not in all): 24 more, where each
# furniture and clutter box is a public Gazebo model (scenes/furniture) with probability 0.6.
# train_light / val_light (not in all): the training / validation scenes and crops again,
# each scene's light strengths drawn at random (render_dataset --light-jitter 1.7).
# unseen (not in all): buildings no run, choice or test has used: the Clearpath office (and its
# vertex-coloured copy: flat colours, no textures), the floorless TurtleBot3 house, and five
# Open-RMF buildings (scenes/rmf_maps; the clinic has two storeys), one of them also without
# its floors.
# Views are rendered at 128x128 (the paper's size) and stored as PNG; training at 64 px
# resizes them on load.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
D=data/e2e
WORKERS=${WORKERS:-2}
what=${1:-all}

link() {  # link MESH as FOLDER/NAME.glb
    mkdir -p "$2"; ln -sfn "$(realpath "$1")" "$2/$3.glb"
}
render() {  # render SCENES OUT MAPS_PER_SCENE SEED [more render_dataset flags]
    local scenes=$1 out=$2 maps=$3 seed=$4
    shift 4
    $PY -m e2e.render_dataset "$scenes" --out "$out" --maps-per-scene "$maps" --seed "$seed" \
        --workers "$WORKERS" "$@"
}

rmf_meshes() {  # the Open-RMF buildings of the unseen set, built from scenes/rmf_maps
    for b in clinic airport_terminal battle_royale triple_H home_world; do
        [[ -f $D/scenes_unseen_rmf/$b.glb ]] || $PY -m scenes.rmf scenes/rmf_maps/$b.building.yaml \
            --out $D/scenes_unseen_rmf/$b.glb
    done
    [[ -f $D/scenes_unseen_rmf/triple_H_nofloor.glb ]] || $PY -m scenes.rmf \
        scenes/rmf_maps/triple_H.building.yaml --no-floors --out $D/scenes_unseen_rmf/triple_H_nofloor.glb
}

if [[ $what == unseen_meshes ]]; then  # the Open-RMF meshes of unseen only, not rendered
    rmf_meshes
fi
if [[ $what == train || $what == all ]]; then  # what `e2e.render_dataset scenes/` renders
    render scenes/train $D/train 500 10
fi
if [[ $what == train_wide ]]; then  # more training variety (not in all): 24 more generated
    # scenes, half of them without a floor mesh (render_dataset assumes and draws a floor)
    $PY -m scenes.generate --count 24 --seed 3000 --floorless 0.5 --out $D/generated_wide >/dev/null
    for g in $D/generated_wide/generated_*/; do link "$g/scene.glb" $D/scenes_wide "wide_$(basename "$g")"; done
    render $D/scenes_wide $D/train_wide 500 15
fi
if [[ $what == train_furnished ]]; then  # public furniture models in place of boxes
    $PY -m scenes.generate --count 24 --seed 4000 --furniture 0.6 --out $D/generated_furnished >/dev/null
    for g in $D/generated_furnished/generated_*/; do
        link "$g/scene.glb" $D/scenes_furnished "furnished_$(basename "$g")"
    done
    render $D/scenes_furnished $D/train_furnished 500 16
fi
if [[ $what == train_light ]]; then  # same scenes (linked by train) and crops, other light
    render scenes/train $D/train_light 500 10 --light-jitter 1.7
fi
if [[ $what == val || $what == all ]]; then
    render scenes/val $D/val 100 11
fi
if [[ $what == val_light ]]; then  # same scenes (linked by val) and crops, other light
    render scenes/val $D/val_light 100 11 --light-jitter 1.7
fi
if [[ $what == calib ]]; then  # views of the five real training scenes for int8 ranges
    for s in small_house fetch_test_zone fetchit_warehouse rmf_hotel_rooms rmf_hotel_lobby; do
        link scenes/train/$s/scene.glb $D/scenes_calib $s
    done
    render $D/scenes_calib $D/calib 4 17 --only-crop-cells
fi
if [[ $what == test || $what == all ]]; then  # held out: touched for the final table only
    render scenes/test $D/test 500 12
fi
if [[ $what == unseen ]]; then  # held out too: scored for the final table only
    link scenes/unseen/clearpath_office/scene.glb $D/scenes_unseen clearpath_office
    ln -sfn "$(realpath scenes/unseen/clearpath_office/scene.ply)" $D/scenes_unseen/clearpath_office_flat.ply
    render $D/scenes_unseen $D/unseen 200 13
    # no floor mesh: the slicer is told where the floor is
    link scenes/unseen/turtlebot3_house/scene.glb $D/scenes_unseen_nofloor turtlebot3_house
    render $D/scenes_unseen_nofloor $D/unseen 200 13 --assume-floor 0
    # Open-RMF buildings (scenes/rmf_maps; meshes built by scenes.rmf): the two-storey clinic
    # (a scene per storey), an airport terminal, a home, two small offices, and one office
    # again without its floors (a floor is assumed and drawn); 50 crops each, only their
    # cells rendered (a crop of a large building shares few cells with the others)
    rmf_meshes
    render $D/scenes_unseen_rmf $D/unseen 50 14 --only-crop-cells
fi

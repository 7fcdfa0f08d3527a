# The project's named planner datasets, one place for their settings (sourced by the scripts;
# the working directory is the repository root). `need NAME...` makes each missing
# data/NAME.npz with planners.make_dataset; an existing file is kept. The worker count does
# not change a dataset's bytes (tests/test_datasets.py), so WORKERS=16 on a bigger machine.
PY=${PY:-.venv/bin/python}
WORKERS=${WORKERS:-2}  # processes for the 100k training sets
REAL_MAPS=${REAL_MAPS:-planners/real_maps}  # the bundled building maps (NOTICE)
# the maps of REAL_MAPS with a 50 x 50 window (12.5 m): all but the two 32 x 32 MovingAI grids,
# strands_aloof (49 x 82 cells) and strands_tum_kitchen (48 x 30)
REAL50=(aws_small_house_slam/map.yaml freiburg_intel/intel.yaml mit_building_31/building_31.yaml
        movingai/Berlin_1_256.map movingai/den520d.map nav2_depot/depot.yaml
        s3dis_area_1/area_1.yaml s3dis_area_3/area_3.yaml s3dis_area_4/area_4.yaml
        stage_frieburg/frieburg.yaml stage_hospital_section/hospital_section.yaml
        strands_kth/map.yaml)

dataset_args() {  # DATASET_ARGS := the make_dataset flags of dataset $1
    case $1 in
    nav15_train) DATASET_ARGS=(--domain nav --size 15 --count 100000 --seed 100 --workers "$WORKERS") ;;
    nav15_val) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 101) ;;
    nav15_test) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 102) ;;
    nav15_more) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 103 --obstacles 15 20) ;;
    nav15_real) DATASET_ARGS=(--domain real --size 15 --count 5000 --seed 104 --source "$REAL_MAPS") ;;
    nav15_more_val) DATASET_ARGS=(--domain nav --size 15 --count 2000 --seed 105 --obstacles 15 20) ;;
    nav15_fmm_train) DATASET_ARGS=(--domain nav --size 15 --count 100000 --seed 110 --target fmm) ;;
    nav15_fmm_val) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 111 --target fmm) ;;
    nav15_fmm_test) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 112 --target fmm) ;;
    manip18_train) DATASET_ARGS=(--domain manip --size 18 --count 100000 --seed 200 --workers "$WORKERS") ;;
    manip18_val) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 201) ;;
    manip18_test) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 202) ;;
    manip18_more) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 203 --obstacles 15 20) ;;
    manip18_more_val) DATASET_ARGS=(--domain manip --size 18 --count 2000 --seed 205 --obstacles 15 20) ;;
    # the paper's larger maps (scripts/large_maps.py, docs/large_maps.md): the same recipes at
    # M = 30 and 50 (real-world crops of 7.5 m and 12.5 m of the same building maps; at 50 the
    # two 32 x 32 MovingAI grids are too small and left out) and manipulation at M = 36
    nav30_train) DATASET_ARGS=(--domain nav --size 30 --count 100000 --seed 130 --workers "$WORKERS") ;;
    nav30_val) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 131) ;;
    nav30_test) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 132) ;;
    nav30_more) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 133 --obstacles 15 20) ;;
    nav30_real) DATASET_ARGS=(--domain real --size 30 --count 5000 --seed 134 --source "$REAL_MAPS") ;;
    nav30_more_val) DATASET_ARGS=(--domain nav --size 30 --count 2000 --seed 135 --obstacles 15 20) ;;
    # Fast Marching distances at M = 30, for the anytime agent's 30 x 30 window (the queue's
    # spt_nav30_fmm, fine-tuned from spt_nav30 as spt_nav15_fmm was from spt_nav15)
    nav30_fmm_train) DATASET_ARGS=(--domain nav --size 30 --count 50000 --seed 140 --target fmm --workers "$WORKERS") ;;
    nav30_fmm_val) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 141 --target fmm) ;;
    nav30_fmm_test) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 142 --target fmm) ;;
    # 30 x 30 crops of the bundled scenes' own 0.25 m slices (scripts/scene_slices.sh), Fast
    # Marching targets: the walls the anytime agent meets (its distances leaked through them,
    # experiments/scene_crops_probe.py), for the queue's spt_nav30_fmm_scenes_reach. Training and
    # validation scenes only; the held-out ones stay out.
    nav30_fmm_scenes_train) DATASET_ARGS=(--domain real --size 30 --count 50000 --seed 160 --target fmm --source data/slices/train --workers "$WORKERS") ;;
    nav30_fmm_scenes_val) DATASET_ARGS=(--domain real --size 30 --count 2000 --seed 161 --target fmm --source data/slices/val) ;;
    nav50_train) DATASET_ARGS=(--domain nav --size 50 --count 100000 --seed 150 --workers "$WORKERS") ;;
    nav50_val) DATASET_ARGS=(--domain nav --size 50 --count 5000 --seed 151) ;;
    nav50_test) DATASET_ARGS=(--domain nav --size 50 --count 5000 --seed 152) ;;
    nav50_more) DATASET_ARGS=(--domain nav --size 50 --count 5000 --seed 153 --obstacles 15 20) ;;
    nav50_real) DATASET_ARGS=(--domain real --size 50 --count 5000 --seed 154 --source
                              "${REAL50[@]/#/$REAL_MAPS/}") ;;
    nav50_more_val) DATASET_ARGS=(--domain nav --size 50 --count 2000 --seed 155 --obstacles 15 20) ;;
    manip36_train) DATASET_ARGS=(--domain manip --size 36 --count 100000 --seed 230 --workers "$WORKERS") ;;
    manip36_val) DATASET_ARGS=(--domain manip --size 36 --count 5000 --seed 231) ;;
    manip36_test) DATASET_ARGS=(--domain manip --size 36 --count 5000 --seed 232) ;;
    manip36_more) DATASET_ARGS=(--domain manip --size 36 --count 5000 --seed 233 --obstacles 15 20) ;;
    manip36_more_val) DATASET_ARGS=(--domain manip --size 36 --count 2000 --seed 235 --obstacles 15 20) ;;
    *) echo "scripts/datasets.sh: unknown dataset $1" >&2; return 2 ;;
    esac
}

need() {  # need NAME...: make every missing data/NAME.npz
    local name
    for name in "$@"; do
        [ -f "data/$name.npz" ] && continue
        dataset_args "$name"
        case $name in *_scenes_train) bash scripts/scene_slices.sh train ;;
                      *_scenes_val) bash scripts/scene_slices.sh val ;; esac
        $PY -m planners.make_dataset --quiet --out "data/$name.npz" "${DATASET_ARGS[@]}"
    done
}

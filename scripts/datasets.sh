# The project's named planner datasets, one place for their settings (sourced by the scripts;
# the working directory is the repository root). `need NAME...` makes each missing
# data/NAME.npz with planners.make_dataset; an existing file is kept. The worker count does
# not change a dataset's bytes (tests/test_datasets.py), so WORKERS=16 on a bigger machine.
PY=${PY:-.venv/bin/python}
WORKERS=${WORKERS:-2}  # processes for the 100k training sets
SHARED_MAPS=${SHARED_MAPS:-../shared/data/maps}

dataset_args() {  # DATASET_ARGS := the make_dataset flags of dataset $1
    case $1 in
    nav15_train) DATASET_ARGS=(--domain nav --size 15 --count 100000 --seed 100 --workers "$WORKERS") ;;
    nav15_val) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 101) ;;
    nav15_test) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 102) ;;
    nav15_more) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 103 --obstacles 15 20) ;;
    nav15_real) DATASET_ARGS=(--domain real --size 15 --count 5000 --seed 104 --source "$SHARED_MAPS") ;;
    nav15_more_val) DATASET_ARGS=(--domain nav --size 15 --count 2000 --seed 105 --obstacles 15 20) ;;
    nav15_fmm_train) DATASET_ARGS=(--domain nav --size 15 --count 100000 --seed 110 --target fmm) ;;
    nav15_fmm_val) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 111 --target fmm) ;;
    nav15_fmm_test) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 112 --target fmm) ;;
    manip18_train) DATASET_ARGS=(--domain manip --size 18 --count 100000 --seed 200 --workers "$WORKERS") ;;
    manip18_val) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 201) ;;
    manip18_test) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 202) ;;
    manip18_more) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 203 --obstacles 15 20) ;;
    manip18_more_val) DATASET_ARGS=(--domain manip --size 18 --count 2000 --seed 205 --obstacles 15 20) ;;
    # the paper's larger maps (scripts/gpu_large.sh)
    nav30_train) DATASET_ARGS=(--domain nav --size 30 --count 100000 --seed 130 --workers "$WORKERS") ;;
    nav30_val) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 131) ;;
    nav30_test) DATASET_ARGS=(--domain nav --size 30 --count 5000 --seed 132) ;;
    manip36_train) DATASET_ARGS=(--domain manip --size 36 --count 100000 --seed 230 --workers "$WORKERS") ;;
    manip36_val) DATASET_ARGS=(--domain manip --size 36 --count 5000 --seed 231) ;;
    manip36_test) DATASET_ARGS=(--domain manip --size 36 --count 5000 --seed 232) ;;
    *) echo "scripts/datasets.sh: unknown dataset $1" >&2; return 2 ;;
    esac
}

need() {  # need NAME...: make every missing data/NAME.npz
    local name
    for name in "$@"; do
        [ -f "data/$name.npz" ] && continue
        dataset_args "$name"
        $PY -m planners.make_dataset --quiet --out "data/$name.npz" "${DATASET_ARGS[@]}"
    done
}

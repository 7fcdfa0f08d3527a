# The project's named planner datasets, one place for their settings (sourced by the scripts;
# the working directory is the repository root). `need NAME...` makes each missing
# data/NAME.npz with planners.make_dataset; an existing file is kept. The worker count does
# not change a dataset's bytes (tests/test_datasets.py).
PY=${PY:-.venv/bin/python}
SHARED_MAPS=${SHARED_MAPS:-../shared/data/maps}

dataset_args() {  # DATASET_ARGS := the make_dataset flags of dataset $1
    case $1 in
    nav15_train) DATASET_ARGS=(--domain nav --size 15 --count 100000 --seed 100 --workers 2) ;;
    nav15_val) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 101) ;;
    nav15_test) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 102) ;;
    nav15_more) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 103 --obstacles 15 20) ;;
    nav15_real) DATASET_ARGS=(--domain real --size 15 --count 5000 --seed 104 --source "$SHARED_MAPS") ;;
    nav15_more_val) DATASET_ARGS=(--domain nav --size 15 --count 2000 --seed 105 --obstacles 15 20) ;;
    nav15_fmm_train) DATASET_ARGS=(--domain nav --size 15 --count 100000 --seed 110 --target fmm) ;;
    nav15_fmm_val) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 111 --target fmm) ;;
    nav15_fmm_test) DATASET_ARGS=(--domain nav --size 15 --count 5000 --seed 112 --target fmm) ;;
    manip18_train) DATASET_ARGS=(--domain manip --size 18 --count 100000 --seed 200 --workers 2) ;;
    manip18_val) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 201) ;;
    manip18_test) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 202) ;;
    manip18_more) DATASET_ARGS=(--domain manip --size 18 --count 5000 --seed 203 --obstacles 15 20) ;;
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

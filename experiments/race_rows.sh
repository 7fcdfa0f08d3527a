# Issue 13: each model's last race stage for a domain, in one place (sourced by
# experiments/race_eval.sh, which scores them on the test sets, and experiments/race_ship.sh, which
# ships them as checkpoints/<model>_<domain>). `race_rows nav15|manip18` sets ROWS
# (row=checkpoint: spt, gppn, vin) and SETS (the domain's test sets); `race_finished ROW CK`
# fails, saying why, unless a race run's 4 epochs are logged in results/race/ and CK's
# record is the logged run's (a row that is a shipped file, not a race run, passes).
# `first_release NAME` prints where the first release's checkpoints/NAME is: checkpoints/archive/v1/
# once experiments/race_ship.sh has shipped the race's file in its place. `race_previous ROW`
# prints the checkpoint a stage 2 or 3 starts from (experiments/race.sh) and that a stage 3 is
# weighed against before shipping (experiments/race_ship.sh): the row's stage before it.
race_rows() {
    local gppn
    [[ $1 =~ ^(nav15|manip18)$ ]] || { echo "unknown domain $1 (nav15 or manip18)" >&2; return 2; }
    gppn=gppn_${1}_$(bash experiments/race_winner.sh "$1")_s3 || return 1  # the width better on validation
    # every model's stage 3, 12 epochs each, in both domains (README: each rule set before
    # any stage 3 result of its domain; the stage 2 rows scored before stay as 8-epoch rows)
    case $1 in
        nav15) SETS=(nav15_test nav15_more nav15_real) ;;
        manip18) SETS=(manip18_test manip18_more) ;;
    esac
    ROWS=("spt_${1}_base_s3=checkpoints/archive/race/spt_${1}_base_s3"
          "$gppn=checkpoints/archive/race/$gppn"
          "vin_${1}_k30_s3=checkpoints/archive/race/vin_${1}_k30_s3")
}

race_finished() {
    local log=results/race/${1}_log.csv
    [[ $2 == checkpoints/archive/race/* ]] || return 0
    if [[ ! -f $log || $(tail -n 1 "$log" | cut -d, -f2) != 4.0 ]] \
        || ! cmp -s "$2.json" "results/race/$1.json"; then
        echo "$1: not finished (its 4 epochs in $log, its candidate $2.json)" >&2
        return 1
    fi
}

race_previous() {
    [[ $1 =~ _s([23])$ ]] || { echo "$1: no stage before it" >&2; return 2; }
    if [[ $1 == spt_nav15_base_s3 ]]; then  # SPT's navigation stage 2: the first spt_nav15
        first_release spt_nav15
    else
        echo "checkpoints/archive/race/${1%_s[23]}_s$((BASH_REMATCH[1] - 1))"
    fi
}

first_release() {
    local f=checkpoints/archive/v1/$1
    [[ -f $f.json ]] || f=checkpoints/$1
    echo "$f"
}

#!/usr/bin/env bash
# Issue 13: the race's remaining runs in order, in two lanes that can share a machine (one
# thread each by default): `bash experiments/race_queue.sh gppn` and `bash experiments/race_queue.sh
# spt`. Each lane runs experiments/race.sh for its runs one after the other; a finished run takes
# seconds (its resume state says so), a cut one resumes (from checkpoints/archive/race/parked/ on a
# new machine), so rerunning a lane's line after a stop goes on where it was. The GPPN lane
# runs both manipulation widths' stage 1, then the stage 2 of the one experiments/race_winner.sh
# picks on validation. Stop lanes with `bash experiments/race_stop.sh NAME...` (their race.sh
# stops with the trainer); then score with experiments/race_eval.sh on an idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
lane=${1:?usage: bash experiments/race_queue.sh gppn|spt|spt3|gppn3|spt3m|gppn3m [THREADS]}
threads=${2:-1}
domain=nav15
[[ $lane == *3m ]] && domain=manip18  # the stage 3 lanes' domain
source experiments/race_rows.sh
stage3() {  # the stage 3 runs of $domain, as experiments/race_rows.sh names them: spt, gppn, vin
    race_rows "$domain"
    runs=("${ROWS[@]%%=*}")
}
case $lane in
    gppn) runs=(gppn_nav15_k10h64_s2 gppn_manip18_k10h64_s1 gppn_manip18_k20h32_s1) ;;
    spt) runs=(spt_manip18_base_s1 vin_manip18_k30_s2 spt_manip18_base_s2) ;;
    # each domain's stage 3 (4 more epochs each, the same for all three models): SPT in one
    # lane, VIN then GPPN (at the width its stage 2 had) in the other
    spt3|spt3m) stage3; runs=("${runs[0]}") ;;
    gppn3|gppn3m) stage3; runs=("${runs[2]}" "${runs[1]}") ;;
    *) echo "unknown lane $lane (gppn, spt, spt3, gppn3, spt3m or gppn3m)" >&2; exit 2 ;;
esac
for name in "${runs[@]}"; do
    echo "== $name" >&2
    bash experiments/race.sh "$name" "$threads"
done
if [[ $lane == gppn ]]; then
    name=gppn_manip18_$(bash experiments/race_winner.sh manip18)_s2
    echo "== $name" >&2
    bash experiments/race.sh "$name" "$threads"
fi

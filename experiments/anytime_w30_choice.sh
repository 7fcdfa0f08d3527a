#!/usr/bin/env bash
# Which M = 30 SPT the anytime agent's 30x30 window should use, chosen on the validation
# scenes (never on the scenes anytime_eval reports): checkpoints/spt_nav30_fmm (the issue's
# recipe: one leg on Fast Marching distances) against checkpoints/spt_nav30 (action
# distances, 97.67% action accuracy at M = 30, where the FMM one has 83.69% on its targets),
# with exact Fast Marching in the same window for scale. The 32 episodes of
# experiments/anytime_rgb_choice.sh (8 on each of four validation scenes, seed 5), oracle
# observation; the rule: the highest success, then SPL. Output: runs/anytime_w30_choice/ and
# results/anytime/w30_choice.json. Budget (2-core AMD EPYC, one thread beside the two queue
# lanes): about 3 min a planner alone, 8-10 min averaged over 4 symmetries.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
S=(scenes/val/husarion_office scenes/val/pal_home scenes/val/rmf_office scenes/val/val_generated_0000)
O=runs/anytime_w30_choice
E=runs/anytime_rgb_choice/episodes.json
[ -f $E ] || E=$O/episodes.json    # a fresh machine: the same draw (seed 5) again
run() {  # out-dir, then anytime_eval's flags
    local d=$1; shift
    OMP_NUM_THREADS=1 $PY -m e2e.anytime_eval --scenes "${S[@]}" --episodes 8 --seed 5 \
        --observe oracle --window 30 --no-gif --threads 1 --out-dir $O/$d --episodes-file $E "$@"
}
# each planner alone (the first pass), then averaged over the 4 rotations of the square
# (planners.symmetry: experiments/symmetry_probe.py measured 83.7 -> 89.7% best moves on FMM
# validation maps with 4, 91.2% with 8). 8 was started and stopped: with 4 the same 9
# episodes failed for both checkpoints, each spending its budget in a pocket whose wall the
# learned distances leak through (docs/large_maps.md), a bias no average of views removes.
# Third: checkpoints/spt_nav30_fmm_scenes_reach (one more leg on 30x30 crops of the training
# scenes' slices, the queue's spt_nav30_fmm_scenes_reach) once it is shipped. Results already
# written are read back from their anytime.json (anytime_eval's cache), not re-run.
scenes_ck=checkpoints/spt_nav30_fmm_scenes_reach
for v in 1 4; do
    sfx=$([ $v = 1 ] && echo "" || echo "_sym$v")
    run fmm_targets$sfx --planner spt $([ $v = 1 ] && echo fmm-window) --symmetries $v
    run action_targets$sfx --planner spt --checkpoint-pattern 'checkpoints/{name}_nav30' \
        --symmetries $v
    if [ -f $scenes_ck.json ]; then
        run fmm_scenes$sfx --planner spt --checkpoint-pattern 'checkpoints/{name}_nav30_fmm_scenes_reach' \
            --symmetries $v
    fi
done
mkdir -p results/anytime
$PY - <<'P'
import json
from pathlib import Path
O = Path("runs/anytime_w30_choice")
keys = ("success", "spl", "decisions", "ms_per_decision")
scores = {}
for v in (1, 4):
    sfx = "" if v == 1 else f"_sym{v}"
    for d, ck in (("fmm_targets", "spt_nav30_fmm"), ("action_targets", "spt_nav30"),
                  ("fmm_scenes", "spt_nav30_fmm_scenes_reach")):
        if not (O / f"{d}{sfx}/anytime.json").exists():  # not shipped yet
            continue
        r = json.loads((O / f"{d}{sfx}/anytime.json").read_text())["planners"]
        scores[f"{ck}, {v} symmetr{'y' if v == 1 else 'ies'}"] = {k: r["spt"][k] for k in keys}
        if v == 1 and "fmm-window" in r:
            exact = {k: r["fmm-window"][k] for k in keys}
grid = list(scores)
best = max(grid, key=lambda k: (scores[k]["success"], scores[k]["spl"]))
scores["fmm-window (exact, for scale)"] = exact
out = {"scenes": "scenes/val: husarion_office pal_home rmf_office val_generated_0000",
       "episodes_per_scene": 8, "seed": 5, "observe": "oracle", "window": 30,
       "rule": "highest success, then SPL", "scores": scores, "chosen": best}
Path("results/anytime/w30_choice.json").write_text(json.dumps(out, indent=1) + "\n")
for k, v in scores.items():
    print(f"{k:34s} success {v['success']:.3f}  spl {v['spl']:.3f}  {v['ms_per_decision']:.0f} ms")
print("chosen:", best)
P

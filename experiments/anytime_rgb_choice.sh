#!/usr/bin/env bash
# The settings of e2e.anytime_eval --observe rgb, chosen on the validation scenes (never on
# the scenes anytime_eval reports): predicted depth used up to R m along the camera axis, and
# P band points (2.5 cm voxels) to call a cell an obstacle. SPT (checkpoints/spt_nav15_fmm),
# 8 episodes on each of four validation scenes (seed 5); the rule: the highest success, then
# SPL. Output: runs/anytime_rgb_choice/rR_pP/ and results/anytime/rgb_choice.json.
# Usage: bash experiments/anytime_rgb_choice.sh. Budget (2-core AMD EPYC, one thread beside
# other jobs): about 4 min a setting.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
S=(scenes/val/husarion_office scenes/val/pal_home scenes/val/rmf_office scenes/val/val_generated_0000)
O=runs/anytime_rgb_choice
# (a first pass also ran R = 1, 2 with P = 1: 56% and 28% success, so longer ranges, where the
# predicted depth is worst, were dropped and shorter ones added)
for r in 0.5 0.75 1.0 1.5; do
    for p in 4 16; do
        OMP_NUM_THREADS=1 $PY -m e2e.anytime_eval --scenes "${S[@]}" --episodes 8 --seed 5 \
            --planner spt --observe rgb --rgb-max-range $r --rgb-min-points $p --no-gif \
            --threads 1 --out-dir $O/r${r}_p$p --episodes-file $O/episodes.json
    done
done
# the navigation mapper's calls of the agent's four neighbours (--rgb-observer; the shipped
# e2e_spt_nav15 on the same views): alone, and beside the depth settings chosen above
# (added after them, 2026-12-24; the same episodes, the same rule)
for o in mapper both; do
    d=$O/rgb_mapper
    [[ $o == both ]] && d=$O/r0.5_p4_both
    OMP_NUM_THREADS=1 $PY -m e2e.anytime_eval --scenes "${S[@]}" --episodes 8 --seed 5 \
        --planner spt --observe rgb --rgb-observer $o --rgb-max-range 0.5 --rgb-min-points 4 \
        --no-gif --threads 1 --out-dir $d --episodes-file $O/episodes.json
done
# the same episodes with rendered depth and with the oracle, for scale
for o in depth oracle; do
    OMP_NUM_THREADS=1 $PY -m e2e.anytime_eval --scenes "${S[@]}" --episodes 8 --seed 5 \
        --planner spt --observe $o --no-gif --threads 1 --out-dir $O/$o --episodes-file $O/episodes.json
done
mkdir -p results/anytime
$PY - <<'P'
import json
from pathlib import Path
O = Path("runs/anytime_rgb_choice")
rows = {d.name: json.loads((d / "anytime.json").read_text())["planners"]["spt"]
        for d in sorted(O.iterdir()) if (d / "anytime.json").exists()}
keep = {k: {m: v[m] for m in ("success", "spl", "decisions", "ms_per_decision")}
        for k, v in rows.items()}
grid = [k for k in keep if k not in ("depth", "oracle", "none")]
best = max(grid, key=lambda k: (keep[k]["success"], keep[k]["spl"]))
out = {"scenes": "scenes/val: husarion_office pal_home rmf_office val_generated_0000",
       "episodes_per_scene": 8, "seed": 5, "planner": "spt (checkpoints/spt_nav15_fmm)",
       "rule": "highest success, then SPL", "scores": keep, "chosen": best}
Path("results/anytime/rgb_choice.json").write_text(json.dumps(out, indent=1))
for k, v in keep.items():
    print(f"{k:10s} success {v['success']:.3f}  spl {v['spl']:.3f}  {v['ms_per_decision']:.0f} ms")
print("chosen:", best)
P

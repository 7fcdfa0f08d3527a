"""Why the 30x30 learned window planner fails where exact Fast Marching in the same window
does not: one validation episode's decision, the learned distances beside the exact ones.

In experiments/anytime_w30_choice.sh, 9 of the 32 validation episodes fail for every learned
30x30 setting (either checkpoint, alone or averaged over 4 symmetries), each spending its
150 decisions; exact Fast Marching in the same window fails 1. This replays one of them
(episode 30, val_generated_0000, oracle observation) with checkpoints/spt_nav30_fmm and, at
decision --frame, plans the same window to the same subgoal with both planners.

    python experiments/anytime_wall_leak.py --out docs/anytime_wall_leak.png

Validation scenes only (the choice's episodes); about a minute on one thread.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from e2e.anytime.agent import load_scene, run_episode
from e2e.anytime_eval import make_planner
from planners.exact import EXACT_DISTANCES
from planners.windowed import project_goal, window


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", default="runs/anytime_rgb_choice/episodes.json")
    ap.add_argument("--episode", type=int, default=30)
    ap.add_argument("--frame", type=int, default=60)
    ap.add_argument("--out", default="docs/anytime_wall_leak.png")
    a = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    saved = json.loads(Path(a.episodes).read_text())
    e = (saved["episodes"] if isinstance(saved, dict) else saved)[a.episode]
    if not e["scene"].startswith(("husarion", "pal_", "rmf_", "val_")):
        raise SystemExit(f"{e['scene']}: not a validation scene of the choice")
    scene = load_scene(f"scenes/val/{e['scene']}/scene.glb", "runs/anytime_w30_choice/slices")
    planner, _, _ = make_planner("spt", "checkpoints/{name}_nav30_fmm", 30)
    res, frames = run_episode(scene, e, planner, keep_frames=True)
    f = frames[a.frame]
    agent, goal = scene.cell(f["pos"]), scene.cell(np.array(e["goal"]))
    grid = f["known"].copy()
    grid[agent] = grid[goal] = 0
    win, (r0, c0) = window((grid == 1).astype(np.uint8), agent, 30)
    here = (agent[0] - r0, agent[1] - c0)
    sub, _ = project_goal(win, here, (goal[0] - r0, goal[1] - c0))
    learned = planner.distance(win, sub)
    exact = EXACT_DISTANCES["fmm"](win, sub)
    free = (win == 0) & (exact >= 0)
    err = learned - exact
    print(f"episode {a.episode} ({e['scene']}, {e['geodesic']:.1f} m): success {res.success}, "
          f"{res.decisions} decisions; decision {a.frame}: agent {here}, subgoal {sub}")
    print(f"learned - exact over the window's reachable cells: mean {err[free].mean():+.2f}, "
          f"10th percentile {np.percentile(err[free], 10):+.2f}, "
          f"at the agent {err[here]:+.2f} (exact {exact[here]:.1f})")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(11, 3.6))
    top = float(np.nanmax(np.where(free, exact, np.nan)))
    for k, (d, title) in enumerate(((learned, "SPT (spt_nav30_fmm)"),
                                    (exact, "exact Fast Marching"))):
        im = ax[k].imshow(np.where(win == 1, np.nan, d), vmin=0, vmax=top, cmap="viridis")
        ax[k].set_title(title, fontsize=9)
        fig.colorbar(im, ax=ax[k], fraction=0.046)
    im = ax[2].imshow(np.where(free, err, np.nan), cmap="coolwarm", vmin=-8, vmax=8)
    ax[2].set_title("learned - exact (cells)", fontsize=9)
    fig.colorbar(im, ax=ax[2], fraction=0.046)
    for x in ax:
        x.imshow(np.where(win == 1, 1.0, np.nan), cmap="gray_r", vmin=0, vmax=1)
        x.plot(here[1], here[0], "o", color="lime", ms=6)
        x.plot(sub[1], sub[0], "*", color="red", ms=10)
        x.set_xticks([]), x.set_yticks([])
    fig.suptitle(f"{e['scene']}, decision {a.frame}: the 30x30 window (black: obstacles, "
                 "unknown planned free), agent (green) and subgoal (red)", fontsize=9)
    fig.tight_layout()
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=80)


if __name__ == "__main__":
    main()

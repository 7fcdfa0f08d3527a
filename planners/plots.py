"""Pictures of planning datasets: maps, goals and action distances side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def preview(data: dict, out: str | Path, n: int = 6) -> None:
    """Save a PNG: for the first ``n`` maps, the map with its goal, the distance field
    and (manipulation) the workspace image the C-space came from."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(n, len(data["maps"]))
    rows = 3 if "workspace" in data else 2
    fig, axes = plt.subplots(rows, n, figsize=(2.2 * n, 2.3 * rows), squeeze=False)
    for i in range(n):
        m, g, d = data["maps"][i], data["goals"][i], data["dist"][i]
        ax = axes[0, i]
        ax.imshow(m, cmap="Greys", vmin=0, vmax=1.5)
        ax.plot(g[1], g[0], "r*", ms=10)
        ax.set_title(f"map {i}", fontsize=9)
        ax = axes[1, i]
        ax.imshow(np.ma.masked_less(d, 0), cmap="viridis")
        ax.set_title(f"distance (max {int(d.max())})", fontsize=9)
        if rows == 3:
            axes[2, i].imshow(data["workspace"][i], cmap="Greys", origin="lower")
            axes[2, i].set_title("workspace", fontsize=9)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)

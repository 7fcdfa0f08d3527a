"""Training data from ``e2e.render_dataset`` folders: each crop with its 4 M^2 views."""

from __future__ import annotations

import json
from collections import OrderedDict
from pathlib import Path

import numpy as np
import torch

from scenes.crops import rotated_view_order


class RenderedDataset(torch.utils.data.Dataset):
    """Item i is a dict of tensors for one crop:

    - ``views`` uint8 (M, M, 4, S, S, 3): view k of cell (r, c) faces the neighbour along
      action k of the (rotated) crop; cells that are not navigable get all-zero images.
    - ``maps`` (M, M) uint8, ``goals`` (2,) int64, ``dist`` (M, M) float32.

    Views are read per scene on first use and the ``cache`` most recent scenes are kept.
    """

    def __init__(self, root: str | Path, scenes: list[str] | None = None, cache: int = 2):
        root = Path(root)
        dirs = sorted(p.parent for p in root.glob("*/scene.json"))
        if scenes is not None:
            dirs = [d for d in dirs if d.name in set(scenes)]
        if not dirs:
            raise FileNotFoundError(f"{root}: no rendered scenes (*/scene.json)")
        self.scenes = dirs
        self.info = [json.loads((d / "scene.json").read_text()) for d in dirs]
        self.crops = []
        for d in dirs:
            with np.load(d / "crops.npz", allow_pickle=False) as z:
                self.crops.append({k: z[k] for k in z.files})
        self.index = [(s, i) for s, c in enumerate(self.crops) for i in range(len(c["maps"]))]
        self.cache = cache
        self._views: OrderedDict[int, np.ndarray] = OrderedDict()
        self._orders = [rotated_view_order(k) for k in range(4)]

    def __len__(self) -> int:
        return len(self.index)

    def scene_views(self, s: int) -> np.ndarray:
        """All views of scene s, (cells, 4, S, S, 3) uint8."""
        if s in self._views:
            self._views.move_to_end(s)
            return self._views[s]
        parts = []
        for f in sorted(self.scenes[s].glob("views_*.npz")):
            with np.load(f, allow_pickle=False) as z:
                parts.append(z["views"])
        views = np.concatenate(parts)
        if len(views) != self.info[s]["navigable_cells"]:
            raise ValueError(f"{self.scenes[s]}: {len(views)} views files' cells, scene.json "
                             f"says {self.info[s]['navigable_cells']}")
        self._views[s] = views
        while len(self._views) > self.cache:
            self._views.popitem(last=False)
        return views

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        s, j = self.index[i]
        crop = self.crops[s]
        cells = crop["cell_index"][j]
        views = self.scene_views(s)
        m, size = cells.shape[0], views.shape[2]
        out = np.zeros((m, m, 4, size, size, 3), np.uint8)
        ok = cells >= 0
        out[ok] = views[cells[ok]][:, self._orders[int(crop["rotation"][j])]]
        return {"views": torch.from_numpy(out), "maps": torch.from_numpy(crop["maps"][j]),
                "goals": torch.from_numpy(crop["goals"][j]),
                "dist": torch.from_numpy(crop["dist"][j])}

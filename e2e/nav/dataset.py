"""Reading ``e2e.render_dataset`` folders: scenes, their crops, and their views.

``RenderedScenes`` is the folder: per scene its crops (maps, goals, dist, cell_index, window,
rotation) and its views, decoded on demand (and resized to the mapper's input), with the
most recently used scenes kept in memory up to ``cache_gb``. ``RenderedDataset`` serves
one crop at a time with its 4 M^2 views, for inspection and small jobs; ``e2e.train`` reads
``RenderedScenes`` directly so that a view is decoded and encoded once for many crops.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from pathlib import Path

import numpy as np
import torch

from e2e.nav.views import (
    ViewsFileError,
    decode_views,
    finished_scenes,
    load_views_file,
    read_views_entries,
)
from scenes.crops import rotated_view_order


class RenderedDataError(ValueError):
    """A rendered folder that cannot be used as asked; the message names the folder."""


#: scene.json settings that a trained mapper depends on.
VIEW_SETTINGS = ("image_size", "cell", "hfov", "camera_height", "pitch", "size")


def scene_grid(scene_dir: str | Path):
    """A rendered scene's slice (``scenes.slice.SceneSlice``) and ``cells`` int (n, 2), its
    navigable cells in view order, from its ``grid.npz`` (read once)."""
    from scenes.slice import SceneSlice

    with np.load(Path(scene_dir) / "grid.npz", allow_pickle=False) as z:
        return SceneSlice.from_arrays(z), z["cells"]


class RenderedScenes:
    """The scenes of one or more rendered folders (``roots``), checked for consistency.

    ``expect`` maps VIEW_SETTINGS keys to required values (e.g. a checkpoint's); a scene whose
    setting differs is refused with its folder named.
    """

    def __init__(self, roots: str | Path | list, scenes: list[str] | None = None,
                 expect: dict | None = None, image_size: int | None = None,
                 cache_gb: float = 2.0) -> None:
        roots = [Path(r) for r in (roots if isinstance(roots, list | tuple) else [roots])]
        dirs = []
        for root in roots:
            found = finished_scenes(root)
            if not found:
                raise RenderedDataError(f"{root}: no rendered scenes (*/scene.json)")
            dirs += found
        if scenes is not None:
            dirs = [d for d in dirs if d.name in set(scenes)]
            if not dirs:
                raise RenderedDataError(f"{roots[0]}: none of the scenes {scenes}")
        self.dirs = dirs
        self.names = [d.name for d in dirs]
        self.info = [json.loads((d / "scene.json").read_text()) for d in dirs]
        for info in self.info:  # folders of format 2 were rendered level
            info.setdefault("pitch", 0.0)
        self.settings = {k: self.info[0].get(k) for k in VIEW_SETTINGS}
        for d, info in zip(dirs, self.info, strict=True):
            for k in VIEW_SETTINGS:
                want = (expect or {}).get(k, self.settings[k])
                if want is not None and info.get(k) != want:
                    raise RenderedDataError(f"{d}: {k} is {info.get(k)}, expected {want}"
                                            + (" (the checkpoint's)" if expect and k in expect
                                               else f" (as in {dirs[0]})"))
            if not sorted(d.glob("views_*.npz")):
                raise RenderedDataError(f"{d}: no views_*.npz files")
        self.crops = []
        for d in dirs:
            with np.load(d / "crops.npz", allow_pickle=False) as z:
                self.crops.append({k: z[k] for k in z.files})
        self.image_size = image_size or self.settings["image_size"]
        self.cache_bytes = int(cache_gb * 2**30)
        self._views: OrderedDict[int, np.ndarray] = OrderedDict()
        #: threads that decode encoded views (0: torch's thread count); 1 and
        #: ``keep_only=False`` put back how views were decoded before 1.1 (e2e.benchmark)
        self.decode_threads = 0
        self.keep_only = True

    def __len__(self) -> int:
        return len(self.dirs)

    @property
    def maps(self) -> int:
        return sum(len(c["goals"]) for c in self.crops)

    def summary(self) -> dict:
        """What a checkpoint records of its data."""
        return {"roots": sorted({str(d.parent) for d in self.dirs}), "scenes": self.names,
                "maps": self.maps, "views": sum(i["views"] for i in self.info),
                **self.settings}

    def scene_bytes(self, s: int) -> int:
        return self.info[s]["views"] * self.image_size ** 2 * 3

    def _threads(self) -> int:
        return self.decode_threads or torch.get_num_threads()

    def views(self, s: int, cells: np.ndarray | None = None, keep: bool = True) -> np.ndarray:
        """Views of scene s, (cells, 4, S, S, 3) uint8 at ``image_size``: all of them, or
        those of ``cells``. Decoded scenes are kept, least recently used first out, while
        they fit in ``cache_gb``; a scene larger than that decodes only the cells asked, and
        so does ``keep=False`` (a caller that visits each scene once: ``e2e.evaluate``)."""
        if s in self._views:
            self._views.move_to_end(s)
            v = self._views[s]
            return v if cells is None else v[cells]
        if cells is not None and (self.scene_bytes(s) > self.cache_bytes
                                  or (not keep and self.keep_only)):
            return self._decode_cells(s, np.asarray(cells))
        views = self._decode_scene(s)
        self._views[s] = views
        while len(self._views) > 1 and sum(v.nbytes for v in self._views.values()) > \
                self.cache_bytes:
            self._views.popitem(last=False)
        return views if cells is None else views[cells]

    def _decode_cells(self, s: int, cells: np.ndarray) -> np.ndarray:
        chunk = self.info[s]["chunk"]
        out = np.empty((len(cells), 4, self.image_size, self.image_size, 3), np.uint8)
        for f in np.unique(cells // chunk):
            path = self.dirs[s] / f"views_{f:03d}.npz"
            rows = np.flatnonzero(cells // chunk == f)
            try:
                v = decode_views(read_views_entries(path), path, cells[rows] - f * chunk,
                                 self._threads())
            except ViewsFileError as e:
                raise RenderedDataError(str(e)) from e
            out[rows] = v if v.shape[2] == self.image_size else resize_views(v, self.image_size)
        return out

    def _decode_scene(self, s: int) -> np.ndarray:
        files = sorted(self.dirs[s].glob("views_*.npz"))
        try:
            views = np.concatenate([load_views_file(f, self._threads()) for f in files])
        except ViewsFileError as e:
            raise RenderedDataError(str(e)) from e
        if len(views) != self.info[s]["navigable_cells"]:
            raise RenderedDataError(f"{self.dirs[s]}: views files hold {len(views)} cells, "
                                    f"scene.json says {self.info[s]['navigable_cells']} (a "
                                    "views file is missing?)")
        if views.shape[2] != self.image_size:
            views = resize_views(views, self.image_size)
        return views


def resize_views(views: np.ndarray, size: int) -> np.ndarray:
    """Views (..., S, S, 3) resized to ``size`` with opencv (area averaging when shrinking)."""
    import cv2

    flat = views.reshape(-1, *views.shape[-3:])
    inter = cv2.INTER_AREA if size < views.shape[-2] else cv2.INTER_LINEAR
    out = np.stack([cv2.resize(v, (size, size), interpolation=inter) for v in flat]) \
        if len(flat) else np.zeros((0, size, size, 3), np.uint8)
    return out.reshape(*views.shape[:-3], size, size, 3)


def augment_views(images: torch.Tensor, kinds: list[str], rng: np.random.Generator
                  ) -> torch.Tensor:
    """Per-view random horizontal flips (the cell in front stays in front) and brightness /
    contrast jitter (x0.7-1.3 each) of uint8 images (N, S, S, 3)."""
    if "flip" in kinds:
        flip = torch.from_numpy(rng.random(len(images)) < 0.5)
        images = torch.where(flip[:, None, None, None], images.flip(2), images)
    if "jitter" in kinds:
        n = len(images)
        gain = torch.from_numpy(rng.uniform(0.7, 1.3, n).astype(np.float32))
        contrast = torch.from_numpy(rng.uniform(0.7, 1.3, n).astype(np.float32))
        x = images.float()
        mean = x.mean((1, 2, 3), keepdim=True)
        x = (x - mean) * contrast[:, None, None, None] + mean * gain[:, None, None, None]
        images = x.clamp_(0, 255).to(torch.uint8)
    return images


class RenderedDataset(torch.utils.data.Dataset):
    """Item i is a dict of tensors for one crop:

    - ``views`` uint8 (M, M, 4, S, S, 3): view k of cell (r, c) faces the neighbour along
      action k of the (rotated) crop; cells that are not navigable get all-zero images.
    - ``observed`` (M, M) bool: the cells that have views.
    - ``maps`` (M, M) uint8, ``goals`` (2,) int64, ``dist`` (M, M) float32.
    """

    def __init__(self, root: str | Path, scenes: list[str] | None = None,
                 image_size: int | None = None, cache_gb: float = 2.0):
        self.data = RenderedScenes(root, scenes, image_size=image_size, cache_gb=cache_gb)
        self.index = [(s, i) for s, c in enumerate(self.data.crops)
                      for i in range(len(c["goals"]))]
        self._orders = [rotated_view_order(k) for k in range(4)]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        s, j = self.index[i]
        crop = self.data.crops[s]
        cells = crop["cell_index"][j]
        views = self.data.views(s)
        m, size = cells.shape[0], views.shape[2]
        out = np.zeros((m, m, 4, size, size, 3), np.uint8)
        ok = cells >= 0
        out[ok] = views[cells[ok]][:, self._orders[int(crop["rotation"][j])]]
        return {"views": torch.from_numpy(out), "observed": torch.from_numpy(ok),
                "maps": torch.from_numpy(crop["maps"][j]),
                "goals": torch.from_numpy(crop["goals"][j]),
                "dist": torch.from_numpy(crop["dist"][j])}


def used_cells(cell_index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The scene cells a set of crops uses, and the crops' index remapped into them."""
    cells, inverse = np.unique(cell_index, return_inverse=True)
    local = inverse.reshape(cell_index.shape) - (1 if cells[0] < 0 else 0)
    local[cell_index < 0] = -1
    return cells[cells >= 0], local

"""How a rendered dataset stores its views: PNG or JPEG bytes (opencv) inside an ``.npz``.

A ``views_NNN.npz`` holds either ``views`` uint8 (n, 4, S, S, 3) as rendered (format 1,
``--encoding raw``) or, encoded image by image (format 2): ``encoded`` uint8, all images'
bytes end to end, ``offsets`` int64 (4n + 1) where image i is
``encoded[offsets[i]:offsets[i + 1]]``, ``shape`` int64 (n, 4, S, S, 3) and ``codec``. Images
are RGB; the codec sees them as BGR only inside this module. Nothing is pickled.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from planners.grid import ACTIONS

ENCODINGS = ("png", "jpeg", "raw")
#: World direction (x, y) that view k of a cell faces: action k moves by (dr, dc), that is
#: (dc, dr) in (x, y) (rows grow with +y). Passed to the renderer with every view.
VIEW_DIRECTIONS = tuple((float(dc), float(dr)) for dr, dc in ACTIONS)


class ViewsFileError(ValueError):
    """A views file that cannot be read; the message names the file."""


def encode_views(views: np.ndarray, encoding: str = "png", quality: int = 90) -> dict:
    """The npz entries that store ``views`` uint8 (n, 4, S, S, 3)."""
    if encoding == "raw":
        return {"views": views}
    import cv2

    if encoding not in ENCODINGS:
        raise ValueError(f"unknown view encoding '{encoding}' (expected one of {ENCODINGS})")
    ext, params = (".png", [cv2.IMWRITE_PNG_COMPRESSION, 3]) if encoding == "png" else \
        (".jpg", [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    flat = views.reshape(-1, *views.shape[-3:])
    blobs = []
    for im in flat:
        ok, buf = cv2.imencode(ext, np.ascontiguousarray(im[..., ::-1]), params)
        if not ok:
            raise RuntimeError(f"opencv could not encode a {im.shape} view as {encoding}")
        blobs.append(buf.reshape(-1))
    offsets = np.zeros(len(blobs) + 1, np.int64)
    offsets[1:] = np.cumsum([len(b) for b in blobs])
    return {"encoded": np.concatenate(blobs) if blobs else np.zeros(0, np.uint8),
            "offsets": offsets, "shape": np.array(views.shape, np.int64),
            "codec": np.array(encoding)}


def decode_views(entries: dict, source: str | Path = "views",
                 cells: np.ndarray | None = None, threads: int = 1) -> np.ndarray:
    """Views uint8 (n, 4, S, S, 3) from the entries of a views file (either format): all
    its cells, or only those of ``cells`` (indices into the file), in that order; encoded
    images are decoded on ``threads`` threads (opencv lets go of Python's lock while it
    decodes), the same bytes on any number."""
    if "views" in entries:
        views = np.asarray(entries["views"])
        return views if cells is None else views[cells]
    import cv2

    try:
        data, offsets = entries["encoded"], entries["offsets"]
        shape = tuple(int(x) for x in entries["shape"])
    except KeyError as e:
        raise ViewsFileError(f"{source}: no 'views' and no encoded views ({e} missing)") from e
    if len(offsets) != int(np.prod(shape[:-3])) + 1 or offsets[-1] != len(data):
        raise ViewsFileError(f"{source}: {len(offsets) - 1} encoded images for shape {shape}")
    cells = np.arange(shape[0]) if cells is None else np.asarray(cells)
    images = (4 * cells[:, None] + np.arange(4)).reshape(-1)
    out = np.empty((len(images), *shape[-3:]), np.uint8)

    def part(js: range) -> None:
        for j in js:
            i = images[j]
            im = cv2.imdecode(data[offsets[i]: offsets[i + 1]], cv2.IMREAD_COLOR)
            if im is None or im.shape != shape[-3:]:
                raise ViewsFileError(f"{source}: image {i} does not decode to {shape[-3:]}")
            out[j] = im[..., ::-1]

    threads = max(1, min(threads, len(images) // 64))  # a thread for 64 images or more
    if threads == 1:
        part(range(len(images)))
    else:
        from concurrent.futures import ThreadPoolExecutor

        step = -(-len(images) // threads)
        with ThreadPoolExecutor(threads) as pool:
            for f in [pool.submit(part, range(k, min(k + step, len(images))))
                      for k in range(0, len(images), step)]:
                f.result()
    return out.reshape(len(cells), *shape[1:])


def read_views_entries(path: str | Path) -> dict:
    """The arrays of one ``views_NNN.npz``; a missing or damaged file is named in the error."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ViewsFileError(f"{path}: not a readable views file: {e}") from e


def load_views_file(path: str | Path, threads: int = 1) -> np.ndarray:
    """All views of one ``views_NNN.npz``."""
    return decode_views(read_views_entries(path), path, threads=threads)


def finished_scenes(root: str | Path) -> list[Path]:
    """The scene folders of a dataset folder, sorted: those with a ``scene.json``, except
    hidden ones (``.NAME.tmp``: a scene still being written, renamed when complete)."""
    return sorted(p.parent for p in Path(root).glob("*/scene.json")
                  if not p.parent.name.startswith("."))

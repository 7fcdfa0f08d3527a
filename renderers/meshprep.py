"""Scene meshes prepared for fast software rendering: few draw calls, fewer vertices.

Without a GPU, Mesa's llvmpipe renders a 128x128 view at little cost per pixel but a
high one per draw call (pyrender binds every primitive from Python) and per vertex.
So before a scene is uploaded, :func:`prepare_parts`

- merges vertices within the same ``cluster``-metre cube (vertex clustering; 2 cm by
  default, about a pixel of a 128 px, 90-degree view at 1.25 m);
- concatenates the parts coloured per vertex or face into one mesh;
- concatenates the textured parts that share a material (apart from its image) into
  one mesh whose texture is an atlas of their images. A part whose UVs repeat its
  image (run outside [0, 1]) has the image tiled that many times first, so repeated
  textures survive; one that repeats too often for that keeps its own image.

The caller's meshes are never modified.
"""

from __future__ import annotations

import math

import numpy as np

#: Largest side, in pixels, of one (tiled) image inside an atlas.
MAX_TILED = 1024
#: Fewest pixels a side one repeat of an image may keep in the atlas: a part whose tiling
#: would squeeze it below this (a large floor whose texture repeats every metre) keeps its
#: own image, which the GL repeats (one draw call more), instead of a flat-looking blur.
MIN_TILE_PX = 16
#: Pixels of edge colour around each atlas image, against bleeding under filtering.
PADDING = 4


def merge_coloured(parts: list) -> list:
    """Parts coloured per vertex or face merged into one mesh; the others kept as they
    are. Software GL pays per draw call, so this speeds up scenes made of many pieces."""
    import trimesh

    coloured = [p for p in parts if p.visual.kind in ("vertex", "face", None)]
    others = [p for p in parts if p.visual.kind not in ("vertex", "face", None)]
    if len(coloured) < 2:
        return list(parts)
    per_vertex = []
    for p in coloured:  # one colour per vertex everywhere, so concatenation keeps them
        q = trimesh.Trimesh(p.vertices, p.faces, process=False)
        q.visual = trimesh.visual.ColorVisuals(q, vertex_colors=p.visual.vertex_colors)
        per_vertex.append(q)
    return [trimesh.util.concatenate(per_vertex), *others]


def cluster_vertices(part, cell: float):
    """``part`` with the vertices in each ``cell``-metre cube merged into their mean
    (keeping apart vertices of different texture coordinates or colours, so seams and
    colour edges stay) and the faces that collapse dropped. Every original vertex goes
    to exactly one new vertex, so no cracks open between faces."""
    import trimesh

    key = [np.floor(part.vertices / cell).astype(np.int64)]
    kind = part.visual.kind
    uv = getattr(part.visual, "uv", None) if kind == "texture" else None
    if kind == "texture" and uv is None:
        return part
    if uv is not None:
        key.append(np.floor(uv * 32).astype(np.int64))
    elif kind in ("vertex", "face"):
        colours = part.visual.vertex_colors.astype(np.float64)
        key.append((colours // 16).astype(np.int64))
    _, inverse, counts = np.unique(np.concatenate(key, axis=1), axis=0,
                                   return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    if len(counts) == len(part.vertices):
        return part

    def mean(values: np.ndarray) -> np.ndarray:
        out = np.zeros((len(counts), values.shape[1]))
        np.add.at(out, inverse, values)
        return out / counts[:, None]

    faces = inverse[part.faces]
    keep = ((faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
            & (faces[:, 0] != faces[:, 2]))
    out = trimesh.Trimesh(mean(part.vertices), faces[keep], process=False)
    if uv is not None:
        out.visual = trimesh.visual.TextureVisuals(uv=mean(uv), material=part.visual.material)
    elif kind in ("vertex", "face"):
        out.visual = trimesh.visual.ColorVisuals(
            out, vertex_colors=np.round(mean(colours)).astype(np.uint8))
    return out


def _atlas_key(material) -> tuple | None:
    """What a textured part's material must share with others to join their atlas, or
    None when it cannot join one (other textures, transparency)."""
    from trimesh.visual.material import PBRMaterial

    if not isinstance(material, PBRMaterial) or material.baseColorTexture is None:
        return None
    if any(getattr(material, t, None) is not None for t in
           ("normalTexture", "metallicRoughnessTexture", "emissiveTexture",
            "occlusionTexture")):
        return None
    if material.alphaMode not in (None, "OPAQUE"):
        return None
    emissive = material.emissiveFactor
    return (material.metallicFactor, material.roughnessFactor, bool(material.doubleSided),
            None if emissive is None else tuple(np.asarray(emissive, float).ravel()))


def _base_colour(material) -> np.ndarray:
    """The material's base colour image as RGB uint8, its colour factor multiplied in."""
    img = np.asarray(material.baseColorTexture.convert("RGB"), dtype=np.float64)
    factor = material.baseColorFactor
    if factor is not None:
        f = np.asarray(factor, dtype=np.float64).ravel()[:3]
        img = img * (f / 255.0 if f.max() > 1.0 else f)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def _tiled(img: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The image repeated as often as ``uv`` runs over it, and uv mapped into [0, 1]; None
    if that would need more than MAX_TILED / 4 repeats along a side, or shrink one repeat
    below MIN_TILE_PX pixels a side to fit in MAX_TILED."""
    from PIL import Image

    lo = np.floor(uv.min(axis=0) + 1e-6)
    reps = np.maximum(np.ceil(uv.max(axis=0) - 1e-6) - lo, 1).astype(int)
    if reps.max() == 1:
        return img, uv - lo
    if reps.max() > MAX_TILED // 4:
        return None
    h, w = img.shape[:2]
    scale = min(1.0, MAX_TILED / (reps[0] * w), MAX_TILED / (reps[1] * h))
    if min(w, h) * scale < MIN_TILE_PX:
        return None
    if scale < 1.0:
        size = (max(4, int(w * scale)), max(4, int(h * scale)))
        img = np.asarray(Image.fromarray(img).resize(size, Image.BILINEAR))
    return np.tile(img, (reps[1], reps[0], 1)), (uv - lo) / reps


def _pack(sizes: list[tuple[int, int]]) -> tuple[list[tuple[int, int]], int, int]:
    """Shelf packing of (h, w) rectangles: top-left corners, atlas width and height."""
    width = max(max(w for _, w in sizes), int(math.sqrt(sum(h * w for h, w in sizes))) + 1)
    width = 1 << (width - 1).bit_length()
    corners: list[tuple[int, int]] = [(0, 0)] * len(sizes)
    x = y = shelf = 0
    for i in sorted(range(len(sizes)), key=lambda i: -sizes[i][0]):
        h, w = sizes[i]
        if x + w > width:
            x, y, shelf = 0, y + shelf, 0
        corners[i] = (y, x)
        x, shelf = x + w, max(shelf, h)
    return corners, width, y + shelf


def atlas_textured(parts: list) -> list:
    """Textured parts that share a material (apart from its image) concatenated into one
    mesh per material, textured by an atlas of their images; other parts kept as they
    are."""
    import trimesh
    from PIL import Image
    from trimesh.visual.material import PBRMaterial

    groups: dict[tuple, list] = {}
    rest = []
    for p in parts:
        key = _atlas_key(p.visual.material) if p.visual.kind == "texture" else None
        uv = getattr(p.visual, "uv", None) if key is not None else None
        tiled = None if uv is None else _tiled(_base_colour(p.visual.material), uv)
        if tiled is None:
            rest.append(p)
        else:
            groups.setdefault(key, []).append((p, *tiled))
    out = []
    for key, members in groups.items():
        if len(members) == 1:
            out.append(members[0][0])
            continue
        images: dict[tuple, int] = {}  # identical images share one place in the atlas
        padded, which = [], []
        for _, img, _ in members:
            tag = img.shape[:2] + (img.tobytes(),)
            if tag not in images:
                images[tag] = len(padded)
                padded.append(np.pad(img, ((PADDING, PADDING), (PADDING, PADDING), (0, 0)),
                                     mode="edge"))
            which.append(images[tag])
        corners, width, height = _pack([im.shape[:2] for im in padded])
        atlas = np.zeros((height, width, 3), np.uint8)
        for (y, x), im in zip(corners, padded, strict=True):
            atlas[y:y + im.shape[0], x:x + im.shape[1]] = im
        vertices, faces, uvs, offset = [], [], [], 0
        for (p, img, uv), i in zip(members, which, strict=True):
            y, x = corners[i]
            h, w = img.shape[:2]
            u = (x + PADDING + uv[:, 0] * w) / width
            v = 1.0 - (y + PADDING + (1.0 - uv[:, 1]) * h) / height
            vertices.append(p.vertices)
            faces.append(p.faces + offset)
            uvs.append(np.stack([u, v], axis=1))
            offset += len(p.vertices)
        merged = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces),
                                 process=False)
        metallic, roughness, double_sided, emissive = key
        merged.visual = trimesh.visual.TextureVisuals(
            uv=np.concatenate(uvs),
            material=PBRMaterial(baseColorTexture=Image.fromarray(atlas),
                                 metallicFactor=metallic, roughnessFactor=roughness,
                                 doubleSided=double_sided,
                                 emissiveFactor=None if emissive is None else list(emissive)))
        out.append(merged)
    return out + rest


def prepare_parts(parts: list, cluster: float = 0.02) -> list:
    """Parts ready to upload: vertices clustered at ``cluster`` metres (0 = keep them
    all), coloured parts merged into one mesh, textured ones into one per material."""
    if cluster < 0:
        raise ValueError(f"cluster must be >= 0 metres, got {cluster}")
    if cluster > 0:
        parts = [cluster_vertices(p, cluster) for p in parts]
    return atlas_textured(merge_coloured(parts))


"""Import public Gazebo furniture and object models as small GLBs for ``scenes.generate``.

One-time data step, not part of the product's run time: reads a checkout of
github.com/osrf/gazebo_models (CC-BY-3.0) and writes ``scenes/furniture/<name>.glb`` and
``scenes/furniture/models.json``. Each model becomes one mesh in metres, Z up, its footprint
centred on the origin and its bottom at z = 0, textures downscaled to at most 128 px a side:

- mesh models: the visual's Collada mesh, its ``<unit meter>`` and the SDF ``<scale>``
  applied (trimesh does not apply the Collada unit);
- primitive models (bookshelf, cabinet, table): the SDF's visual boxes and cylinders at
  their link and visual poses, in a flat colour.

Usage (Collada needs pycollada, which the project does not depend on)::

    pip install pycollada
    python scripts/import_furniture.py PATH/TO/gazebo_models --commit SHA
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from fileio import atomic_write  # noqa: E402

#: name -> (role, note). role "furniture" replaces the generator's tables, shelves and
#: cabinets; "clutter" its small boxes. Models meant for outdoors are kept for shape variety.
MODELS = {
    "bookshelf": ("furniture", "open shelving (SDF boxes)"),
    "cabinet": ("furniture", "open cabinet (SDF boxes)"),
    "table": ("furniture", "table on four cylinder legs (SDF)"),
    "cafe_table": ("furniture", "round cafe table on one stem"),
    "table_marble": ("furniture", "long marble table"),
    "control_console": ("furniture", "control desk with screens"),
    "drc_practice_white_jersey_barrier": ("furniture", "concrete barrier"),
    "cardboard_box": ("clutter", "cardboard box"),
    "first_2015_trash_can": ("clutter", "trash can"),
    "construction_barrel": ("clutter", "barrel"),
    "construction_cone": ("clutter", "traffic cone"),
    "postbox": ("clutter", "post box"),
    "fire_hydrant": ("clutter", "fire hydrant"),
    "mailbox": ("clutter", "mailbox on a post"),
    "drc_practice_blue_cylinder": ("clutter", "plastic drum"),
    "euro_pallet": ("clutter", "pallet (14 cm high)"),
}
MAX_TEXTURE = 128
#: Gazebo's script material names -> RGB, for the primitive models
GAZEBO_COLOURS = {"Gazebo/Wood": (140, 100, 60), "Gazebo/Grey": (150, 150, 150),
                  "Gazebo/White": (230, 230, 230), "Gazebo/Black": (30, 30, 30),
                  "Gazebo/DarkGrey": (90, 90, 90)}


def _pose(text: str | None) -> np.ndarray:
    """4x4 transform of an SDF pose 'x y z roll pitch yaw'."""
    import trimesh

    v = [float(t) for t in (text or "").split()] or [0.0] * 6
    m = trimesh.transformations.euler_matrix(*v[3:6], axes="sxyz")
    m[:3, 3] = v[:3]
    return m


def _downscale(mesh) -> None:
    """Base colour images at most MAX_TEXTURE px a side; the other maps dropped."""
    from PIL import Image

    mat = getattr(mesh.visual, "material", None)
    for attr in ("normalTexture", "emissiveTexture", "metallicRoughnessTexture",
                 "occlusionTexture"):  # the renderer shades by base colour alone
        if getattr(mat, attr, None) is not None:
            setattr(mat, attr, None)
    for attr in ("baseColorTexture", "image"):
        img = getattr(mat, attr, None)
        if isinstance(img, Image.Image) and max(img.size) > MAX_TEXTURE:
            f = MAX_TEXTURE / max(img.size)
            setattr(mat, attr, img.convert("RGB").resize(
                (max(4, round(img.size[0] * f)), max(4, round(img.size[1] * f))),
                Image.LANCZOS))


class _Textures:
    """Finds a Collada file's images by name among the model's meshes and textures."""

    def __init__(self, model: Path):
        self.files = {f.name: f for f in model.rglob("*") if f.is_file()}

    def get(self, name: str) -> bytes:
        path = self.files.get(Path(name.replace("\\", "/")).name)
        if path is None:
            raise FileNotFoundError(name)
        return path.read_bytes()

    def namespaced(self, namespace):
        return self


def _mesh_visual(model: Path, uri: str, scale: np.ndarray) -> list:
    import trimesh

    path = model / uri.split("://", 1)[1].lstrip("/").split("/", 1)[1]
    text = path.read_text(errors="ignore")
    unit = re.search(r'<unit[^>]*meter="([0-9.eE+-]+)"', text)
    up = re.search(r"<up_axis>\s*(\w+)\s*</up_axis>", text)
    if up and up.group(1) != "Z_UP":
        raise ValueError(f"{path}: up axis {up.group(1)}, only Z_UP is handled")
    s = float(unit.group(1)) if unit else 1.0
    parts = trimesh.load(path, force="scene", resolver=_Textures(model)).dump()
    m = np.diag([*(scale * s), 1.0])
    return [p.apply_transform(m) for p in parts]


def _primitive(geom, colour) -> object | None:
    import trimesh

    box, cyl = geom.find("box"), geom.find("cylinder")
    if box is not None:
        part = trimesh.creation.box(extents=[float(t) for t in box.findtext("size").split()])
    elif cyl is not None:
        part = trimesh.creation.cylinder(radius=float(cyl.findtext("radius")),
                                         height=float(cyl.findtext("length")), sections=16)
    else:
        return None
    part.visual.face_colors = np.array([*colour, 255], np.uint8)
    return part


def import_model(model: Path) -> list:
    """The visual parts of one Gazebo model, posed, in metres."""
    root = ET.parse(model / "model.sdf").getroot().find("model")
    parts = []
    for link in root.iter("link"):
        at = _pose(link.findtext("pose"))
        for vis in link.iter("visual"):
            geom = vis.find("geometry")
            where = at @ _pose(vis.findtext("pose"))
            mesh = geom.find("mesh")
            if mesh is not None:
                scale = np.array([float(t) for t in (mesh.findtext("scale") or "1 1 1").split()])
                pieces = _mesh_visual(model, mesh.findtext("uri"), scale)
            else:
                name = vis.findtext("material/script/name") or ""
                piece = _primitive(geom, GAZEBO_COLOURS.get(name, (150, 150, 150)))
                pieces = [] if piece is None else [piece]
            parts += [p.apply_transform(where) for p in pieces]
    if not parts:
        raise ValueError(f"{model}: no visual geometry")
    return parts


def normalise(parts: list) -> list:
    """Footprint centred on the origin, bottom at z = 0."""
    import trimesh

    lo = np.min([p.bounds[0] for p in parts], axis=0)
    hi = np.max([p.bounds[1] for p in parts], axis=0)
    shift = trimesh.transformations.translation_matrix(
        [-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    return [p.apply_transform(shift) for p in parts]


def main(argv: list[str] | None = None) -> int:
    import trimesh

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("models", help="a checkout of github.com/osrf/gazebo_models")
    ap.add_argument("--out", default="scenes/furniture")
    ap.add_argument("--commit", required=True, help="the checkout's commit, recorded")
    args = ap.parse_args(argv)
    src, out = Path(args.models), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = {}
    for name, (role, note) in MODELS.items():
        parts = normalise(import_model(src / name))
        for p in parts:
            _downscale(p)
        scene = trimesh.Scene(parts)
        atomic_write(out / f"{name}.glb", lambda t, scene=scene: scene.export(t, file_type="glb"))
        ext = scene.extents
        manifest[name] = {"role": role, "what": note, "extent_m": [round(float(e), 3) for e in ext],
                          "faces": int(sum(len(p.faces) for p in parts)),
                          "source": f"github.com/osrf/gazebo_models : {name}/",
                          "commit": args.commit, "license": "CC-BY-3.0"}
        print(f"{name}: {ext[0]:.2f} x {ext[1]:.2f} x {ext[2]:.2f} m, "
              f"{manifest[name]['faces']} faces, {(out / f'{name}.glb').stat().st_size} bytes")
    atomic_write(out / "models.json",
                 lambda t: Path(t).write_text(json.dumps(manifest, indent=1) + "\n"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

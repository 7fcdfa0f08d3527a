from __future__ import annotations

import hashlib
import json

import numpy as np
from scipy import ndimage

from scenes import generate
from scenes.mesh import load_mesh
from scenes.slice import slice_mesh


def test_generated_scenes_slice_into_connected_rooms(tmp_path):
    assert generate.main(["--count", "3", "--out", str(tmp_path / "a"), "--seed", "5"]) == 0
    for k in range(3):
        folder = tmp_path / "a" / f"generated_{k:04d}"
        layout = json.loads((folder / "layout.json").read_text())
        assert layout["rooms"] >= 2 and layout["doors"] >= 1
        mesh = load_mesh(folder / "scene.glb")
        s = slice_mesh(mesh)
        assert abs(s.floor_z) < 0.02 and 0.4 < s.navigable.mean() < 0.95
        labels, n = ndimage.label(s.navigable)
        largest = np.bincount(labels.ravel())[1:].max()
        assert largest >= 0.9 * s.navigable.sum(), "doorways should join the rooms"
        textured = any(p.visual.kind == "texture" for p in mesh.parts)
        style = layout["style"]
        assert textured == (style["textured_floor"] or style["textured_walls"])


def test_same_seed_same_scenes(tmp_path):
    for name in ("a", "b"):
        assert generate.main(["--count", "2", "--out", str(tmp_path / name), "--seed", "9"]) == 0
    for k in range(2):
        a, b = (hashlib.sha256((tmp_path / n / f"generated_{k:04d}" / "scene.glb").read_bytes())
                .hexdigest() for n in ("a", "b"))
        assert a == b
    generate.main(["--count", "1", "--out", str(tmp_path / "c"), "--seed", "10"])
    assert (tmp_path / "c" / "generated_0000" / "scene.glb").read_bytes() != \
        (tmp_path / "a" / "generated_0000" / "scene.glb").read_bytes()


def test_generated_scene_renders(tmp_path):
    from renderers.offscreen import ViewRenderer
    from renderers.settings import COMPASS

    generate.main(["--count", "1", "--out", str(tmp_path), "--seed", "2"])
    mesh = load_mesh(tmp_path / "generated_0000" / "scene.glb")
    s = slice_mesh(mesh)
    r, c = np.argwhere(s.navigable)[len(np.argwhere(s.navigable)) // 2]
    pos = (s.origin[0] + (c + 0.5) * s.cell, s.origin[1] + (r + 0.5) * s.cell, 1.25)
    with ViewRenderer(mesh.parts, image_size=32) as renderer:
        views = [renderer.render(pos, d) for d in COMPASS]
    assert all(v.std() > 3 for v in views)


def test_styles_vary_across_scenes():
    """Flat-coloured and textured scenes, open plans and rooms, several corridor widths."""
    styles = [generate.generate_scene(int(s))[1]["style"] for s in range(24)]
    for key in ("open_plan", "textured_floor", "textured_walls", "saturated"):
        assert {st[key] for st in styles} == {True, False}, key
    widths = [st["corridor"] for st in styles]
    assert min(widths) < 1.2 and max(widths) > 1.7


def test_floorless_scenes_are_the_same_scenes_without_their_floor(tmp_path):
    from scenes.slice import NoFloorError

    assert generate.main(["--count", "4", "--out", str(tmp_path / "a"), "--seed", "3"]) == 0
    assert generate.main(["--count", "4", "--out", str(tmp_path / "b"), "--seed", "3",
                          "--floorless", "0.5"]) == 0
    bare = 0
    for k in range(4):
        a, b = (tmp_path / n / f"generated_{k:04d}" for n in ("a", "b"))
        la, lb = (json.loads((d / "layout.json").read_text()) for d in (a, b))
        assert la["floor"] and la["style"] == lb["style"] and la["doors"] == lb["doors"]
        if lb["floor"]:
            assert (a / "scene.glb").read_bytes() == (b / "scene.glb").read_bytes()
            continue
        bare += 1
        full, without = load_mesh(a / "scene.glb"), load_mesh(b / "scene.glb")
        assert len(without.parts) == len(full.parts) - 2  # the floor and its slab
        try:
            slice_mesh(without)
            raise AssertionError("a floorless scene has a floor level")
        except NoFloorError:
            pass
        # standing on the assumed floor, the same cells are navigable
        np.testing.assert_array_equal(slice_mesh(without, assume_floor=0.0).navigable,
                                      slice_mesh(full).navigable)
    assert bare == 2  # the draw for this seed; each scene's own stream

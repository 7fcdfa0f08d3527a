from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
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


def test_bundled_furniture_models_stand_on_the_floor_centred():
    library = generate.furniture_library()
    names = json.loads((generate.FURNITURE_DIR / "models.json").read_text())
    assert {n for role in library.values() for n, _ in role} == set(names)
    assert set(library) == {"furniture", "clutter"}
    for role in library.values():
        for name, meshes in role:
            lo = np.min([m.bounds[0] for m in meshes], 0)
            hi = np.max([m.bounds[1] for m in meshes], 0)
            assert abs(lo[2]) < 1e-4, name  # bottom on the floor
            np.testing.assert_allclose((lo[:2] + hi[:2]) / 2, 0, atol=1e-4, err_msg=name)
            assert 0.1 < hi[2] < 3.0, name  # metres, Z up


def test_placed_models_fill_the_box_they_replace():
    library = generate.furniture_library()
    rng = np.random.default_rng(0)
    placements = 0
    for _ in range(20):
        lo, hi = (1.0, 2.0, 0.0), (1.0 + rng.uniform(0.4, 1.6), 2.0 + rng.uniform(0.4, 1.0), 0.8)
        placed = generate._placed(library["furniture"], lo, hi, rng)
        if placed is None:
            continue
        name, meshes = placed
        a = np.min([m.bounds[0] for m in meshes], 0)
        b = np.max([m.bounds[1] for m in meshes], 0)
        assert abs(a[2]) < 1e-6, name  # standing on the box's bottom
        assert (a[:2] >= np.array(lo[:2]) - 1e-6).all(), name
        assert (b[:2] <= np.array(hi[:2]) + 1e-6).all(), name
        # scaled up to the box along one side at least
        assert np.isclose(b[0] - a[0], hi[0] - lo[0]) or np.isclose(b[1] - a[1], hi[1] - lo[1])
        placements += 1
    assert placements >= 10
    # nothing fits a place 20 times smaller than every model
    assert generate._placed(library["furniture"], (0, 0, 0), (0.02, 0.02, 0.1), rng) is None


def test_furnished_scenes_keep_their_layout_and_get_public_models(tmp_path):
    assert generate.main(["--count", "3", "--out", str(tmp_path / "a"), "--seed", "8"]) == 0
    assert generate.main(["--count", "3", "--out", str(tmp_path / "b"), "--seed", "8",
                          "--furniture", "1"]) == 0
    used = []
    for k in range(3):
        a, b = (tmp_path / n / f"generated_{k:04d}" for n in ("a", "b"))
        la, lb = (json.loads((d / "layout.json").read_text()) for d in (a, b))
        assert la["models"] == [] and la["style"] == lb["style"]
        assert (la["rooms"], la["doors"], la["size_m"]) == (lb["rooms"], lb["doors"], lb["size_m"])
        used += lb["models"]
        # the public models are obstacles where their boxes were: the walls and doorways
        # are the same, so the building stays one connected space
        s = slice_mesh(load_mesh(b / "scene.glb"))
        labels, _ = ndimage.label(s.navigable)
        assert np.bincount(labels.ravel())[1:].max() >= 0.85 * s.navigable.sum()
        assert s.navigable.sum() < slice_mesh(load_mesh(a / "scene.glb")).navigable.sum() * 1.2
    assert len(used) >= 6 and len(set(used)) >= 4
    with pytest.raises(SystemExit):  # a probability above 1
        generate.main(["--count", "1", "--out", str(tmp_path / "c"), "--furniture", "2"])


def test_furniture_library_names_a_missing_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="models.json"):
        generate.furniture_library(tmp_path)


def test_every_bundled_model_has_its_source_and_licence():
    lines = (generate.FURNITURE_DIR / "SOURCE.txt").read_text().splitlines()
    for glb in sorted(generate.FURNITURE_DIR.glob("*.glb")):
        entry = [ln for ln in lines if ln.startswith(f"{glb.name} | source: ")]
        assert len(entry) == 1, glb.name
        assert "| license: CC-BY-3.0" in entry[0] and "| commit: " in entry[0]
        assert f"| size: {glb.stat().st_size} bytes" in entry[0], glb.name

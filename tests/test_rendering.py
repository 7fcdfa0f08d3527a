from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from conftest import MESHES

from planners.exact import action_distances
from planners.grid import ACTIONS
from scenes.crops import rotated_view_order, sample_crops


def colored_box(lo, hi, rgb):
    import trimesh

    b = trimesh.creation.box(extents=np.subtract(hi, lo))
    b.apply_translation(np.add(lo, hi) / 2)
    b.visual.face_colors = [*rgb, 255]
    return b


def write_room(path, size=3.0, seed=0):
    """A small walled room with a coloured box: a quick scene for rendering tests."""
    import trimesh

    rng = np.random.default_rng(seed)
    parts = [colored_box((0, 0, -0.1), (size, size, 0), (150, 120, 90))]
    for lo, hi in (((0, 0, 0), (0.1, size, 2.5)), ((size - 0.1, 0, 0), (size, size, 2.5)),
                   ((0, 0, 0), (size, 0.1, 2.5)), ((0, size - 0.1, 0), (size, size, 2.5))):
        parts.append(colored_box(lo, hi, rng.integers(60, 250, 3)))
    parts.append(colored_box((1.05, 1.05, 0), (1.45, 1.45, 0.8), (200, 30, 30)))
    trimesh.Scene(parts).export(path)
    return path


def test_rotated_view_order_matches_rotated_arrays():
    idx = np.arange(30).reshape(5, 6)
    for k in range(4):
        rot = np.rot90(idx, k)
        order = rotated_view_order(k)
        for (i, j) in np.ndindex(*rot.shape):
            a, b = np.argwhere(idx == rot[i, j])[0]
            for v, (dr, dc) in enumerate(ACTIONS):
                if not (0 <= i + dr < rot.shape[0] and 0 <= j + dc < rot.shape[1]):
                    continue
                odr, odc = ACTIONS[order[v]]
                assert idx[a + odr, b + odc] == rot[i + dr, j + dc]


def test_crops():
    rng = np.random.default_rng(0)
    nav = rng.random((30, 40)) < 0.7
    crops = sample_crops(nav, 15, 20, rng)
    assert crops.maps.shape == (20, 15, 15) and set(crops.rotation) <= {0, 1, 2, 3}
    cells = np.argwhere(nav)
    for c, m, g, d, (r0, c0), k in zip(crops.cell_index, crops.maps, crops.goals, crops.dist,
                                       crops.window, crops.rotation, strict=True):
        np.testing.assert_array_equal(np.rot90(nav[r0:r0 + 15, c0:c0 + 15], k), m == 0)
        assert (c[m == 0] >= 0).all() and (c[m == 1] == -1).all()
        np.testing.assert_array_equal(cells[c[m == 0]][:, 0] >= r0, True)
        assert m[g[0], g[1]] == 0
        np.testing.assert_array_equal(d, action_distances(m, g))
    with pytest.raises(ValueError, match="smaller than"):
        sample_crops(nav[:10], 15, 1, rng)


@pytest.fixture(scope="module")
def renderer_parts(tmp_path_factory):
    from scenes.mesh import load_mesh

    path = write_room(tmp_path_factory.mktemp("room") / "room.glb")
    return load_mesh(path).parts


def test_four_views_differ_and_are_not_blank(renderer_parts):
    from renderers.offscreen import ViewRenderer
    from renderers.settings import COMPASS

    with ViewRenderer(renderer_parts, image_size=64) as r:
        views = [r.render((1.5, 1.9, 1.25), d) for d in COMPASS]
        color, depth = r.render((1.5, 1.9, 1.25), COMPASS[0], depth=True)
    assert all(v.shape == (64, 64, 3) and v.dtype == np.uint8 for v in views)
    assert all(v.std() > 5 for v in views)  # not one flat colour
    for a in range(4):
        for b in range(a + 1, 4):
            assert np.abs(views[a].astype(int) - views[b]).mean() > 5
    np.testing.assert_array_equal(color, views[0])
    # view 0 faces -y from (1.5, 1.9): the centre ray meets the wall at y = 0.1, 1.8 m away
    assert depth[31:33, 31:33] == pytest.approx(1.8, abs=0.02)
    # the red box (x 1.05-1.45, below the camera) is ahead, low and on the right (-x)
    red = (color[..., 0] > 150) & (color[..., 1] < 120) & (color[..., 2] < 120)
    rows, cols = np.nonzero(red)
    assert red.sum() > 50 and rows.min() > 32 and cols.min() > 32


def test_pitch_and_backprojection(renderer_parts):
    """Points back-projected from a tilted camera's depth land on the room's surfaces, and
    tilting down brings the floor in front into view."""
    from renderers.offscreen import ViewRenderer, backproject, backproject_open3d, camera_pose
    from renderers.settings import COMPASS

    pos = np.array([1.5, 1.9, 1.25])
    with ViewRenderer(renderer_parts, image_size=64) as r:
        for pitch in (0.0, -30.0):
            _, depth = r.render(pos, COMPASS[0], depth=True, pitch=pitch)
            pose = camera_pose(pos, COMPASS[0], pitch)
            np.testing.assert_allclose(-pose[:3, 2], [0, -np.cos(np.radians(pitch)),
                                                      np.sin(np.radians(pitch))], atol=1e-12)
            pts = backproject(depth, pose)
            assert len(pts) == (depth > 0).sum() > 3000
            on_floor = np.abs(pts[:, 2]) < 0.02  # the floor's top is z = 0
            on_wall = (np.abs(pts[:, 1] - 0.1) < 0.02) | (np.abs(pts[:, 0] - 0.1) < 0.02) \
                | (np.abs(pts[:, 0] - 2.9) < 0.02)  # the wall faced (y = 0.1) and the sides
            in_box = (np.abs(pts[:, 0] - 1.25) <= 0.21) & (np.abs(pts[:, 1] - 1.25) <= 0.21)
            assert (on_floor | on_wall | in_box).mean() > 0.97
            # open3d's back-projection (the mapping pipelines') gives the same points
            np.testing.assert_allclose(backproject_open3d(depth, pose), pts, atol=1e-5)
            near = backproject_open3d(depth, pose, max_depth=1.0)
            assert 0 < len(near) == ((depth > 0) & (depth <= 1.0)).sum()
            nearest_floor = 1.9 - pts[on_floor, 1].max()
            # level, the lowest ray meets the floor 1.25 m ahead; 30 degrees down, 0.33 m
            assert nearest_floor == pytest.approx(1.25 if pitch == 0 else 1.25 / np.tan(
                np.radians(75)), abs=0.06)


def test_visibility_of_the_cell_in_front(tmp_path):
    from e2e.nav.visibility import facing_obstacles, visible_fraction
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    path = write_room(tmp_path / "room.glb")
    grid = slice_mesh(load_mesh(path), cell=0.25)
    cases = facing_obstacles(grid)
    for r, c, k, rr, cc in cases:
        assert grid.navigable[r, c] and grid.obstacle[rr, cc]
        assert (rr - r, cc - c) == ACTIONS[k]
    frac = visible_fraction(path, [0.0, -30.0], samples=60)
    # the 0.8 m box is out of a level camera's view from the next cell; walls are not
    assert frac[-30.0] > frac[0.0] and frac[-30.0] >= 0.9


def test_render_dataset_end_to_end(tmp_path):
    from e2e import render_dataset
    from e2e.nav.dataset import RenderedDataset

    scenes = tmp_path / "scenes"
    scenes.mkdir()
    write_room(scenes / "a.glb", 4.0, seed=1)
    write_room(scenes / "b.glb", 4.5, seed=2)
    (scenes / "broken.glb").write_bytes(b"glTF\x02\x00\x00\x00 not really")
    out = tmp_path / "out"
    args = ["--out", str(out), "--size", "8", "--maps-per-scene", "2", "--image-size", "16"]
    # the first shard, then a run that was killed mid-scene (its temp folder left behind)
    assert render_dataset.main([str(scenes), *args, "--shard", "0/3"]) == 0
    (out / ".b.tmp").mkdir()
    (out / ".b.tmp" / "views_000.npz").write_bytes(b"half written")
    assert render_dataset.main([str(scenes), *args]) == 1  # broken.glb failed, b was rendered
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenes"] == 2 and summary["maps"] == 4
    assert summary["views"] == 4 * summary["navigable_cells"]
    assert summary["image_size"] == 16 and summary["renderer"].startswith("pyrender/")
    assert not (out / ".b.tmp").exists() and not (out / "broken").exists()
    first = json.loads((out / "a" / "scene.json").read_text())
    (scenes / "broken.glb").unlink()
    assert render_dataset.main([str(scenes), *args]) == 0  # all done: nothing re-rendered
    assert json.loads((out / "a" / "scene.json").read_text()) == first

    ds = RenderedDataset(out)
    assert len(ds) == 4
    item = ds[0]
    assert item["views"].shape == (8, 8, 4, 16, 16, 3) and item["views"].dtype == torch.uint8
    blocked = item["maps"] == 1
    assert (item["views"][blocked] == 0).all()
    assert (item["views"][~blocked].flatten(1).float().std(1) > 0).all()


def test_light_jitter_varies_the_light_per_scene_not_the_crops(tmp_path):
    from e2e import render_dataset
    from e2e.nav.dataset import RenderedDataset
    from renderers.settings import ViewSettings

    view = ViewSettings()
    assert render_dataset.scene_light(view, 1.0, 5) == view
    drawn = [render_dataset.scene_light(view, 2.0, s) for s in range(40)]
    assert drawn[3] == render_dataset.scene_light(view, 2.0, 3)  # from the seed alone
    for v in drawn:
        assert view.ambient / 2 <= v.ambient <= view.ambient * 2
        assert view.light / 2 <= v.light <= view.light * 2
    assert len({v.light for v in drawn}) == 40 and min(v.light for v in drawn) < view.light
    with pytest.raises(ValueError, match="light-jitter"):
        render_dataset.scene_light(view, 0.5, 0)

    (tmp_path / "scenes").mkdir()
    write_room(tmp_path / "scenes" / "a.glb", 4.0)
    args = ["--size", "8", "--maps-per-scene", "3", "--image-size", "16", "--seed", "4"]
    out = {}
    for jitter in ("1", "3"):
        out[jitter] = tmp_path / f"out{jitter}"
        assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(out[jitter]), *args,
                                    "--light-jitter", jitter]) == 0
    plain, lit = (json.loads((out[j] / "a" / "scene.json").read_text()) for j in ("1", "3"))
    assert (plain["ambient"], plain["light"]) == (view.ambient, view.light)
    assert lit["light_jitter"] == 3.0 and (lit["ambient"], lit["light"]) != (plain["ambient"],
                                                                             plain["light"])
    a, b = RenderedDataset(out["1"])[1], RenderedDataset(out["3"])[1]
    for key in ("maps", "goals", "dist"):  # the same crops
        assert torch.equal(a[key], b[key])
    free = a["maps"] == 0
    assert not torch.equal(a["views"][free], b["views"][free])  # other light
    assert (a["views"][~free] == b["views"][~free]).all()  # blocked cells stay all zero


@pytest.mark.skipif(not (MESHES / "simple_room").is_dir(), reason="bundled test meshes not found")
def test_render_dataset_simple_room(tmp_path):
    from e2e import render_dataset

    out = tmp_path / "out"
    assert render_dataset.main([str(MESHES / "simple_room"), "--out", str(out), "--maps-per-scene",
                                "2", "--image-size", "16", "--cell", "0.5"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenes"] == 1 and summary["maps"] == 2
    assert summary["views"] == 4 * summary["navigable_cells"] > 0


def test_training_after_rendering_does_not_crash(tmp_path):
    """Mesa's LLVM loaded before triton's used to crash the first optimizer built later."""
    import subprocess
    import sys

    from conftest import REPO

    write_room(tmp_path / "room.glb")
    code = ("import torch\n"
            "from renderers.offscreen import ViewRenderer\n"
            "from scenes.mesh import load_mesh\n"
            f"r = ViewRenderer(load_mesh({str(tmp_path / 'room.glb')!r}).parts, image_size=16)\n"
            "r.render((1.5, 1.5, 1.25), (1.0, 0.0))\n"
            "torch.optim.AdamW(torch.nn.Linear(2, 2).parameters())\n"
            "print('ok')\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip().endswith("ok"), proc.stderr[-2000:]


def test_coloured_parts_are_merged_for_speed(renderer_parts, tmp_path):
    from renderers.meshprep import merge_coloured
    from scenes import generate
    from scenes.mesh import load_mesh

    visuals = [p.visual for p in renderer_parts]
    merged = merge_coloured(renderer_parts)
    assert len(renderer_parts) == 6 and len(merged) == 1
    assert len(merged[0].faces) == sum(len(p.faces) for p in renderer_parts)
    assert [p.visual for p in renderer_parts] == visuals  # the caller's meshes are left alone
    generate.main(["--count", "1", "--out", str(tmp_path), "--seed", "1"])
    style = json.loads((tmp_path / "generated_0000" / "layout.json").read_text())["style"]
    parts = load_mesh(tmp_path / "generated_0000" / "scene.glb").parts
    kinds = [p.visual.kind for p in merge_coloured(parts)]
    textured = sum(p.visual.kind == "texture" for p in parts)
    assert style["textured_floor"] and kinds.count("texture") == textured
    assert len(kinds) == textured + 1  # textured parts stay apart, the coloured ones merge


def test_view_directions_follow_the_actions():
    """View k of a cell faces the neighbour along action k, in the renderer's own order."""
    from e2e.nav.views import VIEW_DIRECTIONS
    from renderers.settings import COMPASS

    assert VIEW_DIRECTIONS == COMPASS
    for (dr, dc), (x, y) in zip(ACTIONS, VIEW_DIRECTIONS, strict=True):
        assert (x, y) == (dc, dr)  # rows grow with +y, columns with +x


def test_only_crop_cells_renders_the_same_views_of_fewer_cells(tmp_path):
    """``--only-crop-cells``: the same crops (maps, goals, distances), views of only the cells
    some crop uses, each the same image the full dataset has for that crop position."""
    from e2e import render_dataset
    from e2e.nav.dataset import RenderedScenes

    (tmp_path / "scenes").mkdir()
    write_room(tmp_path / "scenes" / "a.glb", 5.0, seed=3)
    args = [str(tmp_path / "scenes"), "--size", "6", "--maps-per-scene", "2",
            "--image-size", "16", "--encoding", "raw"]
    assert render_dataset.main([*args, "--out", str(tmp_path / "all")]) == 0
    assert render_dataset.main([*args, "--out", str(tmp_path / "few"),
                                "--only-crop-cells"]) == 0
    full, few = RenderedScenes(tmp_path / "all"), RenderedScenes(tmp_path / "few")
    a, b = full.crops[0], few.crops[0]
    for key in ("maps", "goals", "dist", "window", "rotation"):
        np.testing.assert_array_equal(a[key], b[key])
    np.testing.assert_array_equal(a["cell_index"] < 0, b["cell_index"] < 0)
    assert few.info[0]["navigable_cells"] < full.info[0]["navigable_cells"]
    assert few.info[0]["only_crop_cells"] and not full.info[0]["only_crop_cells"]
    used = a["cell_index"] >= 0
    np.testing.assert_array_equal(full.views(0)[a["cell_index"][used]],
                                  few.views(0)[b["cell_index"][used]])
    assert few.views(0).shape[0] == len(np.unique(b["cell_index"][used]))


def test_a_floorless_mesh_gets_a_drawn_floor_that_looks_like_its_floor(tmp_path, capsys):
    """The same room with its floor mesh and without it: where the floor is assumed, the drawn
    floor fills the floor pixels as the floor mesh did (black without it); render_dataset
    finds no floor, says so, assumes one at the mesh's lowest point and draws it."""
    import trimesh

    from e2e import render_dataset
    from e2e.nav.dataset import RenderedScenes
    from renderers.offscreen import ViewRenderer
    from scenes.mesh import floor_part, load_mesh

    write_room(tmp_path / "room.glb", 4.0, seed=2)
    room = load_mesh(tmp_path / "room.glb")
    floor = next(p for p in room.parts if np.isclose(p.bounds[1, 2], 0.0))  # the 0.1 m slab
    rest = [p for p in room.parts if p is not floor]
    rgb = tuple(int(c) for c in floor.visual.face_colors[0, :3])
    pose = ((2.6, 2.6, 1.25), (-1.0, 0.0))  # looking at the room's inside, away from the box
    views = {}
    for name, parts in (("floor mesh", room.parts), ("none", rest),
                        ("drawn", [*rest, floor_part(room.bounds, -0.002, rgb)])):
        with ViewRenderer(parts, image_size=64) as r:
            views[name] = r.render(np.array(pose[0]), pose[1], pitch=-30.0).astype(float)
    low = slice(48, 64)  # the bottom rows look down at the floor in front
    assert views["none"][low].mean() < 5  # nothing there: black
    assert views["floor mesh"][low].mean() > 40
    assert np.abs(views["drawn"][low] - views["floor mesh"][low]).mean() < 3

    (tmp_path / "scenes").mkdir()
    trimesh.Scene([p.copy() for p in rest]).export(tmp_path / "scenes" / "bare.glb")
    out = tmp_path / "r"
    assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(out), "--size", "6",
                                "--maps-per-scene", "2", "--image-size", "32",
                                "--encoding", "raw"]) == 0
    assert "no floor found; assuming one at z = 0.00" in capsys.readouterr().out
    data = RenderedScenes(out)
    assert data.info[0]["floor"] == "assumed at z = 0.000, drawn"
    assert data.views(0)[:, :, 24:].mean() > 40  # the views' floor rows are not black
    # the depth targets see the drawn floor as the views do (no hit reads 0 without it)
    from e2e.nav import depth

    assert depth.main(["render", str(out), "--out", str(tmp_path / "d"), "--cells", "4"]) == 0
    with np.load(tmp_path / "d" / "bare.npz") as z:
        floor_rows = z["depth"][:, :, 24:].astype(float)  # floor (or a wall) in front
        assert floor_rows.min() > 0.1 and floor_rows.max() < 5


def write_two_storeys(path, size=5.0, storey=3.0):
    """Two rooms stacked: a ground floor (brown, a red box) and an upper floor 3 m up (blue,
    a green box in another corner), each walled to 2.5 m, and a flat roof on top."""
    import trimesh

    parts = []
    floors = (((150, 120, 90), (200, 30, 30), (1.0, 1.0)),
              ((60, 90, 170), (30, 180, 40), (2.5, 2.5)))
    for k, (floor_rgb, box_rgb, (bx, by)) in enumerate(floors):
        z, top = k * storey, k * storey + 2.5
        parts.append(colored_box((0, 0, z - 0.2), (size, size, z), floor_rgb))
        for lo, hi in (((0, 0, z), (0.1, size, top)), ((size - 0.1, 0, z), (size, size, top)),
                       ((0, 0, z), (size, 0.1, top)), ((0, size - 0.1, z), (size, size, top))):
            parts.append(colored_box(lo, hi, (180, 180, 170)))
        parts.append(colored_box((bx, by, z), (bx + 0.5, by + 0.5, z + 0.8), box_rgb))
    parts.append(colored_box((0, 0, 2 * storey - 0.2), (size, size, 2 * storey), (90, 90, 90)))
    trimesh.Scene(parts).export(path)
    return path


def test_every_storey_of_a_building_is_a_scene_of_its_own(tmp_path, capsys):
    """--floor all (the default) slices and renders each storey, named by its floor height,
    each with its own obstacles and views of its own floor; the roof is no storey; --floor K
    renders one; the ground floor renders as a one-storey mesh would (same seed)."""
    from e2e import render_dataset
    from e2e.nav.dataset import RenderedScenes
    from scenes import slice as slicer
    from scenes.mesh import load_mesh

    (tmp_path / "scenes").mkdir()
    write_two_storeys(tmp_path / "scenes" / "tower.glb")
    mesh = load_mesh(tmp_path / "scenes" / "tower.glb")
    assert [round(z, 2) for z, _ in slicer.floor_levels(mesh.triangles)] == [0.0, 3.0, 6.0]
    found = slicer.storeys(mesh)
    assert [k for k, _ in found] == [0, 1]  # the roof at 6 m is left out
    ground, upper = (s for _, s in found)
    assert ground.floor_z == pytest.approx(0) and upper.floor_z == pytest.approx(3)
    # each floor's box where it stands: cell (row, col) of (x, y) = (1.25, 1.25) and (2.75, 2.75)
    assert ground.obstacle[5, 5] and not ground.obstacle[11, 11]
    assert upper.obstacle[11, 11] and not upper.obstacle[5, 5]
    assert ground.navigable.sum() == upper.navigable.sum()  # same walls, same-sized boxes

    out = tmp_path / "r"
    small = ["--size", "6", "--maps-per-scene", "3", "--image-size", "32", "--encoding", "raw"]
    assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(out), *small]) == 0
    assert "2 storeys, floors at z = 0.00, 3.00 m" in capsys.readouterr().out
    data = RenderedScenes(out)
    assert data.names == ["tower_z0.00", "tower_z3.00"]
    assert [i["building"] for i in data.info] == ["tower", "tower"]
    assert [i["floor_level"] for i in data.info] == [0, 1]
    # the rows that look down at the floor: warm on the ground floor, blue upstairs
    red_minus_blue = [float(np.mean(data.views(s)[:, :, 28:, :, 0].astype(float)
                                    - data.views(s)[:, :, 28:, :, 2])) for s in (0, 1)]
    assert red_minus_blue[0] > 20 and red_minus_blue[1] < -20, red_minus_blue
    # a rerun skips both storeys
    assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(out), *small]) == 0
    assert capsys.readouterr().out.count("already rendered") == 2
    # --floor 1: the upper storey alone, under the mesh's name; --floor 0 is the ground floor
    # of the default run, crops and views alike
    for k, twin in ((0, "tower_z0.00"), (1, None)):
        one = tmp_path / f"floor{k}"
        assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(one), "--floor",
                                    str(k), *small]) == 0
        got = RenderedScenes(one)
        assert got.names == ["tower"] and got.info[0]["floor_z"] == pytest.approx(3.0 * k)
        if twin:
            np.testing.assert_array_equal(got.views(0), data.views(0))
            with np.load(one / "tower" / "crops.npz") as a, \
                    np.load(out / twin / "crops.npz") as b:
                np.testing.assert_array_equal(a["maps"], b["maps"])
    assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(tmp_path / "x"),
                                "--floor", "5", *small]) == 1
    assert "--floor 5 asked, but only 3 floor level(s)" in capsys.readouterr().err


def test_a_y_up_export_renders_and_scores_as_its_z_up_original(tmp_path):
    """A Y-up GLB (as Habitat-style datasets export them) through render_dataset --up y and
    e2e.evaluate: the same slice, crops and views as the Z-up original, the same scores."""
    import trimesh

    from e2e import evaluate, render_dataset
    from e2e.nav.dataset import RenderedScenes
    from scenes.mesh import Y_UP_TO_Z_UP

    for d in ("z", "y"):
        (tmp_path / d).mkdir()
    write_room(tmp_path / "z" / "room.glb", 4.0, seed=4)
    scene = trimesh.load(tmp_path / "z" / "room.glb", force="scene")
    scene.apply_transform(np.linalg.inv(Y_UP_TO_Z_UP))  # Z up -> Y up: (x, y, z) -> (x, z, -y)
    scene.export(tmp_path / "y" / "room.glb")
    args = ["--size", "6", "--maps-per-scene", "3", "--image-size", "16", "--encoding", "raw"]
    for d in ("z", "y"):
        assert render_dataset.main([str(tmp_path / d), "--out", str(tmp_path / f"r{d}"),
                                    "--up", d, *args]) == 0
    z, y = RenderedScenes(tmp_path / "rz"), RenderedScenes(tmp_path / "ry")
    for key in ("maps", "goals", "dist", "cell_index", "window", "rotation"):
        np.testing.assert_array_equal(z.crops[0][key], y.crops[0][key])
    assert np.abs(z.views(0).astype(int) - y.views(0).astype(int)).mean() < 1.0
    scores = [evaluate.run(evaluate.parser().parse_args(
        ["--baseline", "trivial", "--data", str(tmp_path / f"r{d}")])) for d in ("z", "y")]
    for key in ("map_accuracy", "plan_accuracy", "cells"):
        assert scores[0][key] == scores[1][key]
    # the depth targets of the Classical baseline too: the mesh loaded with its own up axis
    from e2e.nav import depth

    for d in ("z", "y"):
        assert depth.main(["render", str(tmp_path / f"r{d}"), "--out", str(tmp_path / f"d{d}"),
                           "--cells", "6"]) == 0
    with np.load(tmp_path / "dz" / "room.npz") as a, np.load(tmp_path / "dy" / "room.npz") as b:
        np.testing.assert_array_equal(a["cells"], b["cells"])
        assert np.abs(a["depth"].astype(float) - b["depth"].astype(float)).max() < 0.01


@pytest.mark.slow
def test_the_render_benchmark_reports_speed_faces_and_memory(tmp_path, capsys):
    """renderers.benchmark on a small room, one EGL process, faces split once: the table has
    views/s, the ratio to the baseline and each process's peak memory; the faces are 4x."""
    from renderers import benchmark
    from scenes.mesh import load_mesh

    mesh = write_room(tmp_path / "room.glb", 3.0)
    faces = len(load_mesh(mesh).triangles)
    out = tmp_path / "bench.json"
    assert benchmark.main([str(mesh), "--views", "8", "--gl", "egl", "--workers", "1",
                           "--subdivide", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("| egl | 1 |"))
    assert row.count("|") == 9 and row.split(" | ")[6].endswith("x")
    r = json.loads(out.read_text())["egl x1"]
    ratio = r["default"]["views_per_s"] / r["before_1_1"]["views_per_s"]
    assert row.split(" | ")[6] == f"{ratio:.2f}x"
    assert f"{4 * faces} faces" in text
    assert r["default"]["faces"] == 4 * faces and 50 < r["default"]["peak_mb"] < 8000


def test_one_scene_split_over_processes_writes_the_same_files(tmp_path, capsys):
    """With fewer scenes than --workers, each scene's views files are rendered by that many
    processes: every file the same byte for byte as one process writes (scene.json and
    summary.json hold the run's seconds)."""
    import filecmp

    from e2e import render_dataset

    (tmp_path / "scenes").mkdir()
    write_room(tmp_path / "scenes" / "room.glb", 5.0, seed=3)
    args = ["--size", "6", "--maps-per-scene", "3", "--image-size", "24", "--chunk", "40"]
    for w in ("1", "2"):
        assert render_dataset.main([str(tmp_path / "scenes"), "--out", str(tmp_path / w),
                                    "--workers", w, *args]) == 0
    out = capsys.readouterr().out
    assert "1 scene(s) into" in out and "each over 2 processes" in out
    one, two = tmp_path / "1" / "room", tmp_path / "2" / "room"
    names = sorted(p.name for p in one.iterdir())
    assert names == sorted(p.name for p in two.iterdir())
    assert len([n for n in names if n.startswith("views_")]) >= 3  # several files to split
    for name in names:
        if name != "scene.json":
            assert filecmp.cmp(one / name, two / name, shallow=False), name
    a, b = (json.loads((d / "scene.json").read_text()) for d in (one, two))
    a.pop("seconds"), b.pop("seconds")
    assert a == b
    with pytest.raises(SystemExit):
        render_dataset.main([str(tmp_path / "scenes"), "--out", str(tmp_path / "x"),
                             "--workers", "-1"])
    assert "--workers must be >= 0" in capsys.readouterr().err


def test_a_rendering_process_that_dies_is_an_error_not_a_hang(tmp_path):
    """One scene split over two processes, one of them killed (as the kernel kills for
    memory): the run ends with an error that says so, the scene is not half written, and a
    rerun renders it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "scenes").mkdir()
    write_room(tmp_path / "scenes" / "room.glb", 6.0)
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "e2e.render_dataset", str(tmp_path / "scenes"), "--out",
           str(out), "--workers", "2", "--image-size", "64", "--maps-per-scene", "2", "--size",
           "6", "--chunk", "32"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not list(out.glob(".*.tmp/views_*.npz")) and time.time() < deadline:
        time.sleep(0.1)
    with open(f"/proc/{proc.pid}/task/{proc.pid}/children") as f:
        children = [int(p) for p in f.read().split()]

    def is_worker(pid: int) -> bool:  # a spawned worker, not multiprocessing's resource tracker
        try:
            line = open(f"/proc/{pid}/cmdline", "rb").read()
        except FileNotFoundError:
            return False
        return b"spawn_main" in line and b"resource_tracker" not in line

    workers = [p for p in children if is_worker(p)]
    assert workers, "no worker to kill"
    os.kill(workers[0], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    said = f"killed {workers[0]} of {children}\n{stdout}\n{stderr[-3000:]}"
    assert proc.returncode == 1, said
    assert "a rendering process died" in stderr, said
    assert not (out / "room").exists() and not list(out.glob(".*.tmp")), said
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "room" / "scene.json").exists()


@pytest.mark.parametrize("scenes", [3, 1])
def test_a_killed_render_leaves_no_worker_behind(tmp_path, scenes):
    """Kill render_dataset (SIGKILL) while its two worker processes render (three scenes, one
    each; or one scene, its views files split between them): the workers die with it, so
    no scene of the killed run is finished later behind a rerun's back."""
    import os
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "scenes").mkdir()
    for k in range(scenes):
        write_room(tmp_path / "scenes" / f"room{k}.glb", 6.0, seed=k)
    out = tmp_path / "r"
    proc = subprocess.Popen([sys.executable, "-m", "e2e.render_dataset", str(tmp_path / "scenes"),
                             "--out", str(out), "--workers", "2", "--image-size", "64",
                             "--maps-per-scene", "2", "--size", "6", "--chunk", "64"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def children() -> list[int]:
        try:
            with open(f"/proc/{proc.pid}/task/{proc.pid}/children") as f:
                return [int(p) for p in f.read().split()]
        except FileNotFoundError:
            return []

    deadline = time.time() + 60
    while len(children()) < 2 and time.time() < deadline:
        time.sleep(0.2)
    workers = children()
    assert len(workers) >= 2, "the pool did not start"
    # a worker is writing a scene (split: a views file of it is written)
    pattern = ".*.tmp" if scenes > 1 else ".*.tmp/views_*.npz"
    while not list(out.glob(pattern)) and time.time() < deadline:
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(3)
    alive = [p for p in workers if os.path.exists(f"/proc/{p}") and
             open(f"/proc/{p}/stat").read().split()[2] != "Z"]
    for p in alive:  # do not leave them running if the test fails
        os.kill(p, signal.SIGKILL)
    assert not alive, f"workers {alive} outlived the killed run"


def test_render_only_named_scenes_keeps_their_seeds(tmp_path, capsys):
    from e2e import render_dataset

    scenes = tmp_path / "scenes"
    scenes.mkdir()
    write_room(scenes / "a.glb", 4.0, seed=1)
    write_room(scenes / "b.glb", 4.5, seed=2)
    args = ["--size", "8", "--maps-per-scene", "2", "--image-size", "16", "--seed", "7"]
    assert render_dataset.main([str(scenes), "--out", str(tmp_path / "one"), *args,
                                "--only", "b"]) == 0
    assert not (tmp_path / "one" / "a").exists()
    assert render_dataset.main([str(scenes), "--out", str(tmp_path / "all"), *args]) == 0
    one, full = (json.loads((tmp_path / d / "b" / "scene.json").read_text())["seed"]
                 for d in ("one", "all"))
    assert one == full  # the seed b has in the whole folder, not that of a folder of one
    assert render_dataset.main([str(scenes), "--out", str(tmp_path / "x"), *args,
                                "--only", "b,c"]) == 2
    assert "no scene c" in capsys.readouterr().err

from __future__ import annotations

import numpy as np
import pytest
from conftest import MESHES

from planners.maps_io import load_map, resample
from scenes import slice as slicer
from scenes.mesh import Y_UP_TO_Z_UP, MeshFileError, load_mesh


@pytest.fixture
def meshes():
    if not MESHES.is_dir():
        pytest.skip(f"{MESHES} not found")
    return MESHES


@pytest.fixture(scope="module")
def small_house_slice():
    if not MESHES.is_dir():
        pytest.skip(f"{MESHES} not found")
    return slicer.slice_mesh(load_mesh(MESHES / "small_house" / "scene.glb"))


def box(lo, hi):
    import trimesh

    b = trimesh.creation.box(extents=np.subtract(hi, lo))
    b.apply_translation(np.add(lo, hi) / 2)
    return b


def test_synthetic_room_cells_and_convention(tmp_path):
    import trimesh

    floor = box((0, 0, -0.1), (4, 3, 0))  # 16 x 12 cells, top at z = 0
    table = box((1.05, 2.05, 0.7), (1.45, 2.45, 0.75))  # rows 8-9 (y), columns 4-5 (x)
    lamp = box((3.0, 0.0, 1.8), (3.5, 0.5, 2.0))  # above the band: no obstacle
    path = tmp_path / "room.glb"
    trimesh.Scene([floor, table, lamp]).export(path)
    s = slicer.slice_mesh(load_mesh(path))
    assert s.origin == (0.0, 0.0) and s.cell == 0.25 and s.floor_z == pytest.approx(0.0)
    assert s.navigable.shape == (12, 16)
    obstacle_cells = {tuple(c) for c in np.argwhere(s.obstacle)}
    assert obstacle_cells == {(r, c) for r in (8, 9) for c in (4, 5)}  # rows follow +y
    assert s.navigable.sum() == 12 * 16 - 4
    out = tmp_path / "room.npz"
    s.save(out)
    again = slicer.SceneSlice.load(out)
    np.testing.assert_array_equal(again.navigable, s.navigable)
    assert again.origin == s.origin and again.floor_z == s.floor_z


def test_y_up_files(tmp_path):
    import trimesh

    floor = box((0, 0, -0.1), (2, 2, 0))
    scene = trimesh.Scene([floor, box((0.05, 0.05, 0.2), (0.2, 0.2, 0.5))])
    scene.apply_transform(np.linalg.inv(Y_UP_TO_Z_UP))
    path = tmp_path / "yup.glb"
    scene.export(path)
    s = slicer.slice_mesh(load_mesh(path, up="y"))
    assert s.obstacle[0, 0] and s.navigable.sum() == 8 * 8 - 1


def test_small_house_matches_its_slam_map(small_house_slice, meshes):
    s = small_house_slice
    assert 0.4 < s.navigable.mean() < 0.8
    slam = load_map(meshes.parent / "maps" / "aws_small_house_slam" / "map.yaml")
    free = resample(slam, 0.25)
    r0 = round((s.origin[1] - slam.origin[1]) / 0.25)
    c0 = round((s.origin[0] - slam.origin[0]) / 0.25)
    h, w = s.navigable.shape
    sub = free[r0: r0 + h, c0: c0 + w]
    iou = (sub & s.navigable).sum() / (sub | s.navigable).sum()
    assert iou > 0.85, iou


def test_edge_cases(meshes, tmp_path):
    cafe = slicer.slice_mesh(load_mesh(meshes / "cafe" / "scene.glb"))
    assert cafe.floor_z == pytest.approx(0.19, abs=0.03)  # the top of the thick slab
    assert 0.3 < cafe.navigable.mean() < 0.9
    room = slicer.slice_mesh(load_mesh(meshes / "simple_room" / "simple_room.glb"))
    assert room.navigable.mean() > 0.8 and room.obstacle.sum() > 0  # no walls, a table
    house = load_mesh(meshes / "turtlebot3_house" / "scene.glb")
    with pytest.raises(slicer.NoFloorError, match="turtlebot3_house.*--assume-floor"):
        slicer.slice_mesh(house)
    assumed = slicer.slice_mesh(house, assume_floor=0.0)
    assert 0.2 < assumed.navigable.mean() < 0.9
    with pytest.raises(MeshFileError, match="--floor 3 asked, but only 1 floor level"):
        slicer.slice_mesh(load_mesh(meshes / "cafe" / "scene.glb"), floor=3)


def test_obj_and_ply_copies_slice_like_the_glb(meshes):
    glb = slicer.slice_mesh(load_mesh(meshes / "cafe" / "scene.glb"))
    obj = slicer.slice_mesh(load_mesh(meshes / "cafe" / "scene.obj"))
    assert (glb.navigable == obj.navigable).mean() > 0.99
    ply = slicer.slice_mesh(load_mesh(meshes / "clearpath_office" / "scene.ply"))
    assert 0.3 < ply.navigable.mean() < 0.9


def test_bad_mesh_files(tmp_path, capsys):
    (tmp_path / "empty.glb").write_bytes(b"")
    with pytest.raises(MeshFileError, match=r"empty\.glb: mesh file is empty"):
        load_mesh(tmp_path / "empty.glb")
    (tmp_path / "junk.glb").write_bytes(b"glTF\x02\x00\x00\x00garbage" * 10)
    with pytest.raises(MeshFileError, match=r"junk\.glb: cannot read mesh"):
        load_mesh(tmp_path / "junk.glb")
    (tmp_path / "notes.txt").write_text("hi")
    with pytest.raises(MeshFileError, match="not a mesh file"):
        load_mesh(tmp_path / "notes.txt")
    with pytest.raises(MeshFileError, match="no such mesh file"):
        load_mesh(tmp_path / "missing.obj")
    assert slicer.main([str(tmp_path / "junk.glb"), "--out", str(tmp_path / "x.npz")]) == 2
    assert "junk.glb: cannot read mesh" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_cli_writes_npz_and_png(meshes, tmp_path):
    out, png = tmp_path / "room.npz", tmp_path / "room.png"
    assert slicer.main([str(meshes / "simple_room" / "simple_room.glb"), "--out", str(out),
                        "--png", str(png)]) == 0
    with np.load(out) as z:
        assert set(z.files) == {"navigable", "obstacle", "origin", "cell", "floor_z"}
        assert z["navigable"].dtype == bool and z["origin"].shape == (2,)
    assert png.stat().st_size > 2000


def test_cli_slices_every_storey_and_the_shared_meshes_have_one(meshes, tmp_path, capsys):
    from test_rendering import write_two_storeys

    mesh = write_two_storeys(tmp_path / "tower.glb")
    assert slicer.main([str(mesh), "--out", str(tmp_path / "t.npz"), "--floor", "all"]) == 0
    assert sorted(p.name for p in tmp_path.glob("t_z*.npz")) == ["t_z0.00.npz", "t_z3.00.npz"]
    assert slicer.SceneSlice.load(tmp_path / "t_z3.00.npz").floor_z == pytest.approx(3.0)
    assert slicer.main([str(mesh), "--out", str(tmp_path / "one.npz"), "--floor", "1"]) == 0
    assert slicer.SceneSlice.load(tmp_path / "one.npz").floor_z == pytest.approx(3.0)
    with pytest.raises(SystemExit):
        slicer.main([str(mesh), "--out", str(tmp_path / "x.npz"), "--floor", "top"])
    assert "expected a level index >= 0 or 'all'" in capsys.readouterr().err
    # a floor's plateau over two height bins is one level: every shared mesh with a floor is
    # one storey, sliced as --floor 0 slices it (so --floor all leaves their datasets as
    # they were)
    for name in ("cafe", "clearpath_office", "rmf_office", "simple_room"):
        m = load_mesh(next((meshes / name).glob("*.glb")))
        (k, s), = slicer.storeys(m)
        ref = slicer.slice_mesh(m)
        assert k == 0 and s.floor_z == ref.floor_z
        np.testing.assert_array_equal(s.navigable, ref.navigable)

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from planners.maps_io import MapFileError, OccupancyGrid, load_map, resample


def write_ros(tmp_path, pixels, image="m.png", **spec):
    Image.fromarray(np.asarray(pixels, np.uint8)).save(tmp_path / image)
    fields = {"image": image, "resolution": 0.05, "origin": "[0.0, 0.0, 0.0]", "negate": 0,
              "occupied_thresh": 0.65, "free_thresh": 0.196, **spec}
    (tmp_path / "m.yaml").write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    return tmp_path / "m.yaml"


def test_ros_thresholds_and_flip(tmp_path):
    # image row 0 is the top (largest y): after loading it is the last row
    px = np.array([[254, 0, 205], [254, 254, 254]])
    g = load_map(write_ros(tmp_path, px))
    np.testing.assert_array_equal(g.free, [[1, 1, 1], [1, 0, 0]])
    np.testing.assert_array_equal(g.occupied, [[0, 0, 0], [0, 1, 0]])
    assert g.resolution == 0.05
    neg = load_map(write_ros(tmp_path, 255 - px, negate=1))
    np.testing.assert_array_equal(neg.free, g.free)


def test_resample_rule():
    free = np.ones((10, 10), bool)
    occupied = np.zeros((10, 10), bool)
    free[0:5, 5:10] = False  # unknown block
    free[5:10, 0:5] = False
    free[5, 0:2] = True  # 2 of 25 pixels free, rest unknown
    occupied[7, 7] = True  # one occupied pixel blocks a whole coarse cell
    free[7, 7] = False
    g = OccupancyGrid(free, occupied, 0.05, (0.0, 0.0), "synthetic")
    np.testing.assert_array_equal(resample(g, 0.25), [[True, False], [False, False]])
    free[0:5, 5:8] = True  # 15 of 25 pixels free, 10 unknown: free
    np.testing.assert_array_equal(resample(g, 0.25), [[True, True], [False, False]])
    fine = resample(g, 0.025)
    assert fine.shape == (20, 20) and fine[0, 0] and not fine[15, 15]


@pytest.mark.parametrize("name,shape", [
    ("aws_small_house_slam/map.yaml", (100, 100)),  # yaml + pgm
    ("s3dis_area_1/area_1.yaml", (194, 99)),  # yaml + png
    ("stage_hospital_section/hospital_section.yaml", (66, 161)),  # reconstructed yaml
    ("mit_building_31/building_31.yaml", (130, 139)),
])
def test_shared_ros_maps(shared_maps, name, shape):
    g = load_map(shared_maps / name)
    coarse = resample(g, 0.25)
    assert coarse.shape == shape
    assert 0.1 < coarse.mean() < 0.95
    assert not (g.free & g.occupied).any()


def test_shared_movingai(shared_maps):
    g = load_map(shared_maps / "movingai" / "maze-32-32-2.map")
    assert g.free.shape == (32, 32) and g.resolution is None
    assert not g.free[-1].any()  # the maze's first text line is a wall of '@'
    np.testing.assert_array_equal(resample(g, 0.25), g.free)


def test_bad_map_files(tmp_path):
    (tmp_path / "junk.yaml").write_text("image: [unclosed\n  : :")
    with pytest.raises(MapFileError, match=r"junk\.yaml: cannot read map yaml"):
        load_map(tmp_path / "junk.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(MapFileError, match=r"list\.yaml: map yaml is not a mapping"):
        load_map(tmp_path / "list.yaml")
    path = write_ros(tmp_path, np.full((4, 4), 254))
    (tmp_path / "m.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    with pytest.raises(MapFileError, match=r"m\.yaml: cannot read map image"):
        load_map(path)
    with pytest.raises(MapFileError, match="has no free cell"):
        load_map(write_ros(tmp_path, np.zeros((4, 4))))
    with pytest.raises(MapFileError, match="lacks 'resolution'"):
        (tmp_path / "nores.yaml").write_text("image: m.png\nfree_thresh: 0.2\n"
                                             "occupied_thresh: 0.6\n")
        load_map(tmp_path / "nores.yaml")
    (tmp_path / "short.map").write_text("type octile\nheight 3\nwidth 3\nmap\n...\n...\n")
    with pytest.raises(MapFileError, match=r"short\.map: expected 3 rows"):
        load_map(tmp_path / "short.map")
    (tmp_path / "odd.map").write_text("type octile\nheight 1\nwidth 3\nmap\n.x.\n")
    with pytest.raises(MapFileError, match="unknown cell characters"):
        load_map(tmp_path / "odd.map")
    with pytest.raises(MapFileError, match="unknown map format"):
        load_map(tmp_path / "m.png")


def test_mesh_slices_read_as_maps(tmp_path):
    # scenes.slice's layout: rows grow with +y already, so no flip; off-floor cells (neither
    # navigable nor obstacle) are unknown, not free
    nav = np.array([[1, 1, 0], [0, 1, 1]], bool)
    obstacle = np.array([[0, 0, 1], [0, 0, 0]], bool)
    np.savez(tmp_path / "s.npz", navigable=nav, obstacle=obstacle, cell=np.float64(0.25),
             origin=np.array([1.5, -2.0]), floor_z=np.float64(0.0))
    g = load_map(tmp_path / "s.npz")
    np.testing.assert_array_equal(g.free, nav)
    np.testing.assert_array_equal(g.occupied, obstacle)
    assert g.resolution == 0.25 and g.origin == (1.5, -2.0)
    np.testing.assert_array_equal(resample(g, 0.25), nav)
    # coarser: the left 2x2 block is 3/4 free (one unknown), the right column holds the obstacle
    assert resample(g, 0.5).tolist() == [[True, False]]
    np.savez(tmp_path / "bare.npz", navigable=nav, cell=np.float64(0.25))  # no obstacle layer
    bare = load_map(tmp_path / "bare.npz")
    np.testing.assert_array_equal(bare.occupied, ~nav)
    assert bare.origin == (0.0, 0.0)


def test_bad_slice_files(tmp_path):
    np.savez(tmp_path / "nocell.npz", navigable=np.ones((3, 3), bool))
    with pytest.raises(MapFileError, match=r"nocell\.npz: a slice file needs 'navigable' and "
                                           r"'cell' \(has navigable\)"):
        load_map(tmp_path / "nocell.npz")
    np.savez(tmp_path / "ints.npz", navigable=np.ones((3, 3), np.int64), cell=np.float64(0.25))
    with pytest.raises(MapFileError, match=r"ints\.npz: .*2-D bool"):
        load_map(tmp_path / "ints.npz")
    np.savez(tmp_path / "shape.npz", navigable=np.ones((3, 3), bool), cell=np.float64(0.25),
             obstacle=np.zeros((2, 3), bool))
    with pytest.raises(MapFileError, match=r"shape\.npz: .*one shape"):
        load_map(tmp_path / "shape.npz")
    np.savez(tmp_path / "zero.npz", navigable=np.ones((3, 3), bool), cell=np.float64(0.0))
    with pytest.raises(MapFileError, match=r"zero\.npz: cell must be positive"):
        load_map(tmp_path / "zero.npz")
    np.savez(tmp_path / "closed.npz", navigable=np.zeros((3, 3), bool), cell=np.float64(0.25))
    with pytest.raises(MapFileError, match=r"closed\.npz: map has no free cell"):
        load_map(tmp_path / "closed.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(MapFileError, match=r"junk\.npz: cannot read slice npz"):
        load_map(tmp_path / "junk.npz")
    np.savez(tmp_path / "pickled.npz", navigable=np.array([object()]), cell=np.float64(0.25))
    with pytest.raises(MapFileError, match=r"pickled\.npz: cannot read slice npz"):
        load_map(tmp_path / "pickled.npz")

"""Open-RMF building maps -> multi-storey meshes (scenes.rmf), sliced storey by storey."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from scenes import rmf
from scenes import slice as slicer
from scenes.mesh import load_mesh

REPO_MAPS = rmf.TEXTURES.parent


def square_level(elevation: float, inner_wall: bool, texture: str) -> dict:
    """A 6 m x 4 m room drawn at 50 px per metre (a measurement of 300 px = 6 m), its
    corners at pixels (0, 0) - (300, 200); an inner wall at x = 3 m on request."""
    verts = [[0, 0, 0, ""], [300, 0, 0, ""], [300, 200, 0, ""], [0, 200, 0, ""],
             [150, 0, 0, ""], [150, 120, 0, ""]]
    walls = [[0, 1, {"texture_name": [1, "default"]}], [1, 2, {}], [2, 3, {}], [3, 0, {}]]
    if inner_wall:
        walls.append([4, 5, {"texture_name": [1, "default"]}])
    return {"elevation": elevation, "vertices": verts, "walls": walls,
            "measurements": [[0, 1, {"distance": [3, 6.0]}]],
            "floors": [{"vertices": [0, 1, 2, 3],
                        "parameters": {"texture_name": [1, texture],
                                       "texture_scale": [3, 2.0]}}]}


def test_a_two_level_map_is_a_two_storey_mesh(tmp_path, capsys):
    path = tmp_path / "twin.building.yaml"
    path.write_text(yaml.safe_dump({"levels": {
        "L1": square_level(0.0, True, "blue_linoleum"),
        "L2": {**square_level(4.0, False, "no_such_texture"), "measurements": []}}}))
    assert rmf.main([str(path), "--out", str(tmp_path / "twin.glb")]) == 0
    assert "6.1 x 4.1 x 6.6 m" in capsys.readouterr().out  # walls 5 cm out, slabs 0.1 m
    mesh = load_mesh(tmp_path / "twin.glb")
    (k0, ground), (k1, upper) = slicer.storeys(mesh)
    assert (k0, k1) == (0, 1) and ground.floor_z == 0 and upper.floor_z == pytest.approx(4.0)
    # y is flipped: the room spans y in [-4, 0]; the inner wall from y = 0 to -2.4 at x = 3
    assert ground.origin == (-0.25, -4.25)

    def cell(x, y):
        return int((y - ground.origin[1]) // 0.25), int((x - ground.origin[0]) // 0.25)

    assert ground.obstacle[cell(3.0, -1.0)] and not ground.obstacle[cell(3.0, -3.5)]
    assert not upper.obstacle[cell(3.0, -1.0)]  # L2 has no inner wall (and L1's scale)
    assert ground.navigable[cell(1.5, -2.0)] and upper.navigable[cell(1.5, -2.0)]
    assert upper.obstacle[cell(5.98, -2.0)]  # the outer wall at x = 6 on both levels
    assert ground.navigable.sum() > upper.navigable.sum() - 40  # the inner wall's cells
    # the floor's texture where there is one, a flat grey where the name has no image
    kinds = sorted(p.visual.kind or "none" for p in mesh.parts)
    assert kinds.count("texture") == 3 and kinds.count("vertex") == 3  # walls without a name too
    # walls only: no floor left to stand on
    assert rmf.main([str(path), "--out", str(tmp_path / "bare.glb"), "--no-floors"]) == 0
    with pytest.raises(slicer.NoFloorError):
        slicer.slice_mesh(load_mesh(tmp_path / "bare.glb"))


def test_bad_building_maps_are_refused_with_the_file_named(tmp_path, capsys):
    cases = {"not_yaml": "levels: [1, 2", "no_levels": "name: x\n",
             "no_scale": yaml.safe_dump({"levels": {"L1": {**square_level(0, False, "x"),
                                                           "measurements": []}}}),
             "bad_wall": yaml.safe_dump({"levels": {"L1": {**square_level(0, False, "x"),
                                                           "walls": [[0, 9, {}]]}}})}
    for name, text in cases.items():
        path = tmp_path / f"{name}.building.yaml"
        path.write_text(text)
        assert rmf.main([str(path), "--out", str(tmp_path / "x.glb")]) == 2
        err = capsys.readouterr().err
        assert str(path) in err, name
    assert not (tmp_path / "x.glb").exists()


def test_ear_clipping_covers_a_concave_polygon_exactly():
    poly = np.array([[0, 0], [4, 0], [4, 3], [2, 1], [0, 3]], float)  # an M shape
    tris = rmf.triangulate(poly)
    area = sum(abs(np.cross(poly[b] - poly[a], poly[c] - poly[a])) / 2 for a, b, c in tris)
    assert len(tris) == 3 and area == pytest.approx(8.0)
    np.testing.assert_array_equal(rmf.triangulate(poly[::-1]).shape, (3, 3))


@pytest.mark.parametrize("name", ["clinic", "triple_H"])
def test_the_bundled_maps_build(tmp_path, name):
    """The clinic's ground floor slices to the navigable cells of the shared rmf_clinic mesh
    (32,350: that mesh was built from the same map by the data's own script)."""
    path = REPO_MAPS / f"{name}.building.yaml"
    assert rmf.main([str(path), "--out", str(tmp_path / "m.glb")]) == 0
    found = slicer.storeys(load_mesh(tmp_path / "m.glb"))
    if name == "clinic":
        assert [round(s.floor_z, 2) for _, s in found] == [0.0, 10.0]
        assert int(found[0][1].navigable.sum()) == 32350
    else:
        assert len(found) == 1

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest
from conftest import reference_distances

from planners.datasets import DatasetError, DatasetSpec, generate, load_dataset, save_dataset
from planners.domains.manip import configuration_space, workspace_image
from planners.domains.nav import nav_maps
from planners.metrics import action_accuracy


def sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def brute_force_collision(circles: np.ndarray, i: int, j: int, m: int, samples: int = 4001):
    """Independent C-space check by dense points along the arm, with forward kinematics
    written out from Appendix B. Returns (min clearance - radius) over the circles."""
    t1, t2 = 2 * math.pi * i / m, 2 * math.pi * j / m
    bx, by = 0.5, 0.5
    ex, ey = bx + 0.25 * math.cos(t1), by + 0.25 * math.sin(t1)
    tx, ty = ex + 0.25 * math.cos(t1 + t2), ey + 0.25 * math.sin(t1 + t2)
    s = np.linspace(0, 1, samples)
    px = np.concatenate([bx + s * (ex - bx), ex + s * (tx - ex)])
    py = np.concatenate([by + s * (ey - by), ey + s * (ty - ey)])
    best = np.inf
    for cx, cy, r in circles:
        if np.isnan(r):
            continue
        best = min(best, np.min(np.hypot(px - cx, py - cy)) - r)
    return best


@pytest.mark.parametrize("domain,size", [("nav", 15), ("manip", 18)])
def test_distances_match_independent_bfs(domain, size):
    data = generate(DatasetSpec(domain, size, 40, seed=7), progress=False)
    torus = domain == "manip"
    for m, g, d in zip(data["maps"], data["goals"], data["dist"], strict=True):
        assert m[g[0], g[1]] == 0
        np.testing.assert_array_equal(d, reference_distances(m != 0, tuple(g), torus))


def test_fmm_targets_lie_between_the_straight_line_and_the_action_distance():
    """--target fmm: continuous geodesic distances in cells, the same maps and goals as the
    action-distance set of the same seed, -1 exactly where BFS finds no way."""
    fmm = generate(DatasetSpec("nav", 15, 200, seed=3, target="fmm"), progress=False)
    act = generate(DatasetSpec("nav", 15, 200, seed=3), progress=False)
    np.testing.assert_array_equal(fmm["maps"], act["maps"])
    np.testing.assert_array_equal(fmm["goals"], act["goals"])
    assert json.loads(str(fmm["meta"]))["target"] == "fmm"
    assert json.loads(str(act["meta"]))["target"] == "action"
    rows, cols = np.mgrid[:15, :15]
    for g, d, a in zip(fmm["goals"], fmm["dist"], act["dist"], strict=True):
        np.testing.assert_array_equal(d < 0, a < 0)
        assert d[g[0], g[1]] == 0 and set(np.unique(d[d < 0])) <= {-1.0}
        ok = a >= 0
        euclid = np.hypot(rows - g[0], cols - g[1])
        assert (d[ok] >= 0.99 * euclid[ok]).all() and (d[ok] <= a[ok] + 1e-4).all()
    assert (fmm["dist"] < act["dist"] - 0.1).any()  # not the action distances again
    # the metric takes continuous targets: the targets themselves score 100%, and the
    # action distances (which break ties FMM does not) less
    assert action_accuracy(fmm["dist"], fmm["dist"], fmm["maps"])[0] == 1.0
    assert action_accuracy(act["dist"], fmm["dist"], fmm["maps"])[0] < 1.0
    with pytest.raises(DatasetError, match="wraps around"):
        generate(DatasetSpec("manip", 18, 10, target="fmm"), progress=False)
    with pytest.raises(DatasetError, match="unknown target"):
        generate(DatasetSpec("nav", 15, 10, target="euclid"), progress=False)


def test_nav_rectangles_follow_the_paper():
    rng = np.random.default_rng(0)
    assert nav_maps(rng, 50, 15, 0, 0).sum() == 0
    one = nav_maps(rng, 2000, 15, 1, 1)
    heights, widths = [], []
    for m in one:
        rows, cols = np.flatnonzero(m.any(1)), np.flatnonzero(m.any(0))
        h, w = rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1
        assert m.sum() == h * w  # exactly one solid rectangle
        heights.append(h)
        widths.append(w)
    assert set(heights) == set(range(1, 8)) and set(widths) == set(range(1, 8))
    more = nav_maps(rng, 500, 15, 15, 20).mean()
    fewer = nav_maps(rng, 500, 15, 0, 5).mean()
    assert more > 2 * fewer


def test_configuration_space_against_brute_force():
    data = generate(DatasetSpec("manip", 18, 30, seed=3), progress=False)
    checked = 0
    for circles, cspace in zip(data["circles"], data["maps"], strict=True):
        for i in range(18):
            for j in range(18):
                gap = brute_force_collision(circles, i, j, 18)
                if abs(gap) < 1e-3:  # too close to the boundary for point sampling
                    continue
                assert cspace[i, j] == (gap < 0), (circles, i, j, gap)
                checked += 1
    assert checked > 9000


def test_configuration_space_conventions():
    # a circle on +x at the fully stretched arm's tip: only configurations near (0, 0) reach it
    circle = np.array([[[0.97, 0.5, 0.04]]], np.float32)
    c = configuration_space(circle, 36)[0]
    assert c[0, 0] == 1 and c[18, 0] == 0 and c[0, 18] == 0 and c.sum() < 20
    # a circle on +y at the elbow: theta1 = 90 degrees collides for every theta2
    circle = np.array([[[0.5, 0.75, 0.02]]], np.float32)
    c = configuration_space(circle, 36)[0]
    assert c[9].all() and c[27].sum() == 0
    # theta2 is relative to link 1: theta1 = 90, theta2 = -90 points link 2 along +x
    circle = np.array([[[0.7, 0.75, 0.02]]], np.float32)
    c = configuration_space(circle, 36)[0]
    assert c[9, 27] == 1 and c[9, 9] == 0


def test_circles_and_workspace():
    data = generate(DatasetSpec("manip", 18, 300, seed=1), progress=False)
    circles = data["circles"]
    assert circles.shape == (300, 5, 3) and circles.dtype == np.float32
    valid = ~np.isnan(circles[..., 2])
    assert set(valid.sum(1)) == set(range(6))
    assert (valid[:, :-1] >= valid[:, 1:]).all()  # used rows first
    c = circles[valid]
    d = np.hypot(c[:, 0] - 0.5, c[:, 1] - 0.5)
    assert (d >= 0.25 - 1e-6).all() and (d <= 0.75 + 1e-6).all()
    assert (c[:, 2] >= 0.05 - 1e-6).all() and (c[:, 2] <= d - 0.15 + 1e-6).all()
    assert data["workspace"].shape == (300, 90, 90) and data["workspace"].dtype == np.uint8
    one = np.array([[[0.25, 0.75, 0.1]]], np.float32)
    ws = workspace_image(one, 100)[0]
    assert ws[75, 25] == 1 and ws[25, 75] == 0  # row follows y, column follows x
    assert abs(ws.sum() - math.pi * 10**2) < 30


def test_same_seed_same_file_any_workers(tmp_path):
    spec = dict(domain="nav", size=15, count=2500, seed=11)
    a, b, c = tmp_path / "a.npz", tmp_path / "b.npz", tmp_path / "c.npz"
    save_dataset(a, generate(DatasetSpec(**spec), progress=False))
    save_dataset(b, generate(DatasetSpec(**spec), workers=2, progress=False))
    save_dataset(c, generate(DatasetSpec(**{**spec, "seed": 12}), progress=False))
    assert sha(a) == sha(b)
    assert sha(a) != sha(c)
    data = load_dataset(a)
    assert data["meta"]["seed"] == 11 and data["meta"]["domain"] == "nav"
    assert data["maps"].dtype == np.uint8 and data["goals"].dtype == np.int64
    assert data["dist"].dtype == np.float32 and data["maps"].shape == (2500, 15, 15)


def test_real_crops_come_from_the_sources(shared_maps):
    from planners.maps_io import load_map, resample

    sources = [str(shared_maps / "movingai" / "maze-32-32-2.map"),
               str(shared_maps / "strands_tum_kitchen" / "tum_kitchen.yaml")]
    data = generate(DatasetSpec("real", 12, 60, seed=2, sources=sources), progress=False)
    grids = [~resample(load_map(s), 0.25) for s in sources]
    assert set(data["source_index"]) == {0, 1}
    for crop, src in zip(data["maps"], data["source_index"], strict=True):
        free = 1 - crop.mean()
        assert 0.25 <= free <= 0.95
        g = grids[src]
        found = any(
            (np.lib.stride_tricks.sliding_window_view(g, (12, 12))
             == np.rot90(crop, k).astype(bool)).all(axis=(2, 3)).any()
            for k in range(4))
        assert found
    meta = data["meta"].item() if hasattr(data["meta"], "item") else data["meta"]
    assert [s["path"] for s in json.loads(meta)["sources"]] == sources


def test_bad_requests():
    with pytest.raises(DatasetError, match="unknown domain 'maze'"):
        generate(DatasetSpec("maze", 15, 10), progress=False)
    with pytest.raises(DatasetError, match="needs --source"):
        generate(DatasetSpec("real", 15, 10), progress=False)
    with pytest.raises(DatasetError, match="obstacle range"):
        generate(DatasetSpec("nav", 15, 10, obstacles=(5, 1)), progress=False)


def write_npz(path, **arrays):
    arrays.setdefault("meta", np.array(json.dumps({"domain": "nav"})))
    save_dataset(path, arrays)
    return path


def test_load_dataset_rejects_bad_files(tmp_path):
    ok = dict(maps=np.zeros((3, 4, 4), np.uint8), goals=np.zeros((3, 2), np.int64),
              dist=np.zeros((3, 4, 4), np.float32))
    load_dataset(write_npz(tmp_path / "ok.npz", **ok))
    with pytest.raises(DatasetError, match=r"bad\.npz: cannot read"):
        (tmp_path / "bad.npz").write_bytes(b"not a zip file at all")
        load_dataset(tmp_path / "bad.npz")
    with pytest.raises(DatasetError, match=r"lacks \['dist'\]"):
        load_dataset(write_npz(tmp_path / "nodist.npz", maps=ok["maps"], goals=ok["goals"]))
    with pytest.raises(DatasetError, match=r"rect\.npz: maps must be \(N, M, M\)"):
        load_dataset(write_npz(tmp_path / "rect.npz", **{**ok, "maps": np.zeros((3, 4, 5)),
                                                          "dist": np.zeros((3, 4, 5))}))
    with pytest.raises(DatasetError, match=r"flat\.npz: maps must be \(N, M, M\)"):
        load_dataset(write_npz(tmp_path / "flat.npz", **{**ok, "maps": np.zeros((4, 4)),
                                                          "dist": np.zeros((4, 4))}))
    maps = ok["maps"].copy()
    maps[2, 0, 0] = 1
    with pytest.raises(DatasetError, match=r"goal\.npz\[2\]: goal \(0, 0\) is on an obstacle"):
        load_dataset(write_npz(tmp_path / "goal.npz", **{**ok, "maps": maps}))
    with pytest.raises(DatasetError, match=r"outside\.npz\[0\]: goal \(4, 0\) is outside"):
        load_dataset(write_npz(tmp_path / "outside.npz",
                               **{**ok, "goals": np.array([[4, 0], [0, 0], [0, 0]])}))
    full = ok["maps"].copy()
    full[1] = 1
    with pytest.raises(DatasetError, match=r"full\.npz: map 1 has no free cell"):
        load_dataset(write_npz(tmp_path / "full.npz", **{**ok, "maps": full}))


def test_a_new_domain_is_one_class_and_one_registration(monkeypatch, tmp_path):
    """A toy domain (one wall across a wrap-around map) goes through generation, goals,
    wrap-around distances, meta and the file contract with no other change."""
    from planners.domains import DOMAINS, Domain

    class Wall(Domain):
        name = "wall"
        torus = True

        def maps(self, spec, rng, n, context):
            maps = np.zeros((n, spec.size, spec.size), np.uint8)
            maps[np.arange(n), rng.integers(spec.size, size=n)] = 1
            return {"maps": maps}

        def meta(self, spec):
            return {"wall": "one random row"}

    monkeypatch.setitem(DOMAINS, "wall", Wall())
    data = generate(DatasetSpec("wall", 7, 40, seed=3), progress=False)
    save_dataset(tmp_path / "w.npz", data)
    back = load_dataset(tmp_path / "w.npz")
    assert back["meta"]["torus"] and back["meta"]["wall"] == "one random row"
    for m, g, d in zip(back["maps"], back["goals"], back["dist"], strict=True):
        np.testing.assert_array_equal(d, reference_distances(m, tuple(g), torus=True))
        assert m.sum() == 7  # one full row


def test_workspace_raster_rules_bracket_the_datasets_rule():
    """The other generators' raster rules of ``experiments/arm_raster_probe.py``: "touch" only
    adds obstacle pixels and "inside" only removes them, "corner" is "centre" half a pixel
    off, and a circle inside a pixel, clear of its centre and corner, shows only to "touch"."""
    from planners.domains.manip import RASTER_RULES, random_circles, workspace_image

    p = 30
    c = random_circles(np.random.default_rng(4), 20, 1, 5)
    w = {r: workspace_image(c, p, r) for r in RASTER_RULES}
    assert (w["centre"] == workspace_image(c, p)).all()
    assert (w["touch"] >= w["centre"]).all() and (w["inside"] <= w["centre"]).all()
    assert (w["touch"] > w["centre"]).any() and (w["inside"] < w["centre"]).any()
    shifted = c.copy()
    shifted[..., :2] += 0.5 / p
    assert (w["corner"] == workspace_image(shifted, p)).all()
    dot = np.array([[[(3 + 0.3) / p, (7 + 0.3) / p, 0.1 / p]]], np.float32)  # in pixel (7, 3)
    on = {r: np.argwhere(workspace_image(dot, p, r)[0]).tolist() for r in RASTER_RULES}
    assert on == {"centre": [], "corner": [], "touch": [[7, 3]], "inside": []}
    with pytest.raises(ValueError, match="raster rule"):
        workspace_image(c, p, "antialiased")


def test_real_crops_of_mesh_slices(tmp_path):
    # a folder of slice files (python -m scenes.slice's .npz) is a source like any map file
    from planners.make_dataset import expand_sources

    rng = np.random.default_rng(0)
    (tmp_path / "b").mkdir()
    slices = []
    for i, where in enumerate((tmp_path / "a.npz", tmp_path / "b" / "c_z3.00.npz")):
        nav = rng.random((20 + 5 * i, 24)) < 0.7
        np.savez(where, navigable=nav, obstacle=~nav, cell=np.float64(0.25))
        slices.append(nav)
    (tmp_path / "notes.txt").write_text("not a map")
    found = expand_sources([str(tmp_path)])
    assert found == [str(tmp_path / "a.npz"), str(tmp_path / "b" / "c_z3.00.npz")]
    data = generate(DatasetSpec("real", 10, 40, seed=3, sources=found, target="fmm"),
                    progress=False)
    assert set(data["source_index"]) == {0, 1}
    for crop, src in zip(data["maps"], data["source_index"], strict=True):
        windows = np.lib.stride_tricks.sliding_window_view(~slices[src], (10, 10))
        assert any((windows == np.rot90(crop, k).astype(bool)).all(axis=(2, 3)).any()
                   for k in range(4))
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match=r"empty: folder holds no \.yaml, \.map or \.npz"):
        expand_sources([str(tmp_path / "empty")])

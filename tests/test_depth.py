"""The depth network (e2e.nav.depth) and the Classical baseline (e2e.nav.classical): depth
targets at the dataset's cameras, the pipeline on rendered depth against the true map, the
exact planner, training and resume, the trunk handed to the mapper."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from conftest import REPO, assert_same_resume
from test_rendering import write_room

from e2e import evaluate, render_dataset
from e2e.model import load_planner
from e2e.nav import depth as depthmod
from e2e.nav.classical import ExactPlanner
from e2e.nav.dataset import RenderedDataError, RenderedScenes
from e2e.nav.depth import DepthNet, DepthTrainConfig, init_weights, load_depthnet, train_depth
from e2e.nav.mapper import NavMapper
from e2e.nav.scoring import evaluate_scenes
from e2e.train import init_trunk
from planners.checkpoints import CheckpointError
from planners.exact import action_distances

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    """A room with a box rendered at 32 px (8x8 crops), and the depth of every cell's views."""
    root = tmp_path_factory.mktemp("depth")
    write_room(root / "a.glb", 4.0, seed=1)
    assert render_dataset.main([str(root / "a.glb"), "--out", str(root / "r"), "--size", "8",
                                "--maps-per-scene", "6", "--image-size", "32"]) == 0
    assert depthmod.main(["render", str(root / "r"), "--out", str(root / "d"), "--cells",
                          "100000", "--size", "16"]) == 0
    return root


def test_depth_targets_cover_the_picked_cells_at_the_scene_camera(room, tmp_path):
    with np.load(room / "d" / "a.npz") as z:
        cells, depth = z["cells"], z["depth"].astype(np.float32)
    summary = json.loads((room / "d" / "summary.json").read_text())
    n = RenderedScenes(room / "r").info[0]["navigable_cells"]
    assert np.array_equal(cells, np.arange(n)) and depth.shape == (n, 4, 16, 16)
    assert summary["views"] == 4 * n and summary["view_settings"]["pitch"] == -30.0
    # a closed room: every ray hits something within its 5.7 m diagonal and 2.5 m walls
    assert (depth > 0).all() and depth.max() < 6.0
    # 30 degrees down at 1.25 m: the bottom row's centre ray, a = atan(7.5 / 8) below the
    # axis, meets the floor 0.38 m ahead, at a depth along the axis of 0.95 m
    a = np.arctan(7.5 / 8)
    floor = 1.25 / np.sin(np.radians(30) + a) * np.cos(a)
    bottom = depth[:, :, -1, 7:9].mean(-1)
    assert np.median(bottom) == pytest.approx(floor, abs=0.03)
    # a subset is picked from the seed and the scene name alone
    part = depthmod.pick_cells("a", 5, n, seed=0)
    assert np.array_equal(part, depthmod.pick_cells("a", 5, n, seed=0))
    assert not np.array_equal(part, depthmod.pick_cells("a", 5, n, seed=1))


def classical_args(data, **kw):
    import argparse

    base = dict(checkpoint=None, baseline="classical-rendered", planner="spt",
                planner_checkpoint=None, data=[str(data)], scenes=None, json=None, max_maps=0,
                batch_size=64, bf16=False, device="cpu", threads=0, cache_gb=1.0, keep_views=1.0,
                keep_seed=0, unseen=None,
                binary=None, depth_checkpoint=None, depth_data=None, min_points=2,
                max_range=4.0)
    return argparse.Namespace(**{**base, **kw})


def test_classical_pipeline_on_rendered_depth_recovers_the_true_map(room, tmp_path):
    """Rendered depth -> open3d points -> band cells must give the slicer's map, walls and
    the box included, where the trivial map misses them."""
    out = tmp_path / "c.json"
    assert evaluate.main(["--baseline", "classical-rendered", "--depth-data", str(room / "d"),
                          "--data", str(room / "r"), "--json", str(out), "--min-points", "2",
                          "--max-range", "4"]) == 0
    res = json.loads(out.read_text())
    planner, _ = load_planner("spt", None)
    trivial = evaluate_scenes("trivial", planner, RenderedScenes(room / "r"))
    assert res["map_accuracy"] >= 0.97 > trivial["map_accuracy"]
    assert res["plan_accuracy"] >= 0.97 and res["planner"] == "exact BFS"
    # with far fewer views' points the map falls back to the trivial one
    blind = evaluate.run(classical_args(room / "r", depth_data=str(room / "d"),
                                        min_points=10**6))
    assert blind["map_accuracy"] == pytest.approx(trivial["map_accuracy"])


def test_classical_refuses_missing_depth(room, tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(RenderedDataError, match="a.npz: missing"):
        evaluate.run(classical_args(room / "r", depth_data=str(tmp_path / "d")))
    with pytest.raises(ValueError, match="needs --depth-checkpoint"):
        evaluate.run(classical_args(room / "r", baseline="classical"))


def test_classical_with_partial_views_reads_the_kept_views_only(room):
    """--keep-views P: the Classical map is the trivial map of the kept cells plus the band
    points of the kept cells' views: every kept, the same as all views; more kept, more seen."""
    from e2e.nav.classical import ClassicalMapper
    from e2e.nav.dataset import used_cells
    from e2e.nav.scoring import kept_cells

    data = RenderedScenes(room / "r")
    mapper = ClassicalMapper(str(room / "d"), min_points=128, max_range=1.0)
    n = len(data.crops[0]["goals"])
    cells, _ = used_cells(data.crops[0]["cell_index"])
    every = mapper.obstacles(data, 0, n)
    np.testing.assert_array_equal(mapper.obstacles(data, 0, n, np.ones(len(cells), bool)), every)
    assert not mapper.obstacles(data, 0, n, np.zeros(len(cells), bool)).any()
    part = mapper.obstacles(data, 0, n, kept_cells("a", cells, 0.25, seed=2))
    assert (part <= every).all() and 0 < part.sum() < every.sum()  # fewer views, fewer points
    res = {p: evaluate.run(classical_args(room / "r", depth_data=str(room / "d"), keep_views=p,
                                          keep_seed=2)) for p in (0.25, 0.5, 1.0)}
    assert res[0.25]["counts"]["faced"] < res[0.5]["counts"]["faced"] < res[1.0]["counts"]["faced"]
    planner, _ = load_planner("spt", None)
    trivial = evaluate_scenes("trivial", planner, data, keep_views=0.5, keep_seed=2)
    assert res[0.5]["counts"]["faced"] == trivial["counts"]["faced"]  # the same cells seen
    assert res[0.5]["obstacle_recall_faced"] > trivial["obstacle_recall_faced"]
    assert res[0.5]["unseen_rule"] == {"rule": "obstacle", "from": "the baselines' default"}


def test_exact_planner_is_bfs_with_the_goal_free():
    rng = np.random.default_rng(0)
    maps = (rng.random((5, 9, 9)) < 0.3).astype(np.float32)
    goals = rng.integers(0, 9, (5, 2))
    maps[0, goals[0, 0], goals[0, 1]] = 1.0  # a goal the map calls an obstacle
    out = ExactPlanner()(torch.from_numpy(maps * 0.9), torch.from_numpy(goals)).numpy()
    grid = (maps * 0.9 >= 0.5).astype(np.uint8)
    grid[np.arange(5), goals[:, 0], goals[:, 1]] = 0
    np.testing.assert_array_equal(out, action_distances(grid, goals))
    assert out[0, goals[0, 0], goals[0, 1]] == 0


def depth_config(room, tmp_path, **kw) -> DepthTrainConfig:
    base = dict(depth=str(room / "d"), views=str(room / "r"), val_depth=str(room / "d"),
                val_views=str(room / "r"), out=str(tmp_path / "ck" / "depth"),
                run_dir=str(tmp_path / "run"), image_size=32, epochs=0.1, batch_size=8,
                warmup_steps=1, val_cells=20, val_every=3, save_every=2, log_every=1,
                bf16=False, seed=3, threads=1)
    return DepthTrainConfig(**{**base, **kw})


def test_depth_training_lowers_the_error_and_resumes_bit_identically(room, tmp_path):
    best = train_depth(depth_config(room, tmp_path / "a"), progress=False)
    net, info = load_depthnet(tmp_path / "a" / "ck" / "depth")
    assert net.config["size"] == 16 and info["seed"] == 3 and info["data"]["views"] > 0
    assert info["validation"]["l1_log"] == pytest.approx(best["l1_log"])
    rows = (tmp_path / "a" / "run" / "log.csv").read_text().splitlines()
    first = float(rows[1].split(",")[3])
    assert best["l1_log"] < first  # below the first batch's loss
    train_depth(depth_config(room, tmp_path / "b", max_minutes=1e-9), progress=False)
    assert json.loads((tmp_path / "b" / "run" / "resume.json").read_text())["step"] == 1
    train_depth(depth_config(room, tmp_path / "b"), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")
    # the mapper starts from the depth network's trunk; another input size is refused
    mapper = NavMapper(32)
    record = init_trunk(mapper, str(tmp_path / "a" / "ck" / "depth"))
    for k, v in net.trunk.state_dict().items():
        assert torch.equal(mapper.trunk.state_dict()[k], v), k
    assert len(record["sha256"]) == 64
    with pytest.raises(CheckpointError, match="image_size is 32, the mapper's 64"):
        init_trunk(NavMapper(64), str(tmp_path / "a" / "ck" / "depth"))
    # a frozen-BatchNorm mapper takes the same trunk, statistics included; GroupNorm cannot
    frozen = NavMapper(32, "frozen")
    init_trunk(frozen, str(tmp_path / "a" / "ck" / "depth"))
    for k, v in net.trunk.state_dict().items():
        assert torch.equal(frozen.trunk.state_dict()[k], v), k
    with pytest.raises(CheckpointError, match="norm is batch, the mapper's group"):
        init_trunk(NavMapper(32, "group"), str(tmp_path / "a" / "ck" / "depth"))
    with pytest.raises(CheckpointError, match="not a DepthNet"):
        load_depthnet(REPO / "checkpoints" / "spt_nav15")
    # a run at another image size starts from these weights (--init); another depth size is
    # refused naming the file
    bigger = DepthNet(48, 16)
    assert init_weights(bigger, str(tmp_path / "a" / "ck" / "depth"))["image_size"] == 32
    for k, v in net.state_dict().items():
        assert torch.equal(bigger.state_dict()[k], v), k
    with pytest.raises(CheckpointError, match="depth.json: size 16, this run's 8"):
        init_weights(DepthNet(32, 8), str(tmp_path / "a" / "ck" / "depth"))
    train_depth(depth_config(room, tmp_path / "c", image_size=48,
                             init=str(tmp_path / "a" / "ck" / "depth")), progress=False)
    _, info = load_depthnet(tmp_path / "c" / "ck" / "depth")
    assert info["init"]["sha256"] == record["sha256"] and info["config"]["image_size"] == 48


def test_probe_labels_and_auc(room):
    from e2e.nav.probe import auc, facing_labels

    with np.load(room / "r" / "a" / "grid.npz") as z:
        nav, cells = z["navigable"], z["cells"]
    labels = facing_labels(room / "r" / "a", np.arange(len(cells)))
    from planners.grid import ACTIONS

    for i in (0, len(cells) // 2, len(cells) - 1):
        r, c = cells[i]
        for k, (dr, dc) in enumerate(ACTIONS):
            inside = 0 <= r + dr < nav.shape[0] and 0 <= c + dc < nav.shape[1]
            assert labels[i, k] == (not inside or not nav[r + dr, c + dc])
    rng = np.random.default_rng(0)
    score, y = rng.normal(size=60), rng.random(60) < 0.4
    pairs = [(a > b) + 0.5 * (a == b) for a in score[y] for b in score[~y]]
    assert auc(score, y) == pytest.approx(np.mean(pairs))

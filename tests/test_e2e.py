"""The end-to-end navigation mapper: aggregation, the encode-once gradient against plain
autograd, training through a frozen planner without map labels, resume, evaluation."""

from __future__ import annotations

import json
import shutil
import time
from collections import Counter

import numpy as np
import pytest
import torch
from conftest import MESHES, REPO, assert_same_resume, is_commit, run_torchrun, signal_at
from test_rendering import write_room

from e2e import render_dataset
from e2e.common import planner_input
from e2e.model import load_e2e, load_planner, recorded_planner
from e2e.nav.dataset import RenderedDataError, RenderedDataset, RenderedScenes
from e2e.nav.mapper import NavMapper, crop_maps, faced_cells
from e2e.nav.scoring import evaluate_scenes
from e2e.train import E2EConfig, group_batch, sample_group, step_gradients, train
from planners.checkpoints import CheckpointError
from planners.grid import ACTIONS
from planners.train import RunInterrupted

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """Two small rooms rendered at 16 px, 8x8 crops."""
    root = tmp_path_factory.mktemp("e2e")
    scenes = root / "scenes"
    scenes.mkdir()
    write_room(scenes / "a.glb", 4.0, seed=1)
    write_room(scenes / "b.glb", 4.5, seed=2)
    assert render_dataset.main([str(scenes), "--out", str(root / "r16"), "--size", "8",
                                "--maps-per-scene", "6", "--image-size", "16"]) == 0
    return root


def config(rendered, tmp_path, **kw) -> E2EConfig:
    base = dict(data=[str(rendered / "r16")], val=str(rendered / "r16"),
                out=str(tmp_path / "ck" / "e2e"), run_dir=str(tmp_path / "run"),
                image_size=16, freeze=True, epochs=2, crops_per_step=4, slack=3,
                warmup_steps=1, save_every=2, log_every=1, val_every=3, threads=1, seed=5,
                bf16=False)
    return E2EConfig(**{**base, **kw})


def test_aggregation_puts_each_view_on_the_cell_it_faces_in_every_rotation():
    m = 6
    index = np.arange(m * m).reshape(m, m)
    rng = np.random.default_rng(0)
    for n, k in [(0, 1), (14, 0), (14, 3), (35, 2), (20, 1)]:
        probs = torch.full((m * m, 4), 0.01)
        probs[n, k] = 0.9
        r, c = divmod(n, m)
        expected = np.zeros((m, m), bool)
        dr, dc = ACTIONS[k]
        if 0 <= r + dr < m and 0 <= c + dc < m:  # facing out of the crop: not shown
            expected[r + dr, c + dc] = True
        for rot in range(4):
            out = crop_maps(probs, torch.tensor(0.001), torch.from_numpy(
                np.rot90(index, rot).copy())[None], torch.tensor([rot]))[0].numpy()
            np.testing.assert_array_equal(out > 0.5, np.rot90(expected, rot))
            assert np.allclose(out[~np.rot90(expected, rot)], 0.01)
    # cells faced only by cells without views get the all-zero image's prediction
    index = np.where(rng.random((m, m)) < 0.5, index, -1)
    observed = np.pad(index >= 0, 1)
    faced = np.zeros((m, m), bool)  # some in-crop neighbour has views
    for dr, dc in ACTIONS:
        faced |= observed[1 - dr: 1 - dr + m, 1 - dc: 1 - dc + m]
    assert faced.any() and not faced.all()
    out = crop_maps(torch.full((m * m, 4), 0.9), torch.tensor(0.1),
                    torch.from_numpy(index)[None], torch.tensor([0]))[0].numpy()
    np.testing.assert_allclose(out, np.where(faced, 0.9, 0.1), rtol=1e-6)
    # unseen="obstacle": zero images leave the max, cells that nothing navigable faces are 1
    probs = torch.full((m * m, 4), 0.2)
    out = crop_maps(probs, torch.tensor(0.7), torch.from_numpy(index)[None], torch.tensor([0]),
                    unseen=1.0)[0].numpy()
    np.testing.assert_allclose(out, np.where(faced, 0.2, 1.0), rtol=1e-6)


def test_mapper_forward_on_dataset_items_matches_the_scene_path(rendered):
    torch.manual_seed(0)
    mapper = NavMapper(16).eval()
    ds = RenderedDataset(rendered / "r16")
    data = RenderedScenes(rendered / "r16")
    for i in (0, 7):
        item = ds[i]
        with torch.no_grad():
            a = mapper(item["views"][None], item["observed"][None])[0]
        s, j = ds.index[i]
        cells = data.crops[s]["cell_index"][j]
        with torch.no_grad():
            probs = torch.sigmoid(mapper.view_logits(
                torch.from_numpy(data.views(s)).flatten(0, 1))).view(-1, 4)
            b = crop_maps(probs, torch.sigmoid(mapper.zero_logit()),
                          torch.from_numpy(cells)[None],
                          torch.tensor([int(data.crops[s]["rotation"][j])]))[0]
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-4)
        assert (item["observed"].numpy() == (item["maps"].numpy() == 0)).all()


def test_scenes_too_large_for_the_cache_decode_only_the_cells_asked(rendered):
    full = RenderedScenes(rendered / "r16")
    tiny = RenderedScenes(rendered / "r16", cache_gb=1e-9)
    cells = np.array([100, 3, 191, 0])
    np.testing.assert_array_equal(tiny.views(0, cells), full.views(0, cells))
    assert not tiny._views  # nothing was decoded whole and kept


def test_views_decode_alike_on_any_number_of_threads_and_evaluation_keeps_none(rendered):
    from e2e.nav.views import decode_views, read_views_entries

    path = sorted((rendered / "r16" / "a").glob("views_*.npz"))[0]
    entries = read_views_entries(path)
    one = decode_views(entries, path)
    assert len(one) * 4 >= 3 * 64  # enough images for three threads to share
    for threads in (2, 3, 8):
        np.testing.assert_array_equal(decode_views(entries, path, threads=threads), one)
    cells = np.array([5, 1, 7])
    np.testing.assert_array_equal(decode_views(entries, path, cells, threads=3), one[cells])
    data = RenderedScenes(rendered / "r16")
    np.testing.assert_array_equal(data.views(0, cells, keep=False), one[cells])
    assert not data._views  # a scene visited once is not decoded whole nor kept
    data.keep_only = False  # how it was before 1.1: the whole scene decoded and kept
    np.testing.assert_array_equal(data.views(0, cells, keep=False), one[cells])
    assert list(data._views) == [0]


def test_binary_planner_input_is_a_threshold_with_a_straight_through_gradient():
    maps = torch.tensor([[0.1, 0.5], [0.49, 0.97]], requires_grad=True)
    assert planner_input(maps, False) is maps
    hard = planner_input(maps, True)
    np.testing.assert_array_equal(hard.detach().numpy(), [[0, 1], [0, 1]])
    (hard * torch.tensor([[1.0, 2.0], [3.0, 4.0]])).sum().backward()
    np.testing.assert_array_equal(maps.grad.numpy(), [[1, 2], [3, 4]])


@pytest.mark.parametrize("norm,binary,reach", [("group", False, 1), ("group", True, 1),
                                               ("frozen", False, 1), ("group", False, 3)])
def test_encode_once_gradient_equals_plain_per_crop_autograd(rendered, norm, binary, reach):
    """With GroupNorm or frozen BatchNorm, in fp32, the two-pass step computes exactly the
    per-crop gradient (with the binary planner input too, and a head of longer reach)."""
    cfg = config(rendered, rendered, norm=norm, augment=[], logit_penalty=0.0,
                 binary=binary)
    data = RenderedScenes(rendered / "r16")
    planner, _ = load_planner("spt", None)
    planner.eval().requires_grad_(False)
    torch.manual_seed(1)
    mapper = NavMapper(16, norm, binary=binary, reach=reach,
                       unseen="zero_view" if reach == 1 else "free").train()
    s, pick = sample_group(data, np.random.default_rng(3), 4, 3)
    batch = group_batch(data, s, pick, cfg, np.random.default_rng(3))
    loss, images = step_gradients(mapper, planner, batch, cfg, torch.device("cpu"))
    ours = {k: p.grad.clone() for k, p in mapper.named_parameters()}
    assert 0 < images < len(batch["images"])  # only views the loss depends on are re-encoded
    mapper.zero_grad()
    ds = RenderedDataset(rendered / "r16")
    first = sum(len(c["goals"]) for c in data.crops[:s])
    items = [ds[first + int(j)] for j in pick]
    maps = mapper(torch.stack([it["views"] for it in items]),
                  torch.stack([it["observed"] for it in items]))
    assert ((maps == 0) | (maps == 1)).all() == binary
    pred = planner(maps, torch.stack([it["goals"] for it in items]))
    plain = ((pred - torch.stack([it["dist"] for it in items])) ** 2).mean()
    plain.backward()
    assert loss == pytest.approx(plain.item(), rel=1e-5)
    for k, p in mapper.named_parameters():  # fp32 sums in another order: 1e-5 apart
        assert (ours[k] - p.grad).abs().max() <= 1e-4 * p.grad.abs().max(), k


def test_frozen_norm_trains_on_the_running_statistics(rendered):
    """norm="frozen": training mode computes what evaluation does, the BatchNorm buffers never
    move, the scale and shift still get gradients; a run needs a trained trunk to start from."""
    torch.manual_seed(2)
    mapper = NavMapper(16, "frozen")
    for m in mapper.trunk.modules():  # statistics unlike a fresh layer's
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 2.0)
    buffers = {k: v.clone() for k, v in mapper.trunk.named_buffers()}
    images = torch.randint(0, 256, (6, 16, 16, 3), dtype=torch.uint8)
    train_out = mapper.train().view_logits(images)
    assert mapper.training and not mapper.trunk.bn1.training
    train_out.sum().backward()
    eval_out = mapper.eval().view_logits(images)
    torch.testing.assert_close(train_out, eval_out)
    for k, v in mapper.trunk.named_buffers():
        assert torch.equal(v, buffers[k]), k
    assert mapper.trunk.bn1.weight.grad.abs().sum() > 0
    batch = NavMapper(16, "batch")
    batch.load_state_dict(mapper.state_dict())  # the same tensors as plain BatchNorm
    assert not torch.allclose(batch.train().view_logits(images), eval_out)
    with pytest.raises(ValueError, match=r"--norm frozen .*\(--init-trunk or --init\)"):
        train(config(rendered, rendered, norm="frozen"), progress=False)
    with pytest.raises(ValueError, match="unknown mapper norm 'layer'"):
        NavMapper(16, "layer")


def test_training_keeps_a_frozen_planner_and_writes_a_checkpoint(rendered, tmp_path):
    best = train(config(rendered, tmp_path), progress=False)
    mapper, planner, info = load_e2e(tmp_path / "ck" / "e2e")
    # the metrics the checkpoint records are those of its own weights on the val crops
    cfg = config(rendered, tmp_path)
    again = evaluate_scenes(mapper.eval(), planner, RenderedScenes(rendered / "r16", image_size=16),
                            cfg.val_maps, chunk=cfg.chunk, bf16=cfg.bf16)
    assert again["map_accuracy"] == pytest.approx(best["map_accuracy"], abs=1e-6)
    assert again["plan_accuracy"] == pytest.approx(best["plan_accuracy"], abs=1e-6)
    shipped, pinfo = load_planner("spt", None)
    for k, v in shipped.state_dict().items():
        assert torch.equal(planner.state_dict()[k], v), k
    assert info["planner"]["frozen"] and info["planner"]["sha256"] == pinfo["sha256"]
    assert info["planner"]["checkpoint"] == "checkpoints/spt_nav15"  # in the repo: relative
    assert info["init_trunk"] is None and "init_trunk" not in info["planner"]
    assert info["view_settings"]["image_size"] == 16 and info["seed"] == 5
    assert info["data"]["maps"] == 12 and is_commit(info["git_commit"])
    torch.manual_seed(5)  # the run's seed: the same initial weights
    fresh = NavMapper(16)
    assert any(not torch.equal(a, b) for a, b in zip(fresh.state_dict().values(),
                                                      mapper.state_dict().values(),
                                                      strict=True))
    rows = (tmp_path / "run" / "log.csv").read_text().splitlines()
    assert rows[0].startswith("step,epoch,lr,train_loss") and len(rows) > 3
    # the final weights are a second candidate: those of the resume state, their own scores
    from safetensors.torch import load_file

    last, _, linfo = load_e2e(tmp_path / "ck" / "e2e_last")
    end = load_file(tmp_path / "run" / "resume.safetensors")
    for k, v in last.state_dict().items():
        assert torch.equal(end[f"mapper.{k}"], v), k
    assert linfo["validation"]["step"] == json.loads(
        (tmp_path / "run" / "resume.json").read_text())["step"]
    assert linfo["kept"] == "the final weights"


def test_a_scene_still_being_written_is_no_scene(rendered, tmp_path):
    """A hidden ``.NAME.tmp`` folder (render_dataset's scene in progress) is left out of the
    dataset and its summary, even once its scene.json is written."""
    data = tmp_path / "r"
    shutil.copytree(rendered / "r16", data)
    shutil.copytree(data / "a", data / ".c.tmp")
    assert RenderedScenes(data).names == ["a", "b"]
    assert [s["scene"] for s in render_dataset.write_summary(data)["per_scene"]] == ["a", "b"]


def test_test_time_threshold_and_mirror_act_on_the_view_logits():
    torch.manual_seed(0)
    mapper = NavMapper(16).eval()
    images = torch.randint(0, 255, (5, 16, 16, 3), dtype=torch.uint8)
    with torch.no_grad():
        plain = mapper.view_logits(images)
        mirrored = mapper.view_logits(images.flip(-2))
        mapper.cfg.mirror = True
        torch.testing.assert_close(mapper.view_logits(images), (plain + mirrored) / 2)
        mapper.cfg.mirror, mapper.cfg.threshold = False, 0.8
        p = torch.sigmoid(mapper.view_logits(images))  # p >= 0.5 iff the plain p >= 0.8
        torch.testing.assert_close(p, torch.sigmoid(plain - np.log(4.0)))
    with pytest.raises(ValueError, match="threshold lies in"):
        NavMapper(16, threshold=1.0)


def test_the_folded_trunk_computes_what_the_trunk_does():
    """BatchNorm folded into the convolutions (encode's fast path) where it runs on running
    statistics: in eval mode and for norm="frozen" in training too; not on batch statistics
    or GroupNorm."""
    torch.manual_seed(0)
    images = torch.randint(0, 255, (130, 16, 16, 3), dtype=torch.uint8)
    for norm in ("batch", "frozen"):
        mapper = NavMapper(16, norm)
        for m in mapper.trunk.modules():  # running statistics away from 0 / 1
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.5, 0.5)
                m.running_var.uniform_(0.5, 2.0)
        mapper.eval()
        with torch.no_grad():
            ref = mapper.view_logits(images)
        torch.testing.assert_close(mapper.encode(images, 64), ref, atol=1e-4, rtol=1e-4)
        assert mapper.folded_trunk() is not None
        mapper.train()
        assert (mapper.folded_trunk() is None) == (norm == "batch")
    assert NavMapper(16, "group").eval().folded_trunk() is None


def test_the_calibration_rule():
    from e2e.evaluate import calibration_choice

    def r(m, p, f):
        return {"map_accuracy": m, "plan_accuracy": p, "false_obstacle_rate_faced": f}

    scores = {"0.3 plain": r(0.95, 0.99, 0.05), "0.5 plain": r(0.9, 0.95, 0.008),
              "0.7 plain": r(0.88, 0.97, 0.004), "0.7 mirror": r(0.89, 0.97, 0.003),
              "0.9 plain": r(0.8, 0.98, 0.001)}
    assert calibration_choice(scores, 0.85) == "0.7 plain"  # 0.3: too many false obstacles;
    assert calibration_choice(scores, 0.79) == "0.9 plain"  # 0.9: maps below the trivial
    assert calibration_choice(scores, 0.95) == "0.5 plain"  # none qualifies: as trained
    scores["0.9 plain"]["plan_accuracy"] = 0.95
    assert calibration_choice(scores, 0.79) == "0.7 plain"  # a tie: the earlier listed


def test_calibration_on_validation_is_recorded_and_followed(rendered, tmp_path, capsys):
    from e2e import evaluate

    train(config(rendered, tmp_path, epochs=1), progress=False)
    ck = str(tmp_path / "ck" / "e2e")
    other = tmp_path / "other"
    shutil.copytree(rendered / "r16", other)
    assert evaluate.main(["--checkpoint", ck, "--data", str(other), "--calibrate"]) == 2
    assert "decides on the run's validation set" in capsys.readouterr().err
    assert evaluate.main(["--checkpoint", ck, "--data", str(rendered / "r16"),
                          "--calibrate"]) == 0
    info = json.loads((tmp_path / "ck" / "e2e.json").read_text())
    cal = info["calibration"]
    assert len(cal["scores"]) == 2 * len(evaluate.THRESHOLDS)
    assert cal["chosen"] == evaluate.calibration_choice(cal["scores"],
                                                        cal["trivial"]["map_accuracy"])
    t, how = cal["chosen"].split()
    assert info["mapper"]["threshold"] == float(t) and info["mapper"]["mirror"] == (how == "mirror")
    # every setting scored from the cached logits is what evaluating with it gives
    for key in ("0.5 plain", "0.3 mirror", "0.8 plain", cal["chosen"]):
        t, how = key.split()
        out = tmp_path / "e.json"
        assert evaluate.main(["--checkpoint", ck, "--data", str(rendered / "r16"), "--threshold",
                              t, "--mirror" if how == "mirror" else "--no-mirror",
                              "--json", str(out)]) == 0
        res = json.loads(out.read_text())
        assert res["test_time"] == {"threshold": float(t), "mirror": how == "mirror"}
        for k in ("map_accuracy", "plan_accuracy", "false_obstacle_rate_faced"):
            assert res[k] == pytest.approx(cal["scores"][key][k], abs=1e-9), (key, k)
    assert evaluate.main(["--checkpoint", ck, "--data", str(rendered / "r16"), "--json",
                          str(out)]) == 0  # no flags: the recorded choice
    assert json.loads(out.read_text())["plan_accuracy"] == pytest.approx(
        cal["scores"][cal["chosen"]]["plan_accuracy"], abs=1e-9)


def test_fine_tuning_changes_the_planner(rendered, tmp_path):
    train(config(rendered, tmp_path, freeze=False, epochs=1, eval_binary=True), progress=False)
    mapper, planner, info = load_e2e(tmp_path / "ck" / "e2e")
    shipped, _ = load_planner("spt", None)
    assert not info["planner"]["frozen"]
    # trained on soft maps, validated and shipped on the thresholded map
    assert mapper.cfg.binary and not info["training"]["binary"]
    assert any(not torch.equal(planner.state_dict()[k], v)
               for k, v in shipped.state_dict().items())


@pytest.mark.parametrize("estimator", ["soft", "flip"])
def test_true_maps_never_reach_the_loss(rendered, tmp_path, estimator):
    noisy = tmp_path / "noisy"
    shutil.copytree(rendered / "r16", noisy)
    rng = np.random.default_rng(0)
    for crops in noisy.glob("*/crops.npz"):
        with np.load(crops) as z:
            entries = {k: z[k] for k in z.files}
        entries["maps"] = rng.integers(0, 2, entries["maps"].shape).astype(np.uint8)
        np.savez(crops, **entries)
    kw = dict(epochs=1, val_every=100, estimator=estimator, flips=6, weight_decay=0.0)
    train(config(rendered, tmp_path / "a", **kw), progress=False)
    train(config(rendered, tmp_path / "b", data=[str(noisy)], **kw), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")
    if estimator == "flip":  # and it trains: the mapper's weights (not only BN) moved
        from safetensors.torch import load_file

        torch.manual_seed(5)
        start = dict(NavMapper(16).named_parameters())
        end = load_file(tmp_path / "a" / "run" / "resume.safetensors")
        assert any(not torch.equal(end[f"mapper.{k}"], v.detach()) for k, v in start.items())


def test_killed_run_resumes_to_the_same_weights(rendered, tmp_path, monkeypatch):
    import e2e.train as train_module

    train(config(rendered, tmp_path / "a", epochs=2), progress=False)
    train(config(rendered, tmp_path / "b", epochs=2, max_minutes=1e-9), progress=False)
    assert json.loads((tmp_path / "b" / "run" / "resume.json").read_text())["step"] == 1
    # a step logged after the last resume state is not logged twice
    log = tmp_path / "b" / "run" / "log.csv"
    log.write_text(log.read_text() + "2,0,0,123456.5,,,,,,0\n")
    # SIGTERM during step 3 of 6 (between the saves at 2 and 4): saved at step 3
    signal_at(monkeypatch, train_module, "optimise", 3, lambda *a: a[5])
    with pytest.raises(RunInterrupted, match="SIGTERM at step 3"):
        train(config(rendered, tmp_path / "b", epochs=2), progress=False)
    assert json.loads((tmp_path / "b" / "run" / "resume.json").read_text())["step"] == 3
    monkeypatch.undo()
    train(config(rendered, tmp_path / "b", epochs=2), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")
    steps = [line.split(",")[0] for line in log.read_text().splitlines()[1:]]
    assert "123456.5" not in log.read_text() and steps == sorted(steps, key=int)


def test_evaluate_refuses_mismatched_or_incomplete_folders(rendered, tmp_path):
    from e2e import evaluate

    train(config(rendered, tmp_path, epochs=0.5, val_every=100), progress=False)
    ck = str(tmp_path / "ck" / "e2e.safetensors")
    scenes = rendered / "scenes"
    for flags, problem in ((["--image-size", "24"], "image_size is 24, expected 16"),
                           (["--image-size", "16", "--cell", "0.3"], "cell is 0.3")):
        out = tmp_path / f"other{len(flags)}"
        assert render_dataset.main([str(scenes / "a.glb"), "--out", str(out), "--size", "8",
                                    "--maps-per-scene", "2", *flags]) == 0
        with pytest.raises(RenderedDataError, match=problem) as e:
            evaluate.run(evaluate_args(ck, out))
        assert str(out / "a") in str(e.value)
    broken = tmp_path / "broken"
    shutil.copytree(rendered / "r16", broken)
    (broken / "b" / "views_000.npz").unlink()
    with pytest.raises(RenderedDataError, match="no views") as e:
        evaluate.run(evaluate_args(ck, broken))
    assert str(broken / "b") in str(e.value)
    assert evaluate.main(["--checkpoint", ck, "--data", str(broken)]) == 2
    with pytest.raises(CheckpointError, match="not an end-to-end"):
        load_e2e(REPO / "checkpoints" / "spt_nav15")


def evaluate_args(checkpoint, data, **kw):
    import argparse

    base = dict(checkpoint=checkpoint, baseline=None, planner="spt", planner_checkpoint=None,
                data=[str(data)], scenes=None, json=None, max_maps=0, batch_size=64,
                bf16=False, device="cpu", threads=0, cache_gb=1.0, unseen=None, binary=None,
                keep_views=1.0, keep_seed=0)
    return argparse.Namespace(**{**base, **kw})


def test_evaluate_json_and_baselines(rendered, tmp_path):
    from e2e import evaluate
    from planners.metrics import action_accuracy

    out = tmp_path / "oracle.json"
    assert evaluate.main(["--baseline", "oracle", "--data", str(rendered / "r16"), "--json",
                          str(out)]) == 0
    res = json.loads(out.read_text())
    for k in ("map_accuracy", "plan_accuracy", "mse", "maps", "ms_per_map", "by_scene"):
        assert k in res
    assert res["map_accuracy"] == 1.0 and set(res["by_scene"]) == {"a", "b"}
    data = RenderedScenes(rendered / "r16")
    planner, _ = load_planner("spt", None)
    maps = np.concatenate([c["maps"] for c in data.crops])
    goals = np.concatenate([c["goals"] for c in data.crops])
    dist = np.concatenate([c["dist"] for c in data.crops])
    with torch.no_grad():
        pred = planner(torch.from_numpy(maps), torch.from_numpy(goals)).numpy()
    assert res["plan_accuracy"] == pytest.approx(action_accuracy(pred, dist, maps)[0])
    trivial = evaluate_scenes("trivial", planner, data)
    assert 0.5 < trivial["map_accuracy"] < 1.0  # walls in front of free cells are missed
    # on faced cells the trivial map says "free": right exactly where the true map is free
    faced_free = faced_total = faced_wall = 0
    for c in data.crops:
        seen = np.pad(c["maps"] == 0, ((0, 0), (1, 1), (1, 1)))
        m = c["maps"].shape[-1]
        faced = np.zeros(c["maps"].shape, bool)
        for dr, dc in ACTIONS:
            faced |= seen[:, 1 - dr: 1 - dr + m, 1 - dc: 1 - dc + m]
        faced_free += int((faced & (c["maps"] == 0)).sum())
        faced_total += int(faced.sum())
        faced_wall += int((faced & (c["maps"] == 1)).sum())
    assert trivial["map_accuracy_faced"] == pytest.approx(faced_free / faced_total)
    assert faced_wall > 0 and trivial["obstacle_recall_faced"] == 0.0
    assert trivial["false_obstacle_rate_faced"] == 0.0
    assert res["map_accuracy_faced"] == res["obstacle_recall_faced"] == 1.0
    assert res["false_obstacle_rate_faced"] == 0.0
    walls = NavMapper(16, unseen="obstacle")  # every view says "obstacle in front"
    with torch.no_grad():
        walls.head[-1].weight.zero_()
        walls.head[-1].bias.fill_(20.0)
    walls = evaluate_scenes(walls, planner, data)
    assert walls["obstacle_recall_faced"] == walls["false_obstacle_rate_faced"] == 1.0


@pytest.mark.slow
@pytest.mark.skipif(not (MESHES / "simple_room").is_dir(), reason="bundled test meshes not found")
def test_tiny_overfit_on_simple_room(tmp_path):
    """Two crops of simple_room at 32 px: the mapper learns their maps through the frozen
    SPT from action distances alone."""
    out = tmp_path / "room"
    # M = 15, the size the shipped SPT was trained at (it plans badly at other sizes)
    assert render_dataset.main([str(MESHES / "simple_room"), "--out", str(out), "--size", "15",
                                "--maps-per-scene", "2", "--image-size", "32", "--cell", "0.5",
                                "--seed", "3"]) == 0
    t0 = time.perf_counter()
    cfg = E2EConfig(data=[str(out)], val=str(out), out=str(tmp_path / "ck"),
                    run_dir=str(tmp_path / "run"), image_size=32, freeze=True, epochs=15,
                    crops_per_step=2, slack=100, lr=3e-4, warmup_steps=5, augment=[],
                    val_every=1000, save_every=1000, threads=2, seed=0, bf16=False)
    train(cfg, progress=False)
    mapper, planner, _ = load_e2e(tmp_path / "ck")
    res = evaluate_scenes(mapper, planner, RenderedScenes(out))
    # it takes about a minute on the 2-core machine (not asserted: a loaded machine is slower)
    print(f"tiny overfit: {time.perf_counter() - t0:.0f} s")
    trivial = evaluate_scenes("trivial", planner, RenderedScenes(out))
    # the trivial map (every faced cell free) is right on 0.90 of these cells; learning shows
    # as a better map and distances far closer to the true ones (mse 4 against 25 here)
    assert res["map_accuracy"] >= 0.9, (res, trivial)
    assert res["map_accuracy"] > trivial["map_accuracy"], (res, trivial)
    assert res["mse"] < 0.5 * trivial["mse"], (res, trivial)


def test_select_keeps_the_checkpoint_best_on_the_chosen_metric(rendered, tmp_path):
    import csv

    best = train(config(rendered, tmp_path, select="mse", val_every=1, epochs=1),
                 progress=False)
    with (tmp_path / "run" / "log.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["val_loss"]]
    assert len(rows) >= 3
    low = min(rows, key=lambda r: float(r["val_loss"]))
    assert best["step"] == int(low["step"])
    assert best["mse"] == pytest.approx(float(low["val_loss"]))
    _, _, info = load_e2e(tmp_path / "ck" / "e2e")
    assert info["validation"]["step"] == best["step"] and info["training"]["select"] == "mse"


@pytest.mark.parametrize("name", ["spt", "vin", "gppn"])
def test_shipped_navigation_mappers_were_chosen_on_validation_through_the_shipped_planner(name):
    """checkpoints/e2e_<planner>_nav15: trained through the frozen shipped planner (its weights
    inside, bit-identical), on no held-out scene, by the same recipe, chosen on validation
    above the trivial map by the same rule."""
    mapper, planner, info = load_e2e(REPO / "checkpoints" / f"e2e_{name}_nav15")
    shipped, pinfo = recorded_planner(info)  # the file it names, its SHA-256 checked
    assert info["planner"]["frozen"] and pinfo["model"] == name
    for k, v in shipped.state_dict().items():
        assert torch.equal(planner.state_dict()[k], v), k
    assert mapper.cfg.norm == "frozen" and mapper.cfg.binary and mapper.cfg.image_size in (64, 128)
    held_out = {"bookstore", "cafe"}
    assert not held_out & (set(info["data"]["scenes"]) | set(info["val_data"]["scenes"]))
    assert not held_out & set(info["init_trunk"]["scenes"])
    sel = info["selected_on"]
    ours, trivial = sel["validation_all_crops"], sel["trivial"]
    assert ours["maps"] == trivial["maps"] == info["val_data"]["maps"]
    assert ours["map_accuracy"] > trivial["map_accuracy"]
    assert all(ours["plan_accuracy"] >= o["plan_accuracy"] for o in sel["others"].values()
               if o["map_accuracy"] > trivial["map_accuracy"])  # the rule's candidates
    size = mapper.cfg.image_size
    images = torch.zeros(3, size, size, 3, dtype=torch.uint8)  # eval: one function, any batch
    torch.testing.assert_close(mapper.view_logits(images),
                               mapper.zero_logit().expand(3), atol=1e-5, rtol=1e-5)


@pytest.mark.slow
def test_torchrun_two_processes_split_the_crops(rendered, tmp_path):
    """Under torchrun each process takes its own crops and gradients are averaged: the run
    takes half the steps of one process over the same epochs and records its world size."""
    args = ["--planner", "spt", "--freeze", "--recipe", "none", "--data", str(rendered / "r16"),
            "--val", str(rendered / "r16"), "--image-size", "16", "--epochs", "1",
            "--crops-per-step", "2", "--slack", "3", "--warmup-steps", "1", "--save-every", "2",
            "--log-every", "1", "--val-every", "100", "--threads", "1", "--seed", "5",
            "--no-bf16"]
    runs = {}
    for procs in (1, 2):
        out = tmp_path / f"w{procs}"
        run_torchrun(procs, 29530 + procs, "e2e.train",
                     [*args, "--out", str(out / "ck"), "--run-dir", str(out / "run")],
                     OMP_NUM_THREADS="1")
        info = json.loads((out / "ck.json").read_text())
        steps = [int(r.split(",")[0]) for r in
                 (out / "run" / "log.csv").read_text().splitlines()[1:]]
        runs[procs] = (info, max(steps))
    assert runs[2][0]["world_size"] == 2 and runs[1][0]["world_size"] == 1
    assert runs[2][1] == -(-runs[1][1] // 2)  # 12 crops: 6 steps of 2, or 3 of 2 per process


def test_where_the_map_matters_is_where_exact_planning_on_the_trivial_map_steps_wrong():
    """A wall the trivial map misses (it faces navigable cells, so the trivial map calls it
    free): exact planning on the trivial map walks into it from the cells beside it, and
    only those cells (plus none elsewhere) are where a map can matter."""
    from e2e.nav.scoring import trivial_plan_correct
    from planners.exact import action_distances

    true_map = np.zeros((1, 5, 5), np.uint8)
    true_map[0, 2, 1:4] = 1  # a wall across the middle, open at both ends
    goals = np.array([[4, 2]])
    dist = action_distances(true_map, goals).astype(np.float32)
    faced = np.ones((1, 5, 5), bool)  # every cell is faced: the trivial map is all free
    ok = trivial_plan_correct(faced, goals, dist, true_map)
    wrong = (dist > 0) & ~ok
    # above the wall the straight way down is blocked: cells (1, 1..3) step wrong
    assert wrong[0, 1, 2] and not wrong[0, 3, 2] and not wrong[0, 4, 0]
    assert not wrong[0][true_map[0] == 1].any()  # wall cells are not counted
    # with the wall known to the trivial map (not faced), exact planning is right everywhere
    faced[0, 2, 1:4] = False
    assert trivial_plan_correct(faced, goals, dist, true_map)[dist > 0].all()


def test_evaluate_reports_plan_accuracy_where_the_map_matters(rendered):
    data = RenderedScenes(rendered / "r16")
    planner, _ = load_planner("spt", None)
    for mapper in ("trivial", "oracle"):
        res = evaluate_scenes(mapper, planner, data)
        assert 0 <= res["cells_where_map_matters"] <= res["cells"]
        for scene in res["by_scene"].values():
            assert "plan_accuracy_where_map_matters" in scene
        if res["cells_where_map_matters"]:
            assert 0 <= res["plan_accuracy_where_map_matters"] <= 1
    # the trivial map through SPT: the cells it steps wrong on are among those counted
    trivial = evaluate_scenes("trivial", planner, data)
    assert trivial["cells_where_map_matters"] == evaluate_scenes(
        "oracle", planner, data)["cells_where_map_matters"]  # a property of the crops


def test_each_unseen_rule_fills_the_cells_no_view_faces():
    from e2e.nav.mapper import unseen_value

    index = np.full((1, 4, 4), -1)
    index[0, 1, 1] = 0  # one cell with views: it faces its four neighbours
    faced = np.zeros((4, 4), bool)
    faced[[0, 2, 1, 1], [1, 1, 0, 2]] = True
    probs = torch.full((1, 4), 0.9)
    for rule, fill in (("obstacle", 1.0), ("free", 0.0)):
        out = crop_maps(probs, torch.tensor(0.3), torch.from_numpy(index),
                        torch.tensor([0]), unseen_value(rule))[0].numpy()
        np.testing.assert_allclose(out[faced], 0.9, rtol=1e-6)
        np.testing.assert_array_equal(out[~faced], fill)
    assert unseen_value("zero_view") is None
    with pytest.raises(ValueError, match="unknown unseen rule"):
        NavMapper(16, unseen="nothing")


def test_the_true_map_is_where_views_exist_until_views_are_taken_away(rendered, tmp_path):
    """The rendered crops have views at every navigable cell and nowhere else, so the map read
    off where views exist is the true map; with only half the cells' views given
    (``keep_views``) it is not, and every mapper sees fewer cells."""
    from e2e import evaluate
    from e2e.nav.scoring import drop_views, kept_cells

    data = RenderedScenes(rendered / "r16")
    for c in data.crops:  # the data's contract that makes the "views" map exact
        np.testing.assert_array_equal(c["maps"] == 0, c["cell_index"] >= 0)
    planner, _ = load_planner("spt", None)
    views = evaluate_scenes("views", planner, data)
    oracle = evaluate_scenes("oracle", planner, data)
    assert views["map_accuracy"] == 1.0 and views["plan_accuracy"] == oracle["plan_accuracy"]
    half = evaluate_scenes("views", planner, data, keep_views=0.5, keep_seed=3)
    assert half["map_accuracy"] < 1.0 and half["false_obstacle_rate_faced"] > 0
    assert half["obstacle_recall_faced"] == 1.0  # a cell without views is never navigable
    trivial = evaluate_scenes("trivial", planner, data)
    fewer = evaluate_scenes("trivial", planner, data, keep_views=0.5, keep_seed=3)
    assert fewer["counts"]["faced"] < trivial["counts"]["faced"]
    assert fewer["counts"]["maps"] == trivial["counts"]["maps"] == data.maps  # same crops
    again = evaluate_scenes("trivial", planner, data, keep_views=0.5, keep_seed=3)
    assert again["counts"] == fewer["counts"]  # seeded
    assert evaluate_scenes("trivial", planner, data, keep_views=0.5, keep_seed=4)["counts"] \
        != fewer["counts"]
    # per scene counts add up to the totals (so scenes scored apart can be pooled exactly)
    total = sum((Counter(r["counts"]) for r in fewer["by_scene"].values()), Counter())
    assert dict(total) == pytest.approx(fewer["counts"])
    # a cell is kept or not whatever the other cells asked for
    every = kept_cells("a", np.arange(200), 0.5)
    some = np.array([3, 17, 150, 199])
    np.testing.assert_array_equal(kept_cells("a", some, 0.5), every[some])
    assert 60 < every.sum() < 140 and kept_cells("a", some, 1.0).all()
    with pytest.raises(ValueError, match="fraction"):
        kept_cells("a", some, 0.0)
    cells, local = drop_views(np.array([5, 8, 9]), np.array([[0, -1], [2, 1]]),
                              np.array([True, False, True]))
    np.testing.assert_array_equal(cells, [5, 9])
    np.testing.assert_array_equal(local, [[0, -1], [1, -1]])
    out = tmp_path / "views.json"
    assert evaluate.main(["--baseline", "views", "--keep-views", "0.5", "--data",
                          str(rendered / "r16"), "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["keep_views"] == 0.5 and res["map_accuracy"] < 1.0


def test_a_share_of_views_outside_zero_to_one_is_an_error(rendered, capsys):
    from e2e import evaluate

    for bad in ("1.5", "0", "-0.5", "half"):
        with pytest.raises(SystemExit):
            evaluate.main(["--baseline", "trivial", "--keep-views", bad, "--data",
                           str(rendered / "r16")])
        assert "--keep-views" in capsys.readouterr().err
    planner, _ = load_planner("spt", None)
    with pytest.raises(ValueError, match=r"in \(0, 1\], got 1.5"):
        evaluate_scenes("trivial", planner, RenderedScenes(rendered / "r16"), keep_views=1.5)


def test_the_views_map_takes_the_unseen_rule_where_no_kept_view_faces(rendered):
    """With views taken away, the views map calls a cell without views an obstacle where a
    kept view faces it, and gives the unseen rule's value where none does."""
    data = RenderedScenes(rendered / "r16")
    planner, _ = load_planner("spt", None)
    rows = {rule: evaluate_scenes("views", planner, data, keep_views=0.5, keep_seed=3,
                                  unseen=rule) for rule in ("obstacle", "free")}
    assert rows["obstacle"]["counts"] == evaluate_scenes(
        "views", planner, data, keep_views=0.5, keep_seed=3)["counts"]  # the default
    ob, fr = rows["obstacle"]["counts"], rows["free"]["counts"]
    assert fr["faced"] == ob["faced"] and fr["faced_right"] == ob["faced_right"]  # faced alike
    assert fr["map_right"] != ob["map_right"]  # the unfaced cells differ


def test_partial_views_encode_every_view_once_and_score_as_the_direct_path(rendered):
    """``EncodedViews`` (every used view encoded once per scene) gives the direct path's
    numbers with all views kept, and evaluate_scenes goes through it with views taken away."""
    from e2e.nav.scoring import EncodedViews

    data = RenderedScenes(rendered / "r16", image_size=16)
    mapper = NavMapper(16, unseen="obstacle").eval()
    planner, _ = load_planner("spt", None)
    direct = evaluate_scenes(mapper, planner, data)
    probs = EncodedViews(mapper, data)
    assert evaluate_scenes(mapper, planner, data, view_probs=probs)["counts"] == direct["counts"]
    assert len(probs.cache) == len(data)
    for p in (0.25, 0.5):
        for rule in ("obstacle", "free"):
            a = evaluate_scenes(mapper, planner, data, keep_views=p, keep_seed=1, unseen=rule)
            b = evaluate_scenes(mapper, planner, data, keep_views=p, keep_seed=1, unseen=rule,
                                view_probs=probs)
            assert a["counts"] == b["counts"]
    with pytest.raises(ValueError, match="cells its crops do not use"):
        probs(0, np.array([10**6]))


def tiny_mapper(rendered, tmp_path) -> tuple[str, str]:
    """A one-epoch mapper checkpoint on the fixture, and its validation folder."""
    train(config(rendered, tmp_path, epochs=1), progress=False)
    return str(tmp_path / "ck" / "e2e"), str(rendered / "r16")


def test_the_unseen_rule_chosen_on_validation_is_recorded_and_followed(rendered, tmp_path,
                                                                       capsys):
    from e2e import evaluate

    ck, val = tiny_mapper(rendered, tmp_path)
    assert evaluate.main(["--checkpoint", ck, "--data", val, "--choose-unseen", "1"]) == 2
    assert "in (0, 1)" in capsys.readouterr().err
    assert evaluate.main(["--checkpoint", ck, "--data", val, "--choose-unseen", "0.25", "0.5",
                          "--keep-seed", "4"]) == 0
    info = json.loads((tmp_path / "ck" / "e2e.json").read_text())
    choice = info["unseen_choice"]
    assert set(choice["chosen"]) == {"0.25", "0.5"} and choice["keep_seed"] == 4
    for key, rule in choice["chosen"].items():
        scores = choice["scores"][key]
        assert set(scores) == {"zero_view", "obstacle", "free"}
        assert scores[rule]["plan_accuracy"] == max(r["plan_accuracy"] for r in scores.values())
        assert rule == evaluate.unseen_choice(scores, info["mapper"]["unseen"])
        out = tmp_path / f"p{key}.json"  # no --unseen: the recorded rule, the recorded score
        assert evaluate.main(["--checkpoint", ck, "--data", val, "--keep-views", key,
                              "--keep-seed", "4", "--json", str(out)]) == 0
        res = json.loads(out.read_text())
        assert res["unseen_rule"]["rule"] == rule and "chosen on validation" in \
            res["unseen_rule"]["from"]
        assert res["plan_accuracy"] == pytest.approx(scores[rule]["plan_accuracy"], abs=1e-12)
    out = tmp_path / "p075.json"  # a share with no choice: the trained rule, said so
    assert evaluate.main(["--checkpoint", ck, "--data", val, "--keep-views", "0.75",
                          "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["unseen_rule"]["rule"] == info["mapper"]["unseen"]
    assert "no rule recorded for P = 0.75" in res["unseen_rule"]["from"]
    # a tie keeps the trained rule, whatever the order
    tie = {r: {"plan_accuracy": 0.5} for r in ("zero_view", "obstacle", "free")}
    assert evaluate.unseen_choice(tie, "free") == "free"


def test_bf16_is_measured_once_and_a_resumed_run_keeps_the_precision_it_started_with(
        rendered, tmp_path, monkeypatch):
    import e2e.train as train_module
    from planners import precision

    monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu": True)
    asked = []

    def measured(requested, mapper, device, answer=True):
        asked.append(answer)
        return answer

    monkeypatch.setattr(train_module, "mapper_bf16", measured)
    cut = config(rendered, tmp_path, epochs=2, bf16=True, max_minutes=1e-9)
    train(cut, progress=False)  # stops after its first step, bf16 chosen by the measurement
    assert asked == [True] and json.loads((tmp_path / "run" / "config.json").read_text())["bf16"]
    monkeypatch.setattr(train_module, "mapper_bf16",
                        lambda *a: measured(*a, answer=False))  # another day: bf16 slower
    train(config(rendered, tmp_path, epochs=2, bf16=True), progress=False)
    assert asked == [True]  # not measured again: the resumed run stays in bf16
    assert json.loads((tmp_path / "run" / "config.json").read_text())["bf16"] is True
    fresh = tmp_path / "fresh"
    train(config(rendered, fresh, epochs=0.5, bf16=True, val_every=100), progress=False)
    assert asked == [True, False]  # a new run is measured and goes fp32
    assert json.loads((fresh / "run" / "config.json").read_text())["bf16"] is False


def test_partial_view_benchmark_scores_every_row_once_and_as_evaluate_does(rendered, tmp_path,
                                                                         capsys):
    from e2e import evaluate, partial_views

    ck, val = tiny_mapper(rendered, tmp_path)
    assert evaluate.main(["--checkpoint", ck, "--data", val, "--choose-unseen", "0.5"]) == 0
    page = tmp_path / "page.md"
    page.write_text("<!-- partial_r16_s2:start -->\n<!-- partial_r16_s2:end -->\n"
                    "<!-- partial_r16_s2_scenes:start -->\n<!-- partial_r16_s2_scenes:end -->\n"
                    "<!-- partial_r16_s2_target:start -->\n<!-- partial_r16_s2_target:end -->\n")
    argv = ["--data", val, "--out", str(tmp_path / "res"), "--keep", "1", "0.5",
            "--keep-seed", "2", "--mappers", ck, "--depth-checkpoint", "", "--no-bf16",
            "--readme", str(page)]
    assert partial_views.main(argv) == 0
    out = tmp_path / "res" / "r16_s2"
    names = sorted(f.name for f in out.glob("*.json"))
    info = json.loads((tmp_path / "ck" / "e2e.json").read_text())
    chosen = info["unseen_choice"]["chosen"]  # P = 1: the trained rule
    rules = {"p1": {"obstacle", "free", info["mapper"]["unseen"]},
             "p05": {"obstacle", "free", chosen["0.5"]}}
    assert names == sorted([f"{r}_{p}_{u}.json" for r in ("trivial", "views")
                            for p in ("p1", "p05") for u in ("obstacle", "free")]
                           + ["oracle_p1.json", "oracle_p05.json"]
                           + [f"e2e_{p}_{u}.json" for p, us in rules.items() for u in us])
    stamps = {f: f.stat().st_mtime_ns for f in out.glob("*.json")}
    capsys.readouterr()
    assert partial_views.main(argv) == 0  # a rerun scores nothing again
    assert {f: f.stat().st_mtime_ns for f in out.glob("*.json")} == stamps
    text = capsys.readouterr().out
    assert "P = 1 (the paper) | P = 0.5 |" in text and "E2E" not in text
    # the mapper row is what e2e.evaluate gives with the same share, seed and recorded rule
    res = json.loads((out / f"e2e_p05_{chosen['0.5']}.json").read_text())
    direct = tmp_path / "direct.json"
    assert evaluate.main(["--checkpoint", ck, "--data", val, "--keep-views", "0.5",
                          "--keep-seed", "2", "--json", str(direct)]) == 0
    d = json.loads(direct.read_text())
    assert res["counts"] == d["counts"] and res["unseen_rule"]["rule"] == \
        d["unseen_rule"]["rule"] == chosen["0.5"] and res["unseen_rule"]["chosen"]
    other = [u for u in rules["p05"] if u != chosen["0.5"]]
    assert not any(json.loads((out / f"e2e_p05_{u}.json").read_text())["unseen_rule"]["chosen"]
                   for u in other)
    # with all views the views map is the true map, and the tables went into the page
    views = json.loads((out / "views_p1_obstacle.json").read_text())
    assert views["map_accuracy"] == 1.0
    written = page.read_text()
    assert written.count("| True map + SPT |") == 1 and "| P = 0.5: map / plan (%) | a | b |" \
        in written and written.count("| **scenes above both** | ") == 1
    assert partial_views.main(["--data", val, "--keep", "1.5"]) == 2
    assert "(0, 1]" in capsys.readouterr().err


def test_the_target_table_counts_scenes_strictly_above_the_best_no_learning_row():
    """target_table: per scene, the mapper's plan against the best of the trivial, views and
    Classical rows (any rule; not the rendered-depth bound) and its map against the trivial
    map under its own rule, both strictly; mappers through another planner are left out."""
    from e2e.partial_views import target_table

    def res(plan: dict, map_: dict, **kw) -> dict:
        return {"plan_accuracy": plan["pooled"], "map_accuracy": map_["pooled"],
                "by_scene": {s: {"plan_accuracy": plan[s], "map_accuracy": map_[s]}
                             for s in ("a", "b")}, **kw}

    spt = {"model": "spt", "sha256": "x"}
    found = {
        ("trivial", "0.5", "free"): res({"pooled": .90, "a": .90, "b": .95},
                                        {"pooled": .80, "a": .80, "b": .70}, planner=spt),
        ("views", "0.5", "obstacle"): res({"pooled": .50, "a": .50, "b": .50},
                                          {"pooled": .90, "a": .90, "b": .90}, planner=spt),
        ("classical", "0.5", "free"): res({"pooled": .91, "a": .92, "b": .90},
                                          {"pooled": .85, "a": .85, "b": .85},
                                          planner="exact BFS"),
        ("classical_rendered", "0.5", "free"): res({"pooled": .99, "a": .99, "b": .99},
                                                   {"pooled": .99, "a": .99, "b": .99},
                                                   planner="exact BFS"),
        ("m", "0.5", "free"): res({"pooled": .94, "a": .93, "b": .95},
                                  {"pooled": .81, "a": .85, "b": .75}, checkpoint="m",
                                  planner=spt, unseen_rule={"rule": "free", "chosen": True}),
        ("g", "0.5", "free"): res({"pooled": .99, "a": .99, "b": .99},
                                  {"pooled": .99, "a": .99, "b": .99}, checkpoint="g",
                                  planner={"model": "gppn", "sha256": "y"},
                                  unseen_rule={"rule": "free", "chosen": True}),
    }
    text = target_table(found)
    assert "| a | 93.00 | 92.00 (classical, unseen free) | 85.00 | 80.00 | yes |" in text
    assert "| b | 95.00 | 95.00 (trivial, unseen free) | 75.00 | 70.00 | no |" in text  # a tie
    assert "| **pooled** | 94.00 | 91.00 (classical, unseen free) | 81.00 | 80.00 | yes |" \
        in text and "| **scenes above both** | 1 of 2 |" in text
    assert "g (unseen" not in text and "99.00" not in text  # GPPN's planner; the bound
    assert target_table({}) == ""


def test_training_with_partial_views_drops_views_per_crop_and_validates_partially(rendered,
                                                                                  tmp_path):
    from e2e.train import drop_crop_views, group_batch

    local = np.array([[[0, 1], [2, -1]], [[1, 2], [-1, 0]]])
    rng = np.random.default_rng(0)
    out = drop_crop_views(np.repeat(local, 200, 0), 3, 0.5, 0.5, rng)
    assert ((out == -1) | (out == np.repeat(local, 200, 0))).all()  # kept or dropped, never moved
    kept = (out >= 0).sum() / (np.repeat(local, 200, 0) >= 0).sum()
    assert 0.45 < kept < 0.55
    assert (drop_crop_views(local, 3, 1.0, 1.0, rng) == local).all()
    # a cell two crops use is kept or not in each of them apart
    both = drop_crop_views(np.repeat(local[:1], 400, 0), 3, 0.5, 0.5, rng)
    assert 0 < (both[:, 0, 0] >= 0).mean() < 1
    # the images of a step do not depend on dropping; the index does
    data = RenderedScenes(rendered / "r16")
    pick = np.arange(4)
    plain = group_batch(data, 0, pick, config(rendered, tmp_path), np.random.default_rng(3))
    part = group_batch(data, 0, pick, config(rendered, tmp_path, keep_views_min=0.3,
                                             keep_views_max=0.6), np.random.default_rng(3))
    assert torch.equal(plain["images"], part["images"])
    assert ((part["local"] == plain["local"]) | (part["local"] == -1)).all()
    assert (part["local"] >= 0).sum() < (plain["local"] >= 0).sum()
    train(config(rendered, tmp_path, epochs=1, keep_views_min=0.3, keep_views_max=0.6,
                 val_keep_views=0.5, val_unseen="free"), progress=False)
    info = json.loads((tmp_path / "ck" / "e2e.json").read_text())
    assert info["training"]["keep_views_min"] == 0.3 and info["training"]["val_keep_views"] == 0.5
    mapper, planner, _ = load_e2e(tmp_path / "ck" / "e2e")
    again = evaluate_scenes(mapper, planner, data, keep_views=0.5, unseen="free")
    assert again["plan_accuracy"] == pytest.approx(info["validation"]["plan_accuracy"], abs=1e-9)
    with pytest.raises(ValueError, match="0 < min <= max <= 1"):
        train(config(rendered, tmp_path, keep_views_min=0.8, keep_views_max=0.5), progress=False)


def test_train_unseen_full_fills_the_dropped_views_holes_with_the_mappers_own_map(rendered,
                                                                                  tmp_path):
    """--train-unseen full: the cells no kept view faces take the map drawn from every view
    (no gradient); the cells kept views face keep the partial map and its gradient."""
    from e2e.train import training_maps

    data = RenderedScenes(rendered / "r16")
    cfg = config(rendered, tmp_path, keep_views_min=0.3, keep_views_max=0.3,
                 train_unseen="full")
    batch = group_batch(data, 0, np.arange(6), cfg, np.random.default_rng(3))
    mapper = NavMapper(16, "group", unseen="free", reach=2)
    torch.manual_seed(0)
    n = int(batch["local_full"].max()) + 1
    probs = torch.rand(n, 4, 2).requires_grad_(True)
    zero = torch.tensor(0.5)
    args = (batch["local"], batch["local_full"], batch["rotation"], mapper.cfg)
    maps = training_maps(probs, zero, *args, "full")
    plain = training_maps(probs, zero, *args, "")
    whole = crop_maps(probs, zero, batch["local_full"], batch["rotation"], 1.0)
    seen = faced_cells(batch["local"], 2)
    assert seen.any() and (~seen).any()
    assert torch.equal(maps[seen], plain[seen])
    assert torch.equal(maps[~seen], whole[~seen].detach())
    assert (plain[~seen] == 0).all() and (maps[~seen] > 0).any()  # free rule vs the fill
    fill, = torch.autograd.grad(maps[~seen].sum(), probs, retain_graph=True,
                                allow_unused=True, materialize_grads=True)
    assert (fill == 0).all()  # the fill carries no gradient
    kept, = torch.autograd.grad(maps[seen].sum(), probs)
    assert kept.abs().sum() > 0  # the kept views' cells do
    planner, _ = load_planner("spt", None)  # and a training step goes through it
    planner.eval().requires_grad_(False)
    batch["flip_gen"] = torch.Generator().manual_seed(0)
    loss, _ = step_gradients(mapper.train(), planner, batch, cfg, torch.device("cpu"))
    assert np.isfinite(loss) and any(p.grad is not None and p.grad.abs().sum() > 0
                                     for p in mapper.parameters())
    with pytest.raises(ValueError, match="--train-unseen"):
        train(config(rendered, tmp_path, train_unseen="truth"), progress=False)


def test_a_view_of_longer_reach_tells_the_cells_ahead_the_nearest_view_winning():
    """reach R: the view's d-th output lands on the cell d ahead of it (every rotation); a
    cell takes it only where no nearer kept view faces it, and the unseen rule beyond R."""
    m, down = 6, ACTIONS.index((1, 0))
    index = np.full((m, m), -1)
    index[0, 2] = 0  # one cell with views, looking down column 2 (and left, right, up)
    probs = torch.full((1, 4, 3), 0.3)
    probs[0, down] = torch.tensor([0.2, 0.9, 0.6])
    expected = np.zeros((m, m))
    expected[1:4, 2] = (0.2, 0.9, 0.6)
    expected[0, [1, 0]] = 0.3  # to the left: 1 and 2 ahead (the view to the right likewise)
    expected[0, [3, 4, 5]] = 0.3
    for rot in range(4):
        out = crop_maps(probs, torch.tensor(0.5), torch.from_numpy(
            np.rot90(index, rot).copy())[None], torch.tensor([rot]), unseen=0.0)[0].numpy()
        np.testing.assert_allclose(out, np.rot90(expected, rot), rtol=1e-6)
    # a second cell with views right below the first: its own views win where they face
    index[2, 2] = 1
    probs = torch.cat([probs, torch.full((1, 4, 3), 0.05)])
    out = crop_maps(probs, torch.tensor(0.5), torch.from_numpy(index)[None], torch.tensor([0]),
                    unseen=1.0)[0].numpy()
    assert out[1, 2] == pytest.approx(0.2)  # both face it from one cell away: the max
    assert out[3, 2] == pytest.approx(0.05)  # the near view (1 away) beats the far one (3)
    assert out[5, 2] == pytest.approx(0.05) and out[5, 0] == 1.0  # (5, 0): nobody looks
    # reach 1 is the paper's head: the same maps as before, and its record has no reach
    one = torch.rand(2, 4)
    torch.testing.assert_close(
        crop_maps(one[..., None].expand(2, 4, 1).reshape(2, 4), torch.tensor(0.5),
                  torch.from_numpy(index)[None], torch.tensor([0]), unseen=0.0),
        crop_maps(one, torch.tensor(0.5), torch.from_numpy(index)[None], torch.tensor([0]),
                  unseen=0.0))
    assert "reach" not in NavMapper(16).config and NavMapper(16, unseen="free", reach=3
                                                             ).config["reach"] == 3
    with pytest.raises(ValueError, match="a rule for the cells no view faces"):
        crop_maps(probs, torch.tensor(0.5), torch.from_numpy(index)[None], torch.tensor([0]))
    with pytest.raises(ValueError, match="unseen 'obstacle' or 'free'"):
        NavMapper(16, reach=2)


def test_a_mapper_of_longer_reach_trains_from_one_of_reach_one(rendered, tmp_path):
    """--init from a reach-1 mapper: the cell in front keeps the view's output and the farther
    ones start at --init-logit, so that with the unseen cells free the maps start as the old
    mapper's; the run trains, and its checkpoint loads with its reach."""
    # GroupNorm: no running statistics, so lr 0 leaves every tensor as it started
    train(config(rendered, tmp_path / "a", epochs=1, unseen="free", norm="group",
                 eval_binary=True), progress=False)
    start, _, _ = load_e2e(tmp_path / "a" / "ck" / "e2e")
    cfg = config(rendered, tmp_path / "b", epochs=1, unseen="free", norm="group", reach=3,
                 lr=0.0, init_logit=-3.0, eval_binary=True,
                 logit_penalty=0.0, keep_views_min=0.5, keep_views_max=0.5,
                 init=str(tmp_path / "a" / "ck" / "e2e"))
    train(cfg, progress=False)
    wide, planner, info = load_e2e(tmp_path / "b" / "ck" / "e2e")
    assert wide.cfg.reach == 3 and info["init"]["path"] == cfg.init
    images = torch.randint(0, 256, (5, 16, 16, 3), dtype=torch.uint8)
    with torch.no_grad():
        a, b = start.eval().view_logits(images), wide.eval().view_logits(images)
    assert b.shape == (5, 3)
    torch.testing.assert_close(b[:, 0], a)  # lr 0: the weights it started from
    torch.testing.assert_close(b[:, 1:], torch.full((5, 2), -3.0))
    data = RenderedScenes(rendered / "r16")
    old, new = (evaluate_scenes(m, planner, data, keep_views=0.5, unseen="free")  # binary maps
                for m in (start, wide))
    assert new["plan_accuracy"] == old["plan_accuracy"] and new["maps"] == old["maps"]
    # the reverse (a longer reach into reach 1) would lose outputs: refused
    with pytest.raises(CheckpointError, match="mapper settings"):
        train(config(rendered, tmp_path / "c", epochs=1, unseen="free", norm="group",
                     init=str(tmp_path / "b" / "ck" / "e2e")), progress=False)

"""End-to-end manipulation (e2e.arm.mapper): the workspace -> configuration-space mapper, sparse and
noisy supervision, training through a frozen planner without the true configuration space,
resume, evaluation."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from conftest import REPO, assert_same_resume, is_commit

from e2e import evaluate, report
from e2e.arm.mapper import (
    ArmData,
    ArmMapper,
    PolarPool,
    PolarResample,
    PolarWindows,
    edge_cells,
    evaluate_arm,
    geometric_maps,
    map_rng,
    shortest_path,
    sparse_mask,
    sparse_paths,
    supervision,
)
from e2e.model import load_e2e, load_planner
from e2e.train import ArmTask, E2EConfig, train
from fileio import sha256
from planners.checkpoints import CheckpointError
from planners.datasets import DatasetError, DatasetSpec, generate, save_dataset
from planners.domains.manip import (
    arm_joints,
    configuration_space,
    random_circles,
    rotate_circles,
    workspace_image,
)
from planners.exact import action_distances
from planners.grid import ACTIONS

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def arm_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("arm")
    for name, count, seed, p in (("train", 8, 1, 90), ("val", 4, 2, 90), ("p60", 4, 3, 60)):
        spec = DatasetSpec(domain="manip", size=18, count=count, seed=seed, workspace_size=p)
        save_dataset(root / f"{name}.npz", generate(spec, progress=False))
    return root


def config(root, tmp_path, **kw) -> E2EConfig:
    base = dict(data=[str(root / "train.npz")], val=str(root / "val.npz"),
                out=str(tmp_path / "ck" / "arm"), run_dir=str(tmp_path / "run"), freeze=True,
                epochs=1, batch_size=4, warmup_steps=1, save_every=1, log_every=1,
                val_every=2, threads=1, seed=3, bf16=False)
    return E2EConfig(**{**base, **kw})


@pytest.mark.parametrize("encoder", ["grid", "polar"])
def test_mapper_shapes_and_a_workspace_of_the_wrong_size(encoder):
    for p, m in ((90, 18), (60, 12)):
        mapper = ArmMapper(p, m, layers=1, encoder=encoder)
        out = mapper(torch.randint(0, 2, (3, p, p), dtype=torch.uint8))
        assert out.shape == (3, m, m) and 0 <= out.min() and out.max() <= 1
    with pytest.raises(ValueError, match="60x60"):
        ArmMapper(60, 12, layers=1)(torch.zeros(1, 90, 90))
    with pytest.raises(ValueError, match="smaller"):
        ArmMapper(10, 18)


def test_polar_tokens_turn_with_the_workspace():
    """Turning the workspace by 2 pi k / M about the base rolls the polar tokens' rows by k
    (up to the image's rasterisation), and a circle on the ray at theta1 = 2 pi i / M lands in
    token row i at its radius."""
    m, p = 18, 90
    pool = torch.nn.Sequential(PolarResample(m), PolarPool())
    rng = np.random.default_rng(4)
    circles = random_circles(rng, 6, 1, 5)
    before = pool(torch.from_numpy(workspace_image(circles, p)).float()[:, None])
    for k in (1, 5, 9):
        turned = workspace_image(rotate_circles(circles, k, m), p)
        after = pool(torch.from_numpy(turned).float()[:, None])
        err = [(after - torch.roll(before, j, 2)).abs().mean() for j in (k - 1, k, k + 1)]
        assert err[1] < 0.05 * before.mean() and err[1] < 0.2 * min(err[0], err[2])
    for i in (0, 4, 13):
        angle = 2 * np.pi * i / m
        one = np.array([[[0.5 + 0.3 * np.cos(angle), 0.5 + 0.3 * np.sin(angle), 0.06]]])
        tokens = pool(torch.from_numpy(workspace_image(one, p)).float()[:, None])[0, 0]
        rows = torch.nonzero(tokens.amax(1) > 0.99).flatten().tolist()
        assert rows == [i]
        cols = torch.nonzero(tokens[i] > 0.99).flatten()
        radii = (cols + 0.5) / m * 0.5  # each token column spans 0.5 / m of radius
        assert radii.min() < 0.3 < radii.max() + 0.5 / m and radii.max() - radii.min() <= 0.15


@pytest.mark.parametrize("encoder, fine", [("grid", False), ("polar", False), ("polar", True)])
def test_views_average_over_exact_symmetries_of_the_workspace(arm_sets, encoder, fine):
    """With turns and mirror the prediction is the average over those symmetries: mirroring
    the image (rows reversed) mirrors it exactly, as (i, j) -> (-i, -j), and the half turn
    (rows and columns reversed) rolls its rows by M / 2; the polar encoder's token roll is the
    turned image's own tokens, with its fine windows too."""
    torch.manual_seed(0)
    m = 18
    ws = ArmData(arm_sets / "val.npz").workspace.float()
    mapper = ArmMapper(90, m, layers=1, encoder=encoder, fine=fine).eval()
    if fine:  # zero at initialisation: give the windows weights to move
        torch.nn.init.normal_(mapper.fine.linear.weight, std=0.05)
    neg = (-torch.arange(m)) % m
    with torch.no_grad():
        plain = mapper(ws)
        assert torch.equal(plain, torch.sigmoid(mapper.logits(ws)))
        mapper.cfg.turns, mapper.cfg.mirror = (2 if encoder == "grid" else m), True
        assert len(mapper.views()) == 2 * mapper.cfg.turns
        avg = mapper(ws)
        assert not torch.allclose(avg, plain, atol=1e-3)
        assert torch.allclose(mapper(ws.flip(-2)), avg[:, neg][:, :, neg], atol=1e-6)
        half = mapper(ws.flip(-2, -1))
        assert torch.allclose(half, avg.roll(m // 2, 1), atol=1e-6 if encoder == "grid" else 1e-4)
        if encoder == "polar":  # the token roll is the turned image's
            rolled = mapper.symmetry_logits(ws, m // 2, False)
            turned = mapper.logits(ws.flip(-2, -1)).roll(-(m // 2), 1)
            assert torch.allclose(rolled, turned, atol=1e-4)
            # and any turn: read through a workspace turned back by k, turned k by the view, it
            # is the original's prediction moved back by k (up to the rasterisation)
            circles, k = random_circles(np.random.default_rng(5), 4, 1, 5), 5
            back = torch.from_numpy(workspace_image(rotate_circles(circles, m - k, m), 90))
            base = mapper.logits(torch.from_numpy(workspace_image(circles, 90)).float())
            view = mapper.symmetry_logits(back.float(), k, False)
            right, wrong = ((view - base.roll(j, 1)).abs().mean() for j in (-k, k))
            assert right < 0.05 * wrong
    for turns, allowed in ((3, "1, 2") if encoder == "grid" else (4, "1, 2, 3, 6, 9, 18"),):
        with pytest.raises(ValueError, match=allowed):
            ArmMapper(90, m, layers=1, encoder=encoder, turns=turns)


def test_fine_windows_start_as_the_plain_mapper_and_read_inside_the_pooling_window():
    """Zero at initialisation, the windows leave a mapper's prediction unchanged; with
    weights they tell apart two feature maps the max-pool cannot (one feature moved inside
    its window); only the polar encoder has them."""
    torch.manual_seed(0)
    plain = ArmMapper(90, 18, layers=1, encoder="polar").eval()
    fine = ArmMapper(90, 18, layers=1, encoder="polar", fine=True).eval()
    missing, unexpected = fine.load_state_dict(plain.state_dict(), strict=False)
    assert sorted(missing) == ["fine.linear.bias", "fine.linear.weight"] and not unexpected
    ws = torch.from_numpy(workspace_image(random_circles(np.random.default_rng(6), 4, 1, 5),
                                          90)).float()
    with torch.no_grad():
        assert torch.equal(fine(ws), plain(ws))
    # one feature at two places inside token (3, 7)'s window: the pool sees one value, the
    # windows two (5 angles centred on row 3: samples 13-17; 2 radii: samples 14-15)
    x = torch.zeros(2, 32, 90, 36)
    x[0, 5, 13, 14] = x[1, 5, 17, 15] = 1.0
    pooled = PolarPool()(x)
    assert torch.equal(pooled[0], pooled[1]) and pooled[0, 5, 3, 7] == 1
    windows = PolarWindows(32, 64)
    assert not windows(x).any()
    torch.nn.init.normal_(windows.linear.weight)
    out = windows(x)
    assert (out[0, :, 3, 7] - out[1, :, 3, 7]).abs().max() > 0.1
    assert not out[:, :, [2, 4]].any() and not out[:, :, :, [6, 8]].any()  # that token only
    with pytest.raises(ValueError, match="polar"):
        ArmMapper(90, 18, layers=1, encoder="grid", fine=True)


def link_margin(circles, m):
    """(n, M, M): the least over circles of (distance from the centre to a link) - radius."""
    base, elbow, tip = arm_joints(m)

    def seg(p, a, b):
        t = np.clip(((p - a) * (b - a)).sum(-1) / ((b - a) ** 2).sum(-1), 0, 1)
        return np.linalg.norm(p - (a + t[..., None] * (b - a)), axis=-1)

    c = circles.astype(np.float64)[:, :, None, None, :]  # (n, k, 1, 1, 3)
    d = np.minimum(seg(c[..., :2], base, elbow), seg(c[..., :2], elbow, tip)) - c[..., 2]
    return np.nanmin(d, 1)


def test_geometric_baseline_is_exact_but_for_edges_under_a_pixel(arm_sets, tmp_path):
    """The classical reference reads the links' pixels: wherever a link clears every circle,
    or crosses one, by more than 1.5 pixels it agrees with the exact configuration space."""
    m, p = 18, 90
    circles = random_circles(np.random.default_rng(7), 40, 1, 5)
    true = configuration_space(circles, m)
    pred = geometric_maps(torch.from_numpy(workspace_image(circles, p)), m).numpy()
    clear = np.abs(link_margin(circles, m)) > 1.5 / p
    assert clear.mean() > 0.9 and true[clear].mean() > 0.1  # both kinds of cell are tested
    assert np.array_equal(pred[clear], true[clear])
    assert (pred == true).mean() > 0.98
    out = tmp_path / "g.json"
    assert evaluate.main(["--baseline", "geometric", "--data", str(arm_sets / "val.npz"),
                          "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["baseline"] == "geometric" and res["map_accuracy"] > 0.95
    results = tmp_path / "results"  # the report's row for it
    results.mkdir()
    (results / "geometric_spt_test.json").write_text(json.dumps(res))
    row = next(line for line in report.arm_table(results).splitlines() if "classical" in line)
    assert row.startswith("| classical") and "+ SPT" in row and (
        f"{100 * res['map_accuracy']:.2f} / {100 * res['plan_accuracy']:.2f}" in row)


def test_edge_cells_and_the_error_figure(arm_sets, tmp_path):
    """A configuration is on an edge when an 8-neighbour, around the torus, is of the other
    class; the error figure's rates are the evaluation's."""
    one = np.zeros((1, 6, 6), np.uint8)
    one[0, 0, 0] = 1  # a corner cell: its neighbours wrap to the far rows and columns
    edge = edge_cells(one)[0]
    assert edge.sum() == 9 and edge[0, 0] and edge[5, 5] and edge[1, 5] and not edge[2, 2]
    assert not edge_cells(np.ones((1, 6, 6), np.uint8)).any()
    png = tmp_path / "errors.png"
    assert report.main(["--arm-errors", str(REPO / "checkpoints" / "e2e_spt_manip18_polar"),
                        str(arm_sets / "val.npz"), str(png)]) == 0
    assert png.stat().st_size > 10_000
    stats = report.arm_errors(REPO / "checkpoints" / "e2e_spt_manip18_polar",
                              arm_sets / "val.npz", png, maps=2)
    res = evaluate_arm("geometric", load_planner("spt", None, torus=True)[0],
                       ArmData(arm_sets / "val.npz"))
    geo = stats["geometric"]
    assert geo["wrong"] == pytest.approx(1 - res["map_accuracy"])
    assert geo["wrong"] == pytest.approx(geo["missed"] + geo["false"])
    assert all(0 <= v["on_edges"] <= 1 for v in stats.values())


def torus_neighbours(a, b, m):
    return any(((a[0] + dr) % m, (a[1] + dc) % m) == tuple(b) for dr, dc in ACTIONS)


def test_sparse_mask_is_exactly_five_shortest_paths_to_the_goal(arm_sets):
    data = ArmData(arm_sets / "train.npz")
    m = data.size
    for i in range(len(data)):
        dist = data.dist[i].numpy()
        goal = tuple(data.goals[i].tolist())
        paths = sparse_paths(dist, map_rng(7, i, 1))
        assert len(paths) == 5
        union = np.zeros((m, m), bool)
        union[goal] = True
        for path in paths:
            assert dist[path[0]] > 0 and tuple(path[-1]) == goal
            assert len(path) == dist[path[0]] + 1  # shortest
            for a, b in zip(path, path[1:], strict=False):
                assert torus_neighbours(a, b, m) and dist[b] == dist[a] - 1
                assert data.maps[i][b] == 0  # the path stays in free space
            for cell in path:
                union[cell] = True
        np.testing.assert_array_equal(sparse_mask(dist, data.goals[i].numpy(),
                                                  map_rng(7, i, 1)), union)
    # wrap-around: on an empty torus the corner is two steps from the goal at the origin
    dist = action_distances(np.zeros((m, m), np.uint8), (0, 0), torus=True)
    rng = np.random.default_rng(0)
    seen = {tuple(shortest_path(dist, (m - 1, m - 1), rng.random((m * m, 4))))
            for _ in range(20)}
    assert seen == {((m - 1, m - 1), (0, m - 1), (0, 0)), ((m - 1, m - 1), (m - 1, 0), (0, 0))}


def test_supervision_comes_from_seed_and_map_index_only(arm_sets):
    data = ArmData(arm_sets / "train.npz")
    idx = torch.tensor([5, 2, 7])
    target, mask = supervision("noisy-sparse", data.dist[idx], data.goals[idx], idx, seed=4)
    for b, i in enumerate(idx.tolist()):  # alone, in another batch: the same
        t1, m1 = supervision("noisy-sparse", data.dist[i: i + 1], data.goals[i: i + 1],
                             torch.tensor([i]), seed=4)
        assert torch.equal(t1[0], target[b]) and torch.equal(m1[0], mask[b])
    other, _ = supervision("noisy-sparse", data.dist[idx], data.goals[idx], idx, seed=5)
    assert not torch.equal(other, target)
    noise = supervision("noisy", data.dist, data.goals, torch.arange(len(data)), seed=4)[0] \
        - data.dist
    assert abs(float(noise.mean())) < 0.05 and abs(float(noise.std()) - 1.0) < 0.05
    # the -1 targets (colliding, unreachable) are noisy too; sparse never supervises them
    assert float(noise[data.dist < 0].abs().min()) > 0
    assert float(data.dist[idx][mask > 0].min()) >= 0 and float(mask.mean()) < 0.5
    dense_t, dense_m = supervision("dense", data.dist[idx], data.goals[idx], idx, seed=4)
    assert torch.equal(dense_t, data.dist[idx]) and bool((dense_m == 1).all())
    # the batches and targets of a run do not depend on its planner
    a = ArmTask(config(arm_sets, arm_sets, supervision="noisy-sparse", planner="spt"))
    b = ArmTask(config(arm_sets, arm_sets, supervision="noisy-sparse", planner="vin"))
    for step in range(4):
        for x, y in zip(a.batch(step), b.batch(step), strict=True):
            assert torch.equal(x, y)


def test_training_keeps_a_frozen_planner_and_writes_a_checkpoint(arm_sets, tmp_path):
    best = train(config(arm_sets, tmp_path, epochs=2), progress=False)
    mapper, planner, info = load_e2e(tmp_path / "ck" / "arm")
    assert info["kind"] == "e2e_manip" and isinstance(mapper, ArmMapper)
    again = evaluate_arm(mapper, planner, ArmData(arm_sets / "val.npz"))
    assert again["plan_accuracy"] == pytest.approx(best["plan_accuracy"], abs=1e-6)
    assert again["map_accuracy"] == pytest.approx(best["map_accuracy"], abs=1e-6)
    shipped, pinfo = load_planner("spt", None, torus=True)
    for k, v in shipped.state_dict().items():
        assert torch.equal(planner.state_dict()[k], v), k
    assert info["planner"]["frozen"] and info["planner"]["sha256"] == pinfo["sha256"]
    assert info["planner"]["checkpoint"].endswith("spt_manip18")
    assert info["data"]["maps"] == 8 and info["supervision"] == "dense"
    assert info["seed"] == 3 and is_commit(info["git_commit"])
    rows = [r.split(",") for r in (tmp_path / "run" / "log.csv").read_text().splitlines()[1:]]
    assert [r[0] for r in rows if r[3]] == ["1", "2", "3", "4"]  # 2 epochs of 2 steps
    assert [r[0] for r in rows if r[8]] == ["2", "4"]  # validation rows
    with pytest.raises(CheckpointError, match="e2e_manip checkpoint, not e2e_nav"):
        load_e2e(tmp_path / "ck" / "arm", kind="e2e_nav")


@pytest.mark.parametrize("planner", ["vin", "gppn"])
def test_every_planner_trains_a_mapper(arm_sets, tmp_path, planner):
    train(config(arm_sets, tmp_path, planner=planner, epochs=0.5, val_every=1), progress=False)
    mapper, net, info = load_e2e(tmp_path / "ck" / "arm")
    shipped, pinfo = load_planner(planner, None, torus=True)
    assert info["planner"]["model"] == planner and info["planner"]["sha256"] == pinfo["sha256"]
    for k, v in shipped.state_dict().items():
        assert torch.equal(net.state_dict()[k], v), k


def test_init_starts_from_a_checkpoints_mapper_and_refuses_another_planner(arm_sets, tmp_path):
    train(config(arm_sets, tmp_path / "a"), progress=False)
    start = tmp_path / "a" / "ck" / "arm"
    train(config(arm_sets, tmp_path / "b", init=str(start), lr=0.0), progress=False)
    first, _, _ = load_e2e(start)
    second, _, info = load_e2e(tmp_path / "b" / "ck" / "arm")
    for k, v in first.state_dict().items():  # lr 0: the second stage keeps the start's weights
        if not k.endswith("num_batches_tracked"):
            assert torch.equal(second.state_dict()[k], v), k
    assert info["init"]["path"] == str(start) and "init" not in info["planner"]
    assert info["init"]["validation"]["step"] > 0
    with pytest.raises(CheckpointError, match="not this run's"):
        train(config(arm_sets, tmp_path / "c", init=str(start), planner="vin"), progress=False)
    with pytest.raises(CheckpointError, match="mapper settings"):
        train(config(arm_sets, tmp_path / "d", init=str(start), arm_encoder="polar"),
              progress=False)
    # thresholded or soft is no weight: a start shipped soft goes on thresholded (and back)
    train(config(arm_sets, tmp_path / "e", init=str(start), binary=True, lr=0.0), progress=False)
    third, _, info = load_e2e(tmp_path / "e" / "ck" / "arm")
    assert third.cfg.binary and info["init"]["binary"] is False
    for k, v in first.state_dict().items():
        if not k.endswith("num_batches_tracked"):
            assert torch.equal(third.state_dict()[k], v), k


def test_polar_encoder_is_recorded_and_loads_back(arm_sets, tmp_path):
    train(config(arm_sets, tmp_path / "p", arm_encoder="polar", epochs=0.5, val_every=1),
          progress=False)
    mapper, _, info = load_e2e(tmp_path / "p" / "ck" / "arm")
    assert info["mapper"]["encoder"] == "polar" and mapper.cfg.encoder == "polar"
    assert isinstance(mapper.encoder[0], PolarResample)
    with pytest.raises(CheckpointError, match="mapper settings"):  # a grid run from it
        train(config(arm_sets, tmp_path / "g", init=str(tmp_path / "p" / "ck" / "arm")),
              progress=False)
    with pytest.raises(ValueError, match="unknown arm encoder"):
        ArmMapper(encoder="hexagonal")
    # the fine windows: added at zero to a mapper without them, never dropped from one with them
    start = str(tmp_path / "p" / "ck" / "arm")
    train(config(arm_sets, tmp_path / "f", arm_encoder="polar", arm_fine=True, init=start,
                 lr=0.0, epochs=0.5, val_every=1), progress=False)
    fine, _, info = load_e2e(tmp_path / "f" / "ck" / "arm")
    assert info["mapper"]["fine"] is True and not fine.fine.linear.weight.any()
    for k, v in mapper.state_dict().items():
        assert torch.equal(fine.state_dict()[k], v), k
    with pytest.raises(CheckpointError, match="mapper settings"):
        train(config(arm_sets, tmp_path / "n", arm_encoder="polar",
                     init=str(tmp_path / "f" / "ck" / "arm")), progress=False)
    # checkpoints written before the option hold no "encoder": they load as the grid's
    old, _, old_info = load_e2e(REPO / "checkpoints" / "e2e_spt_manip18")
    assert "encoder" not in old_info["mapper"] and old.cfg.encoder == "grid"


def test_arm_augment_shows_the_mapper_one_symmetry_per_step(arm_sets, tmp_path):
    """--arm-augment: each step's symmetry comes from the seed and the step, ranges over the
    encoder's whole group, and the mapper trains under it."""
    cfg = config(arm_sets, tmp_path, arm_augment=True, arm_encoder="polar", epochs=1)
    task, mapper = ArmTask(cfg), ArmMapper(90, 18, layers=1, encoder="polar")
    picks = [task.symmetry(mapper, step) for step in range(200)]
    assert picks == [ArmTask(cfg).symmetry(mapper, step) for step in range(200)]
    assert set(picks) == set(mapper.symmetries()) and len(set(picks)) == 36
    assert len(ArmMapper(90, 18, layers=1).symmetries()) == 4  # grid: mirror x half turn
    assert (0, False) not in picks[1:3]  # so the two steps below see turned workspaces
    train(cfg, progress=False)
    info = json.loads((tmp_path / "ck" / "arm.json").read_text())
    assert info["training"]["arm_augment"] is True
    plain = config(arm_sets, tmp_path / "plain", arm_encoder="polar", epochs=1)
    train(plain, progress=False)

    def losses(run_dir):
        rows = (tmp_path / run_dir / "log.csv").read_text().splitlines()
        head = rows[0].split(",")
        return [float(r.split(",")[head.index("train_loss")]) for r in rows[1:]
                if r.split(",")[head.index("train_loss")]]
    ours, theirs = losses("run"), losses("plain/run")
    assert len(ours) == len(theirs) == 2 and ours[0] != pytest.approx(theirs[0], rel=1e-4)


def test_arm_raster_redraws_each_map_by_a_rule_from_seed_map_and_step(arm_sets, tmp_path):
    """--arm-raster: every image is its circles drawn by one of the raster rules, which
    comes from the seed, the map's index and the step alone (not the batch it is in); over
    steps every rule appears; a set without circles is refused; the run records the flag."""
    from e2e.arm.mapper import redrawn_workspaces
    from planners.domains.manip import RASTER_RULES

    data = ArmData(arm_sets / "train.npz")
    idx = torch.arange(len(data))
    drawn = {r: workspace_image(data.circles, 90, r) for r in RASTER_RULES}
    assert (drawn["centre"] == data.workspace.numpy()).all()
    seen = set()
    for step in range(12):
        out = redrawn_workspaces(data, idx, seed=3, step=step).numpy()
        for i in range(len(idx)):
            rules = {r for r in RASTER_RULES if (out[i] == drawn[r][i]).all()}
            assert rules, f"map {i} at step {step} is no rule's image"
            seen.add(frozenset(rules))
        alone = redrawn_workspaces(data, idx[[5, 2]], seed=3, step=step).numpy()
        assert (alone == out[[5, 2]]).all()  # the batch it is in does not matter
    assert all(any(r in s and len(s) == 1 for s in seen) for r in ("corner", "touch", "inside"))
    assert not (redrawn_workspaces(data, idx, 3, 0) == redrawn_workspaces(data, idx, 4, 0)).all()
    data.circles = None
    with pytest.raises(DatasetError, match="circles"):
        redrawn_workspaces(data, idx, 3, 0)
    with np.load(arm_sets / "train.npz") as z:  # and refused before anything else loads
        np.savez(tmp_path / "bare.npz", **{k: z[k] for k in z.files if k != "circles"})
    with pytest.raises(DatasetError, match="bare.npz.*circles"):
        ArmTask(config(arm_sets, tmp_path, arm_raster=True, data=[str(tmp_path / "bare.npz")]))
    cfg = config(arm_sets, tmp_path, arm_raster=True, epochs=0.5)
    train(cfg, progress=False)
    info = json.loads((tmp_path / "ck" / "arm.json").read_text())
    assert info["training"]["arm_raster"] is True


def test_logit_bound_widens_linearly_over_the_run(arm_sets, tmp_path):
    task = ArmTask(config(arm_sets, tmp_path, epochs=2, logit_margin=1.4,
                          logit_margin_final=4.0))  # 2 epochs of 2 steps
    assert [task.margin(s, 1) for s in (0, 2, 4, 9)] == pytest.approx([1.4, 2.7, 4.0, 4.0])
    assert ArmTask(config(arm_sets, tmp_path, logit_margin=2.0)).margin(3, 1) == 2.0


def test_true_configuration_space_never_reaches_the_loss(arm_sets, tmp_path):
    with np.load(arm_sets / "train.npz") as z:
        entries = {k: z[k] for k in z.files}
    entries["maps"] = np.zeros_like(entries["maps"])  # every configuration free
    np.savez(tmp_path / "blank.npz", **entries)
    for name, data in (("a", arm_sets / "train.npz"), ("b", tmp_path / "blank.npz")):
        train(config(arm_sets, tmp_path / name, data=[str(data)], val_every=100,
                     supervision="noisy-sparse"), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")


def test_killed_run_resumes_to_the_same_weights(arm_sets, tmp_path):
    train(config(arm_sets, tmp_path / "a"), progress=False)
    train(config(arm_sets, tmp_path / "b", max_minutes=1e-9), progress=False)
    assert json.loads((tmp_path / "b" / "run" / "resume.json").read_text())["step"] == 1
    train(config(arm_sets, tmp_path / "b"), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")


def test_evaluate_json_baselines_and_a_workspace_the_checkpoint_does_not_take(
        arm_sets, tmp_path, capsys):
    train(config(arm_sets, tmp_path, epochs=0.5, val_every=1), progress=False)
    out = tmp_path / "e.json"
    assert evaluate.main(["--checkpoint", str(tmp_path / "ck" / "arm"), "--data",
                          str(arm_sets / "val.npz"), "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    for k in ("map_accuracy", "plan_accuracy", "mse", "maps", "ms_per_map"):
        assert k in res
    assert res["maps"] == 4 and 0 <= res["plan_accuracy"] <= 1
    assert res["checkpoint_sha256"] == sha256(tmp_path / "ck" / "arm.safetensors")
    for baseline, lo in (("oracle", 0.97), ("free", 0.0)):
        assert evaluate.main(["--baseline", baseline, "--data", str(arm_sets / "val.npz"),
                              "--json", str(out)]) == 0
        res = json.loads(out.read_text())
        assert res["plan_accuracy"] >= lo and (res["map_accuracy"] == 1.0) == (
            baseline == "oracle")
    capsys.readouterr()
    assert evaluate.main(["--checkpoint", str(tmp_path / "ck" / "arm"), "--data",
                          str(arm_sets / "p60.npz")]) == 2
    err = capsys.readouterr().err
    assert "p60.npz" in err and "60 px" in err and "takes 90 px" in err
    assert evaluate.main(["--baseline", "trivial", "--data", str(arm_sets / "val.npz")]) == 2
    # the report: our row beside the paper's, rows not trained yet say so; the figure draws
    results = tmp_path / "results"
    results.mkdir()
    assert evaluate.main(["--checkpoint", str(tmp_path / "ck" / "arm"), "--data",
                          str(arm_sets / "val.npz"), "--json",
                          str(results / "e2e_spt_manip18_noisy_sparse_test.json")]) == 0
    r = json.loads((results / "e2e_spt_manip18_noisy_sparse_test.json").read_text())
    text = report.arm_table(results)
    row = next(line for line in text.splitlines() if "SPT" in line and "noisy-sparse" in line)
    assert f"{100 * r['map_accuracy']:.2f} / {100 * r['plan_accuracy']:.2f}" in row
    assert "77.17 / 94.34" in row and text.count("not trained yet") == 11
    assert "nothing learned" not in text
    (results / "free_spt_test.json").write_text(json.dumps(r))  # a mapper no better than it
    row = next(line for line in report.arm_table(results).splitlines()
               if "SPT" in line and "noisy-sparse" in line)
    assert "(= the all-free map: nothing learned)" in row
    assert "| polar |" not in report.arm_table(results)  # other encoders: rows with results
    (results / "e2e_spt_manip18_polar_test.json").write_text(json.dumps(r))
    text = report.arm_table(results)
    row = next(line for line in text.splitlines() if "| polar | dense |" in line)
    assert row.startswith("| SPT") and "98.96 / 98.42" in row and text.count("not trained") == 11
    assert "views" not in row
    (results / "e2e_spt_manip18_polar_test.json").write_text(json.dumps({**r, "turns": 6,
                                                                       "mirror": True}))
    row = next(line for line in report.arm_table(results).splitlines()
               if "| polar | dense |" in line)
    assert f"{100 * r['plan_accuracy']:.2f} (12 views)" in row
    # soft or thresholded: decided on the run's own validation set, recorded, then followed
    ck = str(tmp_path / "ck" / "arm")
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "p60.npz"),
                          "--choose-binary"]) == 2
    assert "validation set" in capsys.readouterr().err
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "val.npz"),
                          "--choose-binary"]) == 0
    info = json.loads((tmp_path / "ck" / "arm.json").read_text())
    choice = info["binary_choice"]
    assert info["mapper"]["binary"] == (choice["chosen"] == "binary")
    assert (choice["binary"]["plan_accuracy"] > choice["soft"]["plan_accuracy"]) == (
        choice["chosen"] == "binary")
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "val.npz"), "--json",
                          str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["binary"] == info["mapper"]["binary"]
    assert res["plan_accuracy"] == pytest.approx(choice[choice["chosen"]]["plan_accuracy"])
    # test-time views: chosen on the run's own validation set with soft / thresholded, followed
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "val.npz"),
                          "--choose-views", "1", "x"]) == 2
    assert "--choose-views x" in capsys.readouterr().err
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "val.npz"),
                          "--choose-views", "1", "1m", "2m"]) == 0
    info = json.loads((tmp_path / "ck" / "arm.json").read_text())
    choice = info["views_choice"]
    assert len(choice["scores"]) == 6 and choice["scores"]["2m soft"]["views"] == 4
    best = max(choice["scores"].values(), key=lambda r: r["plan_accuracy"])
    assert choice["scores"][choice["chosen"]]["plan_accuracy"] == best["plan_accuracy"]
    spec, rule = choice["chosen"].split()
    assert (info["mapper"]["turns"], info["mapper"]["mirror"], info["mapper"]["binary"]) == (
        int(spec.rstrip("m")), spec.endswith("m"), rule == "binary")
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "val.npz"), "--json",
                          str(out)]) == 0
    res = json.loads(out.read_text())
    assert (res["turns"], res["mirror"]) == (info["mapper"]["turns"], info["mapper"]["mirror"])
    assert res["plan_accuracy"] == pytest.approx(best["plan_accuracy"])
    assert evaluate.main(["--checkpoint", ck, "--data", str(arm_sets / "val.npz"), "--turns",
                          "3"]) == 2
    assert "takes 1, 2" in capsys.readouterr().err
    png = tmp_path / "fig.png"
    assert report.main(["--arm-figure", str(tmp_path / "ck" / "arm"), str(arm_sets / "val.npz"),
                        str(png), "--readme", str(tmp_path / "none.md")]) == 0
    assert png.stat().st_size > 10_000


@pytest.mark.slow
def test_tiny_overfit_learns_the_configuration_space(arm_sets):
    """A small mapper through the frozen shipped SPT, 4 maps, distances only, with the logit
    bound of e2e.train (|logit| <= 1.4): its map beats the all-free map on the maps it was fit
    to (without the bound it collapses to the all-free map: README)."""
    data = ArmData(arm_sets / "train.npz", limit=4)
    planner, _ = load_planner("spt", None, torus=True)
    planner.eval().requires_grad_(False)
    torch.manual_seed(0)
    mapper = ArmMapper(90, 18, d=32, layers=2, heads=4, d_fc=128)
    opt = torch.optim.Adam(mapper.parameters(), lr=1e-3)
    for _ in range(200):
        opt.zero_grad()
        logits = mapper.logits(data.workspace)
        loss = ((planner(torch.sigmoid(logits), data.goals) - data.dist) ** 2).mean() + \
            10 * ((logits.abs() - 1.4).clamp(min=0) ** 2).mean()
        loss.backward()
        opt.step()
    fit = evaluate_arm(mapper, planner, data)
    free = evaluate_arm("free", planner, data)
    assert fit["mse"] < 0.7 * free["mse"]
    assert fit["map_accuracy"] > free["map_accuracy"] + 0.02

"""The flip estimator (e2e.nav.flips, e2e.train --estimator flip): loss changes against brute
force, the surrogate's gradient, a descent that finds the true map, and training runs that
never read the true map."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import assert_same_resume
from torch import nn

from e2e.nav.flips import flip_deltas, flip_surrogate, label_objective, sample_cells, without_goals
from e2e.train import train

torch.set_num_threads(1)


class ConvPlanner(nn.Module):
    """A stand-in planner: a fixed random 3x3 convolution of the map plus a goal term."""

    def __init__(self) -> None:
        super().__init__()
        torch.manual_seed(0)
        self.conv = nn.Conv2d(1, 1, 3, padding=1)

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        out = self.conv(maps[:, None])[:, 0]
        return out + goals[:, :1, None].float() * 0.1


class IdentityPlanner(nn.Module):
    """'Distances' that are the map itself: the loss against the true map is its error."""

    def forward(self, maps: torch.Tensor, goals: torch.Tensor) -> torch.Tensor:
        return maps


def test_sample_cells_draws_distinct_candidates_and_masks_the_rest():
    cand = torch.zeros(3, 5, 5, dtype=torch.bool)
    cand[0] = True
    cand[1, 2, :3] = True  # 3 candidates only
    idx, real = sample_cells(cand, 4, torch.Generator().manual_seed(1))
    assert idx.shape == (3, 4) and real.tolist()[1] == [True, True, True, False]
    assert not real[2].any() and real[0].all()
    assert len(set(idx[0].tolist())) == 4
    assert set(idx[1, :3].tolist()) == {10, 11, 12}


def test_flip_deltas_equal_brute_force_loss_differences():
    planner = ConvPlanner()
    gen = torch.Generator().manual_seed(0)
    base = (torch.rand(4, 6, 6, generator=gen) > 0.6).float()
    goals = torch.randint(0, 6, (4, 2), generator=gen)
    target = torch.randn(4, 6, 6, generator=gen)
    weight = torch.rand(4, 6, 6, generator=gen)
    idx, _ = sample_cells(torch.ones(4, 6, 6, dtype=torch.bool), 5, gen)

    def loss(b, m):
        with torch.no_grad():
            return float((weight[b] * (planner(m[None], goals[b:b + 1])[0] - target[b]) ** 2)
                         .sum())

    base_loss, delta = flip_deltas(base, planner, goals, target, weight, idx, chunk=7)
    for b in range(4):
        assert base_loss[b].item() == pytest.approx(loss(b, base[b]), rel=1e-5)
        for j, i in enumerate(idx[b].tolist()):
            on, off = base[b].clone().view(-1), base[b].clone().view(-1)
            on[i], off[i] = 1.0, 0.0
            want = loss(b, on.view(6, 6)) - loss(b, off.view(6, 6))
            assert delta[b, j].item() == pytest.approx(want, rel=1e-4, abs=1e-6)


def test_surrogate_gradient_is_the_scaled_delta_on_picked_cells_only():
    planner = ConvPlanner()
    maps = torch.rand(2, 5, 5, generator=torch.Generator().manual_seed(3)).requires_grad_(True)
    cand = torch.ones(2, 5, 5, dtype=torch.bool)
    cand[1, 0] = False  # 20 candidates in map 1
    target, weight = torch.zeros(2, 5, 5), torch.ones(2, 5, 5)
    goals = torch.zeros(2, 2, dtype=torch.long)
    _, surrogate = flip_surrogate(maps, planner, goals, target, weight, cand, 4,
                                  torch.Generator().manual_seed(9))
    surrogate.backward()
    idx, _ = sample_cells(cand, 4, torch.Generator().manual_seed(9))
    base = (maps.detach() >= 0.5).float()
    _, delta = flip_deltas(base, planner, goals, target, weight, idx)
    grad = maps.grad.view(2, -1)
    for b, n in ((0, 25), (1, 20)):
        assert torch.allclose(grad[b, idx[b]], delta[b] * n / 4)
        rest = torch.ones(25, dtype=torch.bool)
        rest[idx[b]] = False
        assert (grad[b, rest] == 0).all()


def descend(seed: int, density: float, start: float, lr: float, rule: str) -> tuple[
        torch.Tensor, torch.Tensor]:
    """(true map, the thresholded map after 60 SGD steps on the flip objective with the
    identity 'planner'), 8 maps of 6x6 with obstacles at ``density``, from p = sigmoid(start)."""
    gen = torch.Generator().manual_seed(seed)
    true = (torch.rand(8, 6, 6, generator=gen) > 1 - density).float()
    logits = torch.full((8, 6, 6), start, requires_grad=True)
    opt = torch.optim.SGD([logits], lr=lr)
    cand = torch.ones(8, 6, 6, dtype=torch.bool)
    weight = torch.full((8, 6, 6), 1 / true.numel())
    for _ in range(60):
        opt.zero_grad()
        _, s = flip_surrogate(torch.sigmoid(logits), IdentityPlanner(), torch.zeros(8, 2),
                              true, weight, cand, 12, gen, rule=rule)
        s.backward()
        opt.step()
    return true, (torch.sigmoid(logits) >= 0.5).float()


def test_descent_on_flip_deltas_finds_the_true_map():
    # with the identity 'planner', each cell's delta says exactly whether it is an obstacle:
    # logits followed downhill turn into the true map from an all-free start
    true, found = descend(4, 0.3, -0.5, 50.0, "surrogate")
    assert torch.equal(found, true)


def test_without_goals_takes_out_each_maps_goal_only():
    cand = torch.ones(2, 4, 4, dtype=torch.bool)
    out = without_goals(cand, torch.tensor([[1, 2], [3, 0]]))
    assert cand.all() and out.sum() == 30 and not out[0, 1, 2] and not out[1, 3, 0]


def test_label_rule_is_balanced_cross_entropy_on_the_deltas_signs():
    picked = torch.tensor([[0.2, 0.7, 0.4], [0.9, 0.5, 0.3]], requires_grad=True)
    delta = torch.tensor([[-1.0, 2.0, 0.5], [-0.1, 3.0, 7.0]])  # 2 "obstacle helps", 4 not
    real = torch.tensor([[1.0, 1.0, 1.0], [1.0, 1.0, 0.0]])  # the last draw is not real
    label_objective(picked, delta, real).backward()
    p, y = picked.detach(), (delta < 0).float()
    w = torch.tensor([[1 / 4, 1 / 6, 1 / 6], [1 / 4, 1 / 6, 0.0]])  # 2 x 1/4 = 3 x 1/6 = 1/2
    expect = w * (p - y) / (p * (1 - p))  # d BCE / d p
    assert torch.allclose(picked.grad, expect)
    picked.grad = None
    label_objective(picked, delta, real, balance=False).backward()
    assert torch.allclose(picked.grad, real / 5 * (p - y) / (p * (1 - p)))
    # pos_weight scales the "obstacle helps" terms only: the weighted optimum of one cell
    # with obstacle-label frequency f is p = w f / (w f + 1 - f), at 0.5 only when f = 1 / (1 + w)
    picked.grad = None
    label_objective(picked, delta, real, balance=False, pos_weight=0.25).backward()
    scale = torch.where(y > 0, 0.25, 1.0)
    assert torch.allclose(picked.grad, scale * real / 5 * (p - y) / (p * (1 - p)))
    one = torch.full((1, 5), 0.5, requires_grad=True)
    label_objective(one, torch.tensor([[-1.0, -1.0, -1.0, -1.0, 1.0]]), torch.ones(1, 5),
                    balance=False, pos_weight=0.25).backward()
    assert one.grad.sum().abs() < 1e-6  # f = 4/5 = 1 / (1 + 0.25): 0.5 is the optimum
    with pytest.raises(ValueError, match="pos_weight must be positive"):
        label_objective(picked, delta, real, pos_weight=0.0)


def test_descent_on_flip_labels_finds_the_true_map():
    # the same as above with the signs only: from an all-free start, one obstacle in ten
    true, found = descend(5, 0.1, -1.0, 200.0, "label")
    assert torch.equal(found, true)
    with pytest.raises(ValueError, match="unknown flip rule"):
        flip_surrogate(torch.rand(1, 6, 6), IdentityPlanner(), torch.zeros(1, 2),
                       torch.zeros(1, 6, 6), torch.ones(1, 6, 6),
                       torch.ones(1, 6, 6, dtype=torch.bool), 2, torch.Generator(), rule="size")


def test_flip_needs_a_frozen_planner_and_a_known_estimator(tmp_path):
    from test_arm import config as arm_config

    root = tmp_path  # the check comes before any data is read
    with pytest.raises(ValueError, match="needs --freeze"):
        train(arm_config(root, tmp_path, estimator="flip", freeze=False), progress=False)
    with pytest.raises(ValueError, match="unknown --estimator"):
        train(arm_config(root, tmp_path, estimator="sample"), progress=False)
    with pytest.raises(ValueError, match="unknown --flip-rule"):
        train(arm_config(root, tmp_path, estimator="flip", flip_rule="size"), progress=False)


def test_arm_flip_training_never_reads_the_true_configuration_space_and_resumes(tmp_path):
    from test_arm import config as arm_config

    from planners.datasets import DatasetSpec, generate, save_dataset

    spec = DatasetSpec(domain="manip", size=18, count=8, seed=1, workspace_size=90)
    data = generate(spec, progress=False)
    save_dataset(tmp_path / "train.npz", data)
    save_dataset(tmp_path / "val.npz", generate(DatasetSpec(domain="manip", size=18, count=4,
                                                            seed=2, workspace_size=90),
                                                progress=False))
    blank = {k: data[k] for k in data}
    blank["maps"] = np.zeros_like(data["maps"])
    save_dataset(tmp_path / "blank.npz", blank)
    kw = dict(estimator="flip", flips=4, val_every=100, supervision="sparse", flip_rule="label")
    train(arm_config(tmp_path, tmp_path / "a", **kw), progress=False)
    train(arm_config(tmp_path, tmp_path / "b", data=[str(tmp_path / "blank.npz")], **kw),
          progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")
    train(arm_config(tmp_path, tmp_path / "c", max_minutes=1e-9, **kw), progress=False)
    train(arm_config(tmp_path, tmp_path / "c", **kw), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "c" / "run")

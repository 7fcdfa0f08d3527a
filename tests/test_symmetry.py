"""planners.symmetry: a planner averaged over the symmetries of the square."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from planners.exact import action_distances
from planners.symmetry import VIEWS, Symmetrized, from_view, symmetrized, to_view


class ExactBFS(nn.Module):
    """The exact action distances as a planner module: equivariant by construction."""

    def forward(self, maps, goals):
        d = action_distances(maps.numpy().astype(np.uint8), goals.numpy())
        return torch.from_numpy(d.astype(np.float32))


class RowIndex(nn.Module):
    """A planner that is not equivariant at all: each cell's value is its row."""

    def forward(self, maps, goals):
        m = maps.shape[-1]
        return torch.arange(m, dtype=torch.float32)[None, :, None].expand(len(maps), m, m)


def random_maps(n=6, m=9, seed=0):
    rng = np.random.default_rng(seed)
    maps = (rng.random((n, m, m)) < 0.25).astype(np.uint8)
    goals = rng.integers(0, m, (n, 2))
    maps[np.arange(n), goals[:, 0], goals[:, 1]] = 0
    return torch.from_numpy(maps), torch.from_numpy(goals).long()


@pytest.mark.parametrize("views", sorted(VIEWS))
def test_an_exact_planner_is_unchanged_by_every_average(views):
    # the maps and goals are turned and turned back consistently: a wrong goal transform
    # would plan to another cell and change the distances
    maps, goals = random_maps()
    exact = ExactBFS()(maps, goals)
    np.testing.assert_array_equal(Symmetrized(ExactBFS(), views)(maps, goals).numpy(),
                                  exact.numpy())


def test_each_view_is_undone_and_the_goal_follows_the_map():
    maps, goals = random_maps(n=3, m=7, seed=1)
    for k, t in VIEWS[8]:
        mv, gv = to_view(maps, goals, k, t)
        # the goal cell is the same map cell in the view
        for b in range(3):
            marked = torch.zeros_like(maps[b])
            marked[goals[b, 0], goals[b, 1]] = 1
            seen = to_view(marked[None], goals[b:b + 1], k, t)[0][0]
            assert seen[gv[b, 0], gv[b, 1]] == 1
        np.testing.assert_array_equal(from_view(mv, k, t).numpy(), maps.numpy())


def test_the_average_is_the_mean_of_the_views():
    # rows under the four rotations, put back: r, M-1-c, M-1-r, c -> their mean is (M-1)/2
    maps, goals = random_maps(m=9)
    out = Symmetrized(RowIndex(), 4)(maps, goals)
    np.testing.assert_allclose(out.numpy(), 4.0)
    # identity and transpose: (r + c) / 2
    two = Symmetrized(RowIndex(), 2)(maps, goals)[0].numpy()
    r, c = np.indices((9, 9))
    np.testing.assert_allclose(two, (r + c) / 2)


def test_bad_requests_are_refused():
    with pytest.raises(ValueError, match="views must be one of"):
        Symmetrized(RowIndex(), 3)
    with pytest.raises(ValueError, match="square maps"):
        Symmetrized(RowIndex(), 2)(torch.zeros(1, 4, 5), torch.zeros(1, 2).long())
    model = RowIndex()
    assert symmetrized(model, 1) is model


def test_plan_distance_fn_averages_the_shipped_planner_over_its_views():
    # planners.plan's DistanceFn with 8 views = the mean of the single-view DistanceFn over
    # the eight views made with numpy (rot90 / transpose), each put back
    from planners.plan import learned_distance

    one, m = learned_distance("spt", symmetries=1)
    eight, m8 = learned_distance("spt", symmetries=8)
    assert m == m8 == 15
    maps, goals = random_maps(n=2, m=15, seed=2)
    for mp, g in zip(maps.numpy(), goals.numpy(), strict=True):
        views = []
        for t in (False, True):
            for k in range(4):
                v, (r, c) = (mp.T, (g[1], g[0])) if t else (mp, (g[0], g[1]))
                for _ in range(k):
                    v, (r, c) = np.rot90(v), (m - 1 - c, r)
                d = np.rot90(one(np.ascontiguousarray(v), (int(r), int(c))), -k)
                views.append(d.T if t else d)
        np.testing.assert_allclose(eight(mp, tuple(g)), np.mean(views, 0), atol=1e-4)

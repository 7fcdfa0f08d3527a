from __future__ import annotations

import numpy as np
import pytest

from planners.datasets import DatasetSpec, generate
from planners.metrics import action_accuracy, action_correct, greedy_actions, mse, mse_by_distance


def test_exact_distances_score_one():
    for domain in ("nav", "manip"):
        data = generate(DatasetSpec(domain, 15, 50, seed=4), progress=False)
        acc, cells = action_accuracy(data["dist"], data["dist"], data["maps"],
                                     torus=domain == "manip")
        assert acc == 1.0
        assert cells == int((data["dist"] > 0).sum())


def test_tied_optimal_actions_both_count():
    maps = np.zeros((1, 3, 3), np.uint8)
    dist = np.array([[[2, 1, 2], [1, 0, 1], [2, 1, 2]]], np.float32)  # goal at the centre
    # corner (0, 0): east and south are both optimal; prefer each in turn
    for prefer in ((0, 1), (1, 0)):
        pred = dist.copy()
        pred[0][prefer] = 0.5
        correct, counted = action_correct(pred, dist, maps)
        assert correct[0, 0, 0] and counted[0, 0, 0]
    assert not counted[0, 1, 1]  # the goal itself is not counted
    assert action_accuracy(dist, dist, maps) == (1.0, 8)


def test_wrong_prediction_and_obstacle_neighbours():
    maps = np.array([[[0, 0, 0], [0, 1, 0], [0, 0, 0]]], np.uint8)
    dist = np.array([[[0, 1, 2], [1, -1, 3], [2, 3, 4]]], np.float32)  # goal (0, 0)
    pred = dist.copy()
    pred[0, 1, 1] = -100  # a low value on an obstacle is never chosen
    assert action_accuracy(pred, dist, maps) == (1.0, 7)
    pred[0, 1, 2] = 0.5  # from (0, 2) south now looks best, but (1, 2) is farther away
    correct, counted = action_correct(pred, dist, maps)
    assert not correct[0, 0, 2] and correct[0, 1, 2] and counted.sum() == 7
    acc, _ = action_accuracy(pred, dist, maps)
    assert acc == pytest.approx(6 / 7)


def test_outside_the_map_is_never_chosen():
    maps = np.zeros((1, 1, 3), np.uint8)
    dist = np.array([[[0, 1, 2]]], np.float32)
    pred = np.array([[[0.0, 1.0, 2.0]]])
    assert greedy_actions(pred, maps)[0, 0, 2] == 2  # west: the only free neighbour
    assert action_accuracy(pred, dist, maps) == (1.0, 2)


def test_wrap_around_actions():
    maps = np.zeros((1, 1, 5), np.uint8)
    dist = np.array([[[0, 1, 2, 2, 1]]], np.float32)  # ring, goal at 0
    acc, cells = action_accuracy(dist, dist, maps, torus=True)
    assert (acc, cells) == (1.0, 4)
    assert greedy_actions(dist, maps, torus=True)[0, 0, 4] == 3  # east wraps to the goal
    assert action_accuracy(dist, dist, maps, torus=False)[0] < 1.0


def test_nan_predictions_are_wrong():
    maps = np.zeros((1, 2, 2), np.uint8)
    dist = np.array([[[0, 1], [1, 2]]], np.float32)
    pred = np.full((1, 2, 2), np.nan)
    assert action_accuracy(pred, dist, maps)[0] == 0.0


def test_mse_and_by_distance():
    dist = np.array([[[0, 1], [1, -1]]], np.float32)
    pred = np.array([[[0.0, 2.0], [1.0, 1.0]]])
    assert mse(pred, dist) == pytest.approx((0 + 1 + 0 + 4) / 4)
    assert mse_by_distance(pred, dist) == {0: (0.0, 1), 1: (0.5, 2)}

from __future__ import annotations

import numpy as np
import pytest
from conftest import reference_distances
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.exact import action_distances, astar, fmm_distance, grid_graph, scipy_dijkstra
from planners.grid import PlanningInputError


@st.composite
def map_and_goal(draw, max_side=9):
    h = draw(st.integers(1, max_side))
    w = draw(st.integers(1, max_side))
    density = draw(st.floats(0.0, 0.6))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    obstacle = rng.random((h, w)) < density
    free = np.argwhere(~obstacle)
    if len(free) == 0:
        obstacle[0, 0] = False
        free = np.argwhere(~obstacle)
    goal = tuple(free[draw(st.integers(0, len(free) - 1))])
    return obstacle, goal


@settings(max_examples=150, deadline=None)
@given(map_and_goal(), st.booleans())
def test_bfs_matches_brute_force(case, torus):
    obstacle, goal = case
    got = action_distances(obstacle.astype(np.uint8), goal, torus=torus)
    assert got.dtype == np.int32
    np.testing.assert_array_equal(got, reference_distances(obstacle, goal, torus))


def test_batched_equals_one_by_one():
    rng = np.random.default_rng(1)
    maps = (rng.random((64, 12, 12)) < 0.3).astype(np.uint8)
    goals = np.array([np.argwhere(m == 0)[0] for m in maps])
    for torus in (False, True):
        batch = action_distances(maps, goals, torus=torus)
        np.testing.assert_array_equal(action_distances(maps, goals, torus, parallel=False), batch)
        for m, g, d in zip(maps, goals, batch, strict=True):
            np.testing.assert_array_equal(action_distances(m, g, torus=torus), d)


def test_wrap_around_ring():
    ring = np.zeros((1, 10), np.uint8)
    d = action_distances(ring, (0, 0), torus=True)[0]
    np.testing.assert_array_equal(d, [min(k, 10 - k) for k in range(10)])
    flat = action_distances(ring, (0, 0), torus=False)[0]
    np.testing.assert_array_equal(flat, np.arange(10))


def test_wrap_around_both_axes():
    m = np.zeros((6, 6), np.uint8)
    d = action_distances(m, (0, 0), torus=True)
    assert d[5, 5] == 2 and d[3, 3] == 6 and d[0, 5] == 1 and d[5, 0] == 1


def test_unreachable_pocket_and_obstacles_are_minus_one():
    m = np.zeros((7, 7), np.uint8)
    m[2:5, 2] = m[2:5, 4] = m[2, 2:5] = m[4, 2:5] = 1  # a closed box around (3, 3)
    d = action_distances(m, (0, 0))
    assert d[3, 3] == -1
    assert (d[m == 1] == -1).all()
    assert d[6, 6] == 12
    inside = action_distances(m, (3, 3))
    assert inside[3, 3] == 0 and (inside[m == 0] == -1).sum() == (m == 0).sum() - 1


def test_goal_in_corner():
    m = np.zeros((5, 5), np.uint8)
    d = action_distances(m, (4, 4))
    assert d[0, 0] == 8 and d[4, 4] == 0 and d[4, 0] == 4


@pytest.mark.parametrize("torus", [False, True])
def test_astar_is_optimal_and_valid(torus):
    rng = np.random.default_rng(3)
    for _ in range(50):
        m = (rng.random((11, 11)) < 0.3).astype(np.uint8)
        free = np.argwhere(m == 0)
        goal, start = free[rng.integers(len(free))], free[rng.integers(len(free))]
        d = action_distances(m, goal, torus=torus)
        path = astar(m, start, goal, torus=torus)
        if d[tuple(start)] < 0:
            assert path is None
            continue
        assert len(path) - 1 == d[tuple(start)]
        assert tuple(path[0]) == tuple(start) and tuple(path[-1]) == tuple(goal)
        assert (m[path[:, 0], path[:, 1]] == 0).all()
        steps = np.abs(np.diff(path, axis=0))
        if torus:
            steps = np.minimum(steps, 11 - steps)
        assert (steps.sum(axis=1) == 1).all()


def test_fmm_distance():
    m = np.zeros((21, 21), np.uint8)
    d = fmm_distance(m, (10, 10), cell=0.25)
    rr, cc = np.mgrid[:21, :21]
    euclid = 0.25 * np.hypot(rr - 10, cc - 10)
    assert d[10, 10] == 0
    assert np.all(np.abs(d - euclid) <= 0.05 * euclid)  # within 5% of the straight line
    corner = fmm_distance(m, (0, 20))
    straight = np.hypot(rr, cc - 20)
    assert np.all(np.abs(corner - straight) <= 0.05 * straight)
    m[5, :] = 1
    m[0:5, 10] = 1  # the top-left and top-right pockets are cut off
    d = fmm_distance(m, (15, 15))
    assert (d[m == 1] == -1).all() and (d[0:5, :] == -1).all()
    bfs = action_distances(m, (15, 15))
    reach = bfs > 0
    assert (d[reach] <= bfs[reach] + 1e-6).all() and (d[reach] > 0).all()
    walled = np.ones((5, 5), np.uint8)
    walled[2, 2] = 0
    d = fmm_distance(walled, (2, 2))
    assert d[2, 2] == 0 and (np.delete(d.ravel(), 12) == -1).all()


def test_scipy_baseline_agrees():
    rng = np.random.default_rng(5)
    for torus in (False, True):
        m = (rng.random((13, 13)) < 0.3).astype(np.uint8)
        goal = tuple(np.argwhere(m == 0)[0])
        got = scipy_dijkstra(grid_graph(m, torus=torus), goal, 13, m != 0)
        np.testing.assert_array_equal(got, action_distances(m, goal, torus=torus))


def test_bad_inputs_name_the_map():
    m = np.zeros((3, 4, 4), np.uint8)
    m[1, 2, 2] = 1
    with pytest.raises(PlanningInputError, match=r"maps\[1\]: goal \(2, 2\) is on an obstacle"):
        action_distances(m, np.array([[0, 0], [2, 2], [0, 0]]))
    with pytest.raises(PlanningInputError, match=r"maps\[2\]: goal \(0, 4\) is outside"):
        action_distances(m, np.array([[0, 0], [0, 0], [0, 4]]))
    with pytest.raises(PlanningInputError, match="2-D map"):
        action_distances(np.zeros(5), np.array([0]))
    with pytest.raises(PlanningInputError, match="goals of shape"):
        action_distances(m, np.array([[0, 0]]))
    with pytest.raises(PlanningInputError, match="integer"):
        action_distances(m, np.zeros((3, 2)))
    with pytest.raises(PlanningInputError, match="start"):
        astar(m[1], (2, 2), (0, 0))

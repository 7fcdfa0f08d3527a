"""The windowed planner and ``planners.plan`` on a user's own map."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import REPO, reference_distances
from PIL import Image

from planners.exact import bfs_distance
from planners.grid import ACTIONS
from planners.plan import main as plan_main
from planners.windowed import WindowedPlanner, move_offsets, project_goal, segment_free, window


def rooms_map(seed: int, h: int = 40, w: int = 48) -> np.ndarray:
    """Rooms of random sizes joined by one-cell doors, with dead-end alcoves: an independent
    little generator (walls on a random grid, one door per wall segment)."""
    rng = np.random.default_rng(seed)
    m = np.zeros((h, w), np.uint8)
    rows = np.sort(rng.choice(np.arange(5, h - 5), 3, replace=False))
    cols = np.sort(rng.choice(np.arange(5, w - 5), 3, replace=False))
    for r in rows:
        m[r, :] = 1
    for c in cols:
        m[:, c] = 1
    rb, cb = [-1, *rows, h], [-1, *cols, w]
    for r in rows:  # a door in every room's wall below row r
        for a, b in zip(cb[:-1], cb[1:], strict=True):
            if b - a > 2:
                m[r, rng.integers(a + 1, b)] = 0
    for c in cols:
        for a, b in zip(rb[:-1], rb[1:], strict=True):
            if b - a > 2:
                m[rng.integers(a + 1, b), c] = 0
    return m


def test_moves_window_and_segments():
    np.testing.assert_array_equal(move_offsets(1), ACTIONS)
    far = move_offsets(5)
    assert len(far) == 120 == len({tuple(o) for o in far}) and not (far == 0).all(1).any()
    assert np.abs(far).max() == 5
    m = np.zeros((5, 6), np.uint8)
    m[1, 2] = 1
    win, top = window(m, (0, 0), 3)
    assert top == (-1, -1)
    np.testing.assert_array_equal(win, [[1, 1, 1], [1, 0, 0], [1, 0, 0]])
    assert segment_free(m, (0, 0), (0, 5)) and not segment_free(m, (0, 2), (3, 2))
    diag = np.array([[0, 1], [1, 0]], np.uint8)
    assert not segment_free(diag, (0, 0), (1, 1))  # no squeezing through a corner
    assert not segment_free(m, (0, 0), (0, 6))  # off the map


def test_project_goal_rules():
    win = np.zeros((5, 5), np.uint8)
    win[:, 3] = 1  # columns 4 are cut off from the agent at (2, 0)
    assert project_goal(win, (2, 0), (1, 2)) == ((1, 2), 0.0)  # in the window: itself
    (g, rest) = project_goal(win, (2, 0), (2, 9))
    assert g == (2, 2) and rest == pytest.approx(7.0)  # nearest reachable, not column 4
    guide = np.full((5, 5), 50.0)
    guide[4, 0] = 10.0  # a guide can point elsewhere than the straight line
    g, rest = project_goal(win, (2, 0), (2, 9), guide, horizon=4)
    assert g == (4, 0) and rest == 10.0


@pytest.mark.parametrize("seed", range(4))
def test_exact_windowed_walks_are_shortest(seed):
    """An exact window planner guided by the exact distance walks a shortest path; unguided,
    it still reaches the goal through the rooms' doors (LRTA* leaves every dead end)."""
    grid = rooms_map(seed)
    rng = np.random.default_rng(seed)
    free = np.argwhere(grid == 0)
    goal = tuple(int(v) for v in free[rng.integers(len(free))])
    truth = reference_distances(grid, goal, torus=False)
    far = np.argwhere(truth >= 10)
    start = tuple(int(v) for v in far[rng.integers(len(far))])
    whole = WindowedPlanner(bfs_distance, None).walk(grid, start, goal)
    assert whole.reached and whole.length == truth[start]
    guided = WindowedPlanner(bfs_distance, 15, guide=bfs_distance(grid, goal)).walk(
        grid, start, goal)
    assert guided.reached and guided.length == truth[start]
    for a, b in zip(guided.cells, guided.cells[1:], strict=False):
        assert truth[b] == truth[a] - 1  # every move one step closer
    line = WindowedPlanner(bfs_distance, 15).walk(grid, start, goal, 5000)
    assert line.reached and line.length >= truth[start]


def write_ros(tmp_path, free_cells: np.ndarray, cell_px: int = 5, res: float = 0.05,
              origin=(-1.0, 2.0)):
    """A ROS map of 0.25 m cells drawn at 5 pixels each; row 0 of ``free_cells`` is the
    southmost (the image is flipped)."""
    img = np.where(np.kron(free_cells, np.ones((cell_px, cell_px))) > 0, 254, 0)
    Image.fromarray(np.flipud(img).astype(np.uint8)).save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text(
        f"image: m.png\nresolution: {res}\norigin: [{origin[0]}, {origin[1]}, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return tmp_path / "m.yaml"


def point(cell, origin=(-1.0, 2.0)):
    """Metres of a cell's centre on write_ros's maps."""
    return [origin[0] + (cell[1] + 0.5) * 0.25, origin[1] + (cell[0] + 0.5) * 0.25]


@pytest.mark.parametrize("planner", ["bfs", "astar", "fmm", "spt"])
def test_plan_on_a_ros_map(tmp_path, planner):
    free = rooms_map(3, 30, 36) == 0
    rng = np.random.default_rng(0)
    cells = np.argwhere(free)
    while True:
        s, g = (tuple(int(v) for v in cells[i]) for i in rng.choice(len(cells), 2))
        best = reference_distances(~free, g, torus=False)[s]
        if best > 20:
            break
    ros = write_ros(tmp_path, free.astype(np.uint8))
    out = tmp_path / "plan.json"
    assert plan_main([str(ros), "--start", *map(str, point(s)), "--goal", *map(str, point(g)),
                      "--planner", planner, "--json", str(out), "--out",
                      str(tmp_path / "plan.png")]) == 0
    r = json.loads(out.read_text())
    assert r["reached"] and r["planner"] == planner and r["ms"] > 0
    assert r["path"][0] == pytest.approx(point(s)) and r["path"][-1] == pytest.approx(point(g))
    steps = np.diff(np.array(r["path"]), axis=0)
    assert r["length"] == pytest.approx(np.hypot(*steps.T).sum())
    if planner in ("bfs", "astar"):
        assert r["length"] == pytest.approx(best * 0.25)
    else:
        assert r["length"] <= 1.5 * best * 0.25
    assert (tmp_path / "plan.png").stat().st_size > 5000


def test_plan_on_a_mesh_slice(tmp_path):
    # a scenes.slice file: metres of the mesh's own frame, through the slice's origin; cells
    # with no floor (neither navigable nor obstacle) are not walked through
    free = rooms_map(5, 24, 30) == 0
    off_floor = np.zeros_like(free)
    off_floor[:, 28:] = True
    origin = (3.5, -7.25)
    np.savez(tmp_path / "s.npz", navigable=free & ~off_floor, obstacle=~free & ~off_floor,
             cell=np.float64(0.25), origin=np.array(origin), floor_z=np.float64(0.0))
    cells = np.argwhere(free & ~off_floor)
    s, g = tuple(cells[0]), tuple(cells[-1])
    best = reference_distances(~(free & ~off_floor), g, torus=False)[s]
    out = tmp_path / "p.json"
    assert plan_main([str(tmp_path / "s.npz"), "--start", *map(str, point(s, origin)),
                      "--goal", *map(str, point(g, origin)), "--planner", "bfs",
                      "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["reached"] and r["length"] == pytest.approx(best * 0.25)
    assert r["path"][0] == pytest.approx(point(s, origin))
    assert max(x for x, _ in r["path"]) < origin[0] + 28 * 0.25


def test_plan_units_of_movingai_and_images(tmp_path):
    rows = ["type octile", "height 3", "width 5", "map", "..@..", "..@..", "....."]
    (tmp_path / "m.map").write_text("\n".join(rows) + "\n")
    out = tmp_path / "p.json"
    # row 0 is the file's first map row: the wall must be walked around through row 2
    assert plan_main([str(tmp_path / "m.map"), "--start", "0", "0", "--goal", "0", "4",
                      "--planner", "bfs", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["length"] == 8 and r["path"][0] == [0.5, 0.5] and r["path"][-1] == [0.5, 4.5]
    assert [2.5, 2.5] in r["path"]
    px = np.full((20, 40), 255, np.uint8)
    px[:15, 20:22] = 0  # a wall from the top down, open at the bottom (image rows 15-19)
    Image.fromarray(px).save(tmp_path / "m.png")
    assert plan_main([str(tmp_path / "m.png"), "--resolution", "0.05", "--start", "2", "2",
                      "--goal", "2", "37", "--planner", "bfs", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["reached"] and max(p[0] for p in r["path"]) > 15  # pixels, row 0 at the top


def test_plan_refuses_bad_input(tmp_path, capsys):
    free = np.ones((8, 12), np.uint8)
    free[:, 6] = 0  # two halves that never meet
    ros = write_ros(tmp_path, free)

    def run(*args):
        code = plan_main([*map(str, args), "--planner", "bfs"])
        return code, capsys.readouterr().err

    code, err = run(ros, "--start", *point((1, 1)), "--goal", *point((1, 200)))
    assert code == 2 and "m.yaml" in err and "goal" in err and "off the map" in err
    code, err = run(ros, "--start", *point((1, 6)), "--goal", *point((1, 1)))
    assert code == 2 and "start" in err and "obstacle" in err
    code, err = run(ros, "--start", *point((1, 1)), "--goal", *point((1, 10)))
    assert code == 2 and "cannot reach" in err
    (tmp_path / "bad.yaml").write_text("image: [unclosed\n")
    code, err = run(tmp_path / "bad.yaml", "--start", 0, 0, "--goal", 1, 1)
    assert code == 2 and "bad.yaml" in err
    Image.fromarray(np.full((4, 4), 255, np.uint8)).save(tmp_path / "i.png")
    code, err = run(tmp_path / "i.png", "--start", 0, 0, "--goal", 1, 1)
    assert code == 2 and "--resolution" in err


def test_spt_on_a_bundled_building(tmp_path):
    """The shipped SPT, windowed, on a real building map, against the exact BFS."""
    ros = REPO / "planners" / "real_maps" / "s3dis_area_3" / "area_3.yaml"
    out = tmp_path / "p.json"
    lengths = {}
    for planner in ("bfs", "spt"):
        assert plan_main([str(ros), "--start", "3.0", "7.7", "--goal", "20.0", "0.0",
                          "--planner", planner, "--json", str(out)]) == 0
        r = json.loads(out.read_text())
        assert r["reached"]
        lengths[planner] = r["length"]
    assert lengths["bfs"] > 5 and lengths["spt"] <= 1.5 * lengths["bfs"]


def test_a_window_size_picks_the_shipped_planner_of_that_size(tmp_path, monkeypatch, capsys):
    """--window M plans through checkpoints/NAME_navM; a size not shipped is refused with the
    sizes that are. The M = 30 planner here is the queue's kept first leg, a stand-in that
    does not plan well yet: a short step budget, and the window checked, not the walk."""
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    for ext in ("json", "safetensors"):
        (shipped / f"spt_nav15.{ext}").symlink_to(REPO / "checkpoints" / f"spt_nav15.{ext}")
        (shipped / f"spt_nav30.{ext}").symlink_to(
            REPO / "checkpoints" / "archive" / "large" / f"spt_nav30_l1.{ext}")
    monkeypatch.setenv("SPT_CHECKPOINTS", str(shipped))
    ros = REPO / "planners" / "real_maps" / "s3dis_area_3" / "area_3.yaml"
    out = tmp_path / "p.json"
    for size in (None, 15, 30):
        flag = [] if size is None else ["--window", str(size)]
        assert plan_main([str(ros), "--start", "3.0", "7.7", "--goal", "20.0", "0.0",
                          "--json", str(out), "--max-steps", "5", *flag]) == 0
        r = json.loads(out.read_text())
        assert r["window"] == (size or 15) and r["decisions"] <= 5
    assert r["checkpoint"].endswith("spt_nav30") and "30x30 window" in capsys.readouterr().out
    code = plan_main([str(ros), "--start", "3.0", "7.7", "--goal", "20.0", "0.0",
                      "--window", "50"])
    err = capsys.readouterr().err
    assert code == 2 and "--window 50: no spt planner of that size" in err and "15, 30" in err
    assert plan_main([str(ros), "--start", "3.0", "7.7", "--goal", "20.0", "0.0", "--window",
                      "30", "--planner", "bfs"]) == 2
    assert "plans on the whole map" in capsys.readouterr().err

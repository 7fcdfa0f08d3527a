"""The anytime agent on hand-made scenes: observation, controller, episodes, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import MESHES

from e2e import anytime_eval
from e2e.anytime.agent import (
    OBSTACLE,
    SENSE_RADIUS,
    UNKNOWN,
    AnytimeScene,
    DepthObserver,
    load_scene,
    move_straight,
    observe_oracle,
    run_episode,
    sample_episodes,
)
from planners.exact import fmm_distance
from planners.windowed import WindowedPlanner, choose, move_offsets
from scenes.slice import SceneSlice


def make_scene(obstacle: np.ndarray, name: str = "hand") -> AnytimeScene:
    """A scene from a 0.25 m obstacle grid; the fine slice is the same grid at 0.05 m."""
    obstacle = np.asarray(obstacle, bool)
    coarse = SceneSlice(~obstacle, obstacle.copy(), (0.0, 0.0), 0.25, 0.0)
    fine_obstacle = np.kron(obstacle, np.ones((5, 5), bool))
    fine = SceneSlice(~fine_obstacle, fine_obstacle, (0.0, 0.0), 0.05, 0.0)
    return AnytimeScene(name, coarse, fine)


def rooms(seed: int, h: int = 30, w: int = 40) -> np.ndarray:
    """Walls on a random grid of rooms with one-cell doors, and a border wall."""
    rng = np.random.default_rng(seed)
    g = np.zeros((h, w), bool)
    g[0], g[-1], g[:, 0], g[:, -1] = True, True, True, True
    for r in rng.choice(np.arange(5, h - 5), 2, replace=False):
        g[r, 1:-1] = True
        for c in rng.choice(np.arange(2, w - 2), 3, replace=False):
            g[r, c] = False
    for c in rng.choice(np.arange(5, w - 5), 2, replace=False):
        g[1:-1, c] = True
        for r in rng.choice(np.arange(2, h - 2), 3, replace=False):
            g[r, c] = False
    return g


def test_oracle_observation_stops_at_walls_and_at_the_radius():
    g = np.zeros((40, 40), bool)
    g[:, 20] = True  # a wall through the middle
    scene = make_scene(g)
    known = np.full(g.shape, UNKNOWN, np.int8)
    pos = scene.centre((20, 15))
    observe_oracle(scene, known, pos, radius=3.0)
    assert known[20, 20] == OBSTACLE  # the wall itself is seen
    assert (known[:, 21:] == UNKNOWN).all()  # nothing behind it
    assert known[20, 3] == 0 and known[20, 2] == UNKNOWN  # 12 cells = 3 m in, 13 out
    assert known[8, 15] == 0 and known[7, 15] == UNKNOWN  # the same upward
    seen = np.argwhere(known != UNKNOWN)
    centres = np.stack([scene.centre(tuple(c)) for c in seen])
    assert np.hypot(*(centres - pos).T).max() <= 3.0 + 1e-9


def test_controller_stops_at_the_last_free_point():
    g = np.zeros((10, 10), bool)
    g[:, 6] = True
    scene = make_scene(g)
    start, target = scene.centre((5, 2)), scene.centre((5, 9))
    pos, moved, bump = move_straight(scene, start, target)
    assert bump is not None and scene.cell(bump) == (5, 6)
    assert 6 * 0.25 - 0.03 <= pos[0] < 6 * 0.25 and moved == pytest.approx(pos[0] - start[0])
    pos, moved, bump = move_straight(scene, start, scene.centre((2, 4)))
    assert bump is None and np.allclose(pos, scene.centre((2, 4)))


def test_the_action_rule_picks_the_best_target_and_never_one_behind_a_wall():
    g = np.zeros((15, 15), np.uint8)
    g[:, 9] = 1  # a wall right of the agent, the goal beyond it
    g[0, 9] = 0  # the way round is at the top
    agent, goal = (7, 7), (7, 12)
    d = fmm_distance(g, goal)
    moves = move_offsets(5)
    best, value = choose(d, (0, 0), agent, g == 1, np.full(g.shape, -np.inf), moves)
    # brute force over the moves: straight line clear of the wall, least length + d
    expected = min(((float(np.hypot(dr, dc)) + d[agent[0] + dr, agent[1] + dc],
                     (agent[0] + dr, agent[1] + dc)) for dr, dc in moves
                    if 0 <= agent[0] + dr < 15 and 0 <= agent[1] + dc < 15
                    and d[agent[0] + dr, agent[1] + dc] >= 0 and agent[1] + dc < 9))
    assert best == expected[1] and value == pytest.approx(expected[0])
    assert best[1] < 9 and best[0] < agent[0]  # up toward the gap, not into the wall
    # a distance field that lies (low values behind the wall) still never sends it through
    lie = d.copy()
    lie[:, 10:] = 0.0
    best, _ = choose(lie, (0, 0), agent, g == 1, np.full(g.shape, -np.inf), moves)
    assert best[1] < 9


def test_an_oracle_episode_down_a_straight_corridor_succeeds():
    g = np.ones((7, 60), bool)
    g[3, 1:-1] = False
    scene = make_scene(g)
    episode = {"scene": "hand", "start": scene.centre((3, 2)).tolist(),
               "goal": scene.centre((3, 55)).tolist(), "geodesic": 53 * 0.25}
    for planner in (WindowedPlanner(fmm_distance, 15), WindowedPlanner(fmm_distance, None)):
        result, _ = run_episode(scene, episode, planner)
        assert result.success and result.path_length == pytest.approx(53 * 0.25, abs=0.5)


@pytest.mark.parametrize("seed", [0, 1])
def test_no_move_passes_through_a_wall(seed):
    scene = make_scene(rooms(seed))
    episodes = sample_episodes(scene, 6, np.random.default_rng(seed), geodesic=(2.0, 12.0))
    successes = 0
    for e in episodes:
        for planner in (WindowedPlanner(fmm_distance, 15), WindowedPlanner(fmm_distance, None)):
            result, _ = run_episode(scene, e, planner, budget=120)
            successes += result.success
            path = np.array(result.path)
            for a, b in zip(path[:-1], path[1:], strict=True):
                n = int(np.ceil(np.hypot(*(b - a)) / 0.005)) + 1
                pts = a + np.linspace(0, 1, n)[:, None] * (b - a)
                assert scene.free_at(pts).all(), (e, a, b)
    assert successes >= 10  # and the agents do get somewhere


def test_same_seed_same_episodes_and_results(tmp_path, monkeypatch):
    scene = make_scene(rooms(3))
    monkeypatch.setattr(anytime_eval, "load_scene", lambda mesh, cache: scene)
    mesh = tmp_path / "hand.glb"
    mesh.write_bytes(b"")
    reports = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        rc = anytime_eval.main(["--scenes", str(mesh), "--episodes", "4", "--planner",
                                "fmm", "fmm-window", "fmm-true", "--seed", "2",
                                "--out-dir", str(out), "--no-gif"])
        assert rc == 0
        reports.append(json.loads((out / "anytime.json").read_text()))
    a, b = reports
    assert a["episodes"] == b["episodes"] and len(a["episodes"]) == 4
    for name in ("fmm", "fmm-window", "fmm-true"):
        for k in ("success", "spl", "decisions", "path_length"):
            assert a["planners"][name][k] == b["planners"][name][k]
    assert a["planners"]["fmm-true"]["success"] == 1.0
    assert 0 < a["planners"]["fmm-true"]["spl"] <= 1
    assert set(a["by_scene"]) == {"hand"}
    assert (tmp_path / "run0" / "trajectories.png").stat().st_size > 0
    # another seed draws other episodes
    rc = anytime_eval.main(["--scenes", str(mesh), "--episodes", "4", "--planner", "fmm",
                            "--seed", "3", "--out-dir", str(tmp_path / "run2"), "--no-gif"])
    c = json.loads((tmp_path / "run2" / "anytime.json").read_text())
    assert rc == 0 and c["episodes"] != a["episodes"]
    # a rerun into the same folder reads each planner's result back instead of running it,
    # unless a setting of the result changed (here the budget)
    ran = []

    def refuse(name, *rest, **kw):
        ran.append(name)
        raise RuntimeError("ran again")

    monkeypatch.setattr(anytime_eval, "run_planner", refuse)
    args = ["--scenes", str(mesh), "--episodes", "4", "--planner", "fmm", "fmm-true",
            "--seed", "2", "--out-dir", str(tmp_path / "run0"), "--no-gif"]
    assert anytime_eval.main(args) == 0 and ran == []
    again = json.loads((tmp_path / "run0" / "anytime.json").read_text())
    assert again["planners"]["fmm"] == a["planners"]["fmm"]
    with pytest.raises(RuntimeError, match="ran again"):
        anytime_eval.main(args + ["--budget", "7"])
    assert ran == ["fmm"]
    window = args[:5] + ["fmm-window"] + args[7:]
    assert anytime_eval.main(window) == 0 and ran == ["fmm"]  # its 15 x 15 result, read back
    with pytest.raises(RuntimeError, match="ran again"):  # another window: run again
        anytime_eval.main(window + ["--window", "9"])
    assert ran == ["fmm", "fmm-window"]


def test_a_missing_checkpoint_is_refused_before_any_work(tmp_path, capsys):
    rc = anytime_eval.main(["--scenes", "scenes/test/cafe", "--planner", "spt",
                            "--checkpoint-pattern", str(tmp_path / "{name}_none"),
                            "--out-dir", str(tmp_path / "out")])
    assert rc == 2 and "spt_none.safetensors: no such checkpoint" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_window_sets_the_exact_window_and_must_match_the_learned_planners_size(tmp_path,
                                                                                    capsys):
    planner, full, info = anytime_eval.make_planner("fmm-window", "", 30)
    assert planner.m == 30 and not full and info["kind"] == "exact, 30x30 window"
    assert anytime_eval.make_planner("fmm", "", 30)[0].m is None
    assert anytime_eval.parse_args(["--window", "30"]).checkpoint_pattern == \
        "checkpoints/{name}_nav30_fmm"
    assert anytime_eval.parse_args([]).checkpoint_pattern == "checkpoints/{name}_nav15_fmm"
    # the shipped 15 x 15 planner in a 30 x 30 window is refused before any work
    rc = anytime_eval.main(["--scenes", "scenes/test/cafe", "--planner", "spt", "--window",
                            "30", "--checkpoint-pattern", "checkpoints/{name}_nav15_fmm",
                            "--out-dir", str(tmp_path / "out")])
    assert rc == 2 and "a 15x15 planner, but the window is 30x30" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_anytime_table_names_each_window_and_keeps_both_rows(tmp_path):
    """A 30 x 30 run beside a 15 x 15 one (no ``window`` recorded: before --window) gives rows
    of its own, labelled with its window, instead of being taken for the same planner."""
    from e2e.report import anytime_table

    def result(window, success):
        p = {"success": success, "spl": success / 2, "decisions": 10.0, "ms_per_decision": 1.0}
        r = {"observe": "oracle", "planners": {"spt": p, "fmm-window": p},
             "by_scene": {"cafe": {"spt": p, "fmm-window": p}}}
        return r if window is None else {**r, "window": window}

    files = []
    for name, window, success in (("w15", None, 0.5), ("w30", 30, 0.75)):
        (tmp_path / name).write_text(json.dumps(result(window, success)))
        files.append(("FMM distances", tmp_path / name))
    rows = anytime_table(files).splitlines()[2:]
    assert [r.split(" | ")[0] for r in rows] == [
        "| SPT", "| FMM in the same 15x15 window (exact)", "| SPT, 30x30 window",
        "| FMM in the same 30x30 window (exact)"]
    assert "50.0 / 25.0" in rows[0] and "75.0 / 37.5" in rows[2]
    # the same 30 x 30 planner averaged over four symmetries: a row of its own, and the exact
    # planner of that window (averaging is for the learned ones) not repeated
    sym = {**result(30, 0.875), "symmetries": 4}
    (tmp_path / "w30s4").write_text(json.dumps(sym))
    rows = anytime_table(files + [("FMM distances", tmp_path / "w30s4")]).splitlines()[2:]
    assert rows[4].startswith("| SPT, 30x30 window, mean of 4 symmetries | FMM distances |")
    assert "87.5 / 43.8" in rows[4] and len(rows) == 5


def test_the_symmetry_average_is_a_setting_of_the_learned_planners(tmp_path):
    """--symmetries wraps the learned planner (recorded in its provenance, so the table
    labels it), and only 1, 2, 4 or 8 are taken."""
    planner, _, info = anytime_eval.make_planner("spt", "checkpoints/{name}_nav15_fmm", 15, 4)
    assert info["symmetries"] == 4 and info["kind"] == "learned, 15x15 window, mean of 4 " \
        "symmetries"
    alone = anytime_eval.make_planner("spt", "checkpoints/{name}_nav15_fmm", 15)[0]
    rng = np.random.default_rng(0)
    win = (rng.random((15, 15)) < 0.2).astype(np.uint8)
    win[3, 4] = 0
    assert not np.allclose(planner.distance(win, (3, 4)), alone.distance(win, (3, 4)))
    assert anytime_eval.parse_args([]).symmetries == 1
    with pytest.raises(SystemExit):
        anytime_eval.parse_args(["--symmetries", "3"])


SIMPLE_ROOM = MESHES / "simple_room"


@pytest.mark.skipif(not SIMPLE_ROOM.is_dir(), reason="bundled test meshes not found")
def test_the_depth_map_of_simple_room_agrees_with_its_slice(tmp_path):
    """Four rendered depth images back-projected with open3d: the cells they mark agree
    with the slicer's map on >= 90% (the issue's bar), at several places in the room."""
    scene = load_scene(SIMPLE_ROOM / "simple_room.glb", tmp_path)
    observer = DepthObserver(scene)
    try:
        rng = np.random.default_rng(0)
        cells = np.argwhere(scene.coarse.navigable)
        walls = 0
        for cell in cells[rng.choice(len(cells), 3, replace=False)]:
            known = np.full(scene.true_map.shape, UNKNOWN, np.int8)
            pos = scene.centre(tuple(cell))
            observer(known, pos)
            sensed = known != UNKNOWN
            assert sensed.sum() >= 30
            assert (known[sensed] == scene.true_map[sensed]).mean() >= 0.9
            assert (known == 0).any()
            walls += int((known == OBSTACLE).sum())
            # nothing is sensed beyond the radius
            far = np.argwhere(sensed)
            centres = np.stack([scene.centre(tuple(c)) for c in far])
            assert np.hypot(*(centres - pos).T).max() <= SENSE_RADIUS + 0.25
        assert walls >= 10  # some places see walls (one of the three is open floor within 3 m)
    finally:
        observer.close()


@pytest.mark.skipif(not SIMPLE_ROOM.is_dir(), reason="bundled test meshes not found")
def test_rgb_observation_with_a_perfect_depth_function_is_the_depth_observation(tmp_path):
    """RGBObserver reads colour views only; given a depth function that returns the rendered
    depth of the same camera, it marks what DepthObserver marks. The shipped depth network's
    observation marks free and obstacle cells (how well it maps: the anytime table). One
    renderer at a time, as the agent has."""
    from e2e.anytime.agent import RGBObserver
    from renderers.settings import COMPASS, ViewSettings

    scene = load_scene(SIMPLE_ROOM / "simple_room.glb", tmp_path)
    settings = ViewSettings(image_size=64)
    cells = np.argwhere(scene.coarse.navigable)
    places = [scene.centre(tuple(c)) for c in
              cells[np.random.default_rng(1).choice(len(cells), 3, replace=False)]]

    def observe(observer) -> list[np.ndarray]:
        out = []
        try:
            for pos in places:
                observer.at = pos
                known = np.full(scene.true_map.shape, UNKNOWN, np.int8)
                observer(known, pos)
                out.append(known)
        finally:
            observer.close()
        return out

    seen: list[np.ndarray] = []

    def rendered(images):  # the views' own depth, rendered at the poses they came from
        seen.append(images)
        pos = rgb.at
        eye = np.array([pos[0], pos[1], scene.coarse.floor_z + settings.camera_height])
        return np.stack([rgb.renderer.render(eye, d, depth=True, pitch=settings.pitch)[1]
                         for d in COMPASS])

    expected = observe(DepthObserver(scene, settings=settings))
    rgb = RGBObserver(scene, rendered, max_range=SENSE_RADIUS / 0.5, settings=settings)
    for a, b in zip(expected, observe(rgb), strict=True):
        np.testing.assert_array_equal(a, b)
    assert len(seen) == 3 and seen[0].shape == (4, 64, 64, 3) and seen[0].dtype == np.uint8
    depth_of, _ = anytime_eval.depth_network("checkpoints/depth_nav64")
    for known in observe(RGBObserver(scene, depth_of)):
        assert (known == 0).any() and (known == OBSTACLE).any()


@pytest.mark.skipif(not SIMPLE_ROOM.is_dir(), reason="bundled test meshes not found")
def test_the_view_mapper_observer_marks_the_neighbour_each_called_view_faces(tmp_path):
    """--rgb-observer mapper: view k of the four (COMPASS[k], the datasets' view k) faces the
    neighbour ACTIONS[k] of the agent's cell; each view the mapper calls an obstacle marks
    that neighbour, nothing else is marked; both: the depth path's marks plus those; the
    views are rendered once a decision. The shipped mapper runs on the rendered views."""
    from e2e.anytime.agent import RGBObserver
    from e2e.nav.views import VIEW_DIRECTIONS
    from planners.grid import ACTIONS
    from renderers.settings import COMPASS

    assert COMPASS == VIEW_DIRECTIONS  # the agent's view k is the datasets' view k
    scene = load_scene(SIMPLE_ROOM / "simple_room.glb", tmp_path)
    cells = np.argwhere(scene.coarse.navigable)
    r, c = cells[len(cells) // 2]
    pos = scene.centre((int(r), int(c)))
    calls: list[np.ndarray] = []

    def ahead_of(images):
        calls.append(images)
        return np.array([0.9, 0.1, 0.5, 0.2])  # views 0 and 2 called (p >= 0.5)

    observer = RGBObserver(scene, None, ahead_of=ahead_of)
    try:
        known = np.full(scene.true_map.shape, UNKNOWN, np.int8)
        observer(known, pos)
        expected = np.full_like(known, UNKNOWN)
        for k in (0, 2):
            expected[r + ACTIONS[k][0], c + ACTIONS[k][1]] = OBSTACLE
        np.testing.assert_array_equal(known, expected)
        assert len(calls) == 1 and calls[0].shape == (4, 128, 128, 3)
        ahead, _ = anytime_eval.view_mapper("checkpoints/e2e_spt_nav15")
        probs = ahead(calls[0])
        assert probs.shape == (4,) and ((probs >= 0) & (probs <= 1)).all()
    finally:
        observer.close()
    depth_of, _ = anytime_eval.depth_network("checkpoints/depth_nav64")
    marks = []
    for extra in ({"ahead_of": ahead_of}, {}):  # one renderer at a time, as the agent has
        observer = RGBObserver(scene, depth_of, max_range=0.5, min_points=4, **extra)
        try:
            marks.append(np.full(scene.true_map.shape, UNKNOWN, np.int8))
            observer(marks[-1], pos)
        finally:
            observer.close()
    called = expected == OBSTACLE
    np.testing.assert_array_equal(marks[0][~called], marks[1][~called])
    assert (marks[0][called] == OBSTACLE).all() and len(calls) == 2  # the mapper once a decision
    with pytest.raises(ValueError, match="depth network .* view mapper"):
        RGBObserver(scene, None)
    with pytest.raises(SystemExit):
        anytime_eval.parse_args(["--rgb-observer", "mapper"])  # not --observe rgb


def test_no_observation_senses_nothing_and_only_bumps_mark_obstacles():
    """--observe none: the observer marks nothing; an episode still runs, and every obstacle
    the agent knows at the end is one it bumped into."""
    scene = make_scene(rooms(3))
    observer = anytime_eval.make_observer("none", scene)
    known = np.full(scene.true_map.shape, UNKNOWN, np.int8)
    observer(known, scene.centre((5, 5)))
    assert (known == UNKNOWN).all() and observer.scene is scene
    episode = sample_episodes(scene, 1, np.random.default_rng(0))[0]
    planner = WindowedPlanner(fmm_distance, 15)
    result, frames = run_episode(scene, episode, planner, False, 60, keep_frames=True,
                                 observe=observer)
    last = frames[-1]["known"]
    assert (last == OBSTACLE).sum() <= result.decisions  # at most one bump a decision
    assert not (last == 0).any()  # nothing was ever seen free

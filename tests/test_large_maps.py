"""scripts/large_maps.py, the queue of the larger maps: its legs are valid planners.train runs
that tile one schedule, each warm start fits its checkpoint, and a lane trains, keeps and
skips its finished legs."""

from __future__ import annotations

import importlib.util
import json
import sys

import pytest
from conftest import REPO

from planners.checkpoints import load_model
from planners.datasets import DatasetSpec, generate, save_dataset
from planners.train import parse_args

spec = importlib.util.spec_from_file_location("large_maps", REPO / "scripts" / "large_maps.py")
large_maps = importlib.util.module_from_spec(spec)
sys.modules["large_maps"] = large_maps
spec.loader.exec_module(large_maps)


def model_config(run) -> dict:
    """The settings planners.train builds a run's model with: the model's defaults, its
    --model-arg values, and wrap-around from the data (manipulation)."""
    import inspect

    from planners.models import MODELS

    cls = MODELS[run.model]
    args = {k: int(v) if v.isdigit() else v for k, v in (a.split("=") for a in run.model_args)}
    if "torus" in inspect.signature(cls).parameters:
        args.setdefault("torus", run.domain.startswith("manip"))
    return cls(**args).config


@pytest.mark.parametrize("name", sorted(large_maps.RUNS))
def test_every_warm_start_fits_its_checkpoint(name):
    """A run may change K alone (planners.train.WARM_START_FREE) from the model it starts
    from: the wrong width would stop the queue at its first leg."""
    run = large_maps.RUNS[name]
    start = large_maps.RUNS.get(run.start)
    base = model_config(start) if start else load_model(REPO / run.start)[0].config
    changed = {k for k, v in model_config(run).items() if base.get(k) != v}
    assert changed <= {"k"}, (name, changed)
    kind = start.model if start else json.loads((REPO / f"{run.start}.json").read_text())["model"]
    assert kind == run.model


def test_the_legs_tile_one_schedule_and_parse():
    for run in large_maps.RUNS.values():
        cfgs = [parse_args(large_maps.leg_command(run, k, 1)[3:]) for k in
                range(1, run.legs + 1)]
        covered = [(c.schedule_offset, c.schedule_offset + c.steps) for c in cfgs]
        assert covered[0][0] == 0 and covered[-1][1] == cfgs[0].schedule_steps
        assert all(a[1] == b[0] for a, b in zip(covered, covered[1:], strict=False))
        assert {c.model for c in cfgs} == {run.model} and len({c.seed for c in cfgs}) == len(cfgs)
        assert cfgs[0].init == large_maps.init_of(run, 1)
        assert all(c.init.endswith(run.leg(k)) for k, c in enumerate(cfgs[1:], 1))
        assert cfgs[0].data == f"data/{run.domain}_train.npz"


def tiny_queue(monkeypatch, root, run) -> None:
    """The queue in the scratch checkout ``root``: ``run`` alone in lane spt, legs of two
    steps of 8 maps, kept legs, results and run states under ``root``."""
    monkeypatch.setattr(large_maps, "REPO", root)
    monkeypatch.setattr(large_maps, "PY", sys.executable)
    monkeypatch.setattr(large_maps, "KEPT", root / "kept")
    monkeypatch.setattr(large_maps, "RESULTS", root / "results")
    monkeypatch.setattr(large_maps, "BATCH", 8)
    monkeypatch.setattr(large_maps, "LEG_MAPS", 16)
    monkeypatch.setattr(large_maps, "RUNS", {run.name: run})
    monkeypatch.setattr(large_maps, "LANES", {"spt": (run.name,)})
    monkeypatch.setenv("SPT_QUEUE_RUNS", str(root / "queue"))


def test_a_lane_trains_keeps_and_skips_its_legs(tmp_path, monkeypatch, capsys):
    """A tiny run of two legs from a tiny start: both legs train, chain and are kept; a second
    call trains nothing; status reads them."""
    from planners.train import TrainConfig, train

    for name, seed, n in (("tiny_train", 1, 64), ("tiny_val", 2, 16)):
        save_dataset(tmp_path / "data" / f"{name}.npz",
                     generate(DatasetSpec("nav", 6, n, seed=seed), progress=False))
    tiny = {"d": 16, "layers": 1, "heads": 2, "d_fc": 32}
    train(TrainConfig("spt", str(tmp_path / "data" / "tiny_train.npz"),
                      str(tmp_path / "data" / "tiny_val.npz"), str(tmp_path / "start"),
                      run_dir=str(tmp_path / "start_run"), model_args=tiny, epochs=1,
                      batch_size=8, optimizer="adamw", lr=1e-3, threads=1), progress=False)
    run = large_maps.Run("spt", "tiny", 32, 1e-3, tuple(f"{k}={v}" for k, v in tiny.items()),
                         start=str(tmp_path / "start"))
    tiny_queue(monkeypatch, tmp_path, run)
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    assert large_maps.ship("spt_tiny") == 3  # no leg kept yet: nothing to ship
    assert large_maps.run_lane("spt", 1) == 0
    for k in (1, 2):
        info = json.loads((tmp_path / "kept" / f"spt_tiny_l{k}.json").read_text())
        assert info["training"]["schedule_offset"] == 2 * (k - 1)
        assert info["init"]["checkpoint"] == (str(tmp_path / "start") if k == 1
                                              else str(tmp_path / "kept" / "spt_tiny_l1"))
        assert (tmp_path / "results" / f"spt_tiny_l{k}_log.csv").exists()
    before = (tmp_path / "kept" / "spt_tiny_l2.safetensors").stat().st_mtime_ns
    assert large_maps.run_lane("spt", 1) == 0  # finished: nothing trains again
    assert (tmp_path / "kept" / "spt_tiny_l2.safetensors").stat().st_mtime_ns == before
    assert large_maps.status() == 0
    out = capsys.readouterr().out
    assert "spt_tiny_l1" in out and "done" in out
    # shipping: each leg scored on the whole validation set, the best copied to checkpoints/
    (tmp_path / "checkpoints").mkdir()
    assert large_maps.ship("spt_tiny", threads=1) == 0
    record = json.loads((tmp_path / "results" / "spt_tiny_ship.json").read_text())
    scores = record["accuracy_by_leg"]
    assert set(scores) == {"spt_tiny_l1", "spt_tiny_l2"}
    best = record["shipped"]
    assert scores[best] == max(scores.values())
    assert (tmp_path / "checkpoints" / "spt_tiny.safetensors").read_bytes() == \
        (tmp_path / "kept" / f"{best}.safetensors").read_bytes()
    for leg, acc in scores.items():  # the score is the leg's own on all 16 validation maps
        r = json.loads((tmp_path / "results" / f"{leg}_val.json").read_text())
        assert r["maps"] == 16 and r["accuracy"] == acc
    assert large_maps.ship("spt_nope") == 2


def test_the_device_reaches_every_leg():
    run = large_maps.RUNS["spt_nav30"]
    assert parse_args(large_maps.leg_command(run, 2, 16, "cuda")[3:]).device == "cuda"
    assert parse_args(large_maps.leg_command(run, 2, 1)[3:]).device == "cpu"


def test_a_leg_past_the_deadline_gets_sigterm_and_reports_stopped(tmp_path):
    """run_leg sends the trainer SIGTERM at the deadline (on which planners.train saves its
    step and stops) and says STOPPED; before the deadline the trainer's own code comes back."""
    import time

    marker = tmp_path / "got_sigterm"
    sleeper = [sys.executable, "-c", "import pathlib, signal, sys, time\n"
               f"signal.signal(signal.SIGTERM, lambda *a: (pathlib.Path({str(marker)!r})"
               ".write_text('x'), sys.exit(9)))\ntime.sleep(60)"]
    t = time.time()
    assert large_maps.run_leg(sleeper, time.time() + 1.0) == large_maps.STOPPED
    assert marker.exists() and time.time() - t < 30
    assert large_maps.run_leg([sys.executable, "-c", "raise SystemExit(5)"],
                              time.time() + 60) == 5
    assert large_maps.run_leg([sys.executable, "-c", "pass"], None) == 0


def test_a_lane_keeps_only_legs_that_reached_their_last_step(tmp_path, monkeypatch, capsys):
    """A leg whose trainer came back before its last step (stopped at the deadline, or exit 0
    without finishing) is not kept, and the lane stops there, resumable."""
    run = large_maps.Run("spt", "tiny", 32, 1e-3, start=str(tmp_path / "start"))
    (tmp_path / "start.json").write_text("{}")
    (tmp_path / "data").mkdir()
    for split in ("train", "val"):
        (tmp_path / "data" / f"tiny_{split}.npz").write_text("")
    tiny_queue(monkeypatch, tmp_path, run)
    state = tmp_path / "queue" / "spt_tiny_l1"
    state.mkdir(parents=True)
    for rc, step in ((large_maps.STOPPED, 1), (0, 1)):
        (state / "resume.json").write_text(json.dumps({"step": step}))
        monkeypatch.setattr(large_maps, "run_leg", lambda cmd, deadline, rc=rc: rc)
        assert large_maps.run_lane("spt", 1, minutes=5) == large_maps.STOPPED
        assert not (tmp_path / "kept").exists()
    err = capsys.readouterr().err
    assert "stopped after 5 min, its step saved" in err and "not kept" in err
    assert large_maps.run_lane("spt", 1, only="spt_other") == 2
    assert "spt_other: not a run of lane spt" in capsys.readouterr().err


def test_sigterm_of_the_lane_reaches_its_trainer(tmp_path):
    """``kill LANE_PID`` stops the trainer too (which then saves its step), and the lane exits
    STOPPED: by Python's default the lane would die at once and leave its trainer running."""
    import signal
    import subprocess
    import time

    marker, ready = tmp_path / "got_sigterm", tmp_path / "ready"
    trainer = ("import pathlib, signal, sys, time\n"
               f"signal.signal(signal.SIGTERM, lambda *a: (pathlib.Path({str(marker)!r})"
               ".write_text('x'), sys.exit(9)))\n"
               f"pathlib.Path({str(ready)!r}).write_text('x')\ntime.sleep(60)")
    script = str(REPO / "scripts" / "large_maps.py")
    lane = ("import importlib.util, sys\n"
            f"spec = importlib.util.spec_from_file_location('lm', {script!r})\n"
            "lm = sys.modules['lm'] = importlib.util.module_from_spec(spec)\n"
            "spec.loader.exec_module(lm)\n"
            "lm.stop_on_sigterm()\n"
            f"try:\n    lm.run_leg([sys.executable, '-c', {trainer!r}], None)\n"
            "except lm.LaneStopped:\n    sys.exit(lm.STOPPED)\n")
    proc = subprocess.Popen([sys.executable, "-c", lane], cwd=REPO)
    t = time.time()
    while not ready.exists() and time.time() - t < 30:
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(30) == large_maps.STOPPED
    assert marker.exists()

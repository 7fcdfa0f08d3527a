from __future__ import annotations

import csv
import json

import pytest
import torch
from conftest import assert_same_resume, is_commit, run_torchrun, signal_at

import planners.train as train_module
from planners.checkpoints import load_model
from planners.datasets import DatasetSpec, generate, load_dataset, save_dataset
from planners.evaluate import evaluate, model_planner
from planners.models import SPT
from planners.train import TrainConfig, lr_factor, main, train

torch.set_num_threads(1)
TINY_SPT = {"d": 16, "layers": 1, "heads": 2, "d_fc": 32}
MARGIN = 0.05  # trained over untrained, validation accuracy


@pytest.fixture(scope="module")
def tiny_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("sets")
    for name, seed, n in (("train", 1, 60), ("val", 2, 20)):
        save_dataset(root / f"{name}.npz", generate(DatasetSpec("nav", 6, n, seed=seed),
                                                    progress=False))
    return root


def config(tiny_sets, tmp_path, **kw) -> TrainConfig:
    base = dict(model="spt", data=str(tiny_sets / "train.npz"), val=str(tiny_sets / "val.npz"),
                out=str(tmp_path / "ck" / "spt_tiny"), run_dir=str(tmp_path / "run"),
                model_args=TINY_SPT, epochs=3, batch_size=10, optimizer="adamw", lr=1e-3,
                save_every=4, log_every=2, threads=1, seed=3)
    return TrainConfig(**{**base, **kw})


def test_train_writes_checkpoint_and_logs(tiny_sets, tmp_path):
    torch.manual_seed(3)  # the run's seed: the weights it starts from
    untrained = evaluate(model_planner(SPT(**TINY_SPT)), load_dataset(tiny_sets / "val.npz"))
    best = train(config(tiny_sets, tmp_path, lr=1e-2), progress=False)
    assert best["val_accuracy"] >= untrained["accuracy"] + MARGIN  # 0.70 against 0.58
    info = json.loads((tmp_path / "ck" / "spt_tiny.json").read_text())
    assert info["model"] == "spt" and info["config"]["d"] == 16
    assert info["training"]["optimizer"] == "adamw" and info["seed"] == 3
    assert info["train_meta"]["domain"] == "nav" and info["validation"] == best
    assert info["selected_on"] == {"data": str(tiny_sets / "val.npz"), "seed": 2, "maps": 20,
                                   "metric": "val_accuracy", "rule": "highest",
                                   "every_steps": 6}
    assert is_commit(info["git_commit"])
    rows = list(csv.DictReader((tmp_path / "run" / "log.csv").open()))
    assert [r["step"] for r in rows if r["val_accuracy"]] == ["6", "12", "18"]
    assert (tmp_path / "run" / "tensorboard").is_dir()


def test_killed_run_resumes_to_the_same_weights(tiny_sets, tmp_path):
    train(config(tiny_sets, tmp_path / "a"), progress=False)
    # stop after the first step (time limit), then rerun the same command twice over
    cut = config(tiny_sets, tmp_path / "b", max_minutes=1e-9)
    train(cut, progress=False)
    resume = json.loads((tmp_path / "b" / "run" / "resume.json").read_text())
    assert resume["step"] == 1
    train(config(tiny_sets, tmp_path / "b"), progress=False)
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")


def test_sigterm_saves_the_step_it_is_on_and_the_same_command_finishes_it(
        tiny_sets, tmp_path, monkeypatch):
    """SIGTERM (a cluster's pre-emption; experiments/race_stop.sh) or Ctrl-C mid-run: the step
    finishes, the resume state is saved at it (nothing lost, however far the last
    --save-every is), the command exits 143 / 130, and rerun it ends with the uninterrupted
    run's weights and log, the loss mean across the cut included."""
    import signal

    kw = dict(save_every=1000, log_every=4)  # the only saves: the signal's and the last
    train(config(tiny_sets, tmp_path / "a", **kw), progress=False)
    cfg = config(tiny_sets, tmp_path / "b", **kw)
    args = ["--model", "spt", "--data", cfg.data, "--val", cfg.val, "--out", cfg.out,
            "--run-dir", cfg.run_dir, "--epochs", "3", "--batch-size", "10", "--optimizer",
            "adamw", "--lr", "1e-3", "--save-every", "1000", "--log-every", "4", "--threads",
            "1", "--seed", "3", *[f"--model-arg={k}={v}" for k, v in TINY_SPT.items()]]
    before = signal.getsignal(signal.SIGTERM)
    signal_at(monkeypatch, train_module, "train_step", 5, lambda run, *_: run.step)
    assert main(args) == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before  # the run's handler is gone with it
    resume = json.loads((tmp_path / "b" / "run" / "resume.json").read_text())
    assert resume["step"] == 5 and resume["running"][1] == 1  # step 5: one past the log at 4
    signal_at(monkeypatch, train_module, "train_step", 9, lambda run, *_: run.step,
              signal.SIGINT)
    assert main(args) == 128 + signal.SIGINT
    assert json.loads((tmp_path / "b" / "run" / "resume.json").read_text())["step"] == 9
    monkeypatch.undo()
    assert main(args) == 0
    assert_same_resume(tmp_path / "a" / "run", tmp_path / "b" / "run")
    logs = [[{k: v for k, v in r.items() if k != "seconds"}
             for r in csv.DictReader((tmp_path / x / "run" / "log.csv").open())]
            for x in ("a", "b")]
    assert logs[0] == logs[1] and [r["step"] for r in logs[1]][:3] == ["4", "6", "8"]


def test_a_parked_run_resumes_on_another_machine_to_the_same_weights(tiny_sets, tmp_path):
    """experiments/race_park.sh keeps a cut run in the tracked tree; restored where runs/ is gone
    (another machine), the same command finishes it with the uninterrupted run's weights."""
    import os
    import shutil
    import subprocess
    import time
    from pathlib import Path

    root = tmp_path / "repo"  # the script works from its checkout's root
    (root / "experiments").mkdir(parents=True)
    shutil.copy(Path(__file__).parents[1] / "experiments" / "race_park.sh", root / "experiments")
    park = ["bash", str(root / "experiments" / "race_park.sh")]
    run = root / "runs" / "race" / "x"

    def cfg(**kw):
        return config(tiny_sets, tmp_path, run_dir=str(run), out=str(tmp_path / "ck_b"), **kw)

    train(config(tiny_sets, tmp_path / "a"), progress=False)
    train(cfg(max_minutes=1e-9), progress=False)  # cut after one step
    missing = subprocess.run(park + ["y"], capture_output=True, text=True)
    assert missing.returncode == 2 and "runs/race/y/resume.safetensors: missing" in missing.stderr
    # weights newer than their JSON: a save in progress, refused and nothing parked
    later = time.time() + 5
    os.utime(run / "resume.safetensors", (later, later))
    torn = subprocess.run(park + ["x"], capture_output=True, text=True)
    assert torn.returncode == 1 and "changed while it was copied" in torn.stderr
    assert not (root / "checkpoints" / "archive" / "race" / "parked" / "x").exists()
    os.utime(run / "resume.json", (later + 1, later + 1))
    done = subprocess.run(park + ["x"], capture_output=True, text=True, check=True)
    assert '"step": 1' in done.stdout
    shutil.rmtree(root / "runs")  # the move to another machine
    subprocess.run(park + ["--restore", "x"], check=True, capture_output=True)
    assert json.loads((run / "resume.json").read_text())["step"] == 1
    train(cfg(), progress=False)
    assert_same_resume(tmp_path / "a" / "run", run)
    rows = list(csv.DictReader((run / "log.csv").open()))
    assert [r["step"] for r in rows if r["val_accuracy"]] == ["6", "12", "18"]
    # a run that has its own resume state is never overwritten by a parked one
    before = (run / "resume.json").read_text()
    subprocess.run(park + ["--restore", "x"], check=True, capture_output=True)
    assert (run / "resume.json").read_text() == before


def test_race_stop_signals_the_trainer_and_parks_the_step_it_was_on(tiny_sets, tmp_path):
    """experiments/race_stop.sh NAME: the run's trainer gets SIGTERM, saves the step it is on (no
    --save-every save came before it), exits 143, and that state is parked."""
    import os
    import shutil
    import subprocess
    import sys
    import time
    from pathlib import Path

    repo = Path(__file__).parents[1]
    root = tmp_path / "repo"
    (root / "experiments").mkdir(parents=True)
    for script in ("race_stop.sh", "race_park.sh"):
        shutil.copy(repo / "experiments" / script, root / "experiments")
    stop = ["bash", str(root / "experiments" / "race_stop.sh")]
    run = root / "runs" / "race" / "x"
    cmd = [sys.executable, "-m", "planners.train", "--model", "vin", "--model-arg", "k=4",
           "--model-arg", "hidden=8", "--data", str(tiny_sets / "train.npz"), "--val",
           str(tiny_sets / "val.npz"), "--out", str(tmp_path / "ck"), "--epochs", "5000",
           "--batch-size", "10", "--val-every", "100000", "--save-every", "100000",
           "--log-every", "1", "--threads", "1", "--run-dir", "runs/race/x"]
    trainer = subprocess.Popen(cmd, cwd=root, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": str(repo)})
    try:
        while not (run / "log.csv").exists() or len((run / "log.csv").read_text().split()) < 4:
            assert trainer.poll() is None, trainer.stderr.read()[-2000:]
            time.sleep(0.05)
        done = subprocess.run(stop + ["x"], capture_output=True, text=True, timeout=120)
    finally:
        trainer.kill()  # a no-op when the script stopped it
    assert trainer.wait() == 143 and "SIGTERM" in trainer.stderr.read()
    assert done.returncode == 0, done.stderr
    last = (run / "log.csv").read_text().split()[-1].split(",")[0]
    parked = json.loads((root / "checkpoints/archive/race/parked/x/resume.json").read_text())
    assert parked["step"] == int(last) > 2 and f"x: stopped at step {last}" in done.stdout
    again = subprocess.run(stop + ["x"], capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and "x: no trainer running" in again.stderr


def test_paper_defaults_and_schedules():
    cfg = TrainConfig("spt", "d", "v", "o")
    assert (cfg.optimizer, cfg.lr, cfg.lr_decay, cfg.epochs, cfg.batch_size) == (
        "sgd", 1.0, 0.9, 40, 20)
    assert lr_factor(cfg, 0, 100) == 1.0 and lr_factor(cfg, 250, 100) == pytest.approx(0.81)
    cos = TrainConfig("spt", "d", "v", "o", schedule="cosine", epochs=2, warmup_steps=10)
    assert lr_factor(cos, 0, 100) == pytest.approx(0.1)
    assert lr_factor(cos, 100, 100) == pytest.approx(0.5)


def test_a_schedule_in_legs_follows_the_whole_runs_curve(tiny_sets, tmp_path):
    """A run in legs (--steps, --schedule-offset, --schedule-steps): each leg's rate is the
    whole schedule's at the same place, after the leg's own warm-up."""
    whole = TrainConfig("spt", "d", "v", "o", schedule="cosine", steps=300, lr=1.0)
    legs = [TrainConfig("spt", "d", "v", "o", schedule="cosine", steps=100, lr=1.0,
                        schedule_offset=100 * k, schedule_steps=300, warmup_steps=10)
            for k in range(3)]
    for k, leg in enumerate(legs):
        for step in (10, 55, 99):
            assert lr_factor(leg, step, 7) == pytest.approx(lr_factor(whole, 100 * k + step, 7))
        assert lr_factor(leg, 0, 7) == pytest.approx(0.1 * lr_factor(whole, 100 * k, 7))
    assert lr_factor(legs[2], 100, 7) == pytest.approx(0.0)
    past = config(tiny_sets, tmp_path, steps=5, schedule_offset=296, schedule_steps=300)
    with pytest.raises(ValueError, match="outside the schedule"):
        train(past, progress=False)
    run = train(config(tiny_sets, tmp_path / "s", steps=5, epochs=1000), progress=False)
    assert run["step"] == 5  # --steps, not the epochs, ends the run


def test_cli_errors(tiny_sets, tmp_path, capsys):
    args = ["--model", "spt", "--data", str(tmp_path / "none.npz"), "--val",
            str(tiny_sets / "val.npz"), "--out", str(tmp_path / "x")]
    assert main(args) == 2
    assert "none.npz" in capsys.readouterr().err


@pytest.mark.slow
def test_torchrun_two_processes(tiny_sets, tmp_path):
    out = tmp_path / "ddp"
    run_torchrun(2, 29517, "planners.train",
                 ["--model", "vin", "--data", str(tiny_sets / "train.npz"),
                  "--val", str(tiny_sets / "val.npz"), "--out", str(out), "--run-dir",
                  str(tmp_path / "ddp_run"), "--epochs", "2", "--batch-size", "10",
                  "--model-arg", "k=4", "--model-arg", "hidden=8", "--lr", "0.01",
                  "--threads", "1"], OMP_NUM_THREADS="1")
    info = json.loads(out.with_suffix(".json").read_text())
    assert info["world_size"] == 2 and info["model"] == "vin" and info["config"]["k"] == 4


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no GPU on this machine")
def test_cuda_training_under_torchrun_stops_and_resumes(tiny_sets, tmp_path):
    """The GPU path: each process's GPU made current, the stop flag on the device, and with
    two GPUs NCCL and DDP on them; a --max-minutes cut, then the same command finishes."""
    out = tmp_path / "gpu"
    procs = str(min(2, torch.cuda.device_count()))
    args = ["--model", "spt", "--data", str(tiny_sets / "train.npz"),
            "--val", str(tiny_sets / "val.npz"), "--out", str(out), "--run-dir",
            str(tmp_path / "gpu_run"), "--epochs", "4", "--batch-size", "10", "--device", "cuda",
            *[f"--model-arg={k}={v}" for k, v in TINY_SPT.items()]]
    for extra in (["--max-minutes", "1e-9"], []):
        run_torchrun(procs, 29519, "planners.train", args + extra, timeout=600)
    info = json.loads(out.with_suffix(".json").read_text())
    assert info["machine"]["device"].startswith("cuda") and info["world_size"] == int(procs)
    resume = json.loads((tmp_path / "gpu_run" / "resume.json").read_text())
    assert resume["step"] == 4 * 6


@pytest.mark.parametrize("torus", [False, True])
def test_dihedral_symmetries_keep_exact_distances(torus):
    from planners.exact import action_distances
    from planners.train import DIHEDRAL, dihedral

    data = generate(DatasetSpec("manip" if torus else "nav", 9, 6, seed=5), progress=False)
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"]).long()
    dists = torch.from_numpy(data["dist"].astype("float32"))
    seen = set()
    for which in DIHEDRAL:
        m, g, d = dihedral(maps, goals, dists, which)
        assert (m[torch.arange(len(m)), g[:, 0], g[:, 1]] == 0).all()  # goal still free
        exact = action_distances(m.numpy(), g.numpy(), torus=torus)
        assert (exact == d.numpy()).all(), which
        seen.add(m.numpy().tobytes())
    assert len(seen) == 8  # the eight symmetries give eight different batches


def test_arm_symmetries_are_symmetries_of_the_workspace_and_the_planner(tmp_path):
    """Each (k, mirror) of --augment arm is what turning / mirroring the workspace does to the
    configuration-space builder's output, and keeps the exact wrap-around distances."""
    import numpy as np

    from planners.domains.manip import (
        configuration_space,
        mirror_circles,
        random_circles,
        rotate_circles,
        workspace_image,
    )
    from planners.exact import action_distances
    from planners.train import arm_symmetries, arm_symmetry

    m = 18
    circles = random_circles(np.random.default_rng(7), 40, 1, 5)
    cs = configuration_space(circles, m)
    assert cs.any(axis=(1, 2)).all() and not cs.all()
    neg = (-np.arange(m)) % m
    mirrored = configuration_space(mirror_circles(circles), m)
    assert (mirrored == cs[:, neg][:, :, neg]).all()
    assert (workspace_image(mirror_circles(circles), 90) ==
            workspace_image(circles, 90)[:, ::-1]).all()  # the image's rows reversed
    for k in (1, 5, 9, 17):
        assert (configuration_space(rotate_circles(circles, k, m), m) == np.roll(cs, k, 1)).all()
    # half a turn is also pixel-exact on the image
    assert (workspace_image(rotate_circles(circles, m // 2, m), 90) ==
            workspace_image(circles, 90)[:, ::-1, ::-1]).all()

    data = generate(DatasetSpec("manip", m, 6, seed=5), progress=False)
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"]).long()
    dists = torch.from_numpy(data["dist"].astype("float32"))
    group, seen = arm_symmetries(m), set()
    assert len(group) == 2 * m
    for which in group:
        mm, g, d = arm_symmetry(maps, goals, dists, which)
        assert (mm[torch.arange(len(mm)), g[:, 0], g[:, 1]] == 0).all()  # goal still free
        assert (action_distances(mm.numpy(), g.numpy(), torus=True) == d.numpy()).all(), which
        seen.add(mm.numpy().tobytes())
    assert len(seen) == 2 * m
    # with the builder: the symmetry of the circles' C-space is the C-space of moved circles
    k = 4
    mm, _, _ = arm_symmetry(torch.from_numpy(cs), torch.zeros(len(cs), 2).long(),
                            torch.zeros(cs.shape), (k, True))
    moved = rotate_circles(mirror_circles(circles), k, m)
    assert (mm.numpy() == configuration_space(moved, m)).all()
    # training with it; bounded maps are refused (a roll is no symmetry there)
    for name, seed in (("train", 1), ("val", 2)):
        save_dataset(tmp_path / f"{name}.npz",
                     generate(DatasetSpec("manip", 6, 20, seed=seed), progress=False))
    arm = dict(model="spt", data=str(tmp_path / "train.npz"), val=str(tmp_path / "val.npz"),
               out=str(tmp_path / "ck" / "a"), run_dir=str(tmp_path / "run"),
               model_args=TINY_SPT, epochs=1, batch_size=10, threads=1, seed=3, augment="arm")
    assert "val_accuracy" in train(TrainConfig(**arm), progress=False)


def test_absolute_arm_angles_are_a_shear_and_conventions_keep_exact_distances(tmp_path):
    """The other reading of theta2 (link 2's orientation, not its angle from link 1) is the
    builder's relative space sheared, cell (i, j) from (i, j - i), in the builder, in
    make_dataset and in --augment conventions (which searches its distances again); every
    torus symmetry keeps the exact distances, and the arm's are among them."""
    import numpy as np

    from planners.checkpoints import load_model
    from planners.domains.manip import configuration_space, random_circles, shear_theta2
    from planners.exact import action_distances
    from planners.train import (
        AUGMENT,
        arm_as_torus,
        arm_symmetries,
        arm_symmetry,
        convention,
        conventions,
        torus_symmetries,
        torus_symmetry,
    )

    for m in (18, 12):
        circles = random_circles(np.random.default_rng(m), 60, 1, 5)
        rel, absolute = configuration_space(circles, m), configuration_space(circles, m, "absolute")
        assert (absolute == shear_theta2(rel)).all() and (absolute != rel).any()
    spec = dict(domain="manip", size=9, count=8, seed=4)
    a, b = (generate(DatasetSpec(**spec, arm_angles=x), progress=False)
            for x in ("relative", "absolute"))
    assert np.array_equal(a["circles"], b["circles"], equal_nan=True)
    assert (b["maps"] == shear_theta2(a["maps"])).all()
    assert "orientation" in json.loads(str(b["meta"]))["arm"]["theta"]
    with pytest.raises(ValueError, match="arm angles"):
        generate(DatasetSpec(**{**spec, "arm_angles": "polar"}), progress=False)

    m = 6
    data = generate(DatasetSpec("manip", m, 5, seed=5), progress=False)
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"]).long()
    dists = torch.from_numpy(data["dist"].astype("float32"))
    group, seen = torus_symmetries(m), set()
    assert len(group) == 8 * m * m
    for which in group:
        mm, g, d = torus_symmetry(maps, goals, dists, which)
        assert (mm[torch.arange(len(mm)), g[:, 0], g[:, 1]] == 0).all()  # goal still free
        assert (action_distances(mm.numpy(), g.numpy(), torus=True) == d.numpy()).all(), which
        seen.add(mm.numpy().tobytes())
    assert len(seen) == len(group)
    for k, mirror in arm_symmetries(m):
        arm = arm_symmetry(maps, goals, dists, (k, mirror))
        same = torus_symmetry(maps, goals, dists, arm_as_torus(k, mirror, m))
        assert all((x == y).all() for x, y in zip(arm, same, strict=True)), (k, mirror)
    both = conventions(m)  # half the arm's own, half all others (relative or absolute)
    assert len(both) == 4 * len(group) and AUGMENT["conventions"].torus
    own = {(False, *arm_as_torus(k, r, m)) for k, r in arm_symmetries(m)}
    assert sum(e in own for e in both) == 2 * len(group) + len(own)
    assert sum(e[0] for e in both) == len(group)
    sheared, moved = shear_theta2(data["maps"], data["goals"])
    for which in (both[0], both[2 * len(group)], both[-1]):
        mm, g, d = convention(maps, goals, dists, which)
        assert d.dtype == dists.dtype
        assert (action_distances(mm.numpy(), g.numpy(), torus=True) == d.numpy()).all(), which
    mm, g, _ = convention(maps, goals, dists, both[3 * len(group)])  # absolute, identity
    assert (mm.numpy() == sheared).all() and (g.numpy() == moved).all()
    # a short run with it
    for name, seed in (("train", 1), ("val", 2)):
        save_dataset(tmp_path / f"{name}.npz",
                     generate(DatasetSpec("manip", 6, 20, seed=seed), progress=False))
    run = dict(model="spt", data=str(tmp_path / "train.npz"), val=str(tmp_path / "val.npz"),
               out=str(tmp_path / "ck" / "a"), run_dir=str(tmp_path / "run"),
               model_args=TINY_SPT, epochs=1, batch_size=10, threads=1, seed=3,
               augment="conventions")
    assert "val_accuracy" in train(TrainConfig(**run), progress=False)
    save_dataset(tmp_path / "abs.npz", generate(DatasetSpec("manip", 6, 20, seed=1,
                                                            arm_angles="absolute"), progress=False))
    with pytest.raises(ValueError, match="absolute already"):
        train(TrainConfig(**{**run, "data": str(tmp_path / "abs.npz")}), progress=False)
    # experiments/arm_conventions.py scores it in each convention; as generated = planners.evaluate
    import importlib.util

    from conftest import REPO

    spec_ = importlib.util.spec_from_file_location("conv", REPO / "experiments/arm_conventions.py")
    conv = importlib.util.module_from_spec(spec_)
    spec_.loader.exec_module(conv)
    out = tmp_path / "conv.json"
    assert conv.main(["--checkpoints", run["out"], "--data", run["val"], "--maps", "12",
                      "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["convention"] for r in rows] == list(conv.CONVENTIONS)
    val = load_dataset(run["val"])
    first = {k: val[k][:12] for k in ("maps", "goals", "dist")} | {"meta": val["meta"]}
    planner = model_planner(load_model(run["out"])[0], "cpu")
    key = run["out"].removeprefix("checkpoints/")
    assert rows[0][key] == pytest.approx(100 * evaluate(planner, first)["accuracy"])
    assert len({r[key] for r in rows}) > 1  # the conventions are other maps
    with pytest.raises(SystemExit):  # one checkpoint twice would be one column
        conv.main(["--checkpoints", run["out"], run["out"], "--data", run["val"],
                   "--json", str(out)])
    save_dataset(tmp_path / "nav.npz", generate(DatasetSpec("nav", 6, 5), progress=False))
    with pytest.raises(SystemExit):  # bounded maps are refused
        conv.main(["--checkpoints", run["out"], "--data", str(tmp_path / "nav.npz"),
                   "--json", str(out)])


def test_init_may_change_k_alone(tiny_sets, tmp_path):
    """VIN's and GPPN's weights do not depend on K: a start with another K is taken (the
    larger maps' warm starts, M = 15 -> 30), and recorded; another width is refused."""
    tiny_gppn = {"k": 2, "hidden": 4, "kernel": 3}
    first = config(tiny_sets, tmp_path / "a", model="gppn", epochs=1, model_args=tiny_gppn,
                   out=str(tmp_path / "a" / "ck" / "gppn_tiny"))
    train(first, progress=False)
    warm = config(tiny_sets, tmp_path / "b", model="gppn", epochs=1, lr=0.0, init=first.out,
                  model_args={**tiny_gppn, "k": 5}, out=str(tmp_path / "b" / "ck" / "gppn_k5"))
    train(warm, progress=False)
    info = json.loads((tmp_path / "b" / "ck" / "gppn_k5.json").read_text())
    assert info["config"]["k"] == 5 and info["init"]["config"]["k"] == 2
    assert info["init"]["checkpoint"] == first.out and info["init"]["train_size"] == 6
    start, _ = load_model(first.out)
    warmed, _ = load_model(warm.out)
    for name, value in start.state_dict().items():  # lr 0: the same weights, another K
        assert torch.equal(value, warmed.state_dict()[name])
    wider = config(tiny_sets, tmp_path / "c", model="gppn", init=first.out,
                   model_args={**tiny_gppn, "hidden": 6}, out=str(tmp_path / "c" / "g"))
    with pytest.raises(ValueError, match="may change only k"):
        train(wider, progress=False)


def test_init_starts_from_a_checkpoint_and_checks_it(tiny_sets, tmp_path):
    first = config(tiny_sets, tmp_path / "a", epochs=2)
    train(first, progress=False)
    warm = config(tiny_sets, tmp_path / "b", epochs=1, init=first.out, augment="dihedral")
    train(warm, progress=False)
    info = json.loads((tmp_path / "b" / "ck" / "spt_tiny.json").read_text())
    assert info["init"]["training"]["epochs"] == 2 and info["training"]["augment"] == "dihedral"
    # with lr 0 a warm start validates exactly as the checkpoint it starts from, a cold one not
    cold = train(config(tiny_sets, tmp_path / "c", epochs=1, lr=0.0), progress=False)
    warm_zero = train(config(tiny_sets, tmp_path / "d", epochs=1, lr=0.0, init=first.out),
                      progress=False)
    start = json.loads((tmp_path / "a" / "ck" / "spt_tiny.json").read_text())["validation"]
    assert warm_zero["val_loss"] == pytest.approx(start["val_loss"], rel=1e-5)
    assert warm_zero["val_loss"] != pytest.approx(cold["val_loss"], rel=1e-3)
    other = config(tiny_sets, tmp_path / "e", init=first.out, model_args={**TINY_SPT, "d": 8})
    with pytest.raises(ValueError, match="differ"):
        train(other, progress=False)
    with pytest.raises(ValueError, match="augment"):
        train(config(tiny_sets, tmp_path / "f", augment="rotate"), progress=False)
    for augment in ("arm", "torus", "conventions"):
        with pytest.raises(ValueError, match="wrap-around"):
            train(config(tiny_sets, tmp_path / "g", augment=augment), progress=False)


def test_ignore_unreachable_leaves_only_the_free_cells_no_path_reaches_out():
    from planners.train import parse_args, planning_loss

    maps = torch.tensor([[[0, 0, 1], [1, 1, 1], [0, 0, 1]]], dtype=torch.uint8)  # row 2 cut off
    target = torch.tensor([[[0.0, 1.0, -1.0], [-1.0, -1.0, -1.0], [-1.0, -1.0, -1.0]]])
    pred = torch.tensor([[[0.5, 1.0, 0.0], [-1.0, -3.0, -1.0], [9.0, 7.0, -1.0]]],
                        requires_grad=True)
    full = planning_loss(pred, maps, target)
    assert full.item() == pytest.approx((0.25 + 0 + 1 + 0 + 4 + 0 + 100 + 64 + 0) / 9)
    kept = planning_loss(pred, maps, target, ignore_unreachable=True)
    assert kept.item() == pytest.approx((0.25 + 0 + 1 + 0 + 4 + 0 + 0) / 7)  # obstacles stay
    kept.backward()
    assert pred.grad[0, 2, :2].abs().sum() == 0 and pred.grad[0, 0, 0] != 0
    assert parse_args(["--model", "spt", "--data", "a", "--val", "b", "--out", "c",
                       "--ignore-unreachable"]).ignore_unreachable
    assert not parse_args(["--model", "spt", "--data", "a", "--val", "b", "--out", "c"]
                          ).ignore_unreachable

"""The race's bookkeeping scripts (issue 13) in a scratch checkout: which GPPN width goes on
to stage 2, and a finished run not trained again on another machine."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).parents[1]


def home(name: str) -> str:
    """The folder of the checkout that holds script ``name``: scripts/ (the product's) or
    experiments/ (the race's and the probes')."""
    return "scripts" if (REPO / "scripts" / name).exists() else "experiments"


def place(root: Path, *names: str) -> None:
    """Copy scripts into the scratch checkout ``root``, each into the folder it has here."""
    for name in names:
        (root / home(name)).mkdir(parents=True, exist_ok=True)
        shutil.copy(REPO / home(name) / name, root / home(name))
RACE = "checkpoints/archive/race"  # where the race's stages are kept
HEAD = "step,epoch,lr,train_loss,val_loss,val_accuracy,seconds\n"


@pytest.fixture
def root(tmp_path) -> Path:
    """A checkout with the race scripts, the four race datasets (empty files: present, so
    ``need`` makes none) and a Python that fails if anything tries to train."""
    place(tmp_path, "race.sh", "race_park.sh", "race_winner.sh", "race_rows.sh", "datasets.sh")
    (tmp_path / "data").mkdir()
    for name in ("nav15_train", "nav15_val", "manip18_train", "manip18_val"):
        (tmp_path / "data" / f"{name}.npz").touch()
    for d in ("checkpoints/archive/race", "results/race"):
        (tmp_path / d).mkdir(parents=True)
    return tmp_path


def record(root: Path, where: str, name: str, acc: float, epochs_logged: float) -> None:
    """A stage's candidate record in ``where`` and its log in results/race/."""
    info = {"training": {"epochs": 4, "val": "data/nav15_val.npz", "val_maps": 2000},
            "validation": {"val_accuracy": acc, "step": 9000}}
    (root / where / f"{name}.json").write_text(json.dumps(info))
    (root / "results/race" / f"{name}_log.csv").write_text(
        HEAD + f"9000,{epochs_logged},0.1,1.0,1.0,{acc},100\n")


def script(root: Path, name: str, *args: str, python: str | None = None):
    env = {**os.environ, "PY": python or sys.executable}
    return subprocess.run(["bash", str(root / home(name) / name), *args], capture_output=True,
                          text=True, env=env, timeout=120)


def test_the_gppn_width_better_on_validation_goes_on_once_both_stage_1s_are_done(root):
    record(root, "checkpoints/archive/race", "gppn_manip18_k10h64_s1", 0.9951, 4.0)
    record(root, "results/race", "gppn_manip18_k20h32_s1", 0.9569, 1.38)  # weights lost, cut
    cut = script(root, "race_winner.sh", "manip18")
    assert cut.returncode == 1 and "reached 1.38 of its 4 epochs" in cut.stderr
    record(root, "results/race", "gppn_manip18_k20h32_s1", 0.9960, 4.0)
    won = script(root, "race_winner.sh", "manip18")
    assert won.returncode == 0 and won.stdout == "k20h32\n"
    assert "99.51% validation" in won.stderr and "99.60% validation" in won.stderr
    missing = script(root, "race_winner.sh", "nav15")
    assert missing.returncode == 1 and "gppn_nav15_k20h32_s1.json: no record" in missing.stderr


def test_a_stage_3_lane_runs_the_rows_the_final_table_scores(root):
    """experiments/race_queue.sh: a domain's stage 3 lanes run exactly
    experiments/race_rows.sh's rows (SPT alone; VIN, then GPPN at the width better on
    validation after stage 1)."""
    place(root, "race_queue.sh")
    (root / "experiments/race.sh").write_text('echo "RUN $1 $2"\n')
    record(root, "checkpoints/archive/race", "gppn_manip18_k10h64_s1", 0.9955, 4.0)
    record(root, "checkpoints/archive/race", "gppn_manip18_k20h32_s1", 0.9781, 4.0)
    assert script(root, "race_queue.sh", "spt3m").stdout == "RUN spt_manip18_base_s3 1\n"
    lane = script(root, "race_queue.sh", "gppn3m", "2")
    assert lane.stdout == "RUN vin_manip18_k30_s3 2\nRUN gppn_manip18_k10h64_s3 2\n"
    record(root, "checkpoints/archive/race", "gppn_manip18_k20h32_s1", 0.9960, 4.0)
    assert script(root, "race_queue.sh", "gppn3m").stdout.endswith("gppn_manip18_k20h32_s3 1\n")
    cut = script(root, "race_queue.sh", "gppn3")  # navigation's stage 1s not recorded here
    assert cut.returncode != 0 and "RUN" not in cut.stdout
    assert "unknown lane" in script(root, "race_queue.sh", "spt4").stderr


def test_a_finished_run_is_not_trained_again_and_an_unfinished_one_is(root):
    name = "vin_nav15_k30_s1"
    record(root, "checkpoints/archive/race", name, 0.80, 4.0)
    shutil.copy(root / "checkpoints/archive/race" / f"{name}.json", root / "results/race")
    done = script(root, "race.sh", name, "1", python="false")
    assert done.returncode == 0 and f"{name}: finished" in done.stderr
    # the candidate is not the logged run's (a restart's, its weights the lost run's): train
    (root / "checkpoints/archive/race" / f"{name}.json").write_text('{"validation": {}}')
    again = script(root, "race.sh", name, "1", python="false")
    assert again.returncode != 0 and "finished" not in again.stderr


@pytest.mark.slow
def test_ship_moves_the_first_release_aside_and_ships_a_stage_3_only_where_it_is_better(root):
    """experiments/race_ship.sh nav15: once every row's stage 3 has logged its 4 epochs, each
    model ships the better of its stages 2 and 3 on validation (GPPN's and SPT's stage 3 here, VIN's
    stage 2), the first release's files move to checkpoints/archive/v1/ and the mapper record that
    planned through one points at it (SHA-256 unchanged); until then nothing moves, a rerun
    changes nothing, and stages validated on different maps are refused."""
    place(root, "race_ship.sh", "race_rows.sh")
    ck = root / "checkpoints"
    for name, acc in (("gppn_nav15_k20h32_s1", 0.9935), ("gppn_nav15_k10h64_s1", 0.9950),
                      ("gppn_nav15_k10h64_s2", 0.9957), ("gppn_nav15_k10h64_s3", 0.9961),
                      ("vin_nav15_k30_s2", 0.80), ("vin_nav15_k30_s3", 0.79),
                      ("spt_nav15_base_s3", 0.9925)):
        record(root, "checkpoints/archive/race", name, acc, 4.0)
        shutil.copy(ck / "archive" / "race" / f"{name}.json", root / "results/race")
        (ck / "archive" / "race" / f"{name}.safetensors").write_bytes(f"race {name}".encode())
    for model, acc in (("spt", 0.9920), ("gppn", 0.9950), ("vin", 0.80)):
        (ck / f"{model}_nav15.safetensors").write_bytes(f"first {model}".encode())
        record(root, "checkpoints", f"{model}_nav15", acc, 4.0)
    from planners.checkpoints import weights_sha256

    first_spt = weights_sha256(ck / "spt_nav15")
    mapper = {"kind": "e2e_nav", "planner": {
        "model": "spt", "checkpoint": "checkpoints/spt_nav15", "sha256": first_spt}}
    (ck / "e2e_spt_nav15.json").write_text(json.dumps(mapper, indent=2))
    env_python = {"PYTHONPATH": str(REPO)}

    def ship():
        return subprocess.run(["bash", str(root / "experiments" / "race_ship.sh"), "nav15"],
                              capture_output=True, text=True, timeout=120,
                              env={**os.environ, "PY": sys.executable, **env_python})

    record(root, "results/race", "vin_nav15_k30_s3", 0.79, 2.5)  # VIN's stage 3 still going
    cut = ship()
    assert cut.returncode == 1 and "vin_nav15_k30_s3: not finished" in cut.stderr
    assert not (ck / "archive" / "v1").exists()
    assert (ck / "gppn_nav15.safetensors").read_bytes() == b"first gppn"
    record(root, "results/race", "vin_nav15_k30_s3", 0.79, 4.0)
    for run in range(2):  # the rerun: the same files
        done = ship()
        assert done.returncode == 0, done.stderr
        for model, row in (("gppn", "archive/race/gppn_nav15_k10h64_s3"),
                           ("spt", "archive/race/spt_nav15_base_s3"),
                           ("vin", "archive/race/vin_nav15_k30_s2")):
            shipped, first = ck / f"{model}_nav15", ck / "archive" / "v1" / f"{model}_nav15"
            assert (shipped.with_suffix(".safetensors").read_bytes()
                    == (ck / row).with_suffix(".safetensors").read_bytes()), model
            assert (shipped.with_suffix(".json").read_text()
                    == (ck / row).with_suffix(".json").read_text())
            assert first.with_suffix(".safetensors").read_bytes() == f"first {model}".encode()
        moved = json.loads((ck / "e2e_spt_nav15.json").read_text())["planner"]
        assert moved == {**mapper["planner"], "checkpoint": "checkpoints/archive/v1/spt_nav15"}
        assert ("planner now at" in done.stdout) == (run == 0)
        assert "99.25% validation for checkpoints/archive/race/spt_nav15_base_s3" in done.stderr
    # a stage 3 validated on other maps than its stage 2 is refused
    info = json.loads((ck / "archive" / "race" / "gppn_nav15_k10h64_s3.json").read_text())
    info["training"]["val_maps"] = 500
    (ck / "archive" / "race" / "gppn_nav15_k10h64_s3.json").write_text(json.dumps(info))
    shutil.copy(ck / "archive" / "race" / "gppn_nav15_k10h64_s3.json", root / "results/race")
    other = ship()
    assert other.returncode == 1 and "validated on different maps" in other.stderr
    assert "nothing shipped" in other.stderr


def test_the_final_table_scores_no_unfinished_run(root):
    """experiments/race_eval.sh refuses a domain while a row's last stage (stage 3) has not
    logged its 4 epochs (the candidate so far would be scored as final)."""
    place(root, "race_eval.sh", "race_rows.sh")
    for name in ("manip18_test", "manip18_more"):
        (root / "data" / f"{name}.npz").touch()
    for name in ("gppn_manip18_k20h32_s1", "gppn_manip18_k10h64_s1", "spt_manip18_base_s2",
                 "spt_manip18_base_s3"):
        record(root, "checkpoints/archive/race", name, 0.99, 4.0)
        shutil.copy(root / "checkpoints/archive/race" / f"{name}.json", root / "results/race")
    record(root, "results/race", "spt_manip18_base_s3", 0.99, 1.5)  # still going
    cut = script(root, "race_eval.sh", "manip18")
    assert cut.returncode == 1 and "spt_manip18_base_s3: not finished" in cut.stderr
    assert not (root / "results/race/final").exists()


def test_gpu_large_trains_resumably_across_calls_with_its_state_kept_in_the_tree(tmp_path):
    """scripts/gpu_large.sh, here on the CPU with tiny sets and a tiny SPT: a call cut after
    its first step (its minutes spent) hands back the resume state, --keep puts it in the
    tracked tree, and the next call on a bare machine (no runs/) resumes and finishes it,
    scoring the best checkpoint; the state travels in checkpoints/gpu/parked/."""
    from planners.datasets import DatasetSpec, generate, save_dataset

    root = tmp_path / "repo"
    place(root, "gpu_large.sh", "datasets.sh")
    for split, seed, count in (("train", 1, 70), ("val", 2, 10)):
        save_dataset(root / "data" / f"nav30_{split}.npz",
                     generate(DatasetSpec("nav", 5, count, seed=seed), progress=False))
    env = {**os.environ, "PY": sys.executable, "PYTHONPATH": str(REPO),
           "DEVICE": "cpu", "EPOCHS": "2", "MODEL_ARGS": "d=8 layers=1 heads=2 d_fc=16"}

    def call(*args: str, out: Path) -> subprocess.CompletedProcess:
        proc = subprocess.run(["bash", str(root / "scripts" / "gpu_large.sh"), *args],
                              capture_output=True, text=True, env={**env, "OUT": str(out)},
                              timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        return proc

    first = call("spt_nav30", "1e-9", out=tmp_path / "out1")
    assert "at step 1\n" in first.stdout and not (tmp_path / "out1" / "spt_nav30.json").exists()
    call("--keep", "spt_nav30", str(tmp_path / "out1"), out=tmp_path / "unused")
    shutil.rmtree(root / "runs")  # the next call is on a bare machine
    second = call("spt_nav30", "5", out=tmp_path / "out2")
    assert "resuming spt_nav30 from checkpoints/gpu/parked/spt_nav30" in second.stdout
    assert "| 1/4 [" in second.stderr  # the trainer started at step 1 of 4 (2 epochs of 2)
    assert "at step 4\n" in second.stdout
    score = json.loads((tmp_path / "out2" / "val.json").read_text())
    assert score["maps"] == 10 and score["device"] == "cpu"
    rows = (tmp_path / "out2" / "log.csv").read_text().splitlines()
    assert rows[0].startswith("step,") and rows[-1].startswith("4,")
    assert call("--keep", "spt_nav30", str(tmp_path / "out2"), out=tmp_path / "unused")
    assert (root / "checkpoints/gpu/spt_nav30.safetensors").exists()
    bad = subprocess.run(["bash", str(root / "scripts" / "gpu_large.sh"), "spt_nav99"],
                         capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "unknown run spt_nav99" in bad.stderr


FAKE_OLD_TRAINER = '''
"""A trainer from before planners.train caught SIGTERM: it saves a resume state (weights,
then JSON, each by rename) every 0.3 s and dies at once on SIGTERM."""
import json, os, sys, time
run = sys.argv[sys.argv.index("--run-dir") + 1]
os.makedirs(run, exist_ok=True)
for f in ("log.csv", "config.json"):
    open(os.path.join(run, f), "w").write("x\\n")
step = 0
while True:
    step += 1
    saves = (("resume.safetensors", f"w{step}"), ("resume.json", json.dumps({"step": step})))
    for f, text in saves:
        open(os.path.join(run, f + ".tmp"), "w").write(text)
        os.replace(os.path.join(run, f + ".tmp"), os.path.join(run, f))
    time.sleep(0.3)
'''


def test_race_stop_waits_for_the_next_save_of_a_trainer_that_does_not_catch_sigterm(tmp_path):
    """The fallback of experiments/race_stop.sh: a trainer without a SIGTERM handler would lose
    the steps since its last save, so the script waits until the saved step moves on, then
    kills it and parks that newer state (weights and JSON of the same step)."""
    import time

    place(tmp_path, "race_stop.sh", "race_park.sh")
    (tmp_path / "planners").mkdir()
    (tmp_path / "planners" / "__init__.py").touch()
    (tmp_path / "planners" / "train.py").write_text(FAKE_OLD_TRAINER)
    run = tmp_path / "runs/race/old"
    trainer = subprocess.Popen([sys.executable, "-m", "planners.train", "--run-dir",
                                "runs/race/old"], cwd=tmp_path)
    try:
        while not (run / "resume.json").exists():
            time.sleep(0.05)
        before = json.loads((run / "resume.json").read_text())["step"]
        done = script(tmp_path, "race_stop.sh", "old")
    finally:
        trainer.kill()
    assert trainer.wait() == -15, "killed by the script's SIGTERM, not by the test"
    assert done.returncode == 0, done.stderr
    parked = tmp_path / "checkpoints/archive/race/parked/old"
    step = json.loads((parked / "resume.json").read_text())["step"]
    assert step > before and (parked / "resume.safetensors").read_text() == f"w{step}"
    assert f"old: stopped at step {step}" in done.stdout


def test_stage_3_goes_on_from_stage_2_and_spt_navigation_from_the_shipped_one(root):
    """experiments/race.sh NAME_s3: stage 2's recipe (the domain's augmentation) from the run's
    stage 2 (another seed), in both domains; SPT navigation's stage 2 is the first release's
    checkpoints/spt_nav15."""
    for name, init, augment in (
            ("gppn_nav15_k10h64_s3", f"{RACE}/gppn_nav15_k10h64_s2", "dihedral"),
            ("spt_nav15_base_s3", "checkpoints/spt_nav15", "dihedral"),
            ("spt_manip18_base_s3", f"{RACE}/spt_manip18_base_s2", "conventions"),
            ("gppn_manip18_k10h64_s3", f"{RACE}/gppn_manip18_k10h64_s2", "conventions")):
        run = script(root, "race.sh", name, "1", python="echo")  # prints the trainer's line
        args = run.stdout.split()
        assert args[:2] == ["-m", "planners.train"], run.stderr
        assert args[args.index("--init") + 1] == init
        assert args[args.index("--seed") + 1] == "2"
        assert args[args.index("--augment") + 1] == augment
        assert args[args.index("--data") + 1] == f"data/{name.split('_')[1]}_train.npz"
        assert args[args.index("--out") + 1] == f"{RACE}/{name}"
    (root / "checkpoints/archive/v1").mkdir()  # once a stage 3 is shipped in its place: the first
    (root / "checkpoints/archive/v1/spt_nav15.json").write_text("{}")
    moved = script(root, "race.sh", "spt_nav15_base_s3", "1", python="echo").stdout.split()
    assert moved[moved.index("--init") + 1] == "checkpoints/archive/v1/spt_nav15"
    bad = script(root, "race.sh", "spt_nav15_base_s4", "1", python="echo")
    assert bad.returncode == 2 and "unknown run" in bad.stderr

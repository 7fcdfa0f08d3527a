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


#: A stand-in for scripts/large_maps.py in the scratch checkout of the GPU script's test: its
#: one run ``spt_nav30`` has two legs; each call trains one step of the leg it is on (a leg is
#: two steps) into the queue folder, and a finished leg is kept as the real queue keeps it.
FAKE_QUEUE = r"""
import json, os, sys
from pathlib import Path
args = sys.argv[1:]
if args[0] == "status":
    print("spt_nav30_l1 status line")
    sys.exit(0)
assert args[:4] == ["run", "spt", "--only", "spt_nav30"], args
assert args[args.index("--device") + 1] == "cuda" and args[args.index("--minutes") + 1] == "5"
queue = Path(os.environ["SPT_QUEUE_RUNS"])
for k in (1, 2):
    leg = f"spt_nav30_l{k}"
    if Path(f"checkpoints/archive/large/{leg}.json").exists():
        continue
    state = queue / leg
    step = json.loads((state / "resume.json").read_text())["step"] if state.exists() else 0
    state.mkdir(parents=True, exist_ok=True)
    (state / "resume.json").write_text(json.dumps({"step": step + 1}))
    (state / "resume.safetensors").write_text(f"state {step + 1}")
    (state / "log.csv").write_text(f"step\n{step + 1}\n")
    (queue / "best").mkdir(exist_ok=True)
    (queue / "best" / f"{leg}.json").write_text(json.dumps({"best_step": 1}))
    if step + 1 < 2:
        sys.exit(4)  # stopped at the minutes
    for d in ("checkpoints/archive/large", "results/large"):
        Path(d).mkdir(parents=True, exist_ok=True)
    Path(f"checkpoints/archive/large/{leg}.safetensors").write_text("weights")
    Path(f"checkpoints/archive/large/{leg}.json").write_text("{}")
    Path(f"results/large/{leg}_log.csv").write_text("step\n2\n")
    sys.exit(4)
"""


def test_gpu_large_runs_the_queues_legs_and_carries_a_cut_leg_between_calls(tmp_path):
    """scripts/gpu_large.sh runs the queue's own legs (large_maps.py, here a stand-in) on
    cuda for its minutes; what comes back through $OUT is the legs finished (kept by --keep
    where both CPU lanes see them) and the cut leg's state with its best so far (kept in
    checkpoints/gpu/queue, which the next call, on a bare machine, carries and resumes)."""
    root = tmp_path / "repo"
    place(root, "gpu_large.sh")
    (root / "scripts" / "large_maps.py").write_text(FAKE_QUEUE)
    env = {**os.environ, "PY": sys.executable}

    def call(*args: str, out: Path) -> subprocess.CompletedProcess:
        proc = subprocess.run(["bash", str(root / "scripts" / "gpu_large.sh"), *args],
                              capture_output=True, text=True, cwd=root,
                              env={**env, "OUT": str(out)}, timeout=60)
        assert proc.returncode == 0, proc.stderr[-2000:]
        return proc

    def machine_after_call(out: Path) -> None:
        """What the device machine leaves: only $OUT comes back."""
        for d in ("checkpoints/gpu/queue", "checkpoints/archive", "results"):
            shutil.rmtree(root / d, ignore_errors=True)
        assert (out / "device.txt").exists() and (out / "status.txt").exists()

    def carry_back() -> None:
        """The device tool's carry: the tree's tracked files and checkpoints/gpu/queue."""
        for d, kept in saved.items():
            shutil.rmtree(root / d, ignore_errors=True)
            if kept.exists():
                shutil.copytree(kept, root / d)

    saved = {}
    out1 = tmp_path / "out1"
    call("spt_nav30", "5", out=out1)  # step 1 of leg 1, then the minutes ran out
    machine_after_call(out1)
    assert json.loads((out1 / "queue/spt_nav30_l1/resume.json").read_text())["step"] == 1
    assert (out1 / "queue/best/spt_nav30_l1.json").exists() and not list((out1 / "kept").iterdir())
    call("--keep", "spt_nav30", str(out1), out=tmp_path / "unused")  # back here
    assert (root / "checkpoints/gpu/queue/spt_nav30_l1/resume.safetensors").read_text() == \
        "state 1" and (root / "checkpoints/gpu/queue/best/spt_nav30_l1.json").exists()
    for d in ("checkpoints/gpu/queue", "checkpoints/archive", "results"):
        saved[d] = tmp_path / "saved" / d
        shutil.rmtree(saved[d], ignore_errors=True)
        if (root / d).exists():
            shutil.copytree(root / d, saved[d])
    carry_back()
    out2 = tmp_path / "out2"
    call("spt_nav30", "5", out=out2)  # resumes leg 1 at its step and finishes it
    machine_after_call(out2)
    assert (out2 / "kept/spt_nav30_l1.safetensors").exists()
    assert (out2 / "results/spt_nav30_l1_log.csv").exists()
    assert not (out2 / "queue/spt_nav30_l1").exists()  # finished: its state is spent
    assert "spt_nav30_l1 status line" in (out2 / "status.txt").read_text()
    carry_back()
    call("--keep", "spt_nav30", str(out2), out=tmp_path / "unused")
    assert (root / "checkpoints/archive/large/spt_nav30_l1.json").exists()
    assert (root / "results/large/spt_nav30_l1_log.csv").exists()
    assert not (root / "checkpoints/gpu/queue/spt_nav30_l1").exists()
    assert not list((root / "checkpoints/gpu/queue/best").glob("spt_nav30_l1.*"))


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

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

SCRIPTS = Path(__file__).parents[1] / "scripts"
HEAD = "step,epoch,lr,train_loss,val_loss,val_accuracy,seconds\n"


@pytest.fixture
def root(tmp_path) -> Path:
    """A checkout with the race scripts, the four race datasets (empty files: present, so
    ``need`` makes none) and a Python that fails if anything tries to train."""
    (tmp_path / "scripts").mkdir()
    for script in ("race.sh", "race_park.sh", "race_winner.sh", "datasets.sh"):
        shutil.copy(SCRIPTS / script, tmp_path / "scripts")
    (tmp_path / "data").mkdir()
    for name in ("nav15_train", "nav15_val", "manip18_train", "manip18_val"):
        (tmp_path / "data" / f"{name}.npz").touch()
    for d in ("checkpoints/race", "results/race"):
        (tmp_path / d).mkdir(parents=True)
    return tmp_path


def record(root: Path, where: str, name: str, acc: float, epochs_logged: float) -> None:
    """A stage's candidate record in ``where`` and its log in results/race/."""
    info = {"training": {"epochs": 4}, "validation": {"val_accuracy": acc, "step": 9000}}
    (root / where / f"{name}.json").write_text(json.dumps(info))
    (root / "results/race" / f"{name}_log.csv").write_text(
        HEAD + f"9000,{epochs_logged},0.1,1.0,1.0,{acc},100\n")


def script(root: Path, name: str, *args: str, python: str | None = None):
    env = {**os.environ, "PY": python or sys.executable}
    return subprocess.run(["bash", str(root / "scripts" / name), *args], capture_output=True,
                          text=True, env=env, timeout=120)


def test_the_gppn_width_better_on_validation_goes_on_once_both_stage_1s_are_done(root):
    record(root, "checkpoints/race", "gppn_manip18_k10h64_s1", 0.9951, 4.0)
    record(root, "results/race", "gppn_manip18_k20h32_s1", 0.9569, 1.38)  # weights lost, cut
    cut = script(root, "race_winner.sh", "manip18")
    assert cut.returncode == 1 and "reached 1.38 of its 4 epochs" in cut.stderr
    record(root, "results/race", "gppn_manip18_k20h32_s1", 0.9960, 4.0)
    won = script(root, "race_winner.sh", "manip18")
    assert won.returncode == 0 and won.stdout == "k20h32\n"
    assert "99.51% validation" in won.stderr and "99.60% validation" in won.stderr
    missing = script(root, "race_winner.sh", "nav15")
    assert missing.returncode == 1 and "gppn_nav15_k20h32_s1.json: no record" in missing.stderr


def test_a_finished_run_is_not_trained_again_and_an_unfinished_one_is(root):
    name = "vin_nav15_k30_s1"
    record(root, "checkpoints/race", name, 0.80, 4.0)
    shutil.copy(root / "checkpoints/race" / f"{name}.json", root / "results/race")
    done = script(root, "race.sh", name, "1", python="false")
    assert done.returncode == 0 and f"{name}: finished" in done.stderr
    # the candidate is not the logged run's (a restart's, its weights the lost run's): train
    (root / "checkpoints/race" / f"{name}.json").write_text('{"validation": {}}')
    again = script(root, "race.sh", name, "1", python="false")
    assert again.returncode != 0 and "finished" not in again.stderr

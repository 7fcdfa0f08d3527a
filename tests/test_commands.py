"""The three commands the project is known for, through their command lines, run from a folder
of one's own (not the checkout) with their defaults; only sizes are made small by flags.

    python -m e2e.render_dataset scenes/
    python -m e2e.train --planner spt --freeze
    python -m e2e.anytime_eval
"""

from __future__ import annotations

import json

import torch
from conftest import REPO
from test_rendering import write_room

from e2e import anytime_eval, render_dataset
from e2e import train as e2e_train
from planners import checkpoints

torch.set_num_threads(1)
SMALL_RENDER = ["--size", "8", "--maps-per-scene", "6", "--image-size", "64"]
SMALL_TRAIN = ["--image-size", "64", "--epochs", "0.5", "--crops-per-step", "4",
               "--val-every", "2", "--val-maps", "2", "--threads", "1", "--no-bf16"]


def three_rooms(folder):
    (folder / "scenes").mkdir()
    for k, size in enumerate((4.0, 4.5, 5.0)):
        write_room(folder / "scenes" / f"room_{k}.glb", size, seed=k + 1)


def test_the_three_commands_run_as_written_from_another_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    three_rooms(tmp_path)
    assert render_dataset.main(["scenes/", *SMALL_RENDER]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "data" / "rendered" / "summary.json").exists()
    assert "python -m e2e.train --planner spt --freeze\n" in out  # the next command, as is
    summary = json.loads((tmp_path / "data" / "rendered" / "summary.json").read_text())
    assert summary["scenes"] == 3

    assert e2e_train.main(["--planner", "spt", "--freeze", *SMALL_TRAIN]) == 0
    out = capsys.readouterr().out
    run = tmp_path / "runs" / "e2e_spt_nav"
    info = json.loads((run / "checkpoint.json").read_text())
    val = info["training"]["val_scenes"]
    assert f"validating on 1 of 3 scenes of data/rendered: {val[0]}" in out
    assert len(val) == 1 and val[0] in {"room_0", "room_1", "room_2"}
    assert info["val_data"]["scenes"] == val  # validated on those scenes only
    assert sorted(info["data"]["scenes"] + val) == ["room_0", "room_1", "room_2"]
    # the shipped recipe filled the flags not given; the shipped planner and trunk were found
    # in the checkout's checkpoints/ though the working folder has none
    recipe = e2e_train.RECIPES["nav"]
    for key in ("norm", "unseen", "estimator", "flip_rule", "eval_binary", "lr", "slack"):
        assert info["training"][key] == recipe[key], key
    assert info["training"]["init_trunk"] == "checkpoints/depth_nav64"
    assert info["planner"]["sha256"] == checkpoints.weights_sha256(
        checkpoints.SHIPPED / "spt_nav15")
    assert (run / "log.csv").exists() and (run / "checkpoint_last.json").exists()

    rc = anytime_eval.main(["--scenes", "scenes/test/cafe", "--episodes", "1",
                            "--planner", "spt", "fmm", "--no-gif"])
    assert rc == 0
    report = json.loads((tmp_path / "runs" / "anytime" / "anytime.json").read_text())
    assert set(report["planners"]) == {"spt", "fmm"} and len(report["episodes"]) == 1


def test_training_before_rendering_names_the_command_that_makes_the_data(
        tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert e2e_train.main(["--planner", "spt", "--freeze"]) == 2
    err = capsys.readouterr().err
    assert "data/rendered: no training data there yet" in err
    assert "python -m e2e.render_dataset scenes/\n" in err
    assert not (tmp_path / "runs").exists()
    assert e2e_train.main(["--planner", "spt", "--freeze", "--data", "mine"]) == 2
    assert "python -m e2e.render_dataset scenes/ --out mine" in capsys.readouterr().err


def test_a_split_by_scene_needs_two_scenes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenes").mkdir()
    write_room(tmp_path / "scenes" / "alone.glb", 4.0, seed=1)
    assert render_dataset.main(["scenes/", *SMALL_RENDER]) == 0
    assert e2e_train.main(["--planner", "spt", "--freeze", *SMALL_TRAIN]) == 2
    assert "a split by scene needs two buildings or more" in capsys.readouterr().err


def test_the_split_is_seeded_and_leaves_a_scene_to_train_on():
    names = [f"s{k}" for k in range(10)]
    a = e2e_train.split_scenes(names, 0.2, 0)
    assert a == e2e_train.split_scenes(names, 0.2, 0) and len(a) == 2 and a == sorted(a)
    assert any(e2e_train.split_scenes(names, 0.2, s) != a for s in range(1, 5))
    assert e2e_train.split_scenes(["a", "b"], 0.9, 0) in (["a"], ["b"])


def test_the_storeys_of_a_building_stay_on_one_side_of_the_split():
    names = ["house_z0.00", "house_z3.00", "office", "shop", "tower_z0.00", "tower_z4.00"]
    buildings = ["house", "house", "office", "shop", "tower", "tower"]
    for seed in range(20):
        val = e2e_train.split_scenes(names, 0.5, seed, buildings)
        picked = {b for n, b in zip(names, buildings, strict=True) if n in val}
        assert val == sorted(n for n, b in zip(names, buildings, strict=True) if b in picked)
        assert len(picked) == 2  # half of the four buildings
    # one scene per building: the same draw as without buildings
    assert e2e_train.split_scenes(names, 0.3, 1, names) == e2e_train.split_scenes(names, 0.3, 1)


def test_the_recipe_fills_only_the_flags_not_given():
    cfg = e2e_train.parse_args(["--planner", "gppn", "--freeze", "--lr", "0.002",
                                "--image-size", "64", "--data", "x"])
    assert cfg.lr == 0.002 and cfg.norm == "frozen" and cfg.init_trunk == "checkpoints/depth_nav64"
    assert cfg.out == "runs/e2e_gppn_nav/checkpoint" and cfg.run_dir == "runs/e2e_gppn_nav"
    plain = e2e_train.parse_args(["--recipe", "none", "--data", "x"])
    assert plain.norm == e2e_train.E2EConfig([], "", "").norm == "batch" and plain.lr == 3e-4


def test_a_shipped_checkpoint_missing_names_the_folder_and_the_variable(tmp_path, monkeypatch):
    import pytest

    monkeypatch.setenv(checkpoints.SHIPPED_ENV, str(tmp_path / "nowhere"))
    with pytest.raises(checkpoints.CheckpointError) as e:
        checkpoints.load_navigation_planner("spt")
    msg = str(e.value)
    assert str(tmp_path / "nowhere") in msg and "SPT_CHECKPOINTS" in msg
    assert "does not exist" in msg
    monkeypatch.setenv(checkpoints.SHIPPED_ENV, str(checkpoints.SHIPPED))
    model, _, path = checkpoints.load_navigation_planner("spt")
    assert path == checkpoints.SHIPPED / "spt_nav15"


def test_installed_outside_the_checkout_plans_with_the_shipped_planners(tmp_path):
    """``pip install .`` into a folder of its own, then ``planners.plan --planner spt`` from
    another folder with no variable set: the wheel carries the shipped planner checkpoints
    (setup.py) and plans with them. A mapper, which only a clone has, is refused with the
    folder looked in and the variable named; with the variable it is found."""
    import os
    import shutil
    import subprocess
    import sys

    src, site = tmp_path / "src", tmp_path / "site"  # built from a copy: nothing lands here
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy(REPO / name, src / name)
    for package in ("fileio", "planners", "scenes", "renderers", "e2e"):
        shutil.copytree(REPO / package, src / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(REPO / "checkpoints", src / "checkpoints",
                    ignore=shutil.ignore_patterns("archive", "gpu", "e2e_*"))
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-build-isolation", "--disable-pip-version-check", "--target",
                    str(site), str(src)], check=True, capture_output=True, timeout=300)
    packaged = sorted(p.name for p in (site / "planners" / "shipped").iterdir())
    # every shipped planner (spt_* / gppn_* / vin_* at the top of checkpoints/: M = 15 / 18,
    # Fast Marching, and the larger sizes as they ship), and nothing else
    assert packaged == sorted(p.name for m in ("spt", "gppn", "vin")
                              for p in (REPO / "checkpoints").glob(f"{m}_*")
                              if p.suffix in (".json", ".safetensors"))
    assert {f"{m}_{s}{x}" for m in ("spt", "gppn", "vin") for s in ("nav15", "manip18",
            "nav15_fmm") for x in (".json", ".safetensors")} <= set(packaged)
    assert not (site / "checkpoints").exists()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != checkpoints.SHIPPED_ENV}
    env["PYTHONPATH"] = str(site)
    where = subprocess.run([sys.executable, "-c", "import planners; print(planners.__file__)"],
                           cwd=elsewhere, env=env, capture_output=True, text=True, check=True)
    assert where.stdout.startswith(str(site))  # the installed copy, not the checkout
    cmd = [sys.executable, "-m", "planners.plan",
           str(site / "planners/real_maps/s3dis_area_3/area_3.yaml"), "--start", "3.0", "7.7",
           "--goal", "20.0", "0.0", "--planner", "spt", "--json", "plan.json"]
    planned = subprocess.run(cmd, cwd=elsewhere, env=env, capture_output=True, text=True,
                             timeout=300)
    assert planned.returncode == 0, planned.stderr
    plan = json.loads((elsewhere / "plan.json").read_text())
    assert plan["reached"] and plan["planner"] == "spt"
    mapper = [sys.executable, "-c", "from e2e.model import load_e2e; "
              "load_e2e('checkpoints/e2e_spt_nav15')"]
    lost = subprocess.run(mapper, cwd=elsewhere, env=env, capture_output=True, text=True,
                          timeout=300)
    assert lost.returncode == 1, lost.stderr
    assert str(site / "planners" / "shipped") in lost.stderr and "SPT_CHECKPOINTS" in lost.stderr
    found = subprocess.run(mapper, cwd=elsewhere, capture_output=True, text=True, timeout=300,
                           env={**env, checkpoints.SHIPPED_ENV: str(REPO / "checkpoints")})
    assert found.returncode == 0, found.stderr


def test_scene_names_follow_the_folders(tmp_path):
    name = render_dataset.scene_name
    for folder in ("scenes/cafe", "x/y"):
        (tmp_path / folder).mkdir(parents=True)
    cafe, x = tmp_path / "scenes", tmp_path / "x"
    assert name(cafe / "cafe/scene.glb", cafe) == "cafe"  # the bundled layout
    assert name(cafe / "cafe/scene.glb", cafe / "cafe") == "cafe"
    assert name(cafe / "cafe/scene.glb", cafe / "cafe/scene.glb") == "cafe"  # one mesh
    assert name(x / "a.glb", x) == "a"
    assert name(x / "y/a.glb", x) == "y__a"

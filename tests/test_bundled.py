"""The bundled scenes and maps: what `python -m e2e.render_dataset scenes/` finds, the splits it
writes, the generated scenes' recipe, and that every bundled file says where it came from."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

from e2e import render_dataset
from e2e.train import split_folders
from scenes.generate import main as generate_main

SCENES = REPO / "scenes"
#: The shipped mapper's buildings (checkpoints/e2e_spt_nav15: data/e2e/train and data/e2e/val)
TRAIN = sorted([f"generated_{i:04d}" for i in range(40)] + [
    "small_house", "fetch_test_zone", "fetchit_warehouse", "rmf_hotel_rooms", "rmf_hotel_lobby"])
VAL = sorted([f"val_generated_{i:04d}" for i in range(4)] + [
    "husarion_office", "pal_home", "rmf_office"])


def planned(root: Path, out: Path, **flags) -> list[tuple[str, str, int, int]]:
    args = argparse.Namespace(maps_per_scene=flags.get("maps_per_scene"),
                              seed=flags.get("seed"))
    meshes = render_dataset.find_meshes(root)
    return [(str(d.relative_to(out)), str(m.relative_to(REPO)), a.maps_per_scene, seed)
            for m, d, a, seed in render_dataset.plan_scenes(root, out, meshes, args)]


def test_the_design_cards_render_finds_the_training_and_validation_buildings(tmp_path):
    """`render_dataset scenes/`: exactly the shipped mapper's 45 + 7 buildings, each into its
    split's folder, with the crops and seeds that scripts/e2e_data.sh gave them; furniture,
    the test scenes and the unseen buildings are not looked into."""
    plan = planned(SCENES, tmp_path)
    assert [d for d, *_ in plan] == [f"train/{n}" for n in TRAIN] + [f"val/{n}" for n in VAL]
    assert render_dataset.skipped_folders(SCENES) == [SCENES / "furniture", SCENES / "test",
                                                      SCENES / "unseen"]
    train_seeds = np.random.SeedSequence(10).generate_state(45)
    val_seeds = np.random.SeedSequence(11).generate_state(7)
    assert [(maps, seed) for _, _, maps, seed in plan] == (
        [(500, int(s)) for s in train_seeds] + [(100, int(s)) for s in val_seeds])
    # the split rendered alone (scripts/e2e_data.sh) gets the same scenes, crops and seeds
    alone = planned(SCENES / "train", tmp_path, maps_per_scene=500, seed=10)
    assert [(f"train/{d}", m, n, s) for d, m, n, s in alone] == plan[:45]
    # held-out scenes are rendered by naming their folder, with their render.json
    test = planned(SCENES / "test", tmp_path)
    assert [(d, n) for d, _, n, _ in test] == [("bookstore", 500), ("cafe", 500)]
    flags = planned(SCENES, tmp_path, maps_per_scene=7, seed=3)  # flags win over render.json
    assert {n for _, _, n, _ in flags} == {7}
    assert flags[0][3] == int(np.random.SeedSequence(3).generate_state(45)[0])


def test_the_splits_are_the_shipped_mappers_buildings():
    """scenes/train and scenes/val hold the scenes the shipped mapper's record names."""
    info = json.loads((REPO / "checkpoints" / "e2e_spt_nav15.json").read_text())
    assert sorted(info["data"]["scenes"]) == TRAIN
    assert sorted(info["val_data"]["scenes"]) == VAL


def test_split_settings_are_checked(tmp_path):
    (tmp_path / "render.json").write_text('{"maps_per_scene": "many"}')
    with pytest.raises(ValueError, match="render.json: expected an object"):
        render_dataset.split_settings(tmp_path)
    (tmp_path / "render.json").write_text('{"maps": 3}')
    with pytest.raises(ValueError, match="maps_per_scene and seed"):
        render_dataset.split_settings(tmp_path)
    (tmp_path / "render.json").write_text("{")
    with pytest.raises(ValueError, match="not a JSON object"):
        render_dataset.split_settings(tmp_path)


def test_a_folder_in_splits_trains_on_train_and_validates_on_val(tmp_path):
    for split in ("train", "val"):
        (tmp_path / split / "a").mkdir(parents=True)
        (tmp_path / split / "a" / "scene.json").write_text("{}")
    assert split_folders(str(tmp_path)) == ([str(tmp_path / "train")], str(tmp_path / "val"))
    assert split_folders(str(tmp_path / "train")) == ([str(tmp_path / "train")], "")


@pytest.mark.parametrize("split,count,seed,prefix", [("train", 2, 1000, ""),
                                                     ("val", 1, 2000, "val_")])
def test_the_bundled_generated_scenes_are_their_recipe(tmp_path, split, count, seed, prefix):
    """scenes/{train,val}/GENERATED.txt's commands give the bundled files byte for byte."""
    generate_main(["--count", str(count), "--seed", str(seed), "--out", str(tmp_path)])
    for i in range(count):
        made = tmp_path / f"generated_{i:04d}"
        kept = SCENES / split / f"{prefix}generated_{i:04d}"
        for name in ("scene.glb", "layout.json"):
            assert (made / name).read_bytes() == (kept / name).read_bytes(), kept / name
    assert f"--count {len(list((SCENES / split).glob(prefix + 'generated_*')))} --seed {seed}" \
        in (SCENES / split / "GENERATED.txt").read_text()


def test_every_bundled_mesh_and_map_says_where_it_came_from():
    notice = (REPO / "NOTICE").read_text()
    for mesh in sorted(SCENES.rglob("*.glb")):
        folder = mesh.parent
        if folder.parent.name == "furniture" or folder.name == "furniture":
            continue  # one SOURCE.txt for the furniture models
        if folder.name.startswith(("generated_", "val_generated_")):
            assert (folder.parent / "GENERATED.txt").exists()
            continue
        assert (folder / "SOURCE.txt").exists(), folder
        assert f"{folder.relative_to(REPO)}/" in notice, folder
    for folder in sorted(p for p in (REPO / "planners" / "real_maps").iterdir() if p.is_dir()):
        assert (folder / "SOURCE.txt").exists(), folder
        assert f"planners/real_maps/{folder.name}/" in notice, folder


def test_no_user_page_names_a_folder_outside_the_repository():
    pages = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
    for page in pages:
        assert "../shared" not in page.read_text(), page


@pytest.mark.slow
def test_the_design_cards_first_command_renders_a_real_bundled_scene(tmp_path):
    """`python -m e2e.render_dataset scenes/`, as the README writes it, on one real building
    (--only; small views and few crops to keep it short): discovery, the split, rendering."""
    out = tmp_path / "rendered"
    proc = subprocess.run([sys.executable, "-m", "e2e.render_dataset", "scenes/", "--only",
                           "rmf_office", "--image-size", "32", "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "not looked into: scenes/furniture/" in proc.stdout
    scene = json.loads((out / "val" / "rmf_office" / "scene.json").read_text())
    assert scene["maps"] == 100 and scene["navigable_cells"] > 2000
    assert json.loads((out / "val" / "summary.json").read_text())["scenes"] == 1

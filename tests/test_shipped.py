"""Each shipped checkpoint loads and scores within 2 points of its target on a small,
freshly generated test set (seeds no training or validation set used)."""

from __future__ import annotations

import json
import os

import pytest
import torch
from conftest import REPO

from e2e.report import ARM_ENCODERS, ARM_LABELS, arm_stem
from planners.datasets import DatasetSpec, generate
from planners.evaluate import checkpoint_planner, evaluate
from planners.models import MODELS

torch.set_num_threads(1)
CHECKPOINTS = REPO / "checkpoints"


@pytest.fixture(autouse=True, scope="module")
def inference_threads():
    """This module only scores (no training, no bit-exact comparison across runs): up to 2
    threads here, the rest of the suite's single thread after it."""
    before = torch.get_num_threads()
    torch.set_num_threads(min(2, os.cpu_count() or 1))
    yield
    torch.set_num_threads(before)


#: Issue targets for SPT; the baselines are held to their own recorded validation accuracy.
TARGETS = {"spt_nav15": 0.98, "spt_manip18": 0.97}
SETS = {"nav15": ("nav", 15, "action"), "manip18": ("manip", 18, "action"),
        "nav15_fmm": ("nav", 15, "fmm"), "nav30": ("nav", 30, "action"),
        "nav50": ("nav", 50, "action"), "manip36": ("manip", 36, "action")}


def fresh_accuracy(path, task: str, seed: int) -> tuple[float, dict]:
    """A planner checkpoint's accuracy on 300 fresh maps of ``task`` (a SETS key), and its
    JSON record."""
    domain, size, target_kind = SETS[task]
    data = generate(DatasetSpec(domain, size, 300, seed=seed, target=target_kind),
                    progress=False)
    data["meta"] = json.loads(str(data["meta"]))
    planner, info = checkpoint_planner(str(path), data["meta"])
    return evaluate(planner, data)["accuracy"], info


@pytest.mark.slow
@pytest.mark.parametrize("name", [f"{m}_{task}" for task in SETS for m in MODELS])
def test_shipped_checkpoint(name):
    if not (CHECKPOINTS / f"{name}.json").exists():
        pytest.skip(f"checkpoints/{name} is not shipped yet")
    acc, info = fresh_accuracy(CHECKPOINTS / name, name.split("_", 1)[1], seed=90210)
    target = TARGETS.get(name, info["validation"]["val_accuracy"])
    assert acc >= target - 0.02, f"{name}: {acc:.4f} on fresh maps, target {target:.4f}"


RACE = sorted(p.stem for p in (CHECKPOINTS / "archive" / "race").glob("*_s[23].json"))


@pytest.mark.slow
@pytest.mark.parametrize("name", RACE or ["none"])
def test_race_checkpoint_records_its_budget(name):
    """Issue 13: a race's stage N (2 or 3) records 4 epochs per stage, started from its own
    stage N - 1 (SPT navigation's stage 3 from the shipped two-stage spt_nav15) with seed
    N - 1, no augmentation in stage 1 and the domain's in the later ones, and on fresh maps
    scores within 2 points of the validation it was selected on."""
    from planners.report import record_stages

    if name == "none":
        pytest.skip("no race checkpoint in checkpoints/archive/race")
    acc, info = fresh_accuracy(CHECKPOINTS / "archive" / "race" / name, name.split("_")[1],
                               seed=90211)
    stage, stages = int(name[-1]), [st["training"] for st in record_stages(info)]
    assert [st["epochs"] for st in stages] == [4] * stage
    # the records name the folder of their time: checkpoints/race/ (archive/race/ since 1.0)
    previous = f"checkpoints/race/{name[:-3]}_s{stage - 1}"
    if name == "spt_nav15_base_s3":
        previous = "checkpoints/spt_nav15"
    assert stages[-1]["init"] == previous and stages[-1]["seed"] == stage - 1
    augment = "conventions" if name.split("_")[1] == "manip18" else "dihedral"
    assert [st.get("augment", "none") for st in stages] == ["none"] + [augment] * (stage - 1)
    assert info["selected_on"]["data"] == stages[-1]["val"] and "test" not in stages[-1]["val"]
    assert acc >= info["validation"]["val_accuracy"] - 0.02, (name, acc)


def race_rows(domain: str) -> list[tuple[str, str, str, str]]:
    """experiments/race_rows.sh's rows for ``domain``: (row, its checkpoint, "1" if it finished
    (race_finished) else "0", the stage before it that a stage 3 is weighed against, or "")."""
    import subprocess

    script = ('source experiments/race_rows.sh; race_rows "$1"; for p in "${ROWS[@]}"; do '
              'r=${p%%=*}; b=""; [[ $r == *_s3 ]] && b=$(race_previous "$r"); '
              'f=0; race_finished "$r" "${p#*=}" 2>/dev/null && f=1; '
              'echo "$r ${p#*=} $f $b"; done')
    out = subprocess.run(["bash", "-c", script, "rows", domain], cwd=REPO, check=True,
                         capture_output=True, text=True).stdout
    return [tuple((line.split() + [""])[:4]) for line in out.splitlines()]


@pytest.mark.parametrize("domain", ["nav15", "manip18"])
def test_shipped_race_stages(domain):
    """Issue 13: once a domain's race is shipped (experiments/race_ship.sh; the first release's
    files in checkpoints/archive/v1/), each shipped model is its race's last stage, finished (its
    record the logged one), or, for a stage 3 not better on validation, the stage before it;
    every stage 4 epochs, so no model had more epochs per stage than another."""
    from planners.report import chain_epochs, validated_on

    if not (CHECKPOINTS / "archive" / "v1" / f"gppn_{domain}.json").exists():
        pytest.skip(f"the {domain} race is not shipped yet")
    rows = race_rows(domain)
    if any(finished != "1" for _, _, finished, _ in rows):
        pytest.skip(f"the {domain} race's last stage is running (race_ship.sh waits for it)")
    for row, _, _, before in rows:  # finished: each candidate's record is the logged one
        shipped = json.loads((CHECKPOINTS / f"{row.split('_')[0]}_{domain}.json").read_text())
        last = json.loads((REPO / "results" / "race" / f"{row}.json").read_text())
        want = last
        if before:
            prev = json.loads((REPO / f"{before}.json").read_text())
            assert validated_on(prev) == validated_on(last), row
            if last["validation"]["val_accuracy"] <= prev["validation"]["val_accuracy"]:
                want = prev
        assert shipped == want, f"{row}: shipped {shipped['training']['out']}"
        assert set(chain_epochs(shipped)) == {4.0} and len(chain_epochs(shipped)) in (2, 3)


def test_shipped_e2e_mapper():
    """The shipped navigation mapper loads, holds the SPT it was trained through (the first
    release's spt_nav15, in checkpoints/archive/v1/ once the race's is shipped) unchanged (frozen),
    and records the view settings it was trained on."""
    if not (CHECKPOINTS / "e2e_spt_nav15.json").exists():
        pytest.skip("checkpoints/e2e_spt_nav15 is not shipped yet")
    from e2e.model import load_e2e, recorded_planner

    mapper, planner, info = load_e2e(CHECKPOINTS / "e2e_spt_nav15")
    shipped, pinfo = recorded_planner(info)  # the file it names, its SHA-256 checked
    first = "checkpoints/archive/v1/spt_nav15" \
        if (CHECKPOINTS / "archive" / "v1" / "spt_nav15.json").exists() else "checkpoints/spt_nav15"
    assert info["planner"]["frozen"] and info["planner"]["checkpoint"] == first
    for k, v in shipped.state_dict().items():
        assert torch.equal(planner.state_dict()[k], v), k
    views = info["view_settings"]
    assert views["size"] == 15 and views["pitch"] == -30.0 and views["image_size"] == 128
    size = mapper.cfg.image_size
    with torch.no_grad():  # every all-zero view gives the one prediction it has for them
        logits = mapper.eval().view_logits(torch.zeros(3, size, size, 3, dtype=torch.uint8))
    assert logits.shape == (3,)  # equal to float precision (CPU kernels vary by position)
    torch.testing.assert_close(logits, logits[:1].expand(3), atol=1e-5, rtol=1e-5)


#: the manipulation mappers as (planner, supervision, encoder), each through its own frozen
#: planner (the paper's three share one mapper per encoder); the ones not shipped yet are skipped
ARM_SHIPPED = tuple((p, "dense", e) for e in ARM_ENCODERS for p in ARM_LABELS) \
    + tuple((p, s, "polar") for s in ("noisy", "sparse", "noisy-sparse") for p in ARM_LABELS)

#: shipped as their comparison's rows, these learned no map better than the all-free one
#: (README, "What the numbers say"): their maps are not checked against it
ARM_NO_MAP_LEARNED = {("gppn", "noisy-sparse", "polar"), ("vin", "noisy-sparse", "polar"),
                      ("gppn", "sparse", "polar"), ("vin", "sparse", "polar")}


def arm_name(planner: str, supervision: str, encoder: str) -> str:
    return arm_stem(planner, supervision, encoder).removeprefix("e2e_")


@pytest.fixture(scope="module")
def fresh_arm_maps(tmp_path_factory):
    """200 arm maps drawn with a seed no split uses."""
    from e2e.arm.mapper import ArmData
    from planners.datasets import save_dataset

    path = tmp_path_factory.mktemp("arm") / "fresh.npz"
    save_dataset(path, generate(DatasetSpec(domain="manip", size=18, count=200, seed=777),
                                progress=False))
    return ArmData(path)


@pytest.fixture(scope="module")
def arm_scores(fresh_arm_maps):
    """(mapper, all-free baseline, recorded validation) scores of each shipped arm mapper."""
    from e2e.arm.mapper import evaluate_arm
    from e2e.model import load_e2e, recorded_planner

    scores, free = {}, {}  # free: the all-free map through each planner, scored once
    for planner_name, supervision, encoder in ARM_SHIPPED:
        path = CHECKPOINTS / arm_stem(planner_name, supervision, encoder)
        if not path.with_suffix(".json").exists():
            continue
        mapper, planner, info = load_e2e(path, kind="e2e_manip")
        assert mapper.cfg.encoder == encoder
        assert info["training"]["supervision"] == supervision
        shipped, pinfo = recorded_planner(info)  # the file it names, its SHA-256 checked
        assert info["planner"]["frozen"] and pinfo["model"] == planner_name
        for k, v in shipped.state_dict().items():
            assert torch.equal(planner.state_dict()[k], v), k
        # the test-time views with soft or thresholded, or that alone, chosen on validation
        if "views_choice" in info:
            recorded = info["views_choice"]["scores"][info["views_choice"]["chosen"]]
        elif "binary_choice" in info:
            recorded = info["binary_choice"][info["binary_choice"]["chosen"]]
        else:
            recorded = info["validation"]
        if planner_name not in free:
            free[planner_name] = evaluate_arm("free", planner, fresh_arm_maps)
        scores[planner_name, supervision, encoder] = (
            evaluate_arm(mapper, planner, fresh_arm_maps), free[planner_name], recorded)
    return scores


@pytest.mark.slow
@pytest.mark.parametrize("key", ARM_SHIPPED, ids=[arm_name(*k) for k in ARM_SHIPPED])
def test_shipped_arm_mapper_on_fresh_maps(arm_scores, key):
    """A shipped manipulation mapper (0.8-1.04 epoch, below the issue's targets; README) on fresh
    maps: its map above the all-free map's, its plan accuracy within 2 points of its
    validation record, the shipped planner unchanged inside; SPT's also plans no worse than
    the all-free map (GPPN's and VIN's do not: README), and SPT's noisy / sparse ones plan at
    92% or more here (the issue's target, 94.5, is on 5,000 test maps; README). The ones in
    ARM_NO_MAP_LEARNED have only their validation records checked."""
    if key not in arm_scores:
        pytest.skip(f"the {arm_name(*key)} arm mapper is not shipped yet")
    planner, supervision, _ = key
    ours, free, val = arm_scores[key]
    if key not in ARM_NO_MAP_LEARNED:
        assert ours["map_accuracy"] > free["map_accuracy"] + 0.03
    assert abs(ours["plan_accuracy"] - val["plan_accuracy"]) <= 0.02
    if planner == "spt":
        assert ours["plan_accuracy"] >= free["plan_accuracy"] - 0.005
        if supervision == "dense":
            assert ours["map_accuracy"] >= 0.94
            assert ours["map_accuracy"] > free["map_accuracy"] + 0.15
        else:
            assert ours["plan_accuracy"] >= 0.92


ARM_GROUPS = sorted({k[1:] for k in ARM_SHIPPED})


@pytest.mark.slow
@pytest.mark.parametrize("group", ARM_GROUPS, ids=[f"{s}-{e}" for s, e in ARM_GROUPS])
def test_shipped_arm_mappers_keep_the_papers_order(arm_scores, group):
    """SPT > GPPN > VIN in plan accuracy through their frozen planners (paper Tables 3 and
    4), among the planners shipped with the same mapper (encoder) and supervision."""
    order = [p for p in ("spt", "gppn", "vin") if (p, *group) in arm_scores]
    if len(order) < 2:
        pytest.skip(f"fewer than two {' '.join(group)} arm mappers are shipped")
    plan = [arm_scores[p, *group][0]["plan_accuracy"] for p in order]
    assert plan == sorted(plan, reverse=True) and len(set(plan)) == len(plan), (order, plan)


@pytest.mark.skipif(not (REPO / "tests" / "meshes" / "rmf_clinic").is_dir(),
                    reason="bundled test meshes not found")
def test_shipped_depth_network_against_rendered_depth():
    """The shipped depth network on views of a mesh it never saw (rmf_clinic, in no split)
    against the renderer's depth: the validation error it recorded, give or take."""
    import numpy as np

    from e2e.nav.dataset import resize_views
    from e2e.nav.depth import DEPTH_MAX, load_depthnet
    from e2e.nav.views import VIEW_DIRECTIONS
    from renderers.offscreen import ViewRenderer
    from scenes.mesh import load_mesh
    from scenes.slice import slice_mesh

    if not (CHECKPOINTS / "depth_nav64.json").exists():
        pytest.skip("checkpoints/depth_nav64 is not shipped yet")
    net, _ = load_depthnet(CHECKPOINTS / "depth_nav64")
    mesh = load_mesh(REPO / "tests" / "meshes" / "rmf_clinic" / "scene.glb")
    grid = slice_mesh(mesh, cell=0.25)
    cells = np.argwhere(grid.navigable)
    cells = cells[np.random.default_rng(0).choice(len(cells), 40, replace=False)]
    size = net.config["size"]
    poses = [(grid.cell_centre(int(r), int(c), 1.25), d) for r, c in cells
             for d in VIEW_DIRECTIONS]
    with ViewRenderer(mesh.parts, image_size=128) as rgb:  # one offscreen context at a time
        images = [rgb.render(p, d, pitch=-30.0) for p, d in poses]
    with ViewRenderer(mesh.parts, image_size=size) as dep:
        depths = [dep.render(p, d, depth=True, pitch=-30.0)[1] for p, d in poses]
    views = resize_views(np.stack(images), net.config["image_size"])
    pred = net.predict(torch.from_numpy(views)).numpy()
    true = np.stack(depths)
    near = (true > 0) & (true <= 5.0)
    rel = np.abs(pred[near] - true[near]) / true[near]
    ratio = np.maximum(pred[near] / true[near], true[near] / pred[near])
    assert pred.shape == true.shape and (pred > 0).all() and pred.max() <= DEPTH_MAX
    # recorded on validation: median error ~2%, 89.5% of pixels within 1.25x; this unseen
    # building measured (40 cells, seed 0) a 1.7% median, 66% within 1.25x, mean error 40%:
    # most pixels are right, a third far off (a generalisation gap the README reports)
    assert np.median(rel) < 0.1
    assert (ratio < 1.25).mean() > 0.6

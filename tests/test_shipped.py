"""Each shipped checkpoint loads and scores within 2 points of its target on a small,
freshly generated test set (seeds no training or validation set used)."""

from __future__ import annotations

import json

import pytest
import torch
from conftest import REPO

from planners.datasets import DatasetSpec, generate
from planners.evaluate import checkpoint_planner, evaluate
from planners.models import MODELS

torch.set_num_threads(1)
CHECKPOINTS = REPO / "checkpoints"
#: Issue targets for SPT; the baselines are held to their own recorded validation accuracy.
TARGETS = {"spt_nav15": 0.98, "spt_manip18": 0.97}
SETS = {"nav15": ("nav", 15, "action"), "manip18": ("manip", 18, "action"),
        "nav15_fmm": ("nav", 15, "fmm")}


@pytest.mark.parametrize("name", [f"{m}_{task}" for task in SETS for m in MODELS])
def test_shipped_checkpoint(name):
    if not (CHECKPOINTS / f"{name}.json").exists():
        pytest.skip(f"checkpoints/{name} is not shipped yet")
    domain, size, target_kind = SETS[name.split("_", 1)[1]]
    data = generate(DatasetSpec(domain, size, 300, seed=90210, target=target_kind),
                    progress=False)
    data["meta"] = json.loads(str(data["meta"]))
    planner, info = checkpoint_planner(str(CHECKPOINTS / name), data["meta"])
    target = TARGETS.get(name, info["validation"]["val_accuracy"])
    acc = evaluate(planner, data)["accuracy"]
    assert acc >= target - 0.02, f"{name}: {acc:.4f} on fresh maps, target {target:.4f}"


def test_shipped_e2e_mapper():
    """The shipped navigation mapper loads, holds the shipped SPT unchanged (frozen), and
    records the view settings it was trained on."""
    if not (CHECKPOINTS / "e2e_spt_nav15.json").exists():
        pytest.skip("checkpoints/e2e_spt_nav15 is not shipped yet")
    from e2e.model import load_e2e, load_planner

    mapper, planner, info = load_e2e(CHECKPOINTS / "e2e_spt_nav15")
    shipped, pinfo = load_planner("spt", None)
    assert info["planner"]["frozen"] and info["planner"]["sha256"] == pinfo["sha256"]
    for k, v in shipped.state_dict().items():
        assert torch.equal(planner.state_dict()[k], v), k
    views = info["view_settings"]
    assert views["size"] == 15 and views["pitch"] == -30.0 and views["image_size"] == 128
    size = mapper.cfg.image_size
    with torch.no_grad():  # every all-zero view gives the one prediction it has for them
        logits = mapper.eval().view_logits(torch.zeros(3, size, size, 3, dtype=torch.uint8))
    assert logits.shape == (3,) and torch.all(logits == logits[0])

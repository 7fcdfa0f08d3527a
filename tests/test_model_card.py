"""scripts/model_card.py: a row per shipped checkpoint, from its own record and its results."""

from __future__ import annotations

import importlib.util
import json
import sys

from conftest import REPO

spec = importlib.util.spec_from_file_location("model_card", REPO / "scripts" / "model_card.py")
model_card = importlib.util.module_from_spec(spec)
sys.modules["model_card"] = model_card
spec.loader.exec_module(model_card)


def test_a_queue_leg_shipped_gets_its_queue_command_and_test_figures(tmp_path):
    folder, results = tmp_path / "checkpoints", tmp_path / "results"
    folder.mkdir()
    results.mkdir()
    start = {"training": {"epochs": 4, "out": "checkpoints/spt_nav15"}}
    record = {"model": "spt", "train_meta": {"domain": "nav", "size": 30, "count": 100000,
                                             "seed": 130},
              "training": {"epochs": 40, "steps": 1562, "out": "/home/x/.cache/queue/best/"
                           "spt_nav30_l3"},  # --steps: the leg ran 1,562 steps, not 40 epochs
              "init": start, "validation": {"val_accuracy": 0.9711, "step": 1500, "epoch": 0.48}}
    (folder / "spt_nav30.json").write_text(json.dumps(record))
    (folder / "spt_nav30.safetensors").write_bytes(b"x" * 1024)
    (folder / "orphan.json").write_text("{}")  # no weights: not a row
    for stem, acc in (("test", 0.975), ("more", 0.9), ("real", 0.95)):
        (results / f"spt_nav30_{stem}.json").write_text(json.dumps({"accuracy": acc}))
    text = model_card.card(folder, results)
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == 1
    row = rows[0]
    assert "SPT planner, nav M=30, action distances" in row and "100,000 maps, seed 130" in row
    assert "| 4.5 (4 + 0.5) |" in row and "| 97.11 |" in row and "97.50 / 90.00 / 95.00" in row
    assert "`python scripts/large_maps.py run spt (leg 3 of spt_nav30), then ship spt_nav30`" \
        in row

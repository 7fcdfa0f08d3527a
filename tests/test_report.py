from __future__ import annotations

import json

import pytest
import torch

from planners import evaluate, report
from planners.checkpoints import save_model
from planners.datasets import DatasetSpec, generate, load_dataset, save_dataset
from planners.models import GPPN, SPT, VIN

torch.set_num_threads(1)


def test_evaluate_checkpoints_then_report(tmp_path, capsys):
    data_dir, ck_dir, results = tmp_path / "data", tmp_path / "checkpoints", tmp_path / "results"
    nav = generate(DatasetSpec("nav", 8, 30, seed=1), progress=False)
    manip = generate(DatasetSpec("manip", 8, 10, seed=2), progress=False)
    save_dataset(data_dir / "nav15_test.npz", nav)
    save_dataset(data_dir / "manip18_test.npz", manip)
    meta = json.loads(str(nav["meta"]))
    models = {"spt": SPT(d=16, layers=1, heads=2, d_fc=32), "vin": VIN(k=3, hidden=4),
              "gppn": GPPN(k=2, hidden=4)}
    for name, model in models.items():
        save_model(ck_dir / f"{name}_nav15", model, {"train_meta": meta})
        assert evaluate.main(["--checkpoint", str(ck_dir / f"{name}_nav15.safetensors"),
                              "--data", str(data_dir / "nav15_test.npz"), "--threads", "1",
                              "--json", str(results / f"{name}_nav15_test.json")]) == 0
    r = json.loads((results / "spt_nav15_test.json").read_text())
    direct = evaluate.evaluate(evaluate.model_planner(models["spt"]),
                               load_dataset(data_dir / "nav15_test.npz"))
    assert r["planner"] == "spt" and r["maps"] == 30
    assert r["accuracy"] == pytest.approx(direct["accuracy"]) and r["cells"] == direct["cells"]
    assert r["ms_per_map"] > 0 and r["model_config"]["d"] == 16
    # a navigation checkpoint on a wrap-around set is refused
    assert evaluate.main(["--checkpoint", str(ck_dir / "vin_nav15"),
                          "--data", str(data_dir / "manip18_test.npz")]) == 2
    assert "trained on bounded maps (nav), but the dataset is manip" in capsys.readouterr().err

    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- results:start -->\nold\n<!-- results:end -->\ntail\n")
    assert report.main(["--results", str(results), "--readme", str(readme), "--docs",
                        str(tmp_path / "docs"), "--checkpoints", str(ck_dir),
                        "--data", str(data_dir)]) == 0
    text = readme.read_text()
    assert "old" not in text and text.endswith("<!-- results:end -->\ntail\n")
    spt_row = next(line for line in text.splitlines() if line.startswith("| SPT"))
    assert f"**{100 * r['accuracy']:.2f}** (99.07)" in spt_row and "- (93.34)" in spt_row
    assert (tmp_path / "docs" / "fig6_mse_by_distance.png").stat().st_size > 1000
    assert (tmp_path / "docs" / "fig5_examples.png").stat().st_size > 1000

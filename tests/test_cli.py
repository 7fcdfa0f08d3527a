from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import REPO

from planners import benchmark, evaluate, make_dataset


def test_make_dataset_then_evaluate(tmp_path, capsys):
    out = tmp_path / "nav.npz"
    assert make_dataset.main(["--domain", "nav", "--size", "15", "--count", "300",
                              "--seed", "5", "--out", str(out), "--quiet",
                              "--preview", str(tmp_path / "nav.png")]) == 0
    assert (tmp_path / "nav.png").stat().st_size > 1000
    result_path = tmp_path / "eval.json"
    assert evaluate.main(["--planner", "dijkstra", "--data", str(out),
                          "--json", str(result_path)]) == 0
    result = json.loads(result_path.read_text())
    assert result["accuracy"] == 1.0 and result["maps"] == 300 and result["mse"] == 0.0
    assert result["cells"] > 0 and result["ms_per_map"] > 0
    assert result["data_meta"]["seed"] == 5
    assert "accuracy 1.0000" in capsys.readouterr().out


def test_real_world_set_scores_one(tmp_path, shared_maps):
    out = tmp_path / "real.npz"
    sources = [str(shared_maps / "s3dis_area_3"), str(shared_maps / "movingai" / "den520d.map")]
    assert make_dataset.main(["--domain", "real", "--size", "15", "--count", "200", "--out",
                              str(out), "--quiet", "--source", *sources]) == 0
    assert evaluate.main(["--data", str(out), "--json", str(tmp_path / "e.json")]) == 0
    result = json.loads((tmp_path / "e.json").read_text())
    assert result["accuracy"] == 1.0
    rows = result["by_source"]
    assert [r["source"].split("/")[-1] for r in rows] == ["area_3.yaml", "den520d.map"]
    assert sum(r["maps"] for r in rows) == 200 and all(r["accuracy"] == 1.0 for r in rows)
    # wrong predictions on the first source's maps only show up in its row
    from planners.datasets import load_dataset

    data = load_dataset(out)
    pred = data["dist"].astype("float32").copy()
    first = data["source_index"] == data["source_index"].min()
    pred[first] = -pred[first]
    rows = evaluate.score(pred, data)["by_source"]
    assert rows[0]["accuracy"] < 0.5 and rows[1]["accuracy"] == 1.0


def test_bad_input_leaves_no_file(tmp_path, capsys):
    out = tmp_path / "x.npz"
    assert make_dataset.main(["--domain", "maze", "--out", str(out), "--quiet"]) == 2
    assert "unknown domain 'maze'" in capsys.readouterr().err
    (tmp_path / "broken.yaml").write_text("image: nowhere.png\nresolution: 0.05\n"
                                          "free_thresh: 0.2\noccupied_thresh: 0.6\n")
    assert make_dataset.main(["--domain", "real", "--source", str(tmp_path / "broken.yaml"),
                              "--out", str(out), "--quiet"]) == 2
    assert "broken.yaml: cannot read map image" in capsys.readouterr().err
    assert make_dataset.main(["--domain", "real", "--source", str(tmp_path / "none.map"),
                              "--out", str(out), "--quiet"]) == 2
    assert list(tmp_path.glob("*.npz")) == [] and list(tmp_path.glob(".*tmp")) == []
    (tmp_path / "bad.npz").write_bytes(b"garbage")
    assert evaluate.main(["--data", str(tmp_path / "bad.npz")]) == 2
    assert "bad.npz: cannot read dataset" in capsys.readouterr().err


def test_benchmark_prints_ratios(tmp_path, capsys):
    assert benchmark.main(["--sizes", "15", "--maps", "100", "--single-maps", "20",
                           "--repeats", "1", "--json", str(tmp_path / "b.json")]) == 0
    out = capsys.readouterr().out
    figures = json.loads((tmp_path / "b.json").read_text())["ms_per_map"]["15"]
    assert figures["bfs_batched"] > 0 and figures["scipy_dijkstra"] > 0
    # the printed row holds the measured figures and the ratio computed from them
    row = next(line for line in out.splitlines() if line.startswith("| 15 |")).split(" | ")
    assert float(row[1]) == pytest.approx(figures["bfs_batched"], abs=1e-4)
    ratio = figures["scipy_dijkstra"] / figures["bfs_batched"]
    assert row[5] == f"{ratio:.0f}x"


def test_module_entry_point_runs():
    proc = subprocess.run([sys.executable, "-m", "planners.make_dataset", "--help"],
                          cwd=REPO, capture_output=True, text=True, check=True)
    assert "--obstacles" in proc.stdout

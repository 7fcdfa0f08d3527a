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


def test_accuracy_by_the_goals_region_size(tmp_path):
    """by_region_size: the maps split by how many cells reach the goal; a planner wrong on
    the small regions only is wrong in their rows only, and the counts add up."""
    from planners.datasets import DatasetSpec, generate

    data = generate(DatasetSpec("manip", 18, 300, seed=9, obstacles=(10, 20)), progress=False)
    data["meta"] = json.loads(str(data["meta"]))
    exact = evaluate.score(data["dist"].astype("float32"), data)
    rows = exact["by_region_size"]
    assert [r["region_cells"] for r in rows] == ["1-20", "21-50", "51-100", "101+"]
    assert sum(r["maps"] for r in rows) == 300 and sum(r["cells"] for r in rows) == exact["cells"]
    assert all(r["accuracy"] == 1.0 for r in rows if r["cells"])
    size = (data["dist"] >= 0).sum(axis=(1, 2))
    pred = data["dist"].astype("float32").copy()
    pred[size <= 20] = -pred[size <= 20]  # uphill everywhere in small regions
    rows = evaluate.score(pred, data)["by_region_size"]
    assert rows[0]["maps"] > 0 and rows[0]["accuracy"] < 0.5
    assert all(r["accuracy"] == 1.0 for r in rows[1:] if r["cells"])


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
    # fp32 only, peak memory at M = 15 only: bf16 autocast on a CPU without native bf16 took
    # 56 of this test's 90 s (2-core AMD EPYC)
    assert benchmark.main(["--sizes", "15", "--maps", "100", "--single-maps", "20",
                           "--repeats", "1", "--memory-sizes", "15", "--no-bf16",
                           "--json", str(tmp_path / "b.json")]) == 0
    out = capsys.readouterr().out
    written = json.loads((tmp_path / "b.json").read_text())
    assert written["spt_peak_memory_mib"]["15"]["fp32"] > 0
    figures = written["ms_per_map"]["15"]
    assert figures["bfs_batched"] > 0 and figures["scipy_dijkstra"] > 0
    # the printed row holds the measured figures and the ratio computed from them
    row = next(line for line in out.splitlines() if line.startswith("| 15 |")).split(" | ")
    assert float(row[1]) == pytest.approx(figures["bfs_batched"], abs=1e-4)
    assert float(row[7]) == pytest.approx(figures["spt_fp32"], abs=1e-3) and row[8] == "-"
    assert "spt_bf16" not in figures and "bf16" not in written["spt_peak_memory_mib"]["15"]
    ratio = figures["scipy_dijkstra"] / figures["bfs_batched"]
    assert row[5] == f"{ratio:.0f}x"
    # SPT's two paths side by side, and the path before 1.1 in a process of its own
    # (libgomp's default spin, glibc's allocator settings)
    paths = written["spt_paths"]["15"]
    rows = [ln.split(" | ") for ln in out.splitlines() if ln.startswith("| 15 |")]
    assert len(rows) == 2
    assert rows[1][3] == f"{paths['speedup']:.2f}x" and paths["max_abs_diff"] < 1e-4
    assert paths["train_grad_max_rel_diff"] < 1e-3
    assert rows[1][11] == f"{paths['speedup_over_before']:.2f}x" and paths["before_ms"] > 0
    assert rows[1][12] == f"{paths['train_speedup_over_before']:.2f}x"
    assert written["before_process"] == {"GOMP_SPINCOUNT": "300000", "keep_freed_memory": False}
    assert written["openmp_spin"]["state"] in ("set", "late", "user")
    assert "chosen by this process's measurement" in out


def test_module_entry_point_runs():
    proc = subprocess.run([sys.executable, "-m", "planners.make_dataset", "--help"],
                          cwd=REPO, capture_output=True, text=True, check=True)
    assert "--obstacles" in proc.stdout


def test_k_rule_takes_largest_k_within_budget_and_tables_it(monkeypatch):
    # a stand-in clock: SPT 2 ms per map, drifting up 1% a round (the ratios of a round cancel
    # it), a model's ms growing with K (GPPN at five times VIN's rate): worked out by hand,
    # 1.1 x SPT allows VIN K=230 (2.185 ms / 2 = 1.0925x) and GPPN K=40 (1.0x)
    def fake(models, m, batch, repeats, seed=0):
        def ms(model):
            name = type(model).__name__
            return 2.0 if name == "SPT" else model.config["k"] * (0.0095 if name == "VIN"
                                                                   else 0.05)
        return {name: [ms(model) * 1.01 ** r for r in range(repeats)]
                for name, model in models.items()}

    monkeypatch.setattr(benchmark, "round_robin_ms", fake)
    rule = benchmark.k_rule(15, [8, 32], repeats=3, hidden=[32], k_max=400)
    for batch in (8, 32):
        vin, gppn = rule[batch]["vin"], rule[batch]["gppn_h32"]
        assert vin["k"] == 230 and min(k for k in vin["times"] if k > 230) == 240
        assert vin["times"][230]["ratio"] == pytest.approx(1.0925)
        assert gppn["k"] == 40 and min(k for k in gppn["times"] if k > 40) == 50
        # found by doubling then bisection, not by trying every multiple of 10
        assert list(gppn["times"]) == [10, 20, 40, 50, 60, 80] and len(vin["times"]) < 12
    table = benchmark.format_k_table(15, rule).splitlines()
    assert table[2].split(" | ")[1:] == ["8", "2.02-2.02", "230 (1.09x, 2.21; 1.14x)",
                                         "40 (1.00x, 2.02; 1.25x) |"]
    # no K fits: said so, with K=10's ratio
    monkeypatch.setattr(benchmark, "round_robin_ms", lambda models, *a, **k: {
        n: [0.1 if n == "spt" else 1.0] for n in models})
    rule = benchmark.k_rule(15, [8], repeats=1, hidden=[32])
    assert rule[8]["gppn_h32"]["k"] is None
    assert "none (10.00x at K=10)" in benchmark.format_k_table(15, rule)
    # every K fits: k_max, reached by doubling
    assert rule[8]["vin"]["k"] is None  # VIN at 1.0 ms against SPT's 0.1 too
    monkeypatch.setattr(benchmark, "round_robin_ms", lambda models, *a, **k: {
        n: [1.0 if n == "spt" else 0.1] for n in models})
    k, times = benchmark.choose_k("vin", 15, 1, k_max=400)
    assert k == 400 and list(times) == [10, 20, 40, 80, 160, 320, 400]


def test_round_robin_times_every_model_each_round():
    from planners.models import SPT, VIN

    times = benchmark.round_robin_ms({"spt": SPT(), "vin": VIN(k=10)}, 8, 4, repeats=2)
    assert set(times) == {"spt", "vin"} and all(len(t) == 2 and min(t) > 0
                                                 for t in times.values())

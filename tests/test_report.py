from __future__ import annotations

import json

import pytest
import torch

from planners import evaluate, report
from planners.checkpoints import save_model
from planners.datasets import DatasetSpec, generate, load_dataset, save_dataset
from planners.models import GPPN, SPT, VIN
from planners.symmetry import Symmetrized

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

    # SPT averaged over the eight symmetries of the square: its own file and row
    assert evaluate.main(["--checkpoint", str(ck_dir / "spt_nav15"), "--symmetries", "8",
                          "--data", str(data_dir / "nav15_test.npz"), "--threads", "1",
                          "--json", str(results / "spt_nav15_test_sym8.json")]) == 0
    r8 = json.loads((results / "spt_nav15_test_sym8.json").read_text())
    direct8 = evaluate.evaluate(evaluate.model_planner(Symmetrized(models["spt"], 8)),
                                load_dataset(data_dir / "nav15_test.npz"))
    assert r8["symmetries"] == 8 and r8["accuracy"] == pytest.approx(direct8["accuracy"])
    assert r8["accuracy"] != pytest.approx(r["accuracy"])  # an untrained SPT is not symmetric
    with pytest.raises(SystemExit):  # an exact planner has nothing to average
        evaluate.main(["--planner", "bfs", "--symmetries", "8", "--data",
                       str(data_dir / "nav15_test.npz")])

    assert evaluate.main(["--planner", "bfs", "--data", str(data_dir / "nav15_test.npz"),
                          "--json", str(results / "bfs_nav15_test.json")]) == 0
    assert json.loads((results / "bfs_nav15_test.json").read_text())["accuracy"] == 1.0

    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- results:start -->\nold\n<!-- results:end -->\ntail\n"
                      "<!-- results_ood:start -->\n<!-- results_ood:end -->\n"
                      "<!-- runtime:start -->\n<!-- runtime:end -->\n")
    assert report.main(["--results", str(results), "--readme", str(readme), "--docs",
                        str(tmp_path / "docs"), "--checkpoints", str(ck_dir),
                        "--data", str(data_dir)]) == 0
    text = readme.read_text()
    assert "old" not in text and "<!-- results:end -->\ntail\n" in text
    table1, table2, runtime = (text.split(f"<!-- {m}:start -->")[1].split(f"<!-- {m}:end")[0]
                               for m in ("results", "results_ood", "runtime"))
    assert table1.splitlines()[1] == ("| Method | Nav M=15 | Nav M=30 | Nav M=50 | Manip M=18 | "
                                      "Manip M=36 |")
    spt_row = next(line for line in table1.splitlines() if line.startswith("| SPT"))
    # the one set evaluated, then the larger sizes not evaluated yet beside the paper's
    assert spt_row == (f"| SPT | **{100 * r['accuracy']:.2f}** (99.07) | - (99.56) | "
                       "- (99.42) | - (99.24) | - (99.78) |")
    rows1 = table1.splitlines()
    sym_row = rows1[rows1.index(spt_row) + 1]
    assert sym_row == (f"| SPT, mean of 8 symmetries (not the paper's) | "
                       f"{100 * r8['accuracy']:.2f} | - | - | - | - |")
    assert sum("symmetries" in line for line in rows1) == 1  # none for GPPN / VIN
    ood_spt = next(line for line in table2.splitlines() if line.startswith("| SPT"))
    assert ood_spt.startswith("| SPT | - (93.34) | - (92.71) |") and ood_spt.count("| -") == 8
    bfs_ms = json.loads((results / "bfs_nav15_test.json").read_text())["ms_per_map"]
    rows = runtime.splitlines()
    assert rows[3] == f"| BFS (exact, batched; paper: Dijkstra) | {report.ms_text(bfs_ms)} " \
        "(4.17) | - (43.82) | - (371.05) |"
    assert rows[-1].startswith("Measured on: ") and "threads" in rows[-1]
    assert (tmp_path / "docs" / "fig6_mse_by_distance.png").stat().st_size > 1000
    assert not (tmp_path / "docs" / "fig6_ood_mse_by_distance.png").exists()  # no OOD results
    assert (tmp_path / "docs" / "fig5_examples.png").stat().st_size > 1000


def test_machine_record_names_the_cpu_and_its_vector_extensions():
    from planners.machine import cpu_name, machine_info

    info = "processor: 0\nmodel name\t: AMD EPYC 9R14\nflags\t\t: fpu avx2 avx512f sse\n"
    assert cpu_name(info) == "AMD EPYC 9R14 (avx2, avx512f)"
    assert cpu_name("model name: Old\nflags: sse sse2\n") == "Old (no AVX2)"
    assert cpu_name("") == "unknown (no AVX2)"
    m = machine_info("cpu")
    assert m["threads"] == torch.get_num_threads() and m["device"] == "cpu" and m["cpu"]
    assert report.ms_text(0.00264) == "0.0026" and report.ms_text(12.604) == "12.60"


def test_k_rule_table_from_benchmark_jsons(tmp_path, monkeypatch, capsys):
    from planners import benchmark

    # benchmark JSONs as experiments/k_rule.sh writes them, from a stand-in clock (SPT 1 ms,
    # VIN 0.001 ms per iteration, GPPN 0.03 x K ms at 32 channels, 0.1 x K at 64)
    def fake(models, m, batch, repeats, seed=0):
        def ms(model):
            c = getattr(model, "config", {})
            rate = {"VIN": 0.001, "GPPN": 0.03 if c.get("hidden") == 32 else 0.1}
            return 1.0 if type(model).__name__ == "SPT" else c["k"] * rate[type(model).__name__]
        return {n: [ms(model)] * repeats for n, model in models.items()}

    monkeypatch.setattr(benchmark, "round_robin_ms", fake)
    for m in (15, 18):
        rule = benchmark.k_rule(m, [256], repeats=1, hidden=[64, 32])
        (tmp_path / f"rule_m{m}_t2.json").write_text(json.dumps({"choose_k": {m: rule}}))
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- k_rule:start -->\nold\n<!-- k_rule:end -->\nb\n")
    assert report.main(["--k-rule", str(tmp_path), "--readme", str(readme)]) == 0
    row = readme.read_text().splitlines()[4].split(" | ")
    assert row[0] == "| 2, 256" and row[1] == "M=15 1.0-1.0; M=18 1.0-1.0"
    # 32 channels: K=30 is 0.90x, K=40 1.20x; 64 channels: K=10 is 1.00x, K=20 2.00x
    assert row[2] == "**K=30** (10 0.30x, 20 0.60x, 30 0.90x, 40 1.20x)"
    assert row[3] == "**K=10** (10 1.00x, 20 2.00x)"
    assert row[6] == "M=15 K=400 (0.40x), M=18 K=400 (0.40x) |"
    assert readme.read_text().startswith("a\n") and readme.read_text().endswith("b\n")
    assert report.main(["--k-rule", str(tmp_path / "none"), "--readme", str(readme)]) == 2
    assert "no rule_m<M>_t<threads>.json" in capsys.readouterr().err


def test_race_table_from_logs_and_checkpoint_records(tmp_path, capsys):
    log = ["step,epoch,lr,train_loss,val_loss,val_accuracy,seconds"]
    for step, acc in ((100, 0.5), (200, 0.8), (300, 0.9), (400, 0.85), (500, "")):
        log.append(f"{step},{step / 100},0.001,1.0,0.1,{acc},{step * 6}")
    (tmp_path / "gppn_nav15_k20h32_s1_log.csv").write_text("\n".join(log) + "\n")
    (tmp_path / "gppn_nav15_k20h32_s1.json").write_text(json.dumps({
        "model": "gppn", "config": {"k": 20, "hidden": 32, "torus": False},
        "training": {"threads": 1}, "validation": {"val_accuracy": 0.9, "epoch": 3.0}}))
    readme = tmp_path / "README.md"
    readme.write_text("<!-- race:start -->\n<!-- race:end -->\n")
    assert report.main(["--race", str(tmp_path), "--readme", str(readme)]) == 0
    row = readme.read_text().splitlines()[3]
    # 5 epochs run in 50 min; at 1 / 2 / 4 epochs the last validation at or before each
    assert row == ("| `gppn_nav15_k20h32_s1` | gppn k=20, hidden=32 | 5.00 | 50 (1) | "
                   "50.00 / 80.00 / 85.00 | 90.00 (3.00) |")
    assert report.main(["--race", str(tmp_path / "none")]) == 2
    assert "no NAME_log.csv" in capsys.readouterr().err


def test_race_curves_chain_the_stages_on_epochs_and_wall_time(tmp_path):
    head = "step,epoch,lr,train_loss,val_loss,val_accuracy,seconds"
    (tmp_path / "gppn_nav15_k10h64_s1_log.csv").write_text(
        f"{head}\n100,1.0,0,1,0.1,0.5,3600\n150,1.5,0,1,,,5400\n200,2.0,0,1,0.1,0.8,7200\n")
    (tmp_path / "gppn_nav15_k10h64_s2_log.csv").write_text(f"{head}\n100,1.0,0,1,0.1,0.9,1800\n")
    (tmp_path / "vin_manip18_k30_s2_log.csv").write_text(f"{head}\n100,1.0,0,1,0.1,0.9,60\n")
    (tmp_path / "notes_log.csv").write_text(f"{head}\n")  # not a race run: ignored
    stage1 = {"validation": {"epoch": 4.0, "seconds": 7200, "val_accuracy": 0.9},
              "train_meta": {"domain": "nav", "size": 15}}
    record = tmp_path / "spt_nav15.json"
    record.write_text(json.dumps({"validation": {"epoch": 3.0, "seconds": 3600,
                                                 "val_accuracy": 0.95},
                                  "train_meta": {"domain": "nav", "size": 15}, "init": stage1}))
    (tmp_path / "gppn_nav15_k10h64_s3_log.csv").write_text(f"{head}\n100,1.0,0,1,0.1,0.95,900\n")
    # a stage 3 from the shipped SPT (whose stages left no log): after its record's stages
    stage2 = {"training": {"epochs": 4}, "validation": {"epoch": 3.0, "seconds": 3600},
              "init": {**stage1, "training": {"epochs": 4}}}
    (tmp_path / "spt_nav15_base_s3_log.csv").write_text(f"{head}\n100,2.0,0,1,0.1,0.97,3600\n")
    (tmp_path / "spt_nav15_base_s3.json").write_text(json.dumps({"init": stage2}))
    curves = report.race_curves(tmp_path, (record,))
    # stage 2 after stage 1's last logged row (epoch 2, 2 h), stage 3 after stage 2's (3, 2.5);
    # a stage 2 alone has no place
    assert curves == {"nav15": {
        "gppn_nav15_k10h64": report.Curve([(1.0, 1.0, 0.5), (2.0, 2.0, 0.8), (3.0, 2.5, 0.9),
                                           (4.0, 2.75, 0.95)]),
        "spt_nav15 (kept steps)": report.Curve([(4.0, 2.0, 0.9), (7.0, 3.0, 0.95)], False),
        "spt_nav15_base": report.Curve([(10.0, 4.0, 0.97)])}}
    out = tmp_path / "docs" / "race.png"
    report.plot_race_curves(curves, out)
    assert out.stat().st_size > 1000
    with pytest.raises(FileNotFoundError, match="no race logs"):
        report.plot_race_curves({}, out)


def test_race_final_table_from_evaluations_and_checkpoint_chains(tmp_path, capsys):
    stage1 = {"training": {"epochs": 4}, "init": None}
    for row, model, acc in (("gppn_nav15_k10h64_s2", "gppn", 0.99), ("spt_nav15", "spt", 0.98)):
        d = tmp_path / row
        d.mkdir()
        (d / "checkpoint.json").write_text(json.dumps({
            "model": model, "config": {"k": 10, "torus": False},
            "training": {"epochs": 4}, "init": stage1, "validation": {"val_accuracy": acc}}))
        (d / "nav15_test.json").write_text(json.dumps({"accuracy": acc - 0.01,
                                                       "ms_per_map": 2.5}))
    (tmp_path / "spt_nav15" / "nav15_real.json").write_text(json.dumps({"accuracy": 0.5,
                                                                        "ms_per_map": 1}))
    readme = tmp_path / "README.md"
    readme.write_text("<!-- race_final:start -->\n<!-- race_final:end -->\n")
    assert report.main(["--race-final", str(tmp_path), "--readme", str(readme)]) == 0
    lines = readme.read_text().splitlines()
    assert lines[1].startswith("| model | checkpoint | epochs (stages) | validation % | Nav M=15 %")
    assert lines[3] == ("| gppn k=10 | `gppn_nav15_k10h64_s2` | 8 (4 + 4) | 99.00 | 98.00 | - "
                        "| 2.50 |")
    assert lines[4] == "| spt k=10 | `spt_nav15` | 8 (4 + 4) | 98.00 | 97.00 | 50.00 | 2.50 |"
    # a manipulation row: its own table after navigation's, with its own sets' columns
    d = tmp_path / "a_spt_manip18_base_s2"  # sorts before the navigation rows
    d.mkdir()
    (d / "checkpoint.json").write_text((tmp_path / "spt_nav15" / "checkpoint.json").read_text())
    (d / "manip18_more.json").write_text(json.dumps({"accuracy": 0.97, "ms_per_map": 3.0}))
    assert report.main(["--race-final", str(tmp_path), "--readme", str(readme)]) == 0
    lines = readme.read_text().splitlines()
    assert lines[3:7] == [lines[3], lines[4], "", lines[6]] and lines[4].endswith("| 2.50 |")
    assert lines[6].endswith("| validation % | Manip M=18 More Obstacles % | ms / map |")
    assert lines[8] == ("| spt k=10 | `a_spt_manip18_base_s2` | 8 (4 + 4) | 98.00 | 97.00 "
                        "| 3.00 |")
    assert report.main(["--race-final", str(tmp_path / "none")]) == 2
    assert "no ROW/checkpoint.json" in capsys.readouterr().err


def test_best_checkpoint_per_model_among_shipped_and_race_records(tmp_path, capsys):
    """--best: the highest validation per model and validation set (same file and maps),
    shipped, race and first-release (v1/) records alike, with its stages; a shipped copy of a
    race run one row; mappers and other sets not mixed in."""
    def record(path, model, acc, val="data/nav15_val.npz", maps=2000, init=None):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({
            "model": model, "training": {"epochs": 4, "val": val, "val_maps": maps},
            "init": init, "validation": {"val_accuracy": acc, "epoch": 3.5}}))

    stage1 = {"training": {"epochs": 4}, "init": None}
    record(tmp_path / "archive" / "v1" / "gppn_nav15.json", "gppn", 0.985)
    record(tmp_path / "archive" / "race" / "gppn_nav15_k10h64_s2.json", "gppn", 0.9955, init=stage1)
    (tmp_path / "gppn_nav15.json").write_text(  # shipped: the race's stage 2
        (tmp_path / "archive" / "race" / "gppn_nav15_k10h64_s2.json").read_text())
    record(tmp_path / "archive" / "race" / "gppn_nav15_k10h64_s1.json", "gppn", 0.995)
    record(tmp_path / "gppn_nav15_fewer.json", "gppn", 0.999, maps=100)  # other maps
    record(tmp_path / "spt_nav15.json", "spt", 0.992)
    record(tmp_path / "archive" / "race" / "spt_nav15_base_s2.json", "spt", 0.991)
    (tmp_path / "spt_nav15_old.json").write_text(  # a copy of a race run, not the best
        (tmp_path / "archive" / "race" / "spt_nav15_base_s2.json").read_text())
    (tmp_path / "e2e_spt_nav15.json").write_text(json.dumps({"planner": {}, "validation": {}}))
    readme = tmp_path / "README.md"
    readme.write_text("<!-- best:start -->\n<!-- best:end -->\n")
    assert report.main(["--best", str(tmp_path), "--readme", str(readme)]) == 0
    lines = readme.read_text().splitlines()[3:-1]
    assert lines[0] == "| spt | `data/nav15_val.npz` (2000) | `checkpoints/spt_nav15` | 99.20 | " \
        "4 (4) | 3.50 (4) | `spt_nav15_old` (= `archive/race/spt_nav15_base_s2`) 99.10 |"
    assert lines[1] == ("| gppn | `data/nav15_val.npz` (2000) | "
                        "`checkpoints/gppn_nav15` (= `archive/race/gppn_nav15_k10h64_s2`) | "
                        "99.55 | 8 (4 + 4) | 3.50 (4) | `archive/race/gppn_nav15_k10h64_s1` 99.50, "
                        "`archive/v1/gppn_nav15` 98.50 |")
    assert lines[2] == ("| gppn | `data/nav15_val.npz` (100) | `checkpoints/gppn_nav15_fewer` "
                        "| 99.90 | 4 (4) | 3.50 (4) | - |")
    assert len(lines) == 3
    assert report.main(["--best", str(tmp_path / "none")]) == 2
    assert "no planner checkpoint records" in capsys.readouterr().err


def test_e2e_learning_curves_from_logs(tmp_path):
    from e2e import report as e2e_report

    head = ("step,epoch,lr,train_loss,crops,images,val_loss,val_map_accuracy,"
            "val_plan_accuracy,seconds\n")
    log = tmp_path / "run_log.csv"
    log.write_text(head + "10,0.1,1e-4,50,32,900,,,,10\n25,0.2,1e-4,,,,40.5,0.9,0.95,20\n")
    out = tmp_path / "docs" / "curves.png"
    assert e2e_report.main(["--curves", str(log), "--figure-out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    empty = tmp_path / "empty_log.csv"
    empty.write_text(head + "10,0.1,1e-4,50,32,900,,,,10\n")
    with pytest.raises(ValueError, match="empty_log.csv: no validation rows"):
        e2e_report.curves([empty], out)


def test_e2e_table_of_each_split_goes_between_its_own_markers(tmp_path):
    from e2e import report as e2e_report

    for split, acc in (("test", 0.5), ("unseen", 0.25)):
        row = {"map_accuracy": acc, "plan_accuracy": acc,
               "by_scene": {"room": {"map_accuracy": acc, "plan_accuracy": acc}}}
        (tmp_path / f"trivial_{split}.json").write_text(json.dumps(row))
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- e2e:start -->\n<!-- e2e:end -->\nb\n"
                      "<!-- e2e_unseen:start -->\n<!-- e2e_unseen:end -->\n")
    for split in ("test", "unseen"):
        assert e2e_report.main(["--results", str(tmp_path), "--split", split,
                                "--readme", str(readme)]) == 0
    text = readme.read_text()
    test_part, unseen_part = text.split("b\n")
    assert "50.00 / 50.00" in test_part and "25.00" not in test_part
    assert "25.00 / 25.00" in unseen_part and "50.00" not in unseen_part


def test_e2e_table_adds_where_the_map_matters_once_a_result_has_it(tmp_path):
    from e2e import report as e2e_report

    row = {"map_accuracy": 0.5, "plan_accuracy": 0.5,
           "by_scene": {"room": {"map_accuracy": 0.5, "plan_accuracy": 0.5}}}
    (tmp_path / "trivial_test.json").write_text(json.dumps(row))
    assert "where the map matters" not in e2e_report.table(tmp_path, "test")
    (tmp_path / "spt_test.json").write_text(json.dumps(
        {**row, "plan_accuracy_where_map_matters": 0.25, "cells_where_map_matters": 40}))
    lines = e2e_report.table(tmp_path, "test").splitlines()
    assert "plan % where the map matters" in lines[0]
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    trivial, spt = (line for line in lines[2:])
    assert "| 50.00 / 50.00 | - |" in trivial and "| 25.00 (40 cells) |" in spt


def test_gain_figure_draws_the_mappers_that_have_a_trivial_row(tmp_path, capsys):
    from e2e import report as e2e_report

    def put(stem, m, p):
        scenes = {s: {"map_accuracy": m, "plan_accuracy": p, "plan_accuracy_where_map_matters": p}
                  for s in ("house", "office")}
        (tmp_path / f"{stem}_unseen.json").write_text(json.dumps(
            {"map_accuracy": m, "plan_accuracy": p, "by_scene": scenes}))
    put("trivial", 0.8, 0.2)
    put("spt", 0.9, 0.4)
    put("gppn", 0.85, 0.3)  # no trivial_gppn row: not drawn
    readme = tmp_path / "page.md"
    readme.write_text("<!-- e2e_unseen:start -->\n<!-- e2e_unseen:end -->\n")
    png = tmp_path / "gain.png"
    assert e2e_report.main(["--results", str(tmp_path), "--split", "unseen", "--readme",
                            str(readme), "--gain-figure", str(png)]) == 0
    assert "(SPT mapper)" in capsys.readouterr().out and png.stat().st_size > 10_000
    with pytest.raises(FileNotFoundError, match="no mapper and trivial-map results"):
        e2e_report.gain_figure(tmp_path, "test", png)


def test_arm_supervision_figure_prefers_polar_and_marks_the_missing(tmp_path, capsys):
    """The by-supervision bars: the polar run's result where there is one, else the grid's;
    a planner without either is None ("not trained" on the figure); the paper's figures and
    the all-free map through each planner beside them."""
    from e2e import report as e2e_report

    results = tmp_path / "results"
    results.mkdir()

    def put(stem, m, p):
        (results / f"{stem}_test.json").write_text(json.dumps({"map_accuracy": m,
                                                               "plan_accuracy": p}))
    put("e2e_spt_manip18", 0.90, 0.91)          # grid only: used
    put("e2e_vin_manip18", 0.80, 0.60)          # grid and polar: the polar one is used
    put("e2e_vin_manip18_polar", 0.85, 0.65)
    put("e2e_gppn_manip18_noisy_sparse_polar", 0.75, 0.94)
    put("free_gppn", 0.75, 0.943)
    png = tmp_path / "bars.png"
    assert e2e_report.main(["--arm", str(results), "--arm-bars", str(png),
                            "--readme", str(tmp_path / "none.md")]) == 0
    assert png.stat().st_size > 10_000 and f"wrote {png}" in capsys.readouterr().out
    v = e2e_report.arm_supervision_values(results)
    assert v["dense", "spt"]["ours"][2] == "grid"
    assert v["dense", "spt"]["ours"][:2] == pytest.approx((90.0, 91.0))
    assert v["dense", "vin"]["ours"][2] == "polar"
    assert v["dense", "vin"]["ours"][:2] == pytest.approx((85.0, 65.0))
    assert v["dense", "gppn"]["ours"] is None and v["sparse", "spt"]["ours"] is None
    assert v["noisy-sparse", "gppn"]["free"] == pytest.approx(94.3)
    assert v["noisy-sparse", "spt"]["free"] is None
    assert v["noisy-sparse", "spt"]["paper"] == (77.17, 94.34)


def test_e2e_table_pools_scenes_scored_again_exactly(tmp_path, capsys):
    """One scene of a split scored again (its views rendered anew): each row that was scored
    again gets that scene's numbers and totals pooled from its scenes' crops and cells as a
    single evaluation over all of them would; rows that read the views but were not scored
    again are left out, the others kept."""
    from e2e import report as e2e_report

    def scene(maps, cells, m, p, matters, pm):
        return {"maps": maps, "cells": cells, "map_accuracy": m, "plan_accuracy": p,
                "mse": 10 * m, "cells_where_map_matters": matters,
                "plan_accuracy_where_map_matters": pm}

    def put(folder, stem, split, scenes):
        folder.mkdir(exist_ok=True)
        (folder / f"{stem}_{split}.json").write_text(json.dumps(
            {"map_accuracy": 0.0, "plan_accuracy": 0.0, "obstacle_recall_faced": 0.5,
             "by_scene": scenes}))

    old, new = tmp_path / "old", tmp_path / "new"
    hall, room = scene(50, 1000, 0.9, 0.8, 0, float("nan")), scene(150, 3000, 0.5, 0.6, 40, 0.25)
    for stem in ("trivial", "spt", "spt64w"):
        put(old, stem, "unseen", {"hall": hall, "room": room})
    put(new, "spt", "unseen_hall", {"hall": scene(50, 1000, 0.98, 0.99, 0, float("nan"))})
    rows = e2e_report.load_rows(old, "unseen", (new, "unseen_hall"))
    assert set(rows) == {"trivial", "spt"}  # spt64w reads the views: not scored again
    assert "spt64w: not scored again" in capsys.readouterr().err
    spt = rows["spt"]
    assert spt["map_accuracy"] == pytest.approx((50 * 0.98 + 150 * 0.5) / 200)
    assert spt["plan_accuracy"] == pytest.approx((1000 * 0.99 + 3000 * 0.6) / 4000)
    assert spt["plan_accuracy_where_map_matters"] == pytest.approx(0.25)  # the hall has none
    assert spt["maps"] == 200 and spt["cells"] == 4000 and spt["rescored"] == ["hall"]
    assert "obstacle_recall_faced" not in spt  # cannot be pooled without counts
    assert rows["trivial"]["by_scene"]["hall"]["map_accuracy"] == 0.9  # kept as it was
    lines = e2e_report.table(old, "unseen", (new, "unseen_hall")).splitlines()
    assert any(line.startswith("| SPT (mapper") and "| 98.00 / 99.00 |" in line
               for line in lines)

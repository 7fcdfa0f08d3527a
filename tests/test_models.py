from __future__ import annotations

import json
import time

import numpy as np
import pytest
import torch

from planners.checkpoints import CheckpointError, load_model, save_model
from planners.datasets import DatasetSpec, generate
from planners.evaluate import model_planner
from planners.metrics import action_accuracy
from planners.models import GPPN, MODELS, SPT, VIN
from planners.models.spt import positional_encoding

torch.set_num_threads(1)


def small(name: str, **kw):
    settings = {"spt": dict(d=16, layers=2, heads=2, d_fc=32),
                "vin": dict(k=5, hidden=8), "gppn": dict(k=3, hidden=8)}[name]
    return MODELS[name](**{**settings, **kw})


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("m", [5, 15, 18])
def test_output_shape_any_size(name, m):
    model = small(name)
    maps = torch.zeros(3, m, m)
    maps[0, 1, 1] = 1
    goals = torch.tensor([[0, 0], [m - 1, m - 1], [2, 3]])
    out = model(maps, goals)
    assert out.shape == (3, m, m) and out.dtype == torch.float32
    assert torch.isfinite(out).all()


def test_spt_is_the_papers_architecture():
    model = SPT()
    assert model.config == dict(d=64, layers=5, heads=8, d_fc=512, dropout=0.0)
    assert [type(c).__name__ for c in model.encoder] == ["Conv2d", "ReLU", "Conv2d", "ReLU"]
    assert model.encoder[0].kernel_size == (1, 1) and model.encoder[2].kernel_size == (1, 1)
    assert len(model.layers) == 5 and model.decoder.out_features == 1
    p = positional_encoding(15, 64)
    assert p.shape == (225, 64)
    j = 7  # position j+1 in the paper's 1-based numbering
    assert p[j, 2 * 3] == pytest.approx(np.sin((j + 1) / 225 ** (6 / 64)))
    assert p[j, 2 * 3 + 1] == pytest.approx(np.cos((j + 1) / 225 ** (6 / 64)))


def test_attention_uses_sdpa_off_the_cpu_fast_path(monkeypatch):
    from planners.models import spt_cpu

    monkeypatch.setattr(spt_cpu, "measured_choice", lambda: {
        "attention": {"infer": True, "train": True}, "linear": {"infer": True, "train": True}})

    calls = []
    real = torch.nn.functional.scaled_dot_product_attention

    def spy(*a, **k):
        calls.append(a[0].shape)
        return real(*a, **k)

    monkeypatch.setattr(torch.nn.functional, "scaled_dot_product_attention", spy)
    maps, goals = torch.zeros(2, 6, 6), torch.zeros(2, 2, dtype=torch.long)
    small("spt")(maps, goals)
    assert calls == []  # float32 on the CPU, head size 8: planners.models.spt_cpu's kernels
    with spt_cpu.cpu_kernels(False):
        small("spt")(maps, goals)
    assert calls == [(2, 2, 36, 8)] * 2  # (batch, heads, M^2, d/heads) per layer


@pytest.mark.parametrize("cls", [VIN, GPPN])
def test_circular_padding_for_manipulation(cls):
    model = cls(k=2, hidden=4, torus=True)
    convs = [m for m in model.modules() if isinstance(m, torch.nn.Conv2d) and m.padding != (0, 0)]
    assert convs and all(c.padding_mode == "circular" for c in convs)
    # shifting a wrap-around input shifts the output: the model has no edges
    maps = (torch.rand(1, 8, 8) < 0.3).float()
    maps[0, 0, 0] = 0
    out = model(maps, torch.tensor([[0, 0]]))
    shifted = model(torch.roll(maps, (3, 5), (1, 2)), torch.tensor([[3, 5]]))
    torch.testing.assert_close(torch.roll(out, (3, 5), (1, 2)), shifted, atol=1e-5, rtol=1e-5)


def test_spt_overfits_twenty_maps():
    torch.manual_seed(0)
    data = generate(DatasetSpec("nav", 8, 20, seed=3), progress=False)
    maps, goals = torch.from_numpy(data["maps"]), torch.from_numpy(data["goals"])
    target = torch.from_numpy(data["dist"])
    model = SPT(d=32, layers=3, heads=4, d_fc=64)
    opt = torch.optim.AdamW(model.parameters(), 3e-3)
    t0 = time.perf_counter()
    for step in range(1500):
        loss = ((model(maps, goals) - target) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if step % 100 == 99:
            with torch.no_grad():
                pred = model(maps, goals).numpy()
            acc, _ = action_accuracy(pred, data["dist"], data["maps"])
            if acc > 0.95:
                break
    assert acc > 0.95, f"accuracy {acc:.3f} after {step + 1} steps"
    assert time.perf_counter() - t0 < 60


def test_checkpoint_round_trip(tmp_path):
    model = small("gppn", torus=True)
    save_model(tmp_path / "g", model, {"validation": {"val_accuracy": 0.5}})
    loaded, info = load_model(tmp_path / "g.safetensors", expect="gppn")
    assert info["validation"]["val_accuracy"] == 0.5 and loaded.config == model.config
    maps, goals = torch.zeros(2, 7, 7), torch.tensor([[1, 1], [3, 4]])
    torch.testing.assert_close(loaded(maps, goals), model(maps, goals))
    plan = model_planner(loaded)
    np.testing.assert_allclose(plan(maps.numpy().astype(np.uint8), goals.numpy(), True),
                               model(maps, goals).detach().numpy(), rtol=1e-5, atol=1e-5)


def test_wrong_checkpoint_errors(tmp_path):
    save_model(tmp_path / "s", small("spt"), {})
    with pytest.raises(CheckpointError, match=r"s\.safetensors: holds a spt model, not vin"):
        load_model(tmp_path / "s", expect="vin")
    info = json.loads((tmp_path / "s.json").read_text())
    info["config"]["d"] = 32
    (tmp_path / "s.json").write_text(json.dumps(info))
    with pytest.raises(CheckpointError, match=r"s\.safetensors: weights do not fit a spt"):
        load_model(tmp_path / "s")
    info["model"] = "transformer9000"
    (tmp_path / "s.json").write_text(json.dumps(info))
    with pytest.raises(CheckpointError, match="unknown model 'transformer9000'"):
        load_model(tmp_path / "s")
    (tmp_path / "s.safetensors").write_bytes(b"\x00" * 64)
    info["model"] = "spt"
    (tmp_path / "s.json").write_text(json.dumps(info))
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        load_model(tmp_path / "s")
    with pytest.raises(CheckpointError, match="not found"):
        load_model(tmp_path / "missing")

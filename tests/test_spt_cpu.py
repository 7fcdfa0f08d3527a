"""SPT's CPU fast paths (planners.models.spt_cpu) against PyTorch's reference ops."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from planners.models import SPT, spt_cpu
from planners.models.spt_cpu import (
    _exp_row,
    _row_max,
    attention_h8,
    cpu_kernels,
    linear,
    measured_choice,
    sdpa_attention,
    use_kernels,
)


@pytest.mark.parametrize("s", [1, 9, 25, 50])  # 1 and odd lengths: the last group of 4 rows
@pytest.mark.parametrize("spread", [1.0, 6.0])  # 6: rows where most weights underflow
def test_attention_matches_sdpa_with_gradients(s, spread):
    gen = torch.Generator().manual_seed(s)
    qkv = (spread * torch.randn(3, s, 3 * 16, generator=gen)).requires_grad_()
    ref_in = qkv.detach().clone().requires_grad_()
    g = torch.randn(3, s, 16, generator=gen)
    out = attention_h8(qkv, 2)
    ref = sdpa_attention(ref_in, 2)
    assert (out - ref).abs().max() <= 1e-5 * spread * ref.abs().max()  # scores ~ spread^2
    (out * g).sum().backward()
    (ref * g).sum().backward()
    scale = ref_in.grad.abs().max()
    assert (qkv.grad - ref_in.grad).abs().max() <= 1e-4 * scale


def test_attention_is_deterministic_and_checks_its_shape():
    qkv = torch.randn(2, 30, 192)
    assert torch.equal(attention_h8(qkv, 8), attention_h8(qkv, 8))
    with pytest.raises(ValueError, match="heads of size 8"):
        attention_h8(torch.randn(2, 30, 96), 8)


def test_exp_and_row_max():
    x = np.concatenate([np.linspace(-100, 0, 5001), [-87.0, -86.9, 0.0, -1e-8]]).astype(np.float32)
    out, bits = np.empty_like(x), np.empty(x.size, np.int32)
    _exp_row(x, np.float32(0.0), out, bits, x.size)
    want = np.exp(np.maximum(x.astype(np.float64), -87.0))
    assert np.abs(out / want - 1).max() < 3e-7
    scratch = np.empty(1, np.int32)
    for row in (np.array([-3.5, -0.0, -7.0], np.float32), np.array([-2.0, 5.5, 5.25], np.float32),
                np.random.default_rng(0).normal(size=1001).astype(np.float32)):
        assert _row_max(row, row.size, scratch) == row.max()


def test_linear_matches_nn_linear_with_gradients():
    layer = torch.nn.Linear(64, 32)
    x = torch.randn(5, 7, 64, requires_grad=True)
    for relu in (False, True):
        layer.zero_grad()
        x.grad = None
        y = linear(x, layer, relu)
        ref = torch.relu(layer(x)) if relu else layer(x)
        assert (y - ref).abs().max() < 1e-5
        y.sum().backward()
        got = [x.grad.clone(), layer.weight.grad.clone(), layer.bias.grad.clone()]
        layer.zero_grad()
        x.grad = None
        ref.sum().backward()
        for a, b in zip(got, [x.grad, layer.weight.grad, layer.bias.grad], strict=True):
            assert (a - b).abs().max() <= 1e-4 * b.abs().max()
        with torch.no_grad():
            assert (linear(x, layer, relu) - ref).abs().max() < 1e-5
            other = torch.randn(3, 64)  # another batch size than the packed weight's hint
            want = torch.relu(layer(other)) if relu else layer(other)
            assert (linear(other, layer, relu) - want).abs().max() < 1e-5


def test_the_packed_weight_follows_the_weights():
    if spt_cpu._pointwise is None:
        pytest.skip("this build of torch has no oneDNN")
    layer = torch.nn.Linear(64, 16)
    x = torch.randn(10, 64)
    with torch.no_grad():
        before = linear(x, layer)
        layer.weight.mul_(2.0)  # as an optimiser step would: in place, a new version
        after = linear(x, layer)
        torch.testing.assert_close(after, layer(x), rtol=1e-5, atol=1e-5)
    assert not torch.allclose(before, after)


ALL_FAST = {"attention": {"infer": True, "train": True},
            "linear": {"infer": True, "train": True}}


def test_spt_fast_path_is_the_same_function(monkeypatch):
    monkeypatch.setattr(spt_cpu, "measured_choice", lambda: ALL_FAST)
    torch.manual_seed(0)
    model = SPT()
    maps = (torch.rand(4, 11, 11) < 0.2).float()
    goals = torch.tensor([[0, 0], [5, 5], [10, 3], [2, 9]])
    target = torch.rand(4, 11, 11)
    outs, grads = {}, {}
    for fast in (False, True):
        with cpu_kernels(fast):
            with torch.no_grad():
                outs[fast] = model.eval()(maps, goals)
            model.zero_grad()
            ((model.train()(maps, goals) - target) ** 2).mean().backward()
            grads[fast] = [p.grad.clone() for p in model.parameters()]
    assert (outs[True] - outs[False]).abs().max() < 1e-5
    for a, b in zip(grads[True], grads[False], strict=True):
        assert (a - b).abs().max() <= 1e-4 * b.abs().max().clamp_min(1e-12)


def test_fast_paths_apply_only_where_they_are_exact(monkeypatch):
    monkeypatch.setattr(spt_cpu, "measured_choice", lambda: ALL_FAST)
    x = torch.randn(2, 9, 64)
    assert use_kernels(x, 8, 0.0)
    assert not use_kernels(x, 8, 0.1)  # dropout
    assert not use_kernels(x, 4, 0.0)  # head size 16
    assert not use_kernels(x.double(), 8, 0.0)
    with torch.autocast("cpu", torch.bfloat16):
        assert not use_kernels(x, 8, 0.0)  # bf16 keeps PyTorch's path
    with cpu_kernels(False):
        assert not use_kernels(x, 8, 0.0)
    assert use_kernels(x, 8, 0.0)  # restored on leaving the block


def fake_measure(slow: str):
    """A measurement in which every function whose name contains ``slow`` takes 10 ms."""
    return lambda fns: {name: 10.0 if slow in name else 1.0 for name in fns}


@pytest.mark.parametrize("slow", ["kernels", "sdpa", "kernels_train", "sdpa_infer"])
def test_the_attention_path_is_chosen_by_measurement(slow):
    choice = measured_choice.__wrapped__(fake_measure(slow))["attention"]
    assert choice == {"infer": slow in ("sdpa", "sdpa_infer"), "train": slow == "sdpa"}


@pytest.mark.parametrize("slow", ["onednn", "linear_nn"])
def test_the_linear_path_is_chosen_by_measurement(slow):
    if spt_cpu._pointwise is None:
        pytest.skip("this build of torch has no oneDNN")
    choice = measured_choice.__wrapped__(fake_measure(slow))["linear"]
    assert choice == {"infer": slow == "linear_nn", "train": slow == "linear_nn"}


def test_a_slower_measurement_keeps_pytorchs_path(monkeypatch):
    slow = {"attention": {"infer": False, "train": False},
            "linear": {"infer": False, "train": False}, "ms": {}}
    monkeypatch.setattr(spt_cpu, "measured_choice", lambda: slow)
    x = torch.randn(2, 9, 64)
    assert not use_kernels(x, 8, 0.0)
    layer = torch.nn.Linear(64, 8)
    with torch.no_grad():
        torch.testing.assert_close(linear(x, layer), layer(x), rtol=0, atol=0)


def test_the_choice_is_measured_in_inference_mode_too():
    with torch.inference_mode():
        choice = measured_choice.__wrapped__()
    assert set(choice["ms"]) >= {"attention_kernels_train", "attention_sdpa_infer"}
    assert all(ms > 0 for ms in choice["ms"].values())

"""bf16 autocast only where the device runs it natively (planners.precision)."""

import torch

from planners import precision
from planners.evaluate import model_planner


def test_bf16_kept_where_native_and_dropped_where_emulated(monkeypatch, capsys):
    monkeypatch.setattr(precision, "_warned", set())
    monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu": True)
    assert precision.use_bf16(True, "cpu") is True
    assert precision.use_bf16(False, "cpu") is False
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu": False)
    assert precision.use_bf16(False, "cpu") is False
    assert capsys.readouterr().err == ""  # nothing asked, nothing said
    assert precision.use_bf16(True, "cpu") is False
    assert precision.use_bf16(True, "cpu") is False
    err = capsys.readouterr().err
    assert err.count("no native bf16") == 1 and "fp32" in err  # said once, not per call


def test_bf16_fast_answers_for_this_cpu_and_a_missing_gpu():
    assert isinstance(precision.bf16_fast("cpu"), bool)
    if not torch.cuda.is_available():
        assert precision.bf16_fast("cuda") is False


class _Probe(torch.nn.Module):
    """Returns its input map as distances, in the dtype autocast gave the matmul."""

    def __init__(self) -> None:
        super().__init__()
        self.lin = torch.nn.Linear(4, 4, bias=False)
        self.dtypes: list[torch.dtype] = []

    def forward(self, maps, goals):
        y = self.lin(maps.float())
        self.dtypes.append(y.dtype)
        return maps.float()


def test_model_planner_runs_fp32_when_bf16_would_be_emulated(monkeypatch):
    import numpy as np

    maps, goals = np.zeros((2, 4, 4), np.uint8), np.zeros((2, 2), np.int64)
    monkeypatch.setattr(precision, "_warned", set())
    for fast, want in ((False, torch.float32), (True, torch.bfloat16)):
        monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu", f=fast: f)
        probe = _Probe()
        model_planner(probe, bf16=True)(maps, goals, False)
        assert probe.dtypes == [want]

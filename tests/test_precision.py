"""bf16 autocast only where the device runs it natively (planners.precision)."""

import pytest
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
    monkeypatch.setattr(precision, "time_both", lambda *a, **k: (2.0, 1.0))  # bf16 faster
    for fast, want in ((False, torch.float32), (True, torch.bfloat16)):
        monkeypatch.setattr(precision, "_measured", {})
        monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu", f=fast: f)
        probe = _Probe()
        model_planner(probe, bf16=True)(maps, goals, False)
        assert probe.dtypes[-1] == want  # the planning pass (after the measurement's, if any)
    monkeypatch.setattr(precision, "_measured", {})
    monkeypatch.setattr(precision, "time_both", lambda *a, **k: (1.0, 2.0))  # bf16 slower
    probe = _Probe()
    model_planner(probe, bf16=True)(maps, goals, False)
    assert probe.dtypes == [torch.float32]


class _Clock:
    """A stub timer: each run(bf16) call advances it by that precision's milliseconds."""

    def __init__(self, fp32_ms: float, bf16_ms: float) -> None:
        self.now, self.ms, self.calls = 0.0, {False: fp32_ms, True: bf16_ms}, []

    def __call__(self) -> float:
        return self.now

    def run(self, bf16: bool) -> None:
        self.calls.append(bf16)
        self.now += self.ms[bf16] / 1000


def test_bf16_only_where_measured_faster_said_once_and_forced_on_request(monkeypatch, capsys):
    monkeypatch.setattr(precision, "_measured", {})
    monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu": True)
    monkeypatch.delenv(precision.FORCE_ENV, raising=False)
    faster = _Clock(fp32_ms=7.1, bf16_ms=4.8)
    assert precision.measured_bf16(True, faster.run, ("a",), timer=faster) is True
    err = capsys.readouterr().err
    assert "4.80 ms a call against 7.10 in fp32, so bf16 is used" in err
    assert True in faster.calls and False in faster.calls and faster.now < 1.1  # <= ~1 s
    slower = _Clock(fp32_ms=8.3, bf16_ms=103.5)  # the collapse issue 50 measured
    assert precision.measured_bf16(True, slower.run, ("b",), timer=slower) is False
    assert "so fp32 is used" in capsys.readouterr().err
    again = _Clock(1.0, 2.0)  # the same key: the first measurement stands, nothing timed
    assert precision.measured_bf16(True, again.run, ("a",), timer=again) is True
    assert again.calls == [] and capsys.readouterr().err == ""
    assert precision.measured_bf16(False, again.run, ("c",), timer=again) is False
    monkeypatch.setenv(precision.FORCE_ENV, "1")
    assert precision.measured_bf16(True, slower.run, ("d",), timer=slower) is True
    monkeypatch.delenv(precision.FORCE_ENV)
    monkeypatch.setattr(precision, "bf16_fast", lambda device_type="cpu": False)
    monkeypatch.setattr(precision, "_warned", set())
    emulated = _Clock(1.0, 0.5)
    assert precision.measured_bf16(True, emulated.run, ("e",), timer=emulated) is False
    assert emulated.calls == []  # emulated bf16 is not worth timing


def test_the_exact_planners_leave_openmp_to_torch():
    """The parallel BFS runs first, torch after it (as in planners.benchmark and every command
    that makes ground truth before planning): numba must not have loaded the system's libgomp,
    which a later torch would run on instead of its own (bf16 was 10-20x slower there)."""
    import os
    import subprocess
    import sys

    if not os.path.exists("/proc/self/maps"):
        pytest.skip("needs /proc/self/maps (Linux)")
    code = ("import numpy as np\n"
            "from planners.exact import action_distances\n"
            "action_distances(np.zeros((16, 9, 9), np.uint8), np.zeros((16, 2), np.int64))\n"
            "import numba, torch\n"
            "torch.ones(4) @ torch.ones(4)\n"
            "print(numba.threading_layer())\n"
            "print(*sorted({l.split()[-1] for l in open('/proc/self/maps') if 'gomp' in l}))\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True, timeout=300).stdout.split("\n")
    assert out[0] == "workqueue"
    assert not [lib for lib in out[1].split() if "torch" not in lib], out[1]

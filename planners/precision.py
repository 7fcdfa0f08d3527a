"""Whether bf16 autocast pays on a device: ``--bf16`` is a request that never makes a run
slower.

First the device's flags: where PyTorch would emulate bf16 (a CPU without AVX-512 BF16 or AMX:
most laptops, AMD EPYC with AVX2 only) a ResNet18 forward pass runs about 20 times slower than
in fp32, so the request falls back to fp32 at once. Then, where the model at hand is known
(``measured_bf16``), a measurement: a small forward pass of that model timed in fp32 and under
bf16 autocast (a second at most, once per process and model and input shape), bf16 kept only
where it is faster, the choice and both timings said once. ``SPT_FORCE_BF16=1`` keeps bf16
wherever it was asked, for whoever wants it anyway.
"""

from __future__ import annotations

import functools
import os
import sys
import time
from collections.abc import Callable

import torch

#: Set to 1 to keep a bf16 request whatever the device and the measurement say.
FORCE_ENV = "SPT_FORCE_BF16"


@functools.cache
def bf16_fast(device_type: str = "cpu") -> bool:
    """True where bf16 autocast runs natively on ``device_type`` ("cpu", "cuda", ...)."""
    if device_type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if device_type == "cpu":
        check = getattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", None)
        return True if check is None else bool(check())  # unknown build: trust the request
    return True  # other accelerators: trust the request


_warned: set[str] = set()


def forced() -> bool:
    return os.environ.get(FORCE_ENV, "") not in ("", "0")


def use_bf16(requested: bool, device_type: str = "cpu") -> bool:
    """``requested``, unless this device would emulate bf16: then False, said once."""
    if not requested or forced() or bf16_fast(device_type):
        return requested
    if device_type not in _warned:
        _warned.add(device_type)
        print(f"bf16 autocast requested, but this {device_type} has no native bf16 (no "
              "AVX-512 / AMX): running in fp32, which is faster here", file=sys.stderr)
    return False


_measured: dict[tuple, bool] = {}


def time_both(run: Callable[[bool], object], device_type: str = "cpu", budget_s: float = 1.0,
              timer: Callable[[], float] = time.perf_counter) -> tuple[float, float]:
    """Milliseconds of ``run(bf16)`` in fp32 and in bf16 (autocast set by ``run``): one
    warm-up call of each, then alternating timed calls until ``budget_s`` is spent (at least
    one of each); the fastest of each."""
    def once(bf16: bool) -> float:
        t0 = timer()
        with torch.no_grad():
            run(bf16)
        if device_type == "cuda":
            torch.cuda.synchronize()
        return 1000 * (timer() - t0)

    once(False), once(True)
    best, start = {False: float("inf"), True: float("inf")}, timer()
    while True:
        for bf16 in (False, True):
            best[bf16] = min(best[bf16], once(bf16))
        if timer() - start >= budget_s:
            return best[False], best[True]


def measured_bf16(requested: bool, run: Callable[[bool], object], key: tuple,
                  device_type: str = "cpu", what: str = "the model",
                  timer: Callable[[], float] = time.perf_counter) -> bool:
    """``requested`` only where bf16 autocast is measured faster than fp32 for ``run`` (a
    small forward pass of the model at hand; ``run(bf16)`` sets the autocast itself), or
    where ``SPT_FORCE_BF16`` is set. ``key`` names the model and input shape: one
    measurement per key and process, its choice and timings said once on stderr."""
    if not requested or forced():
        return requested
    if not use_bf16(True, device_type):
        return False  # emulated: no need to time it
    key = (device_type, *key)
    if key not in _measured:
        fp32, bf16 = time_both(run, device_type, timer=timer)
        _measured[key] = bf16 < fp32
        print(f"bf16 autocast for {what} on {device_type}: {bf16:.2f} ms a call against "
              f"{fp32:.2f} in fp32, so {'bf16' if _measured[key] else 'fp32'} is used "
              f"({FORCE_ENV}=1 keeps bf16 anyway)", file=sys.stderr)
    return _measured[key]


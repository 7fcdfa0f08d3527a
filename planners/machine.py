"""Where a number was measured: the CPU's model name and vector extensions, the cores and
torch's threads. Every timing a result file records carries this (timings compare only
within one machine, and the project's machines differ between sessions)."""

from __future__ import annotations

import os
import platform
from pathlib import Path

#: The vector extensions that change the speed of this project's kernels.
ISA = ("avx2", "avx512f", "avx512_bf16", "avx512_vnni", "avx_vnni", "amx_bf16", "amx_int8")


def cpu_name(cpuinfo: str | None = None) -> str:
    """``"AMD EPYC (avx2, avx512f, avx512_bf16)"``: the CPU's model name and those of
    :data:`ISA` it has, from ``/proc/cpuinfo`` (or the text given); ``"unknown"`` off Linux."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            return "unknown"
    lines = cpuinfo.splitlines()
    name = next((ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("model name")),
                "unknown")
    flags = next((set(ln.split(":", 1)[1].split()) for ln in lines if ln.startswith("flags")),
                 set())
    isa = [f for f in ISA if f in flags]
    return f"{name} ({', '.join(isa) or 'no AVX2'})"


def machine_info(device: str = "cpu") -> dict:
    """What a result or checkpoint JSON records of the machine it came from."""
    import torch

    return {"platform": platform.platform(), "cpu": cpu_name(), "cpus": os.cpu_count(),
            "device": str(device), "threads": torch.get_num_threads()}

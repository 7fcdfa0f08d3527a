"""Whether bf16 autocast pays on a device: use it where the hardware runs bf16 natively,
fall back to fp32 (with one notice) where it would be emulated.

On a CPU without AVX-512 (most laptops, AMD EPYC with AVX2) PyTorch emulates bf16 matrix
products: a ResNet18 forward pass runs about 20 times slower than in fp32 there, so a
``--bf16`` meant for a Sapphire Rapids or a GPU must not turn an evaluation into hours.
"""

from __future__ import annotations

import functools
import sys

import torch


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


def use_bf16(requested: bool, device_type: str = "cpu") -> bool:
    """``requested``, unless this device would emulate bf16: then False, said once."""
    if not requested or bf16_fast(device_type):
        return requested
    if device_type not in _warned:
        _warned.add(device_type)
        print(f"bf16 autocast requested, but this {device_type} has no native bf16 (no "
              "AVX-512 / AMX): running in fp32, which is faster here", file=sys.stderr)
    return False

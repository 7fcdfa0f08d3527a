"""How long torch's OpenMP threads spin once a parallel region ends: 10,000 turns, not 300,000.

PyTorch's CPU wheels run their parallel regions on GNU OpenMP (``libgomp``). When a region
ends, its worker threads keep spinning for ``GOMP_SPINCOUNT`` turns before they sleep, and
without ``OMP_WAIT_POLICY`` that is 300,000 turns: 10-30 ms on the CPUs measured. SPT's
attention kernels (``planners.models.spt_cpu``) run on numba's own thread pool right after a
linear layer, so on two cores torch's spinning worker took one of them for most of the
kernel: measured on a 2-core AMD EPYC (AVX2), the kernels' forward pass at M = 15 on 20 maps
took 15.7 ms right after a linear layer against 9.7 ms on its own (15.8 on one thread), the
backward pass 28.0 against 18.4. With 10,000 turns (a fraction of a millisecond, still longer
than the gaps between torch's own operations in a model) the workers sleep before the
kernels start.

``limit_spin`` sets ``GOMP_SPINCOUNT=10000`` in the environment, which libgomp reads once
when torch first loads it; ``planners`` (and so ``e2e``) call it on import. It does nothing
where the user chose (``GOMP_SPINCOUNT`` or ``OMP_WAIT_POLICY`` set) or where it is too late
(torch or a libgomp already loaded: ``import planners`` before ``import torch`` in your own
scripts). Child processes inherit it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import MutableMapping

#: the spin count set, in libgomp's turns of its wait loop
SPIN = 10_000
#: libgomp's own default without OMP_WAIT_POLICY (``planners.benchmark``'s path before 1.1)
LIBGOMP_DEFAULT = 300_000
USER_SETTINGS = ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY")


def libgomp_loaded(maps: str = "/proc/self/maps") -> bool:
    """Whether a libgomp is mapped into this process already (False where ``maps`` cannot
    be read, as off Linux)."""
    try:
        with open(maps) as f:
            return "libgomp" in f.read()
    except OSError:
        return False


def limit_spin(environ: MutableMapping[str, str] = os.environ,
               modules: dict | None = None, loaded: bool | None = None) -> str:
    """Set ``GOMP_SPINCOUNT`` to ``SPIN`` where it can still take effect. Returns "set",
    "user" (``GOMP_SPINCOUNT`` or ``OMP_WAIT_POLICY`` already set: left as they are) or
    "late" (torch already imported or a libgomp loaded: nothing changed)."""
    if any(name in environ for name in USER_SETTINGS):
        return "user"
    modules = sys.modules if modules is None else modules
    if "torch" in modules or (libgomp_loaded() if loaded is None else loaded):
        return "late"
    environ["GOMP_SPINCOUNT"] = str(SPIN)
    return "set"


#: what ``limit_spin`` did when ``planners`` was first imported (the benchmark records it)
STATE = limit_spin()

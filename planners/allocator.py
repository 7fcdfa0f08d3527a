"""Keep freed memory for reuse: glibc's allocator settings for CPU training and evaluation.

By default glibc serves every allocation above a threshold (128 KiB, rising as large blocks
are freed, up to 32 MiB) with a fresh ``mmap`` and returns it to the kernel on free, so each
large temporary tensor (a (20, 225, 512) activation is 9 MiB) costs a page fault for every
4 KiB page it touches, each time. ``keep_freed_memory`` raises the threshold to 32 MiB and
trims the heap only above 512 MiB free, so those blocks are reused instead: about 1.1x on an
SPT training step at M = 15 (2-core AMD EPYC, both settings alternated in one process, as
``planners.benchmark`` times them). The price: a process may hold up to 512 MiB it no
longer uses. The
commands that train and evaluate call it at start; ``SPT_KEEP_FREED=0`` leaves glibc's
defaults. No effect (and False) where the C library is not glibc.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os

ENV = "SPT_KEEP_FREED"
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's <malloc.h>
KEEP = {M_MMAP_THRESHOLD: 32 * 2**20, M_TRIM_THRESHOLD: 512 * 2**20}
#: glibc's initial values (their dynamic adjustment is off once set by hand)
DEFAULTS = {M_MMAP_THRESHOLD: 128 * 2**10, M_TRIM_THRESHOLD: 128 * 2**10}


@functools.cache
def _libc():
    name = ctypes.util.find_library("c")
    try:
        lib = ctypes.CDLL(name) if name else None
    except OSError:
        return None
    return lib if lib is not None and hasattr(lib, "mallopt") else None


def set_allocator(settings: dict[int, int], libc=None) -> bool:
    """mallopt each (parameter, value); True if the C library took them all."""
    libc = libc or _libc()
    if libc is None:
        return False
    return all(libc.mallopt(param, value) == 1 for param, value in settings.items())


def keep_freed_memory(libc=None) -> bool:
    """``KEEP`` (unless ``SPT_KEEP_FREED=0``); whether it was applied."""
    if os.environ.get(ENV, "1") == "0":
        return False
    return set_allocator(KEEP, libc)

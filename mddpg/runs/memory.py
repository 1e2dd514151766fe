"""Keep freed memory in the process: glibc's malloc settings for the stacked update.

glibc serves a block of more than 128 KiB (``M_MMAP_THRESHOLD``) from a fresh ``mmap`` and
returns it to the kernel when it is freed; it also gives back the top of the heap once more
than ``M_TRIM_THRESHOLD`` of it is free. The stacked update of S seeds
(:mod:`mddpg.agent.stacked`, :mod:`mddpg.agent.fast_stacked`) allocates and frees about a hundred
activation and gradient tensors of that size per update (16 seeds: ``(16, 64, 64)`` float32 is
256 KiB), so each one is page-faulted in again at every update: ~190 page faults per update,
10-15 % of its time on this project's virtual machines (``bench/stacked.py``).
:func:`keep_freed_memory` raises both thresholds, so freed blocks are reused. It changes no
number, only where memory comes from; the cost is that the process keeps up to
:data:`TRIM_BYTES` of freed memory.
"""

from __future__ import annotations

import ctypes
import logging

log = logging.getLogger("mddpg.train")

__all__ = ["MMAP_BYTES", "TRIM_BYTES", "keep_freed_memory"]

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters (malloc.h)
MMAP_BYTES = 32 * 1024 * 1024  # blocks below this come from the heap (glibc's largest allowed)
TRIM_BYTES = 256 * 1024 * 1024  # free heap top kept before it is returned to the kernel

_done = False


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds (see the module docstring); once per process.

    Returns whether the settings are in force (False where the C library is not glibc: other
    allocators have their own policies, and nothing is changed)."""
    global _done
    if _done:
        return True
    try:  # the C library the process runs on (no ldconfig lookup); without mallopt: not glibc
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    ok = mallopt(M_MMAP_THRESHOLD, MMAP_BYTES) == 1 and mallopt(M_TRIM_THRESHOLD, TRIM_BYTES) == 1
    if not ok:
        log.debug("mallopt refused the thresholds; the allocator keeps its own")
    _done = ok
    return ok

"""keep_freed_memory: glibc keeps freed blocks instead of page-faulting them in again."""

import os
import platform
import subprocess
import sys

import pytest

from mddpg.runs.memory import keep_freed_memory

pytestmark = pytest.mark.skipif(
    platform.system() != "Linux" or platform.libc_ver()[0] != "glibc",
    reason="glibc's malloc settings",
)
TUNING = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "GLIBC_TUNABLES")

ROUNDS = """
import resource, sys
import numpy as np
from mddpg.runs.memory import keep_freed_memory
if sys.argv[1] == "tuned":
    assert keep_freed_memory() and keep_freed_memory()  # once per process; again is a no-op
def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
start = faults()
for _ in range(200):  # what a stacked update does: ~320 KiB temporaries made and freed
    a = np.ones((20, 64, 64), np.float32)
    b = a * 2.0
    c = b + a
    del a, b, c
print((faults() - start) / 200)
"""


def _faults_per_round(mode: str) -> float:
    env = {k: v for k, v in os.environ.items() if k not in (*TUNING, "LD_PRELOAD")}
    out = subprocess.run(  # glibc as it comes: no tuning or other allocator from the caller
        [sys.executable, "-c", ROUNDS, mode], capture_output=True, text=True, timeout=120, env=env
    )
    assert out.returncode == 0, out.stderr
    return float(out.stdout.strip().splitlines()[-1])


def test_freed_blocks_are_reused_instead_of_faulted_in_again() -> None:
    plain, tuned = _faults_per_round("plain"), _faults_per_round("tuned")
    # glibc as it comes: each 320 KiB block is a fresh mmap (80 pages) or a re-grown heap top
    assert plain > 50, plain
    assert tuned < 5, tuned


def test_keep_freed_memory_reports_it_is_in_force() -> None:
    assert keep_freed_memory() is True  # glibc on the project's machines

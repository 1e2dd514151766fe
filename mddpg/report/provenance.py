"""Where a report came from: the project's version, the machine, the times.

The version is the git commit of the checkout the package runs from (``git rev-parse``; with
``+ uncommitted changes`` when the work tree differs from it), or the installed package's
version when there is no git checkout (a wheel).
"""

from __future__ import annotations

import math
import os
import platform
import subprocess
import time
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parents[1]


def version() -> str:
    """``mddpg 0.1.0, git 1a2b3c4d5e6f (+ uncommitted changes)`` or ``mddpg 0.1.0``."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as package_version

    try:
        text = f"mddpg {package_version('mddpg')}"
    except PackageNotFoundError:
        text = "mddpg (not installed)"
    commit = _git("rev-parse", "--short=12", "HEAD")
    if commit:
        dirty = _git("status", "--porcelain", "--untracked-files=no")
        text += f", git {commit}" + (" (+ uncommitted changes)" if dirty else "")
    return text


def _git(*args: str) -> str:
    """Output of ``git <args>`` in the package's checkout, or ``""`` (no git, no checkout)."""
    root = PACKAGE_DIR.parent
    if not (root / ".git").exists():
        return ""
    try:
        done = subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return done.stdout.strip() if done.returncode == 0 else ""


def machine() -> str:
    """``Linux-6.1-x86_64 (x86_64), 2 cores, Python 3.11.9``."""
    return (
        f"{platform.platform()} ({platform.machine() or 'unknown'}), "
        f"{os.cpu_count() or '?'} cores, Python {platform.python_version()}"
    )


def duration(seconds: float) -> str:
    """``1 h 02 min``, ``3 min 05 s``, ``12.3 s``; ``unknown`` for NaN."""
    if not math.isfinite(seconds):
        return "unknown"
    if seconds >= 3600:
        h, rest = divmod(int(round(seconds)), 3600)
        return f"{h} h {rest // 60:02d} min"
    if seconds >= 60:
        m, s = divmod(int(round(seconds)), 60)
        return f"{m} min {s:02d} s"
    return f"{seconds:.1f} s"


def now() -> str:
    """The local time, ``2026-12-14 03:30:33``."""
    return time.strftime("%Y-%m-%d %H:%M:%S")

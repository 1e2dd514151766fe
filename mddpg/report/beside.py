"""One computation in a forked child process beside the caller's own work (``jobs: 2``).

:func:`beside` forks; the child runs ``fn(*args)`` and sends the pickled result (or the
exception it raised) through a pipe; :meth:`Beside.result` waits for it. With fork the child
starts from the parent's memory (nothing is pickled on the way in), and numpy's global random
state that rliable draws from is the child's own copy: :func:`mddpg.report.stats._conf_int`
seeds it for every interval, so the numbers are those of the same call in the parent. Where
fork is not available or not safe, ``fn`` runs in the caller at :meth:`Beside.result`: only
Linux forks here (macOS's system libraries, Accelerate among them, are not fork-safe once
loaded, which is why Python there starts processes by spawn).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import traceback
from collections.abc import Callable
from typing import Any, Generic, TypeVar

__all__ = ["Beside", "beside", "forks"]

T = TypeVar("T")


def forks() -> bool:
    """Whether :func:`beside` forks here (Linux), rather than running in the caller."""
    return sys.platform.startswith("linux") and hasattr(os, "fork")


class ChildError(RuntimeError):
    """The child died without a result (killed, or its exception could not be pickled)."""


class Beside(Generic[T]):
    """A running (or, without fork, a deferred) ``fn(*args)``."""

    def __init__(self, fn: Callable[..., T], args: tuple[Any, ...]) -> None:
        self._fn, self._args = fn, args
        self._pid: int | None = None
        self._fd: int | None = None
        if forks():
            read, write = os.pipe()
            try:
                pid = os.fork()
            except OSError:  # no process to be had (EAGAIN, ENOMEM): run in the caller
                os.close(read)
                os.close(write)
                return
            if pid == 0:  # the child: never returns
                os.close(read)
                _child(write, fn, args)
            os.close(write)
            self._pid, self._fd = pid, read

    def result(self) -> T:
        """``fn(*args)``: the child's result, or its exception raised here."""
        if self._pid is None:
            return self._fn(*self._args)
        assert self._fd is not None
        fd, self._fd = self._fd, None
        with os.fdopen(fd, "rb") as fh:
            data = fh.read()
        status = _reap(self._pid)
        self._pid = None
        if not data:
            raise ChildError(f"the report's second process ended without a result ({status})")
        try:
            ok, value = pickle.loads(data)
        except Exception as exc:  # noqa: BLE001 - e.g. an exception type that does not unpickle
            text = f"the report's second process sent what cannot be read: {exc}"
            raise ChildError(text) from None
        if ok:
            return value
        raise value

    def cancel(self) -> None:
        """Stop the child (the caller failed first)."""
        if self._pid is not None:
            with contextlib.suppress(ProcessLookupError):  # ended already
                os.kill(self._pid, signal.SIGKILL)
            _reap(self._pid)
            self._pid = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def _reap(pid: int) -> int | None:
    """The child's exit status (None where it was reaped already, e.g. SIGCHLD ignored)."""
    try:
        return os.waitpid(pid, 0)[1]
    except ChildProcessError:
        return None


def _child(fd: int, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
    code = 0
    try:
        try:
            payload = pickle.dumps((True, fn(*args)), protocol=pickle.HIGHEST_PROTOCOL)
        except BaseException as exc:  # noqa: BLE001 - sent to the parent, raised there
            # the traceback does not pickle: its text rides along as a note, which a bug's
            # traceback in the parent prints (a ConfigError's one-line message leaves it out)
            exc.add_note(
                "In the report's second process:\n"
                + "".join(traceback.format_tb(exc.__traceback__))
            )
            try:
                payload = pickle.dumps((False, exc), protocol=pickle.HIGHEST_PROTOCOL)
                pickle.loads(payload)  # what the parent will do with it
            except Exception:  # noqa: BLE001 - an exception that does not round-trip
                payload = pickle.dumps(
                    (False, ChildError("".join(traceback.format_exception(exc)))),
                    protocol=pickle.HIGHEST_PROTOCOL,
                )
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
    except BaseException:  # noqa: BLE001 - the parent sees an empty pipe
        code = 1
    finally:
        os._exit(code)  # no atexit handlers, no flushing of the parent's buffers


def beside(fn: Callable[..., T], *args: Any) -> Beside[T]:
    """Start ``fn(*args)`` in a child process (see the module docstring)."""
    return Beside(fn, args)

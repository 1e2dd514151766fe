"""beside: one computation in a forked child, its result or its exception back in the parent."""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Iterator

import numpy as np
import pytest

from mddpg.report.beside import ChildError, beside, forks
from mddpg.schema import ConfigError

needs_fork = pytest.mark.skipif(not forks(), reason="beside forks on Linux only")


@pytest.fixture(autouse=True)
def bounded() -> Iterator[None]:
    """Every test here ends within 60 s (a wait on the pipe that hangs fails instead)."""

    def timeout(*_: object) -> None:
        raise TimeoutError("a beside test took over 60 s")

    old = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(60)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _draws(seed: int) -> tuple[int, np.ndarray]:
    state = np.random.get_state()  # noqa: NPY002 - the global state rliable draws from
    np.random.seed(seed)  # noqa: NPY002
    try:
        return os.getpid(), np.random.choice(10, 5)  # noqa: NPY002
    finally:
        np.random.set_state(state)  # noqa: NPY002


@needs_fork
def test_the_result_comes_from_another_process_with_the_same_numbers() -> None:
    job = beside(_draws, 3)
    pid, child = job.result()
    assert pid != os.getpid()
    np.testing.assert_array_equal(child, _draws(3)[1])


def test_a_large_result_passes_the_pipe() -> None:
    big = beside(np.arange, 2_000_000).result()  # 16 MB, far above a pipe's buffer
    assert big.shape == (2_000_000,) and big[-1] == 1_999_999


def _index_error() -> None:
    return [][1]


@needs_fork
def test_a_bugs_traceback_from_the_child_is_kept_as_a_note() -> None:
    with pytest.raises(IndexError) as info:
        beside(_index_error).result()
    notes = "".join(getattr(info.value, "__notes__", []))
    assert "second process" in notes and "_index_error" in notes


def test_without_a_process_to_fork_it_runs_in_the_caller(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_fork() -> int:
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", no_fork)
    pid, _ = beside(_draws, 1).result()
    assert pid == os.getpid()


@needs_fork
def test_it_forks_only_on_linux(monkeypatch: pytest.MonkeyPatch) -> None:
    """macOS (darwin) is not fork-safe once its system libraries are loaded: the caller runs
    it there."""
    assert beside(_draws, 1).result()[0] != os.getpid()
    monkeypatch.setattr(sys, "platform", "darwin")
    pid, _ = beside(_draws, 1).result()
    assert pid == os.getpid()


def _config_error() -> None:
    raise ConfigError("claims.yaml", "claims[0].metric", "found 'x'; allowed: a metric")


def test_the_childs_exception_is_raised_in_the_parent() -> None:
    with pytest.raises(ConfigError) as info:
        beside(_config_error).result()
    assert info.value.key == "claims[0].metric" and "allowed: a metric" in str(info.value)


class _Unpicklable(Exception):
    def __init__(self) -> None:
        super().__init__("no")
        self.handle = lambda: None  # a lambda does not pickle

    def __reduce__(self):  # type: ignore[override]
        raise TypeError("cannot pickle")


def _raise_unpicklable() -> None:
    raise _Unpicklable()


@needs_fork
def test_an_exception_that_does_not_pickle_arrives_as_text() -> None:
    with pytest.raises(ChildError, match="_Unpicklable"):
        beside(_raise_unpicklable).result()


def _killed() -> None:
    os.kill(os.getpid(), 9)


@needs_fork
def test_a_child_that_dies_is_an_error_not_a_hang() -> None:
    with pytest.raises(ChildError, match="without a result"):
        beside(_killed).result()


@needs_fork
def test_cancel_stops_a_running_child() -> None:
    job = beside(time.sleep, 50)
    pid = job._pid
    assert pid is not None
    t0 = time.perf_counter()
    job.cancel()
    job.cancel()  # again: nothing left to stop
    assert time.perf_counter() - t0 < 5
    with pytest.raises(ProcessLookupError):  # killed and reaped: no such process any more
        os.kill(pid, 0)


def test_config_errors_pickle_with_their_fields() -> None:
    import pickle

    from mddpg.fuzzy.errors import RuleTableError, RuleTableNotFoundError
    from mddpg.resources import ConfigNotFoundError
    from mddpg.runs.files import ResumeError

    for err in (
        ConfigError("a.yaml", "k", "found 1; allowed: 2"),
        ResumeError("run/checkpoint.pt", "seed", "found 3; allowed: 4"),
        RuleTableError("rules/reward/paper.yaml", "sets", "unknown input 'x'"),
        ConfigNotFoundError("claims 'x'", "", "not found; looked in conf"),  # also OSErrors
        RuleTableNotFoundError("rules", "reward", "not found; looked in rules/reward"),
    ):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err)
        assert (back.source, back.key, back.detail) == (err.source, err.key, err.detail)

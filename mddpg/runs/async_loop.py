"""Collection and updates in two threads (``train.async_updates=true``; Section VI: "two
parallel threads" on the robot, where a step takes ~1.1 s and an update ~1 ms).

The collector (the calling thread) owns the env and the explorer and runs episodes exactly as
:func:`mddpg.runs.loop.run_episode`; the explorer acts with its own copy of the actor
(``Parts.acting_actor``, :func:`~mddpg.runs.compose.build` with ``acting_copy=True``). The
learner (a thread) runs an update round when the collector asks for one, while the collector
goes on with the next episode::

    episode e ends, (e + 1) % updates_every == 0  ->  ask for round e        (no wait)
    episode e + 1 runs, round e runs beside it
    before episode e + 2: wait for round e, copy the actor into the acting copy

so a round overlaps the next episode, and the policy acting in an episode is at most one round
old (the synchronous loop's is up to date: the two are not bit-identical). The replay buffer is
shared under one lock (the learner's round, :func:`~mddpg.runs.loop.update_round`, draws each
batch under it and updates without it);
the metrics row of episode e (with round e's losses) is written when round e has finished.
Checkpoints are taken with the learner idle, so a checkpoint holds every transition collected
before it and the weights after every round asked for before it.

Failures: an exception in the learner is re-raised in the collector at its next wait, as
:class:`LearnerFailed` with the learner's message (the collector never waits without a
timeout, and checks that the learner is alive while waiting); an exception in the collector
(including Ctrl-C) stops the learner after its current round (the thread is a daemon: a
hung round cannot keep the process alive) and is re-raised.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from mddpg.runs.compose import Parts, sync_acting_actor
from mddpg.runs.loop import (
    MetricsSink,
    Schedule,
    episode_seed,
    run_episode,
    show_progress,
    update_round,
)

__all__ = ["LearnerFailed", "LockedReplay", "train_loop_async"]

POLL = 0.05
"""Seconds between checks that the learner is alive while the collector waits for it."""


class LearnerFailed(RuntimeError):
    """The learner thread stopped with an exception (its text is the message)."""


class LockedReplay:
    """The replay buffer with every access under ``lock`` (``add``, ``sample``, ``len``,
    state dicts): shared by the collector and the learner."""

    def __init__(self, replay: Any, lock: threading.Lock) -> None:
        self.inner, self.lock = replay, lock

    def add(self, *args: Any, **kwargs: Any) -> None:
        with self.lock:
            self.inner.add(*args, **kwargs)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Any:
        with self.lock:
            return self.inner.sample(batch_size, rng)

    def __len__(self) -> int:
        with self.lock:
            return len(self.inner)

    def state_dict(self) -> dict[str, Any]:
        with self.lock:
            return self.inner.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        with self.lock:
            self.inner.load_state_dict(state)


class _Learner(threading.Thread):
    """Runs update rounds asked for through :meth:`ask`; results through :meth:`result`."""

    def __init__(self, parts: Parts, replay: LockedReplay, updates: int, warmup: int) -> None:
        super().__init__(name="mddpg-learner", daemon=True)
        self.parts, self.replay, self.updates, self.warmup = parts, replay, updates, warmup
        self.requests: queue.Queue[int | None] = queue.Queue()
        self.results: queue.Queue[tuple[int, int, dict[str, float]]] = queue.Queue()
        self.error: BaseException | None = None
        self.busy = threading.Event()  # a round asked for and not yet finished
        self.idle = threading.Event()  # the opposite of busy: what a waiting collector waits on
        self.idle.set()
        self.seconds = 0.0  # time spent in rounds

    def ask(self, episode: int) -> None:
        self.idle.clear()
        self.busy.set()
        self.requests.put(episode)

    def run(self) -> None:
        while True:
            episode = self.requests.get()
            if episode is None:
                return
            began = time.perf_counter()
            try:
                try:  # the synchronous loop's round, on the locked replay
                    n, losses = update_round(self.parts, self.updates, self.warmup)
                except FloatingPointError as exc:
                    raise FloatingPointError(f"episode {episode}: {exc}") from None
                self.seconds += time.perf_counter() - began
                self.results.put((episode, n, losses))
                self.busy.clear()
                self.idle.set()
            except BaseException as exc:  # handed to the collector, which re-raises it
                self.error = exc
                self.busy.clear()
                self.idle.set()
                return

    def wait_idle(self, timeout: float | None = None) -> None:
        """Block until the asked round is done (or raise :class:`LearnerFailed`); ``timeout``
        seconds at most (None: as long as the learner is alive and working)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.busy.is_set():
            if self.error is not None or not self.is_alive():
                break
            if deadline is not None and time.monotonic() > deadline:
                raise LearnerFailed(f"the learner did not finish a round within {timeout} s")
            self.idle.wait(POLL)  # sleeps until the round ends (busy.wait would spin: it is set)
        if self.error is not None:
            err = self.error
            if isinstance(err, FloatingPointError):
                raise err
            raise LearnerFailed(f"the learner thread failed: {type(err).__name__}: {err}") from err
        if self.busy.is_set():
            raise LearnerFailed("the learner thread stopped without finishing its round")

    def stop(self, timeout: float = 10.0) -> None:
        self.requests.put(None)
        self.join(timeout)


def train_loop_async(
    parts: Parts,
    schedule: Schedule,
    sink: MetricsSink,
    start: int = 0,
    wall_offset: float = 0.0,
    on_checkpoint: Callable[[int, float], None] | None = None,
    progress: Any = None,
    on_episode: Callable[[dict[str, Any]], None] | None = None,
) -> float:
    """:func:`mddpg.runs.loop.train_loop` with the updates in a learner thread (see the module
    docstring); the same arguments and rows. ``parts`` must have an ``acting_actor``.
    ``on_episode(row)`` is called after each row is written (tests, progress of link
    latency). Returns the wall time (s)."""
    if parts.acting_actor is None:
        raise ValueError("the asynchronous loop needs parts built with acting_copy=True")
    lock = threading.Lock()
    replay = LockedReplay(parts.replay, lock)
    collector = replace(parts, replay=replay)
    learner = _Learner(collector, replay, schedule.updates, schedule.warmup)
    learner.start()
    sync_acting_actor(parts)
    recent: deque[dict[str, Any]] = deque(maxlen=100)
    pending: list[dict[str, Any]] = []  # rows waiting for their round's losses
    began = time.perf_counter() - wall_offset

    def settle() -> None:
        """Wait for the asked round, give its losses to its row, write the rows, sync."""
        learner.wait_idle()
        done: dict[int, tuple[int, dict[str, float]]] = {}
        while not learner.results.empty():
            ep, n, losses = learner.results.get_nowait()
            done[ep] = (n, losses)
        for row in pending:
            n, losses = done.get(row["episode"], (0, {}))
            row.update(
                updates=n,
                critic_loss=losses.get("critic_loss", math.nan),
                actor_loss=losses.get("actor_loss", math.nan),
            )
            _emit(row)
        pending.clear()
        sync_acting_actor(parts)

    def _emit(row: dict[str, Any]) -> None:
        sink.write(row)
        recent.append(row)
        if on_episode is not None:
            on_episode(row)
        show_progress(progress, recent)

    try:
        for ep in range(start, schedule.episodes):
            row = run_episode(collector, episode_seed(schedule.seed, ep))
            row.update(episode=ep, wall_time=time.perf_counter() - began)
            if pending:
                settle()  # the round asked for before this episode (it ran beside it)
            pending.append(row)
            if (ep + 1) % schedule.updates_every == 0:
                learner.ask(ep)
            else:
                settle()
            done = ep + 1
            final = done == schedule.episodes
            if on_checkpoint is not None and done % schedule.checkpoint_every == 0 and not final:
                settle()
                on_checkpoint(done, time.perf_counter() - began)
        settle()
    finally:
        learner.stop()
    return time.perf_counter() - began

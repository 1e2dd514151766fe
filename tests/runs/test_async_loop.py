"""The two-thread loop: same rows and updates as the synchronous one, overlap of updates with
collection, failures of either thread, checkpoints holding every collected transition."""

from __future__ import annotations

import threading
import time

import pytest

from mddpg.runs.async_loop import LearnerFailed, train_loop_async
from mddpg.runs.compose import build
from mddpg.runs.loop import Schedule, train_loop

from .conftest import TINY, composed


class Rows(list):
    def write(self, row):
        self.append(dict(row))


def schedule(episodes=6, every=2, updates=3, checkpoint=100) -> Schedule:
    return Schedule(episodes, every, updates, 32, checkpoint, 0)


class SlowEnv:
    """The simulator with ``latency`` seconds per step (as the robot link adds)."""

    def __init__(self, env, latency: float):
        self.env, self.latency = env, latency
        self.inside = 0.0  # seconds spent in reset and step (the collection's own time)

    def __getattr__(self, name):
        return getattr(self.env, name)

    def reset(self, **kw):
        t0 = time.perf_counter()
        out = self.env.reset(**kw)
        self.inside += time.perf_counter() - t0
        return out

    def step(self, a):
        t0 = time.perf_counter()
        time.sleep(self.latency)
        out = self.env.step(a)
        self.inside += time.perf_counter() - t0
        return out


def _parts(acting_copy=True, extra=()):
    return build(composed([*TINY, *extra]), acting_copy=acting_copy)


def test_same_rows_and_update_counts_as_the_synchronous_loop():
    sync_rows, async_rows = Rows(), Rows()
    train_loop(_parts(acting_copy=False), schedule(), sync_rows)
    train_loop_async(_parts(), schedule(), async_rows)
    assert [r["episode"] for r in async_rows] == list(range(6))
    assert [r["updates"] for r in async_rows] == [r["updates"] for r in sync_rows]
    # the episodes before the first update round act with the same (initial) policy
    for a, b in zip(async_rows[:2], sync_rows[:2], strict=True):
        assert (a["steps"], a["return"]) == (b["steps"], pytest.approx(b["return"], abs=1e-9))
    assert all(r["critic_loss"] == r["critic_loss"] for r in async_rows if r["updates"])


def test_the_acting_copy_follows_the_agent_only_at_episode_boundaries():
    parts = _parts()
    initial = {k: v.clone() for k, v in parts.acting_actor.state_dict().items()}
    equal = []

    def same(a, b):
        return all(bool((a[k] == b[k]).all()) for k in a)

    def on_checkpoint(done, wall):  # called with the learner idle, after the copy
        equal.append(same(parts.agent.actor.state_dict(), parts.acting_actor.state_dict()))

    train_loop_async(parts, schedule(episodes=8, every=1, checkpoint=2), Rows(),
                     on_checkpoint=on_checkpoint)  # fmt: skip
    assert equal == [True, True, True]
    assert not same(initial, parts.acting_actor.state_dict())  # it did follow the updates


def _slow_updates(parts, seconds: float):
    update = parts.agent.update

    def slow(batch):
        time.sleep(seconds)
        return update(batch)

    parts.agent.update = slow


@pytest.mark.timeout(120)
def test_updates_overlap_the_collection():
    """A round (20 updates of 5 ms) is shorter than an episode (~20 steps of 15 ms): the
    asynchronous loop's wall time is the collection's plus the last round; the synchronous
    one adds every round."""
    latency, per_update, updates = 0.015, 0.005, 20
    walls = {}
    for mode in ("sync", "async"):
        parts = _parts(acting_copy=mode == "async", extra=["train.warmup=1", "agent.batch_size=8"])
        env = parts.env = SlowEnv(parts.env, latency)
        _slow_updates(parts, per_update)
        rows = Rows()
        run = train_loop_async if mode == "async" else train_loop
        wall = run(parts, Schedule(8, 1, updates, 1, 100, 0), rows)
        steps = sum(r["steps"] for r in rows)
        walls[mode] = (wall, steps, sum(r["updates"] for r in rows) * per_update, env.inside)
    wall, steps, rounds, inside = walls["sync"]
    assert wall >= inside + rounds  # the synchronous schedule adds every round
    per_step = (wall - rounds) / steps  # collection: the env plus acting and bookkeeping
    wall, steps, rounds, inside = walls["async"]
    last_round = updates * per_update  # the last round has no episode beside it
    assert wall <= 1.1 * per_step * steps + last_round, walls


@pytest.mark.timeout(60)
def test_a_learner_crash_stops_the_collector_with_its_message():
    parts = _parts()

    def broken(batch):
        raise RuntimeError("out of memory in the critic")

    parts.agent.update = broken
    began = time.monotonic()
    with pytest.raises(LearnerFailed, match="RuntimeError: out of memory in the critic"):
        train_loop_async(parts, schedule(episodes=20), Rows())
    assert time.monotonic() - began < 30
    assert not [t for t in threading.enumerate() if t.name == "mddpg-learner"]


@pytest.mark.timeout(60)
def test_a_collector_crash_stops_the_learner():
    parts = _parts()
    env_step = parts.env.step
    calls = {"n": 0}

    def failing(a):
        calls["n"] += 1
        if calls["n"] == 60:
            raise ConnectionError("link lost")
        return env_step(a)

    parts.env.step = failing
    with pytest.raises(ConnectionError, match="link lost"):
        train_loop_async(parts, schedule(episodes=20), Rows())
    time.sleep(0.2)
    assert not [t for t in threading.enumerate() if t.name == "mddpg-learner" and t.is_alive()]


def test_checkpoints_hold_every_collected_transition():
    parts = _parts()
    rows = Rows()
    checks = []

    def on_checkpoint(done, wall):
        collected = sum(r["steps"] for r in rows)
        checks.append((done, len(rows), len(parts.replay), collected))

    train_loop_async(parts, schedule(episodes=6, checkpoint=3), rows, on_checkpoint=on_checkpoint)
    (done, written, stored, collected) = checks[0]
    assert done == written == 3 and stored == collected

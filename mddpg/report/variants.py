"""Runs grouped into variants: equal composed configs apart from the pooled keys.

The composed config of a run (``.hydra/config.yaml``) is flattened to dotted keys
(``reward.kind``, ``controller.kp.z``; lists are values). Keys in ``pool`` (``seed``, the
run-location keys ``resume`` and ``train.progress``..., and everything below a pooled key) are
dropped; runs whose remaining configs are equal form one variant. A variant's hash is the
SHA-256 of that remaining config (canonical JSON), its label the few config values that tell it
from the other variants (e.g. ``reward=fuzzy exploration=ou``; see :func:`labels`).
"""

from __future__ import annotations

import hashlib
import json
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from mddpg.report.discovery import Run

DEFAULT_POOL = (
    "seed",
    "seeds",
    "resume",
    "train.progress",
    "train.tensorboard",
    "train.checkpoint_every",
    "train.threads",
    "train.parallel_seeds",
    "train.parallel_exact",
    "train.figures",
    "objective",
)
"""Keys that do not split variants: the seed and where/how a run ran, not what it learnt
(``train.figures``: which PNGs it drew; ``objective``: what a tuning sweeper read)."""

NAME_SUFFIXES = (".kind", ".name", ".mode", ".algo")
"""Keys that name a choice: preferred in labels (``reward.kind``, ``task.name``, ...)."""

LABEL_ORDER = ("task", "reward", "exploration", "controller", "agent", "train", "eval")
"""The order of top-level keys in labels."""


@dataclass
class Variant:
    """Runs of one composed config (pooled keys aside)."""

    id: str  # V1, V2, ... in order of first appearance
    hash: str  # 12 hex digits of the SHA-256 of the config
    config: dict[str, Any] = field(repr=False)  # flat: dotted key -> value
    runs: list[Run] = field(repr=False)
    label: str = ""
    differs: dict[str, Any] = field(
        default_factory=dict
    )  # keys whose values differ between variants

    @property
    def seeds(self) -> list[int | None]:
        """The runs' seeds, sorted (None last)."""
        return sorted((r.seed for r in self.runs), key=lambda s: (s is None, s or 0))


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}, "c": [1, 2]}`` -> ``{"a.b": 1, "c": [1, 2]}`` (mappings only)."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping) and value:
            out.update(flatten(value, dotted))
        else:
            out[dotted] = value
    return out


def check_pool(pool: Iterable[str], runs: Sequence[Run], source: str) -> None:
    """A ``pool`` key (beyond :data:`DEFAULT_POOL`) that is a key of none of the runs'
    composed configs, nor above one, is a :class:`ConfigError` (a misspelt key would silently
    pool nothing and split the variants)."""
    from mddpg.schema import ConfigError, did_you_mean

    keys = sorted({k for r in runs for k in flatten(r.config)})
    for p in pool:
        if p not in DEFAULT_POOL and not any(pooled(k, [p]) for k in keys):
            raise ConfigError(
                source,
                "pool",
                f"found '{p}', a key of none of the runs' composed configs; allowed: their "
                f"dotted keys (e.g. agent.tau, reward.kind){did_you_mean(p, keys)}",
            )


def pooled(key: str, pool: Iterable[str]) -> bool:
    """Whether ``key`` is one of ``pool`` or below one (``hydra`` pools ``hydra.run.dir``)."""
    return any(key == p or key.startswith(f"{p}.") for p in pool)


def identity(config: Mapping[str, Any], pool: Iterable[str]) -> dict[str, Any]:
    """The flat config without the pooled keys (what makes a variant)."""
    pool = list(pool)
    return {k: v for k, v in flatten(config).items() if not pooled(k, pool)}


def config_hash(flat: Mapping[str, Any]) -> str:
    """12 hex digits of the SHA-256 of ``flat`` as canonical JSON (sorted keys)."""
    text = json.dumps(flat, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def check_distinct(runs: Sequence[Run], source: str, pool: Iterable[str] = DEFAULT_POOL) -> None:
    """The same run given twice (a folder copied, or two sweeps of the same seeds and config
    in ``runs=``) would count one seed as two independent runs: narrower intervals, and
    ``min_runs`` met by repetition. Two runs with equal seeds and equal configs but for the
    ``pool`` keys (the ones that group them: where and how they ran) are one ConfigError on
    ``runs``."""
    from mddpg.schema import ConfigError

    where = [k for k in pool if k != "seed"]
    first: dict[tuple[Any, str], Run] = {}
    for run in runs:
        key = (run.seed, config_hash(identity(run.config, where)))
        if key in first:
            raise ConfigError(
                source,
                "runs",
                f"found one run twice: {first[key].path} and {run.path} have seed {run.seed} "
                "and the same config, so they would count as two independent runs; allowed: "
                "each run once (leave one of the folders out of runs=)",
            )
        first[key] = run


def group(runs: Sequence[Run], pool: Iterable[str] = DEFAULT_POOL) -> list[Variant]:
    """Variants of ``runs`` in order of first appearance, runs sorted by seed, labelled."""
    pool = list(pool)
    by_hash: dict[str, Variant] = {}
    for run in runs:
        flat = identity(run.config, pool)
        h = config_hash(flat)
        if h not in by_hash:
            by_hash[h] = Variant(f"V{len(by_hash) + 1}", h, flat, [])
        by_hash[h].runs.append(run)
    variants = list(by_hash.values())
    for v in variants:
        v.runs.sort(key=lambda r: (r.seed is None, r.seed or 0, str(r.path)))
    named = [{ALGORITHM: algorithm_of(v.config), **v.config} for v in variants]
    for v, label in zip(variants, labels(named), strict=True):
        v.label = label
    differing = differing_keys([v.config for v in variants])
    for v in variants:
        present = {k.split(".")[0] for k in v.config}
        v.differs = {}
        for k in differing:  # a node this variant has none of (sb3 of an MDDPG run): once
            top = k.split(".")[0]
            v.differs.update({top: None} if top not in present else {k: v.config.get(k)})
    return variants


ALGORITHM = "algorithm.name"
"""A key of the labels only (not of the configs or their hashes): ``mddpg``, or ``sb3.algo``
for a run of ``mddpg-train-sb3`` (``td3``, ``sac``), so that mixed runs read as such."""


def algorithm_of(config: Mapping[str, Any]) -> str:
    """``mddpg`` or the Stable-Baselines3 algorithm of a flat run config."""
    return str(config["sb3.algo"]) if "sb3.algo" in config else "mddpg"


def _value(config: Mapping[str, Any], key: str) -> str:
    """A config value as text for comparisons and labels (``missing`` where absent)."""
    if key not in config:
        return "(missing)"
    value = config[key]
    if isinstance(value, bool):
        return str(value).lower()
    if value is None:
        return "null"
    if isinstance(value, list | tuple):
        return "[" + ",".join(_value({"x": v}, "x") for v in value) + "]"
    return str(value)


def differing_keys(configs: Sequence[Mapping[str, Any]]) -> list[str]:
    """Keys whose values are not the same in every config, in :data:`LABEL_ORDER`."""
    keys: list[str] = []
    for c in configs:
        keys.extend(k for k in c if k not in keys)
    out = [k for k in keys if len({_value(c, k) for c in configs}) > 1]
    return sorted(out, key=_display_order)


def _display_order(key: str) -> tuple[int, int, str]:
    top = key.split(".")[0]
    rank = LABEL_ORDER.index(top) if top in LABEL_ORDER else len(LABEL_ORDER)
    return (rank, 0 if key.endswith(NAME_SUFFIXES) else 1, key)


def short_key(key: str) -> str:
    """``reward.kind`` -> ``reward``, ``task.name`` -> ``task``; other keys as they are."""
    for suffix in (".kind", ".name"):
        if key.endswith(suffix) and key.count(".") == 1:
            return key[: -len(suffix)]
    return key


def labels(configs: Sequence[Mapping[str, Any]], width: int = 48) -> list[str]:
    """Short labels telling the configs apart.

    Keys are chosen greedily: keys that name a choice (``*.kind``, ``*.name``, ``*.mode``)
    first, then the others, each taken when it splits variants that the keys taken so far do
    not tell apart, until every variant is told apart. A label is ``key=value`` for the taken
    keys (``reward=fuzzy exploration=ou``). When a label would be longer than ``width``
    characters, values that more than half of the variants share are left out of the labels
    (the variants stay told apart). One config is labelled by its task, reward and exploration.
    """
    if not configs:
        return []
    if len(configs) == 1:
        keys = [k for k in ("task.name", "reward.kind", "exploration.kind") if k in configs[0]]
        text = " ".join(f"{short_key(k)}={_value(configs[0], k)}" for k in keys)
        return [text or "all runs"]
    candidates = sorted(
        differing_keys(configs), key=lambda k: (not k.endswith(NAME_SUFFIXES), k.count("."))
    )
    chosen: list[str] = []
    blocks = [list(range(len(configs)))]
    for key in candidates:
        if all(len(b) == 1 for b in blocks):
            break
        split = []
        for block in blocks:
            parts: dict[str, list[int]] = {}
            for i in block:
                parts.setdefault(_value(configs[i], key), []).append(i)
            split.extend(parts.values())
        if len(split) > len(blocks):
            chosen.append(key)
            blocks = split
    chosen.sort(key=_display_order)

    def text(i: int, omit: Mapping[str, str]) -> str:
        items = [
            f"{short_key(k)}={_value(configs[i], k)}"
            for k in chosen
            if omit.get(k) != _value(configs[i], k)
        ]
        return " ".join(items) or "the others' common values"

    out = [text(i, {}) for i in range(len(configs))]
    if max(len(t) for t in out) > width:
        majority = {}
        for k in chosen:
            value, count = Counter(_value(c, k) for c in configs).most_common(1)[0]
            if count * 2 > len(configs):
                majority[k] = value
        out = [text(i, majority) for i in range(len(configs))]
    return out


def select(variants: Sequence[Variant], where: Mapping[str, Any]) -> list[Variant]:
    """The variants whose config has every ``key: value`` of ``where`` (a list value: any of
    its items; numbers compared as numbers, so ``1`` matches ``1.0``; anything else as text)."""
    return [v for v in variants if all(matches(v.config, k, val) for k, val in where.items())]


def matches(config: Mapping[str, Any], key: str, wanted: Any) -> bool:
    """Whether ``config[key]`` is ``wanted`` (or one of them, for a list)."""
    if key not in config:
        return False
    if isinstance(wanted, list):
        return any(matches(config, key, w) for w in wanted)
    value = config[key]
    if _is_number(value) and _is_number(wanted):
        return float(value) == float(wanted)
    return _value(config, key) == _value({"x": wanted}, "x")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def values_of(variants: Sequence[Variant], key: str) -> list[str]:
    """The values ``key`` takes in ``variants`` (for "no run has ..." messages)."""
    return sorted({_value(v.config, key) for v in variants})

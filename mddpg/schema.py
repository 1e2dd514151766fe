"""One schema mechanism and one error format for every config of the project.

Every YAML table and app config (task, controller, exploration, reward, the apps' composed
configs) is a pydantic model built on :class:`Schema`: types, unknown and missing keys, NaN and
inf (always refused) and ranges (``Field(gt=0)``) are declared on the fields; cross-field checks
live in one ``model_validator`` per model and raise :class:`Invalid` naming the key. A mistake
becomes one :class:`ConfigError` line::

    conf/task/my_task.yaml: contact.frictoin: unknown key; allowed: friction, stiffness
    (did you mean 'friction'?)

This module is the bottom of the package: it imports nothing of the project, so every room
(the fuzzy engine included) may use it.
"""

from __future__ import annotations

import difflib
import math
import re
import typing
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, Strict, StrictBool, StrictInt, ValidationError

__all__ = [
    "Bool",
    "ConfigError",
    "Int",
    "Invalid",
    "Num",
    "Schema",
    "allowed_list",
    "describe",
    "exception_line",
    "first_line",
    "did_you_mean",
    "Seed",
    "is_finite_number",
    "read_yaml",
    "validate",
]

Num = Annotated[float, Strict()]  # a finite int or float (booleans and strings refused)
Int = StrictInt
Bool = StrictBool
# a seed: numpy, torch and gymnasium take 0 .. 2**32 - 1 everywhere a run passes one on
Seed = Annotated[StrictInt, Field(ge=0, le=2**32 - 1)]

M = TypeVar("M", bound="Schema")


def first_line(text: object) -> str:
    """The first non-blank line of ``text``, runs of white space as one space."""
    lines = [ln.strip() for ln in str(text).strip().splitlines() if ln.strip()]
    return re.sub(r"\s+", " ", lines[0] if lines else str(text))


def exception_line(exc: BaseException) -> str:
    """``<type>: <first line of its message>`` (the type alone for an empty message)."""
    text = first_line(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class ConfigError(ValueError):
    """A mistake in a config file or override: ``<source>: <key>: <what is wrong>``.

    ``source`` names the file (and the overrides that touched it), ``key`` the dotted key path
    inside it (``""`` for the whole file); the message says what was found and what is allowed,
    with a "did you mean" where a name is close.
    """

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source = source
        self.key = key
        self.detail = message
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {message}")

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled with its attributes, not through ``__init__`` (whose signature subclasses
        change): the report's second process sends its errors back (mddpg.report.beside)."""
        return (_rebuilt_error, (type(self), self.args, dict(self.__dict__)))


def _rebuilt_error(cls: type[ConfigError], args: tuple, state: dict[str, Any]) -> ConfigError:
    # the not-found errors are also FileNotFoundError: OSError's __new__ is theirs
    err = OSError.__new__(cls) if issubclass(cls, OSError) else cls.__new__(cls)
    err.args = args
    err.__dict__.update(state)
    return err


class Invalid(ValueError):
    """Raised inside a model validator: ``key`` is relative to the model, ``message`` as above."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}")


def did_you_mean(name: object, allowed: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest allowed name, or ``""``; a name too short
    for a close match that is a ``_``-separated word of allowed names (``lr``: ``actor_lr``,
    ``critic_lr``) names those."""
    options = [str(a) for a in allowed]
    matches = difflib.get_close_matches(str(name), options, n=1, cutoff=0.5)
    if matches:
        return f" (did you mean '{matches[0]}'?)"
    words = [a for a in options if str(name) and str(name) in a.split("_")]
    if 0 < len(words) <= 3:
        return " (did you mean " + " or ".join(f"'{w}'" for w in words) + "?)"
    return ""


def allowed_list(allowed: Iterable[Any]) -> str:
    """Comma-separated names, for messages."""
    return ", ".join(str(a) for a in allowed)


def describe(value: object) -> str:
    """What a value is, in words, for messages (``the number nan``, ``a list of 3``...)."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        if _is_number(value):  # quoted, or what ${oc.env:X} gives
            return (
                f"the text '{value}' (a number as text: unquote it; ${{oc.env:X}} gives text, "
                "use the shell's $X, or in a YAML file ${oc.decode:${oc.env:X}})"
            )
        return f"the text '{value}'"
    if isinstance(value, int | float):
        return f"the number {value}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, Sequence):
        return f"a list of {len(value)}"
    return type(value).__name__


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return bool(text.strip())


class Schema(BaseModel):
    """Base of every config model: unknown keys refused, NaN/inf refused, frozen."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


# ---------------------------------------------------------------------- errors
def _join(prefix: str, loc: Sequence[int | str]) -> str:
    out = prefix
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out = f"{out}.{part}" if out else str(part)
    return out


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation can hold (through Optional, list, tuple, dict, ...)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    for arg in typing.get_args(annotation):
        out.extend(_models_in(arg))
    return out


def model_at(model: type[BaseModel], loc: Sequence[int | str]) -> type[BaseModel] | None:
    """The model that holds the last key of ``loc`` (for the allowed keys of an unknown one)."""
    current: type[BaseModel] | None = model
    for part in loc:
        if current is None:
            return None
        if isinstance(part, int):
            continue
        field = current.model_fields.get(str(part))
        if field is None:
            return None
        inner = _models_in(field.annotation)
        current = inner[0] if inner else None
    return current


_TYPE_WORDS = {
    "float_type": "a number",
    "int_type": "a whole number",
    "bool_type": "true or false",
    "string_type": "a text",
    "list_type": "a list",
    "tuple_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "finite_number": "a finite number",
    "int_from_float": "a whole number",
}
_BOUND_WORDS = {
    "greater_than": ">",
    "greater_than_equal": ">=",
    "less_than": "<",
    "less_than_equal": "<=",
}


def _message(model: type[BaseModel], err: Mapping[str, Any]) -> tuple[list[int | str], str]:
    """(key path, message) of one pydantic error."""
    loc = [p for p in err["loc"] if not (isinstance(p, str) and "[" in p)]  # union branch tags
    kind, value, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    if kind == "missing":
        return loc, "missing key"
    if kind == "extra_forbidden":
        parent = model_at(model, loc[:-1])
        names = list(parent.model_fields) if parent is not None else []
        return loc, (
            f"unknown key; allowed: {allowed_list(names)}{did_you_mean(loc[-1], names)}"
            if names
            else "unknown key"
        )
    if kind == "value_error" and isinstance(ctx.get("error"), Invalid):
        inner: Invalid = ctx["error"]
        extra = [p for p in inner.key.split(".") if p] if inner.key else []
        return loc + extra, inner.message
    if kind == "literal_error":
        expected = ctx.get("expected", "").replace(" or ", ", ")
        options = [o.strip().strip("'") for o in expected.split(",")]
        return loc, (
            f"found {describe(value)}; allowed: {' | '.join(options)}"
            + (did_you_mean(value, options) if isinstance(value, str) else "")
        )
    if kind in _BOUND_WORDS:
        bound = next(iter(ctx.values()))
        return loc, f"found {describe(value)}; allowed: a number {_BOUND_WORDS[kind]} {bound}"
    if kind in ("too_short", "too_long"):
        n_min, n_max = ctx.get("min_length"), ctx.get("max_length")
        return loc, f"found {describe(value)}; allowed: a list of {n_max or n_min} or " + (
            "fewer" if kind == "too_long" else "more"
        ) + " items"
    if kind in _TYPE_WORDS:
        return loc, f"found {describe(value)}; allowed: {_TYPE_WORDS[kind]}"
    return loc, f"found {describe(value)}; {err['msg']}"


def validate(model: type[M], raw: Any, source: str, prefix: str = "") -> M:
    """``raw`` (a mapping from YAML or a composed config) as ``model``, or one :class:`ConfigError`.

    ``source`` names the file; ``prefix`` the key path of ``raw`` inside it (e.g. ``"task"``).
    Where several keys are wrong, the first one is reported.
    """
    if isinstance(raw, model):
        return raw
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        errors = exc.errors()
        # a value error names the real problem; a union reports every branch, so prefer it
        # (then a misspelt key before the "missing key" its typo also causes)
        first = next(
            (e for kind in ("value_error", "extra_forbidden") for e in errors if e["type"] == kind),
            errors[0],
        )
        loc, message = _message(model, first)
        raise ConfigError(source, _join(prefix, loc), message) from None


# ---------------------------------------------------------------------- YAML
def read_yaml(path: str | Path, label: str | None = None) -> Any:
    """Parse a YAML file; a syntax error or a duplicate key is one :class:`ConfigError` naming
    the file and the line."""
    import yaml

    path = Path(path)
    label = label or str(path)

    class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml's parser: ~5x faster
        pass

    def _mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = loader.construct_object(key_node)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise ConfigError(
                    f"{label}, line {line}",
                    str(key),
                    f"duplicate key (first given at line {seen[key]}); give each key once",
                )
            seen[key] = line
        return loader.construct_mapping(node)

    _Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
    # YAML 1.1 reads 1e-3 (no dot) as text; OmegaConf (the Hydra path) reads it as a float: match it
    _Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?[0-9][0-9_]*(\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"),
    )
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(label, "", f"cannot be read: {exc.strerror or exc}") from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{label}, line {mark.line + 1}" if mark is not None else label
        problem = " ".join(str(p) for p in (exc.context, exc.problem) if p)
        raise ConfigError(where, "", f"YAML syntax error: {problem}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(label, "", f"YAML syntax error: {exc}") from None


def is_finite_number(value: object) -> bool:
    """True for an int or float that is neither NaN nor infinite (booleans are not numbers)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)

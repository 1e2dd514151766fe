"""Controller tables: the schema of ``rules/controller/<name>.yaml`` and :func:`load_controller`.

Shape (Eq. 2 axis order; units in brackets)::

    kp:    {x, y, z [mm/N], rx, ry, rz [deg/Nm]}   # gains of a_e = Kp (F - F_ref), >= 0 (z > 0)
    f_ref: {x, y, z [N], rx, ry, rz [Nm]}          # on the pegs: z > 0 pushes into the hole
    b: [-]                                         # the policy's revision a lies in [-b, b]^6
    step_limit: {translation [mm], rotation [deg]} # clamp of the executed motion per step

A table is checked by :class:`ControllerSchema` (:mod:`mddpg.schema`): a mistake raises one
:class:`ControllerConfigError` line naming the file, the key, what was found and what is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, model_validator

from mddpg.schema import ConfigError, Invalid, Num, Schema, describe, read_yaml, validate

__all__ = [
    "AXES",
    "ControllerConfigError",
    "ControllerSchema",
    "ControllerTable",
    "load_controller",
]

AXES = ("x", "y", "z", "rx", "ry", "rz")

Gain = Annotated[Num, Field(ge=0)]  # a negative gain pushes harder the harder the peg presses
Pos = Annotated[Num, Field(gt=0)]


class ControllerConfigError(ConfigError):
    """A mistake in a controller table: ``<file>: <key>: found ...; allowed: ...``."""


class GainsSchema(Schema):
    """``kp``: one gain per axis (mm/N for x, y, z; deg/Nm for rx, ry, rz)."""

    x: Gain
    y: Gain
    z: Gain
    rx: Gain
    ry: Gain
    rz: Gain


class ReferenceSchema(Schema):
    """``f_ref``: the force (N) and moment (Nm) the controller holds, per axis."""

    x: Num
    y: Num
    z: Num
    rx: Num
    ry: Num
    rz: Num


class StepLimitSchema(Schema):
    """``step_limit``: the largest executed translation (mm) and rotation (deg) per step."""

    translation: Pos
    rotation: Pos


class ControllerSchema(Schema):
    """A whole controller table."""

    name: str | None = None
    kp: GainsSchema
    f_ref: ReferenceSchema
    b: Pos
    step_limit: StepLimitSchema

    @model_validator(mode="after")
    def _check(self) -> ControllerSchema:
        # the executed z motion is a_e_z (1 + a) with a_e_z = kp_z (F_z - f_ref_z): a free peg
        # (F = 0) descends only if both are positive, whatever the policy does
        if self.kp.z == 0.0:
            raise Invalid(
                "kp.z",
                "found the number 0.0; allowed: a number > 0 (with kp.z = 0 neither the "
                "controller nor the policy can move the pegs along z: a_bar_z = a_e_z (1 + a) = 0)",
            )
        if self.f_ref.z <= 0.0:
            raise Invalid(
                "f_ref.z",
                f"found {describe(self.f_ref.z)}; allowed: a number > 0 (the force pushing the "
                "pegs into the holes, on the pegs with Z up; with f_ref.z <= 0 a free peg does not "
                "descend; the authors' code writes -100 N in its own signs)",
            )
        return self


@dataclass(frozen=True)
class ControllerTable:
    """Parsed controller table; tuples in Eq. 2 order (x, y, z, rx, ry, rz)."""

    name: str
    kp: tuple[float, ...]  # mm/N for x, y, z; deg/Nm for rx, ry, rz
    f_ref: tuple[float, ...]  # N, Nm; on the pegs (Fz > 0 pushes into the hole)
    b: float
    step_translation: float  # mm
    step_rotation: float  # deg


def load_controller(
    table: str | Path | Mapping[str, Any] | ControllerTable, source: str | None = None
) -> ControllerTable:
    """Load a controller table by name (``rules/controller/<name>.yaml``, the user's folders
    first), YAML path, or mapping (a dict or Hydra ``DictConfig``).

    ``source`` labels a mapping in error messages (e.g. the file Hydra composed it from).
    Raises :class:`ControllerConfigError` (a :class:`mddpg.schema.ConfigError`).
    """
    from mddpg.envs.config import plain
    from mddpg.resources import find_file

    if isinstance(table, ControllerTable):
        return table
    if isinstance(table, Mapping):
        src = source or "<mapping>"
        raw, name = plain(table, src, ControllerConfigError), source or "<mapping>"
    elif isinstance(table, str | Path):
        try:
            path = find_file("rules/controller", table, "controller table")
            raw = read_yaml(path)
        except ConfigError as exc:
            raise ControllerConfigError(exc.source, exc.key, exc.detail) from None
        src, name = str(path), path.stem
    else:
        raise ControllerConfigError(
            source or "load_controller",
            "",
            f"found {describe(table)}; allowed: a table name, a YAML path or a mapping",
        )
    try:
        spec = validate(ControllerSchema, {} if raw is None else raw, src)
    except ConfigError as exc:
        raise ControllerConfigError(exc.source, exc.key, exc.detail) from None
    limit = spec.step_limit
    return ControllerTable(
        name=spec.name or name,
        kp=tuple(getattr(spec.kp, a) for a in AXES),
        f_ref=tuple(getattr(spec.f_ref, a) for a in AXES),
        b=spec.b,
        step_translation=limit.translation,
        step_rotation=limit.rotation,
    )

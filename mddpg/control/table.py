"""Controller tables: the schema of ``rules/controller/<name>.yaml`` and :func:`load_controller`.

Shape (Eq. 2 axis order; units in brackets)::

    kp:    {x, y, z [mm/N], rx, ry, rz [deg/Nm]}   # gains of a_e = Kp (F - F_ref), >= 0 (z > 0)
    f_ref: {x, y, z [N], rx, ry, rz [Nm]}          # on the pegs: z > 0 pushes into the hole
    b: [-]                                         # the policy's revision a lies in [-b, b]^6
                                                   # (multiplicative: b < 1)
    step_limit: {translation [mm], rotation [deg]} # clamp of the executed motion per step
    mode: multiplicative | residual | direct       # how a is composed (default multiplicative)
    residual_scale: {x, y, z [mm], rx, ry, rz [deg]} or null   # c, per unit of a, > 0

The executed pose increment per ``mode`` (then clamped to ``step_limit`` in every mode):

- ``multiplicative`` (Eq. 7, the paper): ``a_bar = a_e * a + a_e``;
- ``residual`` (ours; residual RL): ``a_bar = a_e + c * a``;
- ``direct`` (ours): ``a_bar = c * a``; ``kp`` and ``f_ref`` only give ``a_e`` for
  ``info["expert_action"]`` (what the P controller alone would execute).

``residual_scale`` is required by ``residual`` and ``direct``; ``multiplicative`` ignores it (the
shipped tables carry it so that ``controller.mode=residual`` works from the command line).

A table is checked by :class:`ControllerSchema` (:mod:`mddpg.schema`): a mistake raises one
:class:`ControllerConfigError` line naming the file, the key, what was found and what is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from mddpg.schema import ConfigError, Invalid, Num, Schema, describe, read_yaml, validate

__all__ = [
    "AXES",
    "MODES",
    "ControllerConfigError",
    "ControllerSchema",
    "ControllerTable",
    "load_controller",
]

AXES = ("x", "y", "z", "rx", "ry", "rz")
MODES = ("multiplicative", "residual", "direct")  # how the policy's output a is composed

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


class ScaleSchema(Schema):
    """``residual_scale``: c per axis, mm (x, y, z) and deg (rx, ry, rz) per unit of ``a``."""

    x: Pos
    y: Pos
    z: Pos
    rx: Pos
    ry: Pos
    rz: Pos


class ControllerSchema(Schema):
    """A whole controller table."""

    name: str | None = None
    kp: GainsSchema
    f_ref: ReferenceSchema
    b: Pos
    step_limit: StepLimitSchema
    mode: Literal["multiplicative", "residual", "direct"] = "multiplicative"
    residual_scale: ScaleSchema | None = None

    @model_validator(mode="after")
    def _check(self) -> ControllerSchema:
        if self.mode != "multiplicative" and self.residual_scale is None:
            form = "a_e + c * a" if self.mode == "residual" else "c * a"
            raise Invalid(
                "residual_scale",
                f"found nothing (null) with mode '{self.mode}'; allowed: a mapping {{x, y, z, rx, "
                f"ry, rz}} of numbers > 0, the mm and deg of motion per unit of a "
                f"(mode '{self.mode}' executes a_bar = {form})",
            )
        if self.mode == "direct":
            self._check_direct_range()
            return self  # kp and f_ref only give the expert estimate a_e: any values do
        if self.mode == "multiplicative" and self.b >= 1.0:
            raise Invalid(
                "b",
                f"found {describe(self.b)} with mode 'multiplicative'; allowed: a number < 1 "
                "(a_bar = a_e (1 + a) with a in [-b, b]: with b = 1 the policy can stop the P "
                "controller (a = -1) and with b > 1 reverse it, on every axis, so it no longer "
                "starts from a working skill; the paper's b is 0.2; for a wider range use mode "
                "'residual')",
            )
        # the zero action runs the P controller: a_e_z = kp_z (F_z - f_ref_z) must move a free
        # peg (F = 0) down, so both must be positive
        if self.kp.z == 0.0:
            why = (
                "neither the controller nor the policy can move the pegs along z: "
                "a_bar_z = a_e_z (1 + a) = 0"
                if self.mode == "multiplicative"
                else "the P controller, which the zero action runs, does not move the pegs along z"
            )
            raise Invalid(
                "kp.z", f"found the number 0.0; allowed: a number > 0 (with kp.z = 0 {why})"
            )
        if self.f_ref.z <= 0.0:
            raise Invalid(
                "f_ref.z",
                f"found {describe(self.f_ref.z)}; allowed: a number > 0 (the force pushing the "
                "pegs into the holes, on the pegs with Z up; with f_ref.z <= 0 a free peg does not "
                "descend; the authors' code writes -100 N in its own signs)",
            )
        return self

    def _check_direct_range(self) -> None:
        """Direct mode: ``b * c`` within the step limit, else part of ``[-b, b]`` is clamped to
        one motion (a flat, useless stretch of the policy's range)."""
        assert self.residual_scale is not None
        for axis in AXES:
            c = getattr(self.residual_scale, axis)
            rot = axis.startswith("r")
            unit = "deg" if rot else "mm"
            lim = self.step_limit.rotation if rot else self.step_limit.translation
            if self.b * c > lim * (1 + 1e-12):
                raise Invalid(
                    f"residual_scale.{axis}",
                    f"found {describe(c)}; allowed: a number <= {lim / self.b:.6g} "
                    f"(step_limit / b) with mode 'direct': a_bar = c * a with |a| <= b = "
                    f"{self.b:g} reaches {self.b * c:.6g} {unit}, beyond the step limit of "
                    f"{lim:g} {unit}, so part of the policy's range would all be clamped to one "
                    "motion; raise step_limit or lower the scale",
                )


@dataclass(frozen=True)
class ControllerTable:
    """Parsed controller table; tuples in Eq. 2 order (x, y, z, rx, ry, rz)."""

    name: str
    kp: tuple[float, ...]  # mm/N for x, y, z; deg/Nm for rx, ry, rz
    f_ref: tuple[float, ...]  # N, Nm; on the pegs (Fz > 0 pushes into the hole)
    b: float
    step_translation: float  # mm
    step_rotation: float  # deg
    mode: str = "multiplicative"  # one of MODES
    residual_scale: tuple[float, ...] | None = None  # c, mm and deg per unit of a; or None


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
        mode=spec.mode,
        residual_scale=None
        if spec.residual_scale is None
        else tuple(getattr(spec.residual_scale, a) for a in AXES),
    )

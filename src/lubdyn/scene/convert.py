"""Stage 2 of loading a scene: values to reduced units, checked against their kind.

Every scene value has a *kind* (``"length"``, ``"time"``, ``"integer"``, a choice,
...): the fixed sections declare theirs in :mod:`lubdyn.scene.schema`, components
in their attrs field metadata (:func:`lubdyn.units.param`). :func:`convert` turns
one value into reduced units with the scene's scales (a
:class:`~lubdyn.units.UnitSystem`) and raises a :class:`~lubdyn.errors.SceneError`
naming the field when it is of the wrong kind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import SceneError
from ..units import ANY, CHOICE, REDUCED, Param, UnitSystem, to_reduced
from . import schema as S

_REQUIRED = S.REQUIRED
_NUMERIC = S.NUMERIC

#: the longest run: step numbers and the time step * dt stay exact in float64 up to
#: here (and 2**53 steps of a microsecond would take 285 years)
MAX_STEPS = 2**53


def _quantity_any(value, field: str, system: UnitSystem = REDUCED) -> float:
    """A numeric string of unknown kind: a plain number, or a quantity converted by
    its own dimension with the scene's scales."""
    return to_reduced(value, ANY, field, system)


def convert(value, kind: str, field: str, system: UnitSystem = REDUCED):
    """Convert one scene value of the given kind (see :mod:`lubdyn.units`) to reduced
    units with the scene's scales ``system``."""
    if kind == S.BOOLEAN:
        if not isinstance(value, bool):
            raise SceneError(field, f"expected true or false, got {value!r}.")
        return value
    if kind in (S.STRING, CHOICE):
        if not isinstance(value, str):
            raise SceneError(field, f"expected a string, got {value!r}.")
        return value
    if kind == S.INTEGER:
        if isinstance(value, bool):
            raise SceneError(field, f"expected an integer, got {value!r}.")
        if isinstance(value, int):
            return value
        try:
            x = to_reduced(value, "dimensionless", field)
        except SceneError:
            x = math.nan
        if not (math.isfinite(x) and x == int(x)):
            raise SceneError(field, f"expected an integer, got {value!r}.",
                             "give a whole number.")
        return int(x)
    if kind.endswith("-vectors"):
        base = kind[: -len("-vectors")]
        if not isinstance(value, (list, tuple)):
            raise SceneError(field, f"expected a list of 3-vectors, got {value!r}.")
        return [convert(v, base + "-vector", f"{field}[{k}]", system)
                for k, v in enumerate(value)]
    if kind.endswith("-vector"):
        base = kind[: -len("-vector")]
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise SceneError(field, f"expected three values [x, y, z], got {value!r}.")
        out = [to_reduced(v, base, f"{field}[{k}]", system) for k, v in enumerate(value)]
        for k, x in enumerate(out):
            _finite(float(x), f"{field}[{k}]")
        return out
    if kind == "integer-list":
        if not isinstance(value, (list, tuple)):
            raise SceneError(field, f"expected a list of particle indices, got {value!r}.")
        return [convert(v, S.INTEGER, f"{field}[{k}]") for k, v in enumerate(value)]
    if kind == S.DATA:
        return value
    if kind == S.ANY:
        if isinstance(value, str) and _NUMERIC.match(value):
            return _quantity_any(value, field, system)
        return value
    return to_reduced(value, kind, field, system)


def _finite(x: float, field: str, *, positive=False, non_negative=False) -> float:
    if not math.isfinite(x):
        raise SceneError(field, f"must be finite, got {x!r}.")
    if positive and not x > 0:
        raise SceneError(field, f"must be positive, got {x!r}.")
    if non_negative and x < 0:
        raise SceneError(field, f"must not be negative, got {x!r}.")
    return x


def _section(raw: dict, name: str) -> dict:
    sec = raw.get(name, {})
    if not isinstance(sec, Mapping):
        raise SceneError(name, f"expected a table [{name}], got {type(sec).__name__}.")
    return dict(sec)


def _fixed_section(raw: dict, name: str, skip=(), system: UnitSystem = REDUCED) -> dict:
    """Convert the keys of a fixed section; unknown keys are errors. Absent keys with
    a default get it; absent keys without one stay absent. Keys in ``skip`` are
    left to the caller. ``system``: the scene's scales."""
    spec = S.SECTIONS[name]
    sec = _section(raw, name)
    out = {}
    for key, value in sec.items():
        if key not in spec:
            raise S.unknown_key_error(name, key, spec)
        if key in skip:
            continue
        out[key] = convert(value, spec[key][0], f"{name}.{key}", system)
    for key, (_kind, default) in spec.items():
        if key not in out and default is not None:
            out[key] = default
    return out


def _plain(value):
    """A default value as it may appear in a resolved scene, or None to omit it."""
    if value is None or value is _REQUIRED:
        return None
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, (tuple, list)):
        items = [_plain(v) for v in value]
        return None if any(v is None for v in items) else items
    if isinstance(value, np.generic):
        return value.item()
    return None



def _check_param(value, spec: Param, field: str) -> None:
    """A converted value against its declared choices and bounds."""
    if spec.kind == CHOICE and value not in spec.choices:
        raise SceneError(field, f"unknown value {value!r}.{S.suggest(value, spec.choices)}",
                         f"use one of {', '.join(map(repr, spec.choices))}.")
    if spec.low is None and spec.high is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    lo = -math.inf if spec.low is None else spec.low
    hi = math.inf if spec.high is None else spec.high
    if not lo <= value <= hi:
        raise SceneError(field, f"{value!r} is outside {spec.low} ... {spec.high}.")



def _check_count(value: int, field: str, low: int, what: str = "") -> None:
    if not low <= value <= MAX_STEPS:
        raise SceneError(field, f"must be from {low} to {MAX_STEPS:.3g}{what}, got {value}.")


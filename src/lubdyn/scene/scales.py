"""The scales of a scene: reduced numbers, or SI quantities and the units they imply.

A scene is *reduced* when no value carries an SI unit and it has no ``[units]``
section: every number is used as written (bit for bit as before SI scenes existed).

A scene is an *SI scene* as soon as one value carries an SI unit (``"1 um"``,
``"1 mPa*s"``, ``"10 1/s"``, ...) or it has a ``[units]`` section. Its reduced units
are fixed by three SI quantities of the scene, each of which becomes 1:

==========  =====================================================  ==================
scale       taken from (first that applies)                        reduced value 1
==========  =====================================================  ==================
length      ``[units] length``; else ``[particles] radius`` (the   the radius ``a``
            smallest one of a list)
mass        ``[units] mass``; else ``[particles] density`` (the    the density
            mass scale is then ``rho a^3``)
time        ``[units] time``; else ``[flow] shear_rate`` (non-      the shear rate
            zero; the time scale is ``1/gdot``); else ``[flow]      (or sigma / eta,
            shear_stress`` with ``[fluid] viscosity`` (stress       or the viscosity)
            control: the time scale is ``eta / sigma``); else
            ``[fluid] viscosity`` with the density (``rho a^2 /
            eta``)
==========  =====================================================  ==================

So a sheared SI scene has ``a = 1``, density 1 (as every reduced scene by
default), ``gdot = 1`` (times are strains: ``dt`` becomes ``gdot dt``) and viscosity
``eta / (rho a^2 gdot)``, the inverse particle Reynolds number. The resolved scene
records the scales (``units = {length = "1e-06 m", mass = ..., time = ...}``)
and only reduced numbers, so loading it again reads it in those stated units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import pint

from ..errors import SceneError
from ..units import KIND_DIMENSIONS, REDUCED, UnitSystem, parse_quantity, split_dimensions
from . import schema as S


def _si_tagged(value) -> bool:
    """Does ``value`` carry an SI unit (a length, mass or time dimension)?"""
    if isinstance(value, str):
        if not S.NUMERIC.match(value):
            return False
        try:
            q = parse_quantity(value, "")
        except SceneError:
            return False
    elif isinstance(value, pint.Quantity):
        q = value
    else:
        return False
    if not isinstance(q, pint.Quantity):
        return False
    try:
        si, _ = split_dimensions(q, "")
    except SceneError:
        return False
    return any(si)


def _first_si(node, path: str) -> str | None:
    """The dotted field of the first SI-tagged value under ``node``, or None."""
    if isinstance(node, Mapping):
        for k, v in node.items():
            hit = _first_si(v, f"{path}.{k}" if path else str(k))
            if hit:
                return hit
        return None
    if isinstance(node, (list, tuple)):
        for k, v in enumerate(node):
            hit = _first_si(v, f"{path}[{k}]")
            if hit:
                return hit
        return None
    return path if _si_tagged(node) else None


def _si_value(raw: Mapping, section: str, key: str, kind: str):
    """The SI magnitude of ``raw[section][key]`` if it is an SI quantity of this kind
    (wrong or reduced values are left to the field's own conversion)."""
    sec = raw.get(section)
    if not isinstance(sec, Mapping) or key not in sec:
        return None
    value = sec[key]
    if isinstance(value, (list, tuple)):
        vals = [_si_value({section: {key: v}}, section, key, kind) for v in value]
        vals = [v for v in vals if v is not None]
        return min(vals) if vals else None
    if not _si_tagged(value):
        return None
    q = parse_quantity(value, f"{section}.{key}")
    si, red = split_dimensions(q, f"{section}.{key}")
    if any(red) or si != KIND_DIMENSIONS[kind]:
        return None
    x = float(q.to_base_units().magnitude)
    return x if math.isfinite(x) and x != 0 else None


def _explicit(raw: Mapping) -> dict:
    """The ``[units]`` section: {base name: SI value}."""
    sec = raw.get("units", {})
    if not isinstance(sec, Mapping):
        raise SceneError("units", f"expected a table [units], got {type(sec).__name__}.")
    out = {}
    for key, value in sec.items():
        if key not in S.UNITS_KEYS:
            raise S.unknown_key_error("units", key, S.UNITS_KEYS)
        field = f"units.{key}"
        q = parse_quantity(value, field)
        if not isinstance(q, pint.Quantity) or q.dimensionless:
            raise SceneError(field, f"the {key} scale {value!r} has no unit.",
                             f"give the SI size of one reduced {key} unit, e.g. "
                             f"{S.UNITS_EXAMPLES[key]!r}.")
        si, red = split_dimensions(q, field)
        if any(red) or si != KIND_DIMENSIONS[key]:
            raise SceneError(field, f"{value!r} is not a {key}.",
                             f"give it in SI, e.g. {S.UNITS_EXAMPLES[key]!r}.")
        x = float(q.to_base_units().magnitude)
        if not (math.isfinite(x) and x > 0):
            raise SceneError(field, f"the {key} scale must be positive and finite, got "
                             f"{value!r}.")
        out[key] = x
    return out


def scene_units(raw: Mapping) -> UnitSystem:
    """The :class:`~lubdyn.units.UnitSystem` of a raw scene (see the module doc).

    Ambiguous bare numbers are collected (``defer``): the loader raises the first
    of them once the rest of the scene is checked."""
    si_field = _first_si({k: v for k, v in raw.items()
                          if k != "units" and k not in S.TOP_LEVEL_TEXT}, "")
    if si_field is None and "units" not in raw:
        return REDUCED
    explicit = _explicit(raw)
    basis: list = [None, None, None]
    set_by: dict = {}
    if "length" in explicit:
        basis[0], set_by["length"] = (explicit["length"], (1, 0, 0)), "units.length"
    else:
        a = _si_value(raw, "particles", "radius", "length")
        if a is not None:
            basis[0], set_by["length"] = (a, (1, 0, 0)), "particles.radius"
    if "mass" in explicit:
        basis[1], set_by["mass"] = (explicit["mass"], (0, 1, 0)), "units.mass"
    else:
        rho = _si_value(raw, "particles", "density", "density")
        if rho is not None:
            basis[1], set_by["mass"] = (rho, KIND_DIMENSIONS["density"]), "particles.density"
    if "time" in explicit:
        basis[2], set_by["time"] = (explicit["time"], (0, 0, 1)), "units.time"
    else:
        rate = _si_value(raw, "flow", "shear_rate", "rate")
        eta = _si_value(raw, "fluid", "viscosity", "viscosity")
        stress = _si_value(raw, "flow", "shear_stress", "stress")
        if rate is not None:
            basis[2], set_by["time"] = (abs(rate), (0, 0, -1)), "flow.shear_rate"
        elif stress is not None and eta is not None:
            # stress control: the solvent's rate sigma / eta is 1 (time scale eta / sigma)
            basis[2], set_by["time"] = (abs(stress) / eta, (0, 0, -1)), \
                "flow.shear_stress / fluid.viscosity"
        elif eta is not None and basis[1] is not None:
            basis[2], set_by["time"] = (eta, KIND_DIMENSIONS["viscosity"]), "fluid.viscosity"
    if si_field is None:
        si_field = "[units]"
    else:
        value = _lookup(raw, si_field)
        si_field = f"{si_field} = {value!r}"
    return UnitSystem(basis=tuple(basis), si=True, explicit=frozenset(explicit),
                      si_field=si_field, set_by=set_by, defer=True)


def _lookup(raw, dotted: str):
    node = raw
    for part in dotted.replace("[", ".[").split("."):
        if part.startswith("["):
            node = node[int(part[1:-1])]
        elif part:
            node = node[part]
    return node

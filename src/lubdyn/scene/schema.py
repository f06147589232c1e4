"""What a scene may contain: sections, keys, defaults and the physical kind of each value.

A scene is a TOML document (or the equivalent dict) with the fixed sections
``box, flow, fluid, particles, integrator, neighbours, run, output`` (and the
optional ``units``), and the arrays of tables ``interactions`` and
``observables``. This module only *describes* them; :mod:`lubdyn.scene.load` checks
a scene against the description and fills in the defaults.

Quantities are converted to reduced units with :func:`lubdyn.units.to_reduced`
using the *kind* recorded here (``"length"``, ``"time"``, ...). Component
parameters (interactions, integrators, neighbour finders, observables) carry their
kinds on the class itself (:func:`lubdyn.units.param`, or a class-level
``parameters`` mapping): :func:`parameter_specs` collects them, so a plugin's
parameters are checked like the built-ins'. There is no table by parameter name.
"""

from __future__ import annotations

import difflib
import inspect
import re

import attrs

from ..errors import SceneError
from ..legacy_names import SCENE_KEYS
from ..units import ANY, BOOLEAN, INTEGER, PARAM_KEY, STRING, Param

NUMERIC = re.compile(r"^\s*[-+]?(\d|\.\d)")
DATA = "data"  # a file name or an inline list, read by lubdyn.scene.load.read_array

BOUNDARIES = ("walls", "lees_edwards", "none")
INITIAL_VELOCITIES = ("linear", "rest")

#: Fixed sections: key -> (kind, default). A default of ``None`` means "absent
#: unless given" (resolved scenes omit it).
SECTIONS: dict[str, dict[str, tuple[str, object]]] = {
    "box": {
        "lengths": ("length-vector", None),
        "size": ("length", None),
        "boundary": (STRING, "walls"),
    },
    "flow": {
        "shear_rate": ("rate", 0.0),
        # stress control instead of a rate (lubdyn.stress_control, scene/stress.py)
        "shear_stress": ("stress", None),
        # the Lees-Edwards stress feedback (lubdyn.stress_feedback)
        "stress_average": (STRING, None),
        "stress_filter_strain": ("dimensionless", None),
    },
    "fluid": {
        "viscosity": ("viscosity", None),
    },
    "particles": {
        "phi": ("dimensionless", None),
        "n": (INTEGER, None),
        "positions": (DATA, None),
        "radius": ("length", 1.0),
        # a table {type = ..., ...} (lubdyn.polydisperse), checked by the particles loader
        "size_distribution": ("table", None),
        "density": ("density", 1.0),
        "min_gap": ("length", 0.01),
        "wall_gap": ("length", None),
        "seed": (INTEGER, 0),
        "max_iter": (INTEGER, None),
        "rotation": (BOOLEAN, True),
        "initial_velocity": (STRING, "linear"),
        "velocities": (DATA, None),
        "omegas": (DATA, None),
    },
    "run": {
        "steps": (INTEGER, None),
        "strain": ("dimensionless", None),
        "threads": (INTEGER, None),  # kernel threads; absent = 1
    },
    "output": {
        "sample_every": (INTEGER, 100),
        "trajectory_every": (INTEGER, 0),
        "checkpoint_every": (INTEGER, 10000),
        "plots": (BOOLEAN, True),
        "steady_fraction": ("dimensionless", 0.5),
        "steady_strain": ("dimensionless", None),
    },
}

#: Sections holding one component chosen by registry name (``type = ...``).
COMPONENT_SECTIONS = {"integrator": "integrators", "neighbours": "neighbours"}
#: Arrays of tables holding several components.
COMPONENT_ARRAYS = {"interactions": "interactions", "observables": "observables"}
#: Default registry name of the single-component sections.
DEFAULT_TYPES = {"integrator": "semi_implicit", "neighbours": "cell_list"}

#: The optional [units] section: the SI size of one reduced unit (lubdyn.scene.scales).
UNITS_KEYS = ("length", "mass", "time")
UNITS_EXAMPLES = {"length": "1 um", "mass": "4.4e-15 kg", "time": "0.1 s"}

#: Top-level keys that only document the scene.
TOP_LEVEL_TEXT = ("title", "description")

ALL_TOP_LEVEL = (*SECTIONS, "units", *COMPONENT_SECTIONS, *COMPONENT_ARRAYS, *TOP_LEVEL_TEXT)

#: TOML spellings of parameters whose Python name is a keyword or awkward.
PARAMETER_ALIASES = {"lambda": "lambda_"}
ALIASES_BACK = {v: k for k, v in PARAMETER_ALIASES.items()}


def suggest(name: str, choices) -> str:
    """`` Did you mean 'x'?`` for the closest of ``choices``, or an empty string."""
    close = difflib.get_close_matches(name, list(choices), n=2, cutoff=0.6)
    return f" Did you mean {' or '.join(map(repr, close))}?" if close else ""


def unknown_key_error(field: str, key: str, accepted) -> SceneError:
    accepted = list(accepted)
    return SceneError(f"{field}.{key}" if field else key,
                      f"unknown key {key!r}.{suggest(key, accepted)} "
                      f"Accepted keys: {', '.join(accepted)}.",
                      "remove or rename it.")


# ---------------------------------------------------------------------------- components

#: a parameter without a default
REQUIRED = object()


def _parameter_names(cls) -> tuple[dict, dict, bool]:
    """``({name: default or REQUIRED}, {name: annotation}, accepts_any_keyword)``
    from the attrs fields or the ``__init__`` signature of a component class."""
    defaults, notes = {}, {}
    if attrs.has(cls):
        for a in attrs.fields(cls):
            if not a.init:
                continue
            name = getattr(a, "alias", None) or a.name.lstrip("_")
            d = a.default
            if d is attrs.NOTHING:
                d = REQUIRED
            elif isinstance(d, attrs.Factory):  # type: ignore[arg-type]
                d = REQUIRED if d.takes_self else d.factory()
            defaults[name] = d
            notes[name] = a.type
        return defaults, notes, False
    any_kw = False
    for p in inspect.signature(cls).parameters.values():
        if p.kind is p.VAR_KEYWORD:
            any_kw = True
        elif p.kind is not p.VAR_POSITIONAL:
            defaults[p.name] = REQUIRED if p.default is p.empty else p.default
            notes[p.name] = None if p.annotation is p.empty else p.annotation
    return defaults, notes, any_kw


def component_parameters(cls) -> tuple[dict, bool]:
    """``({name: default or REQUIRED}, accepts_any)`` of a component class, from its
    attrs fields or its ``__init__`` signature."""
    defaults, _, any_kw = _parameter_names(cls)
    return defaults, any_kw


def _inferred_kind(default, note) -> str:
    """The kind of an undeclared parameter: boolean, integer or string when its type
    annotation says so (or a bool/str default), else ``"any"`` (see
    :func:`parameter_specs`)."""
    if isinstance(default, bool):
        return BOOLEAN
    text = note if isinstance(note, str) else getattr(note, "__name__", None) or str(note or "")
    types = {t.strip() for t in text.replace("Optional[", "").rstrip("]").split("|")} - {"None"}
    if types == {"bool"}:
        return BOOLEAN
    if types == {"int"}:
        return INTEGER
    if types == {"str"} or (isinstance(default, str) and not types - {"str", ""}):
        return STRING
    return ANY


def _declared(cls) -> dict:
    """``parameters`` (and the older ``scene_kinds``) mappings over the class's MRO."""
    out: dict = {}
    for klass in reversed(cls.__mro__):
        for name, kind in vars(klass).get("scene_kinds", {}).items():
            out[name] = Param(kind)
        for name, spec in vars(klass).get("parameters", {}).items():
            out[name] = spec if isinstance(spec, Param) else Param(spec)
    return out


def parameter_specs(cls) -> dict[str, Param]:
    """The :class:`~lubdyn.units.Param` of every scene parameter of a component.

    In order of precedence: the field's :func:`~lubdyn.units.param` metadata (attrs
    classes); the class-level mapping ``parameters = {name: Param(...)}`` (merged
    over base classes); the older ``scene_kinds = {name: kind}``. A parameter with
    none of these gets ``"boolean"``, ``"integer"`` or ``"string"`` when its type
    annotation says so, and otherwise ``"any"``: a bare number is used as given
    (as a reduced value) and a quantity is converted by its own dimension, without
    a dimension check.
    """
    defaults, notes, _ = _parameter_names(cls)
    declared = _declared(cls)
    meta = {}
    if attrs.has(cls):
        for a in attrs.fields(cls):
            spec = a.metadata.get(PARAM_KEY)
            if spec is not None:
                meta[getattr(a, "alias", None) or a.name.lstrip("_")] = spec
    out = {}
    for name in defaults:
        spec = meta.get(name) or declared.get(name)
        out[name] = spec if spec is not None else Param(_inferred_kind(defaults[name],
                                                                       notes.get(name)))
    return out


def _docstring_line(cls, name: str) -> str:
    for klass in cls.__mro__:
        m = re.search(rf"^\s*{re.escape(name)}\s*:\s*(.+)$", klass.__doc__ or "", re.M)
        if m:
            return m.group(1).strip()
    return ""


def parameter_table(cls) -> list[dict]:
    """Rows ``{name, kind, default, doc, choices}`` describing a component's scene
    parameters (``default`` None: required or absent unless given), e.g. to write a
    reference table. ``doc`` falls back to the class docstring's ``name : text`` line.

    Examples
    --------
    >>> from lubdyn.integrators import Euler
    >>> from lubdyn.scene import parameter_table
    >>> [(row["name"], row["kind"]) for row in parameter_table(Euler)][:1]
    [('dt', 'time')]
    """
    defaults, _, _ = _parameter_names(cls)
    rows = []
    for name, spec in parameter_specs(cls).items():
        d = defaults[name]
        new = SCENE_KEYS.get(name)  # a parameter still called by its old "sweep" name
        rows.append({"name": new if new and new not in defaults else ALIASES_BACK.get(name, name),
                     "kind": spec.kind,
                     "default": None if d is REQUIRED else d,
                     "required": d is REQUIRED,
                     "doc": spec.doc or _docstring_line(cls, name),
                     "choices": list(spec.choices)})
    return rows

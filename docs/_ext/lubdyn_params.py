"""What a scene may say to each registered component: the adapter behind the reference.

The scene-file and component reference pages are generated from this module, never
written by hand, so that they cannot drift from the code. It reads two things from
lubdyn itself:

* the **registries** (``lubdyn.REGISTRIES``): every scene ``type`` name, its class
  and where it comes from (``built-in`` or the plugin distribution);
* each component's **parameters**: their TOML spelling, unit kind (``"length"``,
  ``"time"``, ``"integer"``, ...), default and a line of description.

The parameters come from ``lubdyn.scene.parameter_table(cls)`` when lubdyn has that
helper (kinds declared in the attrs field metadata of each component), and otherwise
from today's scene loader: the parameter names and defaults of
``lubdyn.scene.load.component_parameters(cls)`` with the kinds looked up by name in
``lubdyn.scene.schema.PARAMETER_KINDS`` (extended by a class's ``scene_kinds``), the
same lookup :func:`lubdyn.scene.load.resolve_component` performs when it converts a
scene. The descriptions come from the class docstring's numpy-style ``Parameters``
section when the table does not carry one.

Nothing here needs Sphinx; the tests import it directly.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import re
from collections.abc import Iterable, Mapping

__all__ = ["Parameter", "Component", "parameters", "components", "scene_sections",
           "parameter_table_function", "docstring_parameters", "format_default",
           "summary_line", "KIND_UNITS"]


class _Required:
    """Marker of a parameter without a default."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED = _Required()

#: What a kind means in a scene, for the reference pages (reduced units: lengths in
#: particle radii ``a``; any value may be a pint quantity string of that dimension).
KIND_UNITS: dict[str, str] = {
    "length": "length [a]",
    "length-vector": "3 lengths [a]",
    "time": "time",
    "rate": "rate [1/time]",
    "velocity": "velocity [length/time]",
    "force": "force",
    "force-vector": "force, 3 components",
    "force-vectors": "forces, one 3-vector per particle",
    "viscosity": "viscosity [mass/(length time)]",
    "density": "density [mass/length^3]",
    "stress": "stress [force/length^2]",
    "dimensionless": "dimensionless number",
    "integer": "integer",
    "integer-list": "list of integers",
    "boolean": "true / false",
    "string": "string",
    "data": "file name or inline list of rows",
    "table": "inline table",
    "any": "any TOML value",
    "mass": "mass",
    "torque": "torque [force length]",
    "stiffness": "stiffness [force/length]",
    "damping": "damping [force/velocity]",
    "choice": "one of the listed strings",
}
# every kind lubdyn declares (lubdyn.units.KINDS): a vector of a scalar kind is three
# components, a "-vectors" kind one 3-vector per particle
for _base in [k for k in list(KIND_UNITS) if "-" not in k and k not in (
        "integer", "boolean", "string", "data", "table", "any", "choice")]:
    KIND_UNITS.setdefault(f"{_base}-vector", f"{KIND_UNITS[_base]}, 3 components")
    KIND_UNITS.setdefault(f"{_base}-vectors", f"{KIND_UNITS[_base]}, one 3-vector per particle")


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One parameter of a component, as a scene file spells it."""

    name: str                 # TOML key (``lambda``, not ``lambda_``)
    kind: str                 # unit kind, see KIND_UNITS
    default: object = REQUIRED  # REQUIRED, None (absent/automatic) or a value
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclasses.dataclass(frozen=True)
class Component:
    """One registry entry."""

    registry: str             # "interactions", "integrators", ...
    name: str                 # the scene ``type``
    cls: type
    origin: str               # "built-in", "user" or a distribution name
    parameters: tuple[Parameter, ...]
    accepts_any: bool = False  # the class takes further keyword arguments

    @property
    def path(self) -> str:
        return f"{self.cls.__module__}.{self.cls.__qualname__}"

    @property
    def public_path(self) -> str:
        """The import path users see: the subpackage that re-exports the class."""
        mod = self.cls.__module__
        if mod.startswith("lubdyn."):
            pkg = ".".join(mod.split(".")[:2])
            try:
                if getattr(importlib.import_module(pkg), self.cls.__name__, None) is self.cls:
                    return f"{pkg}.{self.cls.__qualname__}"
            except ImportError:  # pragma: no cover
                pass
        return self.path

    @property
    def roles(self) -> tuple[str, ...]:
        return tuple(sorted(getattr(self.cls, "roles", ()) or ()))


# --------------------------------------------------------------------- parameter source


def parameter_table_function():
    """``lubdyn.scene.parameter_table`` (or the same name in the scene modules), or
    None when this lubdyn does not have it."""
    for mod in ("lubdyn.scene", "lubdyn.scene.schema", "lubdyn.scene.load"):
        try:
            fn = getattr(importlib.import_module(mod), "parameter_table", None)
        except ImportError:
            continue
        if callable(fn):
            return fn
    return None


def _is_required_marker(value) -> bool:
    if value is REQUIRED or value is inspect.Parameter.empty:
        return True
    try:
        import attrs

        if value is attrs.NOTHING:
            return True
    except ImportError:  # pragma: no cover
        pass
    return type(value).__name__.strip("_").lower() in ("required", "missing", "nothing") or \
        repr(value).strip("<>_ ").upper() in ("REQUIRED", "MISSING", "NOTHING")


def _get(obj, *names, default=None):
    for n in names:
        if isinstance(obj, Mapping):
            if n in obj:
                return obj[n]
        elif hasattr(obj, n):
            return getattr(obj, n)
    return default


def _one(name, entry, aliases: Mapping[str, str]) -> Parameter:
    """A Parameter from one entry of whatever ``parameter_table`` returns."""
    if isinstance(entry, str):  # name -> kind
        kind, default, doc, required = entry, REQUIRED, "", None
    elif isinstance(entry, (tuple, list)):  # (kind, default[, doc])
        kind = entry[0]
        default = entry[1] if len(entry) > 1 else REQUIRED
        doc = entry[2] if len(entry) > 2 else ""
        required = None
    else:
        kind = _get(entry, "kind", "unit_kind", "unit", "dimension", default="any")
        default = _get(entry, "default", default=REQUIRED)
        doc = _get(entry, "doc", "description", "help", default="") or ""
        required = _get(entry, "required", default=None)
    if required is True or _is_required_marker(default):
        default = REQUIRED
    elif required is False and default is REQUIRED:
        default = None
    toml = aliases.get(str(name), str(name))
    return Parameter(toml, str(kind), default, str(doc).strip())


def _normalise(table, aliases: Mapping[str, str]) -> list[Parameter]:
    """Accept the shapes a ``parameter_table`` may reasonably return: a mapping
    name -> (kind, default, doc) / {kind, default, doc} / kind, a sequence of
    records (dicts, named tuples, attrs or dataclass objects with ``name``), a
    sequence of ``(name, kind, default[, doc])`` tuples, or a pandas DataFrame."""
    if hasattr(table, "to_dict") and hasattr(table, "columns"):  # a DataFrame
        if "name" not in table.columns:
            table = table.reset_index().rename(columns={"index": "name"})
        table = table.to_dict("records")
    if isinstance(table, Mapping):
        return [_one(k, v, aliases) for k, v in table.items()]
    out = []
    for entry in table:
        if isinstance(entry, (tuple, list)) and not hasattr(entry, "_fields"):
            out.append(_one(entry[0], tuple(entry[1:]), aliases))
        else:
            out.append(_one(_get(entry, "name", "key"), entry, aliases))
    return out


def _aliases() -> dict[str, str]:
    """Python parameter name -> TOML spelling (``lambda_`` -> ``lambda``)."""
    try:
        from lubdyn.scene import schema
    except ImportError:  # pragma: no cover
        return {}
    return {py: toml for toml, py in getattr(schema, "PARAMETER_ALIASES", {}).items()}


def _from_schema(cls) -> tuple[list[Parameter], bool]:
    """Today's source: the loader's parameter list and the schema's kinds by name."""
    from lubdyn.scene import load, schema

    params, any_kw = load.component_parameters(cls)
    kinds = {**schema.PARAMETER_KINDS, **getattr(cls, "scene_kinds", {})}
    required = getattr(load, "_REQUIRED", REQUIRED)
    aliases = _aliases()
    out = []
    for name, default in params.items():
        out.append(Parameter(aliases.get(name, name), kinds.get(name, schema.ANY),
                             REQUIRED if default is required or _is_required_marker(default)
                             else default))
    return out, any_kw


def _accepts_any(cls) -> bool:
    try:
        from lubdyn.scene import load

        return bool(load.component_parameters(cls)[1])
    except Exception:  # the helper moved or changed shape: the table is authoritative
        return False


def parameters(cls) -> tuple[list[Parameter], bool]:
    """``(parameters, accepts_any)`` of a component class, with descriptions.

    Uses ``parameter_table(cls)`` when lubdyn has it, else today's schema table."""
    fn = parameter_table_function()
    if fn is not None:
        params, any_kw = _normalise(fn(cls), _aliases()), _accepts_any(cls)
    else:
        params, any_kw = _from_schema(cls)
    docs = docstring_parameters(cls)
    aliases_back = {toml: py for py, toml in _aliases().items()}
    filled = []
    for p in params:
        doc = p.doc or docs.get(p.name) or docs.get(aliases_back.get(p.name, ""), "")
        filled.append(dataclasses.replace(p, doc=doc))
    return filled, any_kw


# --------------------------------------------------------------------------- registries


def components(registry: str | None = None) -> list[Component]:
    """Every registered component (of one registry, or of all), sorted by name."""
    from lubdyn import REGISTRIES

    out = []
    for kind, reg in REGISTRIES.items():
        if registry is not None and kind != registry:
            continue
        for e in reg.entries():
            params, any_kw = parameters(e.cls)
            out.append(Component(kind, e.name, e.cls, e.origin, tuple(params), any_kw))
    return out


def scene_sections() -> dict[str, list[Parameter]]:
    """The fixed sections of a scene (``[box]``, ``[particles]``, ...): key, kind and
    default of each, from ``lubdyn.scene.schema.SECTIONS``."""
    from lubdyn.scene import schema

    out = {}
    for section, keys in schema.SECTIONS.items():
        rows = []
        for key, spec in keys.items():
            if isinstance(spec, Mapping):
                kind, default = spec.get("kind", "any"), spec.get("default")
                doc = spec.get("doc", "")
            else:
                kind, default = spec[0], spec[1]
                doc = spec[2] if len(spec) > 2 else ""
            rows.append(Parameter(key, str(kind), default, doc))
        out[section] = rows
    return out


# ------------------------------------------------------------------------------- text


_SECTION_RE = re.compile(r"^(?P<indent>[ \t]*)(?P<title>[A-Z][A-Za-z ]+)\n(?P=indent)-{3,}\s*$",
                         re.MULTILINE)


def docstring_parameters(cls) -> dict[str, str]:
    """``{name: one-paragraph description}`` from the numpy-style ``Parameters``
    section of a class docstring (or of its ``__init__``), e.g.::

        margin : distance [length] excluded next to each wall (default Lz/4)
    """
    found: dict[str, tuple[str, list[str]]] = {}
    owners = [c for c in getattr(cls, "__mro__", (cls,)) if c is not object]
    for obj in [x for c in owners for x in (c, vars(c).get("__init__"))]:
        doc = inspect.getdoc(obj) if obj is not None else None
        if not doc:
            continue
        heads = list(_SECTION_RE.finditer(doc))
        for k, m in enumerate(heads):
            if m.group("title").strip() not in ("Parameters", "Other Parameters"):
                continue
            end = heads[k + 1].start() if k + 1 < len(heads) else len(doc)
            current: list[str] = []
            for line in doc[m.end():end].splitlines():
                head = re.match(r"^(\S[^:]*?)\s*:\s*(.*)$", line)
                if head and not line[0].isspace():
                    current = [n.strip().strip("*`") for n in head.group(1).split(",")]
                    for n in current:
                        found.setdefault(n, (head.group(2).strip(), []))
                elif line.strip():
                    for n in current:
                        found[n][1].append(line.strip())
    # numpy style puts a type after the colon and the description below it; lubdyn's
    # short style puts the description itself after the colon (continued below).
    out = {}
    for n, (head, desc) in found.items():
        if desc and _looks_like_type(head):
            out[n] = " ".join(desc)
        else:
            out[n] = " ".join([head, *desc]).strip()
    return out


_TYPE_WORDS = {"int", "float", "bool", "str", "complex", "bytes", "list", "tuple", "dict",
               "set", "none", "optional", "array_like", "array-like", "ndarray", "array",
               "of", "or", "shape", "callable", "path-like", "path", "sequence", "mapping",
               "iterable", "default", "numpy", "np", "scalar", "number", "object", "any"}


def _looks_like_type(text: str) -> bool:
    """Whether the text after ``name :`` is a numpy-style type, not a description."""
    if text.startswith("{"):
        return True  # a set of choices, {"w", "a"}
    words = re.findall(r"[A-Za-z_][\w.\-]*", text)
    return all(w.lower() in _TYPE_WORDS or w[0].isupper() or "." in w for w in words)


def summary_line(cls) -> str:
    """The first sentence-line of a class docstring."""
    doc = inspect.getdoc(cls) or ""
    para = doc.strip().split("\n\n")[0]
    return " ".join(para.split())


def format_default(value) -> str:
    """A default as a scene would write it (``required``, ``automatic``, ``1e-3``...)."""
    if value is REQUIRED:
        return "required"
    if value is None:
        return "automatic / absent"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:g}"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, Iterable):
        try:
            return "[" + ", ".join(format_default(v) for v in value) + "]"
        except TypeError:  # pragma: no cover
            pass
    return str(value)

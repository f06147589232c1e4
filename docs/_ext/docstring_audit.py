"""List the public API objects whose docstrings lack physics/units or an example.

    python docs/_ext/docstring_audit.py > docs/DOCSTRING_TODO.md

The objects are those the API reference pages (``docs/api/*.rst``) document with an
``auto...`` directive, and the public methods and properties of those classes. For
each the audit reports what its docstring lacks:

* ``no docstring``;
* ``no units``: no bracketed unit (``[length]``, ``[force/length^2]``...), no
  "reduced units" and no "dimensionless", for objects that take or return physical
  quantities (classes of the four interfaces and functions with numeric
  parameters; judged loosely, so read each entry);
* ``no example``: no ``Examples`` section and no ``>>>`` line.

It only reads; it never edits a source file.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from pathlib import Path

API = Path(__file__).resolve().parent.parent / "api"
REPO = API.parent.parent
_DIRECTIVE = re.compile(r"^\.\. (auto(?:class|function|exception|data)|automodule|currentmodule)"
                        r":: (\S+)")
_UNITS = re.compile(r"\[[^\]]*(length|time|force|mass|viscosity|velocity|1/|a\b|rate|torque|"
                    r"dimensionless)[^\]]*\]|reduced units|dimensionless|\[a\]", re.I)


#: modules whose objects take or return physical quantities (the units check applies)
_PHYSICAL = ("lubdyn.interactions", "lubdyn.integrators", "lubdyn.neighbours",
             "lubdyn.observables", "lubdyn.state", "lubdyn.box", "lubdyn.boundaries",
             "lubdyn.simulation", "lubdyn.geometry", "lubdyn.model", "lubdyn.units",
             "lubdyn.analysis.structure", "lubdyn.testing.reference")
_NOT_PHYSICAL = ("lubdyn.kernels.schedule",)


def _inherits_doc(cls, name: str) -> bool:
    """Whether a base class documents the method this class overrides."""
    for base in cls.__mro__[1:]:
        if name in vars(base) and (inspect.getdoc(vars(base)[name]) or "").strip():
            return True
    return False


def documented_objects():
    seen = []
    for rst in sorted(API.glob("*.rst")):
        module = None
        for line in rst.read_text().splitlines():
            m = _DIRECTIVE.match(line.strip())
            if not m:
                continue
            kind, name = m.groups()
            if kind in ("automodule", "currentmodule"):
                module = name
                continue
            full = name if name.startswith("lubdyn.") else f"{module}.{name}"
            seen.append((rst.stem, full))
    return seen


def resolve(full: str):
    parts = full.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for p in parts[cut:]:
            obj = getattr(obj, p)
        return obj
    raise ImportError(full)


def lacks(obj, physical: bool) -> list[str]:
    doc = inspect.getdoc(obj) or ""
    if not doc.strip():
        return ["no docstring"]
    out = []
    if physical and not _UNITS.search(doc):
        out.append("no units")
    if ">>>" not in doc and not re.search(r"^Examples?\n-+", doc, re.M):
        out.append("no example")
    return out


def members(cls):
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if inspect.isfunction(value) or isinstance(value, (property, classmethod, staticmethod)):
            yield name, getattr(cls, name, value)


def main(stream=sys.stdout) -> int:
    rows = []
    for page, full in documented_objects():
        try:
            obj = resolve(full)
        except Exception as exc:  # pragma: no cover
            rows.append((page, full, [f"cannot import: {exc}"]))
            continue
        physical = (inspect.isclass(obj) or callable(obj)) and \
            full.startswith(_PHYSICAL) and not full.startswith(_NOT_PHYSICAL)
        missing = lacks(obj, physical)
        if missing:
            rows.append((page, full, missing))
        if inspect.isclass(obj) and obj.__module__.startswith("lubdyn"):
            for name, m in members(obj):
                if _inherits_doc(obj, name):
                    continue
                if not (inspect.getdoc(m) or "").strip() or \
                        (inspect.getdoc(m) == inspect.getdoc(getattr(object, name, None))):
                    rows.append((page, f"{full}.{name}", ["no docstring"]))
    # registered components: every scene parameter should be described in the docstring
    try:
        import lubdyn_params as P

        for c in P.components():
            if c.origin != "built-in":
                continue
            bare = [p.name for p in c.parameters if not p.doc]
            if bare:
                rows.append(("components", f"{c.public_path} (type = {c.name!r})",
                             ["parameters without a description: " + ", ".join(bare)]))
    except Exception as exc:  # pragma: no cover
        rows.append(("components", "lubdyn_params", [f"cannot read the registry: {exc}"]))
    print("# Docstrings to complete\n", file=stream)
    print("Generated by `python docs/_ext/docstring_audit.py > docs/DOCSTRING_TODO.md` from the "
          "objects the API reference documents. Each entry names what the docstring lacks "
          "(the units check is loose: read the entry before acting on it). The owners of "
          "`src/` complete them; the site renders whatever is there.\n", file=stream)
    current = None
    for page, full, missing in rows:
        if page != current:
            print(f"\n## api/{page}\n", file=stream)
            current = page
        src = ""
        try:
            obj = resolve(full)
            target = inspect.unwrap(obj.fget if isinstance(obj, property) else obj)
            file = inspect.getsourcefile(target)
            line = inspect.getsourcelines(target)[1]
            src = f" (`{Path(file).resolve().relative_to(REPO).as_posix()}:{line}`)"
        except Exception:
            pass
        print(f"- `{full}`{src}: {', '.join(missing)}", file=stream)
    print(f"\n{len(rows)} entries.", file=stream)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

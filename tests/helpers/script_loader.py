"""Load a repository script (a study's analysis, a benchmark) as a module in a test.

The scripts under ``docs/studies/`` and ``benchmarks/`` are not part of the package;
a test that checks one of their functions loads the file with :func:`load_script`
(``from script_loader import load_script``: ``tests/conftest.py`` puts this folder
on the import path). Each call executes the file afresh and returns a new module,
which is not entered in ``sys.modules``.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

#: the repository's root folder (``tests/helpers/../..``)
REPO = Path(__file__).resolve().parents[2]


def load_script(path: str | Path, name: str | None = None) -> ModuleType:
    """The script at ``path`` (absolute, or relative to the repository root) as a
    module named ``name`` (default: the file's stem)."""
    path = Path(path)
    if not path.is_absolute():
        path = REPO / path
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module

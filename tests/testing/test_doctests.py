"""The Examples sections of lubdyn's docstrings run, and say what they print.

Every module of the installed package is imported and its docstring examples are run
with :mod:`doctest` (one test per module, so a failure names it). This is how the
default test run covers them; ``python -m pytest --doctest-modules src/lubdyn/...``
runs the same examples from the source tree.

The docstrings of the statistics, structure and units modules must also stay
complete (physics, units, an example), as ``docs/_ext/docstring_audit.py`` checks.
"""

from __future__ import annotations

import doctest
import importlib
import io
import pkgutil
import sys
from pathlib import Path

import pytest

import lubdyn

_SKIP = {"lubdyn.__main__"}  # runs the command line on import
MODULES = sorted(m.name for m in pkgutil.walk_packages(lubdyn.__path__, "lubdyn.")
                 if m.name not in _SKIP and not m.name.endswith(".__main__"))
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=FLAGS, verbose=False)
    report = []
    for test in finder.find(module, name):
        runner.run(test, out=report.append)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, "".join(report)


def test_the_modules_with_new_examples_are_covered():
    for name in ("lubdyn.analysis.blocking", "lubdyn.analysis.equilibration",
                 "lubdyn.analysis.series", "lubdyn.analysis.statistics",
                 "lubdyn.analysis.steady", "lubdyn.analysis.structure",
                 "lubdyn.analysis.viscosity", "lubdyn.units"):
        assert name in MODULES
        tests = doctest.DocTestFinder(exclude_empty=True).find(importlib.import_module(name))
        assert sum(len(t.examples) for t in tests) > 0, name


_AUDIT = Path(__file__).resolve().parents[2] / "docs" / "_ext" / "docstring_audit.py"


@pytest.mark.skipif(not _AUDIT.exists(), reason="needs the repository's docs/ folder")
def test_analysis_and_units_docstrings_are_complete():
    sys.path.insert(0, str(_AUDIT.parent))
    try:
        audit = importlib.import_module("docstring_audit")
        out = io.StringIO()
        audit.main(stream=out)
    finally:
        sys.path.remove(str(_AUDIT.parent))
    entries = [line for line in out.getvalue().splitlines()
               if line.startswith("- `lubdyn.analysis") or line.startswith("- `lubdyn.units")]
    assert entries == []

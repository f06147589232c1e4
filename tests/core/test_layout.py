"""The layout of the run, command-line, testing and registry modules: small modules,
old names importable, registries named for what they are."""

import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path

import pytest

import lubdyn

SRC = Path(lubdyn.__file__).parent


@pytest.mark.parametrize("folder", ["cli", "io", "scene", "testing"])
def test_no_module_over_400_lines(folder):
    for path in sorted((SRC / folder).glob("*.py")):
        assert len(path.read_text().splitlines()) <= 400, path.name


def test_the_run_modules_are_small():
    for name in ("runner.py", "run_session.py", "run_support.py", "rundir.py",
                 "registry.py", "builtins.py"):
        assert len((SRC / name).read_text().splitlines()) <= 400, name
    import inspect

    from lubdyn.run_session import _Run

    assert len(inspect.getsource(_Run).splitlines()) < 200


# ---------------------------------------------------------------------------- cli


def test_cli_is_a_package_split_by_subcommand():
    import lubdyn.cli as cli

    assert Path(cli.__file__).name == "__init__.py"
    for name in ("main", "register_command", "commands", "print_summary", "report_error",
                 "report_exception", "build_parser", "EXIT_OK", "EXIT_SCENE", "_COMMANDS"):
        assert hasattr(cli, name), name
    assert list(cli.commands())[:2] == ["run", "plugins"]
    assert cli.commands()["run"].handler.__module__ == "lubdyn.cli.run"
    assert cli.commands()["plugins"].handler.__module__ == "lubdyn.cli.plugins"


def test_the_entry_point_and_python_dash_m_still_work():
    (ep,) = [e for e in entry_points(group="console_scripts") if e.name == "lubdyn"]
    assert ep.value == "lubdyn.cli:main"
    from lubdyn.cli import main

    assert ep.load() is main
    out = subprocess.run([sys.executable, "-m", "lubdyn", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == f"lubdyn {lubdyn.__version__}"


# ---------------------------------------------------------------------------- testing


def test_contract_names_stay_importable_from_contracts():
    from lubdyn.testing import contracts

    for name in contracts.__all__ + ["DEFAULT_WALL_RADII", "_cluster"]:
        assert hasattr(contracts, name), name
    from lubdyn.testing.pair_contracts import check_pair_resistance

    assert contracts.check_pair_resistance is check_pair_resistance


# ---------------------------------------------------------------------------- registries


def test_registries_live_in_registry_with_names_that_say_what_they_are():
    from lubdyn import builtins, registry

    pairs = [(registry.interaction_registry, lubdyn.interactions, "interactions"),
             (registry.integrator_registry, lubdyn.integrators, "integrators"),
             (registry.neighbour_registry, lubdyn.neighbours, "neighbours"),
             (registry.observable_registry, lubdyn.observables, "observables")]
    for new, old, kind in pairs:
        assert new is old is registry.REGISTRIES[kind] is builtins.REGISTRIES[kind]
        assert getattr(builtins, kind) is new
        assert new.group == f"lubdyn.{kind}"  # plugins' entry-point groups unchanged
        assert set(builtins.BUILTIN_NAMES[kind]) <= set(new.names())
    assert lubdyn.interaction_registry is lubdyn.interactions
    # the old module-like access still reaches the subpackage's names
    assert lubdyn.interactions.Interaction.__name__ == "Interaction"


def test_the_plugin_is_found_in_its_entry_point_group():
    eps = entry_points(group="lubdyn.interactions")
    if not eps:
        pytest.skip("no plugin declares lubdyn.interactions here")
    names = lubdyn.interaction_registry.names()
    assert all(e.name in names for e in eps)

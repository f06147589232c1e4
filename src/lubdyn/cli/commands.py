"""The table of ``lubdyn`` subcommands, and the one-paragraph error report.

Other modules add their own subcommands with :func:`register_command`;
:func:`_load_optional_commands` imports the optional modules that do.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import textwrap
import warnings
from collections.abc import Callable

import attrs

OPTIONAL_MODULES = ("lubdyn.bench_cli", "lubdyn.studies.cli", "lubdyn.sweep.cli",
                    "lubdyn.sweep.replicas")


@attrs.frozen
class Command:
    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    handler: Callable[[argparse.Namespace], int]
    description: str | None = None
    epilog: str | None = None


_COMMANDS: dict[str, Command] = {}


def register_command(name: str, help: str, add_arguments, handler, description=None,
                     epilog=None, replace: bool = False) -> Command:
    """Add a subcommand ``lubdyn NAME``.

    Parameters
    ----------
    name : the subcommand
    help : one line shown in ``lubdyn --help``
    add_arguments : ``f(parser)`` adding the arguments to its argparse parser
    handler : ``f(args) -> int`` running the command and returning the exit code;
        it may raise :class:`~lubdyn.errors.LubdynError`, which main reports
    description, epilog : longer texts for ``lubdyn NAME --help``
    replace : allow replacing an existing command of that name
    """
    if name in _COMMANDS and not replace and _COMMANDS[name].handler is not handler:
        raise ValueError(f"lubdyn command {name!r} is already registered")
    cmd = Command(name, help, add_arguments, handler, description, epilog)
    _COMMANDS[name] = cmd
    return cmd


def commands() -> dict[str, Command]:
    return dict(_COMMANDS)


def _load_optional_commands() -> None:
    for mod in OPTIONAL_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            # only "the module is not there" is silent; a missing dependency is not
            if exc.name is None or not (mod == exc.name or mod.startswith(exc.name + ".")):
                warnings.warn(f"lubdyn: the optional commands in {mod} are unavailable: {exc}",
                              stacklevel=2)
        except Exception as exc:  # a broken add-on must not break the rest of the CLI
            warnings.warn(f"lubdyn: the optional commands in {mod} failed to load: {exc!r}",
                          stacklevel=2)


# ---------------------------------------------------------------------------- errors


def report_error(message: str, stream=None) -> None:
    """One paragraph on stderr: ``lubdyn: error: ...``."""
    stream = stream or sys.stderr
    text = " ".join(str(message).split())
    print(textwrap.fill(text, width=88, initial_indent="lubdyn: error: ",
                        subsequent_indent="    "), file=stream)


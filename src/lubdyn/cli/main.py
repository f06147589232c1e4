"""The ``lubdyn`` entry point: the parser of the registered subcommands, and every
failure turned into one ``lubdyn: error:`` paragraph and an exit code."""

from __future__ import annotations

import argparse
import sys
import textwrap

from .. import __version__
from ..errors import (
    EXIT_BROKEN_PIPE,
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_REFUSED,
    EXIT_SCENE,
    signal_exit_code,
)
from .commands import _COMMANDS, _load_optional_commands, report_error

MAIN_EPILOG = """\
getting started:
  lubdyn run examples/quickstart.toml      a small sheared suspension (under a minute)
  lubdyn run SCENE --help                  what 'run' writes and how to resume
  lubdyn plugins                           the names a scene's  type = "..."  can use

Scenes are TOML files with the sections [box], [flow], [fluid], [particles],
[[interactions]], [integrator], [neighbours], [[observables]], [run] and [output];
the commented files in examples/ show every option.
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lubdyn",
        description="Semi-implicit lubrication dynamics of dense non-colloidal suspensions.",
        epilog=MAIN_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"lubdyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for cmd in _COMMANDS.values():
        desc = cmd.description or cmd.help
        if "\n" not in desc:
            desc = textwrap.fill(desc, 80)
        p = sub.add_parser(cmd.name, help=cmd.help, description=desc,
                           epilog=cmd.epilog,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        cmd.add_arguments(p)
        p.set_defaults(_handler=cmd.handler)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``lubdyn`` command; returns the exit code.

    Every failure ends in one ``lubdyn: error:`` paragraph on stderr and an exit code
    of :mod:`lubdyn.errors` (see docs/robustness.md), never in a traceback: an
    unexpected exception (a bug) is summarised and its traceback saved to a file
    (set ``LUBDYN_TRACEBACK=1`` to see it on stderr instead).
    """
    _load_optional_commands()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version or a usage error
        return exc.code if isinstance(exc.code, int) else EXIT_SCENE
    handler = getattr(args, "_handler", None)
    if handler is None:
        parser.print_help(sys.stderr)
        report_error("no command given: choose one of the commands listed above.")
        return EXIT_SCENE
    try:
        code = int(handler(args) or 0)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        return _broken_pipe()
    except (Exception, KeyboardInterrupt, SystemExit) as exc:  # a message and a code each
        # (other BaseExceptions, e.g. a test harness's time limit, are not ours to end)
        return report_exception(exc)


def report_exception(exc: BaseException) -> int:
    """Report ``exc`` as one paragraph on stderr; return its exit code."""
    from ..errors import (
        InstabilityError,
        Interrupted,
        LubdynError,
        OutputError,
        SceneError,
    )

    if isinstance(exc, SystemExit):
        if isinstance(exc.code, int) or exc.code is None:
            return exc.code or EXIT_OK
        report_error(str(exc.code))
        return EXIT_SCENE
    try:
        if isinstance(exc, SceneError):
            report_error(f"invalid scene: {exc}")
        elif isinstance(exc, InstabilityError):
            report_error(f"the run became unstable: {exc}")
        elif isinstance(exc, LubdynError):
            report_error(str(exc))
        elif isinstance(exc, Interrupted):
            report_error("interrupted.")
            return signal_exit_code(exc.signum)
        elif isinstance(exc, KeyboardInterrupt):
            report_error("interrupted.")
            return EXIT_INTERRUPTED
        elif isinstance(exc, (FileNotFoundError, IsADirectoryError)):
            report_error(str(exc) if not getattr(exc, "filename", None)
                         else f"{exc.strerror or exc}: {exc.filename}")
            return EXIT_SCENE
        elif isinstance(exc, BrokenPipeError):
            return _broken_pipe()
        elif isinstance(exc, OSError):
            err = OutputError.from_os_error(exc)
            report_error(str(err))
            return err.exit_code
        elif isinstance(exc, MemoryError):
            report_error("out of memory: the run needs more memory than is free. Use fewer "
                         "particles or a larger [output] sample_every, or a machine with "
                         "more memory.")
            return EXIT_REFUSED
        else:
            return _internal_error(exc)
    except BrokenPipeError:  # stderr itself is gone
        return _broken_pipe()
    return getattr(exc, "exit_code", EXIT_SCENE)


def _internal_error(exc: BaseException) -> int:
    import os
    import tempfile
    import traceback

    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    if os.environ.get("LUBDYN_TRACEBACK"):
        print(text, file=sys.stderr, end="")
        return EXIT_FAILURE
    where = None
    try:
        fd, where = tempfile.mkstemp(prefix="lubdyn-error-", suffix=".txt")
        with os.fdopen(fd, "w") as fh:
            fh.write(f"lubdyn {__version__}, {' '.join(sys.argv)}\n{text}")
    except OSError:
        where = None
    saved = (f"the details are in {where}" if where else
             "set LUBDYN_TRACEBACK=1 to see the details")
    report_error(f"internal error: {type(exc).__name__}: {exc}. This is a bug in lubdyn; "
                 f"please report it ({saved}).")
    return EXIT_FAILURE


def _broken_pipe() -> int:
    """Standard output (or error) was closed by its reader, e.g. ``lubdyn run ... |
    head -1``: stop writing to it, say so on stderr if it is still open."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass
    try:
        print("lubdyn: note: standard output was closed early (broken pipe); whatever "
              "ran was not affected.", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
    return EXIT_BROKEN_PIPE

"""The ``lubdyn`` command line.

Subcommands are kept in a small table so that other modules can add their own::

    from lubdyn.cli import register_command

    def add_arguments(parser):          # an argparse.ArgumentParser
        parser.add_argument("scene")

    def handler(args) -> int:           # the exit code
        ...
        return 0

    register_command("bench", "time the kernels", add_arguments, handler)

:func:`main` imports the optional modules ``lubdyn.bench_cli``, ``lubdyn.studies.cli``,
``lubdyn.sweep.cli`` and ``lubdyn.sweep.replicas`` (when they exist) before it builds
the parser, so that their ``register_command`` calls take effect.

Exit codes (defined in :mod:`lubdyn.errors`, documented in docs/robustness.md):
0 success, 1 internal error, 2 invalid scene or usage, 3 the run became unstable,
4 outputs could not be written, 5 refused to start (the folder holds a run, or the
scene does not fit in memory), 128 + N stopped by signal N (130 Ctrl-C, 129 SIGHUP,
143 SIGTERM), 141 standard output closed early (broken pipe).

The package holds one module per subcommand (:mod:`~lubdyn.cli.run`,
:mod:`~lubdyn.cli.plugins`), the command table (:mod:`~lubdyn.cli.commands`) and the
entry point (:mod:`~lubdyn.cli.main`).
"""

from ..errors import (  # noqa: F401  (re-exported: the sub-command modules use them)
    EXIT_BROKEN_PIPE,
    EXIT_FAILURE,
    EXIT_HANGUP,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_REFUSED,
    EXIT_SCENE,
    EXIT_TERMINATED,
    EXIT_UNSTABLE,
    signal_exit_code,
)
from .commands import (  # noqa: F401
    _COMMANDS,
    OPTIONAL_MODULES,
    Command,
    _load_optional_commands,
    commands,
    register_command,
    report_error,
)
from .main import MAIN_EPILOG, build_parser, main, report_exception  # noqa: F401

# isort: off
# the built-in subcommands register on import, in the order ``lubdyn --help`` lists them
from .run import RUN_EPILOG, print_summary  # noqa: F401
from .plugins import PLUGINS_EPILOG  # noqa: F401
# isort: on

__all__ = ["main", "register_command", "commands", "Command", "report_error",
           "print_summary", "build_parser", "report_exception"]

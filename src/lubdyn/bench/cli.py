"""Options of ``lubdyn bench`` and ``python -m lubdyn.bench`` (and the ``--worker``
entry of an isolated record).

Examples
--------
>>> import argparse
>>> from lubdyn.bench.cli import add_arguments
>>> p = argparse.ArgumentParser()
>>> add_arguments(p)
>>> p.parse_args(["--quick"]).workers
1
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

from .plan import CASES, RENAMED_CASES
from .report import plot_scaling, report_markdown
from .runs import run_benchmark
from .timing import RECORD_TAG, run_timing

__all__ = ["add_arguments", "handle", "main"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``lubdyn bench``."""
    p.add_argument("--quick", action="store_true",
                   help="tiny versions of every case, in seconds (checks the machinery only)")
    p.add_argument("--out", "-o", default=None, metavar="FILE",
                   help="JSON output file (default: a new file in the temporary folder, "
                        "named at the end; never the working folder)")
    p.add_argument("--cases", nargs="+", choices=(*CASES, *RENAMED_CASES), metavar="CASE",
                   help=f"cases to run (default: all of {', '.join(CASES)}; "
                        "sweep_control is the old name of pass_control)")
    p.add_argument("--threads", nargs="+", type=int, default=[1, 2], metavar="T",
                   help="thread counts of the scaling case (and extra paper runs; default 1 2)")
    p.add_argument("--sizes", nargs="+", type=int, metavar="N",
                   help="particle numbers of the scaling case (default 1000 3000 10000 "
                        "30000 100000)")
    p.add_argument("--steps", type=int, metavar="S",
                   help="timed steps of the paper, pass-control and effects cases "
                        "(default 2000)")
    p.add_argument("--warmup", type=int, default=200, metavar="W",
                   help="untimed steps before timing (default 200; scaling: fewer at large N)")
    p.add_argument("--repeats", type=int, default=4, metavar="R",
                   help="timed segments per record (>= 3; default 4)")
    p.add_argument("--explicit-dt", type=float, default=1e-5, metavar="DT",
                   help="time step of Velocity-Verlet and Euler (default 1e-5)")
    p.add_argument("--cache-dir", default=str(Path(tempfile.gettempdir()) /
                                              "lubdyn-bench-packings"),
                   metavar="DIR", help="where packings are cached (default: a temp dir)")
    iso = p.add_mutually_exclusive_group()
    iso.add_argument("--isolate", dest="isolate", action="store_true", default=None,
                     help="run each record in a fresh subprocess (default unless --quick)")
    iso.add_argument("--no-isolate", dest="isolate", action="store_false",
                     help="run every record in this process")
    p.add_argument("--wait-policy", choices=["passive", "active"], default=None,
                   help="OMP_WAIT_POLICY of the runs (default: lubdyn's, passive unless "
                        "the environment sets it)")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="time limit of each subprocess [s]")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the records on a running dask scheduler (default: a local "
                        "cluster of one worker; 'inline': in this process)")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="records timed at the same time (default 1: timings must not "
                        "share the cores)")
    p.add_argument("--report", metavar="MD", help="also write the Markdown tables here")
    p.add_argument("--plot", metavar="PNG", help="also write the scaling plot here")


def handle(args) -> int:
    """Run ``lubdyn bench`` with parsed ``args``.

    Returns 0 when every record timed; 3 (``EXIT_UNSTABLE``, as ``lubdyn sweep`` and
    ``lubdyn study`` for a failed task) when any record failed, after one
    ``lubdyn: error:`` paragraph naming them. The JSON is written either way.
    """
    from ..cli.commands import report_error
    from ..errors import EXIT_OK, EXIT_UNSTABLE, LubdynError

    if getattr(args, "workers", 1) is not None and getattr(args, "workers", 1) < 1:
        raise LubdynError(f"--workers must be >= 1, got {args.workers}.")
    if args.repeats < 1:
        raise LubdynError(f"--repeats must be >= 1, got {args.repeats}.")
    if getattr(args, "wait_policy", None):
        # inherited by the record subprocesses (in this process: only if numba's
        # OpenMP threads have not started yet)
        os.environ["OMP_WAIT_POLICY"] = args.wait_policy.upper()
    data = run_benchmark(args)
    if args.report:
        Path(args.report).write_text(report_markdown(data) + "\n")
    if args.plot:
        plot_scaling(data, args.plot)
    bad = [r for r in data["records"] if r.get("status") != "ok"]
    if not bad:
        return EXIT_OK
    # a failed record must not look like a finished benchmark to a script or a job
    # array: the JSON keeps every record (the failed ones with their error as status)
    where = f" ({args.out})" if args.out else ""
    listed = "; ".join(f"{r['case']} {r.get('label', '')}: {r['status']}" for r in bad)
    report_error(f"{len(bad)} of {len(data['records'])} benchmark records failed "
                 f"({listed}). The benchmark JSON{where} holds every record, the failed "
                 "ones with their error as status.")
    return EXIT_UNSTABLE


def main(argv=None) -> int:
    """``python -m lubdyn.bench ARGS``; ``--worker SPEC`` times one record and prints
    it (the isolated records)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--worker"]:
        rec = run_timing(json.loads(argv[1]))
        print(RECORD_TAG + json.dumps(rec), flush=True)
        return 0
    p = argparse.ArgumentParser(prog="python -m lubdyn.bench",
                                description="Time lubdyn on the benchmark cases.")
    add_arguments(p)
    return handle(p.parse_args(argv))


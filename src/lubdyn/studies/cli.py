"""``lubdyn study``: run one of the studies from the command line.

Imported by :func:`lubdyn.cli.main` (see ``OPTIONAL_MODULES`` there)::

    lubdyn study stability [--out DIR] [--quick] [--workers N] [--scheduler ADDRESS]
    lubdyn study accuracy-cost SCENE [--out DIR] [--quick] [--workers N] [--force]
    lubdyn study validation SCENE [--out DIR] [--quick] [--workers N]

Every study runs its tasks through :func:`lubdyn.batch.run_batch` (a local dask
cluster by default, ``--scheduler`` for a running one).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..batch.failures import collect_failures, failure_line
from ..cli import EXIT_OK, EXIT_SCENE, EXIT_UNSTABLE, register_command, report_error
from ..errors import signal_exit_code

STUDIES = ("stability", "accuracy-cost", "validation")
NEEDS_SCENE = ("accuracy-cost", "validation")

STUDY_EPILOG = """\
studies:
  stability       largest stable time step of each integrator on hard cases (dense
                  suspensions between walls, pairs at and below the regularisation
                  gap, particles touching a wall, weak repulsion, poly-dispersity,
                  a pressed pair); writes results.csv, summary.csv, stability.md
  accuracy-cost   error in eta_r against wall time over a ladder of integrators and
                  time steps, from pre-sheared states of SCENE
  validation      rheology of SCENE against the reference curves

examples:
  lubdyn study stability --quick --out /tmp/stability     a plumbing check (minutes)
  lubdyn study stability --workers 2                      the full study (long)
  lubdyn study stability --scheduler tcp://10.0.0.5:8786  on a running dask cluster
  lubdyn study accuracy-cost examples/shear_phi040.toml --out results/ac

A study keeps what it has finished in DIR: run the same command again to continue
(--force runs everything again). Its tasks run on a local dask cluster of one
single-threaded worker per core (--workers N), or on a running cluster
(--scheduler tcp://host:8786); --scheduler inline runs them in this process.
When a task fails, the study still finishes the others and writes its tables, then
names the failed tasks (scene key, error) and exits with code 3.
"""


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", choices=STUDIES, help="which study to run")
    p.add_argument("scene", nargs="?", default=None,
                   help="scene file (TOML) the study starts from (accuracy-cost and "
                        "validation only)")
    p.add_argument("--out", "-o", metavar="DIR",
                   help="results folder (default: runs/study-<study>)")
    p.add_argument("--quick", action="store_true",
                   help="small boxes and short runs: checks the plumbing, not the physics")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local dask cluster, one core each "
                        "(default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running dask scheduler (default: start a local "
                        "cluster; 'inline': run in this process)")
    p.add_argument("--force", action="store_true",
                   help="run every task again, also those already finished in DIR")


def _handler(args) -> int:
    out = Path(args.out) if args.out else Path("runs") / f"study-{args.study}"
    if args.workers is not None and args.workers < 1:
        report_error(f"--workers must be >= 1, got {args.workers}.")
        return EXIT_SCENE
    if args.study in NEEDS_SCENE and args.scene is None:
        report_error(f"'lubdyn study {args.study}' needs a SCENE file, e.g. "
                     f"'lubdyn study {args.study} examples/shear_phi040.toml'.")
        return EXIT_SCENE
    if args.study == "stability":
        if args.scene is not None:
            report_error("'lubdyn study stability' takes no SCENE: its cases are built in "
                         "(see lubdyn.studies.stability).")
            return EXIT_SCENE
    # only what was given: each study has its defaults (workers: the cores)
    kw = {k: v for k, v in (("workers", args.workers), ("scheduler", args.scheduler),
                            ("force", args.force or None)) if v is not None}
    try:
        with collect_failures() as failed:
            _run_study(args, out, kw)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None)
        report_error(f"the study was stopped. Finished tasks are kept in {out}/; run the "
                     "same command again to continue.")
        return signal_exit_code(signum)
    if failed:  # the finished tasks are in the tables; these are not
        report_error(f"study {args.study}: {failure_line(failed)} (the finished tasks are "
                     f"kept in {out}/)")
        return EXIT_UNSTABLE
    print(f"lubdyn: study {args.study} done; results in {out}/")
    return EXIT_OK


def _run_study(args, out: Path, kw: dict) -> None:
    if args.study == "stability":
        from .stability import stability_study

        stability_study(out, quick=args.quick, **kw)
    elif args.study == "accuracy-cost":
        from .accuracy_cost import accuracy_cost_study

        accuracy_cost_study(args.scene, out, quick=args.quick, **kw)
    else:
        from .validation import validation_study

        validation_study(args.scene, out, quick=args.quick, **kw)


register_command("study", "run a study (stability, accuracy-cost, validation)",
                 _add_arguments, _handler,
                 description="Run one of lubdyn's studies and write its tables, plots and "
                             "report into a results folder.",
                 epilog=STUDY_EPILOG)

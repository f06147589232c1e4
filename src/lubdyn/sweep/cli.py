"""``lubdyn sweep SWEEP.toml``: run a parameter sweep (registered with the main CLI)."""

from __future__ import annotations

import math
import sys

from ..cli import EXIT_OK, EXIT_UNSTABLE, register_command, report_error
from ..errors import LubdynError, signal_exit_code

SWEEP_EPILOG = """\
examples:
  lubdyn sweep examples/sweep_phi.toml
      every variation on a local cluster, one worker process per core
  lubdyn sweep sweep.toml --workers 4 --out /scratch/sweep1
      four local workers, outputs in /scratch/sweep1
  lubdyn sweep sweep.toml --scheduler tcp://10.0.0.5:8786
      use a running dask cluster (e.g. dask-jobqueue's SLURMCluster)
  lubdyn sweep sweep.toml --dry-run
      check every variation and list the runs, without running anything

outputs (in the sweep's output folder):
  results.csv, results.parquet   one row per run: parameters, status, error,
                                 eta_r, eta_r_err, N1, N2, ..., wall_time, ms_per_step
  runs/<id>/                     one folder per run (what 'lubdyn run' writes)
  plan.json                      the runs: id, overrides, folder

Run the same command again (or add --resume) after a stop or a crash: finished
runs are skipped and unfinished ones continue from their last checkpoint (--force
runs them all again from step 0). Ctrl-C,
SIGTERM and SIGHUP (or creating OUT/STOP) stop every running run at the end of its
step with a checkpoint; a second signal stops at once.

exit codes: 0 every run completed, 2 invalid sweep, 3 some runs failed, became
unstable or were stopped (see the status and error columns), 4 outputs could not be
written, 130 / 143 / 129 stopped by SIGINT / SIGTERM / SIGHUP (see docs/robustness.md)
"""


def _add_arguments(p) -> None:
    p.add_argument("sweep", help="sweep file (TOML), e.g. examples/sweep_phi.toml")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running dask scheduler (default: start a local "
                        "cluster; 'inline': run in this process)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--out", "-o", metavar="DIR",
                   help="output folder (default: [sweep] out of the sweep file)")
    p.add_argument("--no-progress", action="store_true", help="do not report progress")
    p.add_argument("--dry-run", action="store_true",
                   help="validate every variation and list the runs, run nothing")
    p.add_argument("--force", action="store_true",
                   help="run every variation again from step 0, also the finished ones "
                        "(and a folder of a different scene is overwritten)")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep in its output folder (it must exist): only the "
                        "missing runs are run (the same as running the command again)")


def _fmt(v, e) -> str:
    if v is None or not isinstance(v, float) or not math.isfinite(v):
        return "n/a"
    return f"{v:.4g} +- {e:.2g}" if isinstance(e, float) and math.isfinite(e) else f"{v:.4g}"


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return str(v)


def _print_table(df, keys, stream) -> None:
    rows = [["run", *keys, "status", "eta_r"]]
    for _, r in df.iterrows():
        rows.append([str(r["run_id"]), *[_cell(r[k]) for k in keys], str(r["status"]),
                     _fmt(r["eta_r"], r["eta_r_err"])])
    widths = [max(len(row[k]) for row in rows) for k in range(len(rows[0]))]
    for row in rows:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip(),
              file=stream)


def _cmd_sweep(args) -> int:
    from .run import run_sweep
    from .spec import load_sweep, plan_sweep

    if args.workers is not None and args.workers < 1:
        raise LubdynError(f"--workers must be >= 1, got {args.workers}.")
    if args.scheduler is not None and args.workers is not None:
        print("lubdyn sweep: --workers is ignored with --scheduler (the cluster has its own "
              "workers)", file=sys.stderr)
    if args.force and args.resume:
        raise LubdynError("--force (run everything again) is not allowed with --resume.")
    if args.dry_run:
        spec = load_sweep(args.sweep)
        variations = plan_sweep(spec)
        out = args.out or spec.out
        print(f"lubdyn sweep: {spec.name}: {len(variations)} runs, all valid; outputs would "
              f"go to {out}/")
        for v in variations:
            print(f"  {v.id}  {v.target_steps} steps  {v.describe()}")
        return EXIT_OK
    spec = load_sweep(args.sweep)
    out = args.out or spec.out
    if args.resume:
        from pathlib import Path

        if not (Path(out) / "plan.json").is_file():
            raise LubdynError(f"cannot resume: {out} holds no sweep (no plan.json). Run "
                              "without --resume to start it.")
    try:
        df = run_sweep(spec, scheduler=args.scheduler, n_workers=args.workers,
                       out=args.out, progress=not args.no_progress, force=args.force)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None)
        import signal as _signal

        name = _signal.Signals(signum).name if signum else "Ctrl-C"
        report_error(f"the sweep was stopped by {name}. Finished runs are kept, running ones "
                     f"stopped with a checkpoint; continue with  lubdyn sweep {args.sweep}"
                     + (f" --out {args.out}" if args.out else "") + " --resume  (results "
                     f"so far in {out}/results.csv).")
        return signal_exit_code(signum)
    keys = [c for c in df.columns if c not in _fixed_columns()]
    counts = df["status"].value_counts().to_dict()
    parts = ", ".join(f"{n} {s}" for s, n in counts.items())
    print(f"lubdyn sweep: {spec.name}: {len(df)} runs: {parts}")
    _print_table(df, keys, sys.stdout)
    from pathlib import Path

    pq = " (and results.parquet)" if (Path(out) / "results.parquet").exists() else ""
    print(f"  results in {out}/results.csv{pq}; runs in {out}/runs/")
    bad = df[df["status"] != "completed"]
    for _, r in bad.iterrows():
        report_error(f"run {r['run_id']} ({r['run_dir']}) {r['status']}: {r['error']}")
    return EXIT_OK if bad.empty else EXIT_UNSTABLE


def _fixed_columns():
    from .engine import RESULT_COLUMNS

    return set(RESULT_COLUMNS)


register_command("sweep", "run a parameter sweep of a scene on a dask cluster",
                 _add_arguments, _cmd_sweep,
                 description="Run every variation of a base scene listed in a sweep file "
                             "(a grid of values and/or explicit runs), in parallel on a "
                             "local or an existing dask cluster, and collect a table of "
                             "results. Every variation is checked before anything runs.",
                 epilog=SWEEP_EPILOG)

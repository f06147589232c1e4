"""Run the frictional jamming study on :func:`lubdyn.batch.run_batch` and redo its table.

::

    python -m lubdyn.studies.friction_study --runs RUN_DIR \\
        --table docs/studies/friction/cases.csv [--phis 0.50 0.52 0.54] \\
        [--mus 0 0.5 1] [--box 10.7] [--strain 2] [--dt DT] [--workers 2] [--inline]
        [--rebuild]
    python -m lubdyn.studies.friction_report docs/studies/friction

Every case (:mod:`lubdyn.studies.friction_jamming`) is one batch task; its row is
appended to the table as soon as it finishes, and a case whose scene key (and
strain) already has a row is not run again (``--force`` runs it anyway).

Examples
--------
>>> from lubdyn.studies.friction_study import build_tasks
>>> from lubdyn.studies.friction_jamming import default_cases
>>> [t.id for t in build_tasks(default_cases((0.5,), (0.0, 1.0)), "/tmp/x")]
['phi0.500_mu0_L10_s1', 'phi0.500_mu1_L10_s1']
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..batch import BatchTask, run_batch, scene_key
from .friction_jamming import ROW_FIELDS, Case, append_row, read_rows, run_case

__all__ = ["build_tasks", "run_study", "rebuild_table", "cases_from_args", "main"]


def build_tasks(cases, runs_dir) -> list:
    """One :class:`~lubdyn.batch.BatchTask` per case (``fn = run_case``; any case
    with ``name``, ``scene()``, ``describe()``, ``collect()`` and ``fields``, as
    :class:`~lubdyn.studies.friction_jamming.Case` and
    :class:`~lubdyn.studies.flow_curve.FlowCase`)."""
    return [BatchTask(id=c.name, fn=run_case, arg=(c, str(runs_dir)),
                      key=scene_key(c.scene()), describe=c.describe())
            for c in cases]


def _finished(table: Path):
    """``done(task)``: the row of a finished case with the task's scene key (the
    key leaves out the run length: a case rerun to a longer strain needs ``force``)."""
    by_key = {r["scene_key"]: r for r in read_rows(table)
              if r.get("status") in ("completed", "unstable")}

    def done(task: BatchTask):
        return by_key.get(task.key)

    return done


def run_study(cases, runs_dir, table, scheduler=None, workers: int = 2,
              force: bool = False, progress: bool = True, name: str = "friction") -> dict:
    """Run the cases not yet in ``table`` and append their rows (each case's
    ``fields``); returns all rows by case name. ``name`` names the study in the
    progress line and the batch."""
    table = Path(table)
    table.parent.mkdir(parents=True, exist_ok=True)
    tasks = build_tasks(cases, runs_dir)
    return run_batch(tasks, on_record=lambda t, rec: append_row(table, rec, t.arg[0].fields),
                     done=_finished(table), force=force, scheduler=scheduler,
                     n_workers=workers, progress=progress, name=name,
                     prefix=f"lubdyn study {name}", unit="case",
                     summary=lambda r: ("completed" if r.get("status") == "completed"
                                        else str(r.get("status")), r.get("error") or None))


def rebuild_table(cases, runs_dir, table) -> list:
    """Write ``table`` anew from the run folders of ``cases`` (those that exist),
    e.g. after the row format changed; returns the rows."""
    rows = [(c, c.collect(Path(runs_dir) / c.name)) for c in cases
            if (Path(runs_dir) / c.name / "summary.json").exists()]
    Path(table).unlink(missing_ok=True)
    for c, r in rows:
        append_row(Path(table), r, c.fields)
    return [r for _, r in rows]


def cases_from_args(a) -> list:
    """The cases of the command line: every ``phi`` of ``--phis`` with every ``mu`` of
    ``--mus`` (box, seed, strain, stiffness and time step as given)."""
    return [Case(p, m, a.box, a.seed, a.strain, a.kn, a.dt) for p in a.phis for m in a.mus]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubdyn.studies.friction_study",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--runs", required=True, help="folder for the run folders")
    ap.add_argument("--table", required=True, help="cases.csv to append to")
    ap.add_argument("--phis", type=float, nargs="+", default=[0.50, 0.52, 0.54])
    ap.add_argument("--mus", type=float, nargs="+", default=[0.0, 0.5, 1.0])
    ap.add_argument("--box", type=float, default=10.7)
    ap.add_argument("--strain", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kn", type=float, default=1e6, help="contact stiffness [F_v/a]")
    ap.add_argument("--dt", type=float, default=None,
                    help="time step of every case (default: 5e-3 up to phi 0.52, 2e-3 above)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--inline", action="store_true", help="run in this process")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--rebuild", action="store_true",
                    help="only rewrite the table from the existing run folders")
    a = ap.parse_args(argv)
    cases = cases_from_args(a)
    if a.rebuild:
        rows = rebuild_table(cases, a.runs, a.table)
        print(f"{len(rows)} rows of {len(ROW_FIELDS)} columns written to {a.table}")
        return 0
    run_study(cases, a.runs, a.table, scheduler="inline" if a.inline else None,
              workers=a.workers, force=a.force)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

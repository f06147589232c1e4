"""Running a sweep: its runs as one batch (:func:`lubdyn.batch.run_batch`), and the
tidy results table.

Layout of a sweep's output folder::

    out/
      plan.json               the variations: id, overrides, folder
      results.csv             one row per run (rewritten atomically after every run)
      results.parquet         the same table
      runs/<id>/              one run: scene.toml (resolved), sweep_run.json (state of
                              the run in the sweep) and everything lubdyn run writes

Each run is one batch task, :func:`~lubdyn.sweep.engine.execute_run` (see there for
resuming, and for stopping with ``out/STOP``).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..batch.runner import BatchTask, run_batch
from ..io import atomic_path, atomic_write_text
from .engine import (
    RESULT_COLUMNS,
    RUN_FILE,
    STOP_FILE,
    _done_summary,
    _read_json,
    _record,
    execute_run,
    prepare_sweep,
)

__all__ = ["run_sweep", "results_table", "write_results"]


def _column_values(values: list):
    """Override values as table cells: numbers, booleans and strings stay, anything
    else (lists, tables, mixed types) becomes its JSON text."""
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present):
        return values
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return values
    if all(isinstance(v, str) for v in present):
        return values
    return [None if v is None else json.dumps(v) for v in values]


def results_table(tasks: list[dict], records: dict) -> pd.DataFrame:
    """The tidy table: one row per run, override columns first.

    ``tasks`` are those of :func:`~lubdyn.sweep.engine.prepare_sweep`, ``records``
    the rows returned by :func:`~lubdyn.sweep.engine.execute_run` by run id (runs
    without one are ``pending``).

    Examples
    --------
    >>> from lubdyn.sweep import results_table
    >>> t = {"id": "a1", "overrides": {"particles.phi": 0.3}, "steps": 10,
    ...      "rel_dir": "runs/a1"}
    >>> df = results_table([t], {})
    >>> list(df.columns[:3]), df["status"].item()
    (['run_id', 'particles.phi', 'status'], 'pending')
    """
    keys: list[str] = []
    for t in tasks:
        for k in t["overrides"]:
            if k not in keys:
                keys.append(k)
    rows = []
    for t in tasks:
        rec = records.get(t["id"]) or _record(t, "pending", None, None, None)
        rows.append(rec)
    df = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    for pos, k in enumerate(keys):
        df.insert(1 + pos, k, _column_values([t["overrides"].get(k) for t in tasks]))
    for col in ("N", "steps", "target_steps", "attempts", "resumed_from"):
        df[col] = pd.array(df[col], dtype="Int64")
    return df


def write_results(df: pd.DataFrame, out: Path) -> None:
    """``results.csv`` and ``results.parquet`` in ``out``, each replaced atomically."""
    atomic_write_text(out / "results.csv", df.to_csv(index=False))
    try:
        import pyarrow  # noqa: F401
    except ImportError:  # pragma: no cover - pyarrow is a test dependency
        return
    with atomic_path(out / "results.parquet") as tmp:
        df.to_parquet(tmp, index=False)


def _finished(task: dict) -> dict | None:
    """The row of a run finished for good in an earlier session, else None."""
    d = Path(task["dir"])
    s = _done_summary(d, task["steps"])
    if s is None:
        return None
    return _record(task, s["status"], s.get("error"), s, _read_json(d / RUN_FILE))


def run_sweep(spec_or_path, scheduler=None, n_workers: int | None = None, out=None,
              progress: bool = True, poll: float = 1.0, grace: float = 120.0,
              force: bool = False) -> pd.DataFrame:
    """Run every variation of a sweep and return the results table.

    Parameters
    ----------
    spec_or_path : sweep file, dict or :class:`~lubdyn.sweep.SweepSpec`
    scheduler : None for a local cluster on this machine (one single-threaded worker
        process per core); an address ``"tcp://host:8786"``, a
        ``distributed.Client`` or a cluster object to use an existing cluster;
        ``"inline"`` to run in this process
    n_workers : workers of the local cluster (default: the cores, at most the number
        of runs); ignored with an existing cluster
    out : output folder (default: ``[sweep] out``)
    progress : report done / running / failed on stderr
    poll : seconds between updates of the running count
    grace : seconds the running runs get to stop after a stop signal
    force : run every variation again from step 0, also the finished ones

    Returns
    -------
    pandas.DataFrame
        One row per run: ``run_id``, the override parameters, ``status``
        (``completed``, ``unstable``, ``failed`` or ``interrupted``), ``error`` and
        the summary values (``eta_r``, ``eta_r_err``, ``N1``, ..., ``wall_time``,
        ``ms_per_step``); also written to ``out/results.csv`` and
        ``out/results.parquet``.

    Every variation is validated before anything starts (:class:`SweepError`). A
    sweep started again with the same file skips finished runs and continues the
    others from their checkpoints.

    A stop signal (SIGINT, SIGTERM, SIGHUP; main thread only) or the file
    ``out/STOP`` stops the runs at their next step with a checkpoint; once they
    have (at most ``grace`` seconds), the results table is written and
    :class:`~lubdyn.errors.Interrupted` is raised (its ``signum`` says which signal).

    Examples
    --------
    >>> from lubdyn.sweep import run_sweep                          # doctest: +SKIP
    >>> df = run_sweep("examples/sweep_phi.toml", n_workers=2)       # doctest: +SKIP
    >>> df.groupby("particles.phi")["eta_r"].mean()                  # doctest: +SKIP
    """
    spec, out, variations, tasks = prepare_sweep(spec_or_path, out, force=force)
    describe = {v.id: v.describe() for v in variations}
    records: dict = {}
    finished = {} if force else {t["id"]: r for t in tasks
                                 if (r := _finished(t)) is not None}
    records.update(finished)
    write_results(results_table(tasks, records), out)
    by_id = {t["id"]: t for t in tasks}

    def on_record(bt: BatchTask, rec: dict) -> None:
        records[bt.id] = rec
        write_results(results_table(tasks, records), out)

    def failed(bt: BatchTask, message: str) -> dict:
        t = by_id[bt.id]
        return _record(t, "failed", message, None, _read_json(Path(t["dir"]) / RUN_FILE))

    batch = [BatchTask(id=t["id"], fn=execute_run, arg=t, key=t["scene_key"],
                       describe=describe[t["id"]]) for t in tasks]
    run_batch(batch, on_record=on_record, done=lambda bt: finished.get(bt.id),
              failed=failed, summary=lambda r: (r["status"], r["error"]),
              scheduler=scheduler, n_workers=n_workers, progress=progress, name=spec.name,
              prefix="lubdyn sweep", unit="run", stop_file=out / STOP_FILE, poll=poll,
              grace=grace)
    return results_table(tasks, records)

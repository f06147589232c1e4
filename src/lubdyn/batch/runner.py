"""One batch runner: independent tasks on a dask cluster, resumable, failure-proof.

Sweeps, replicas, the studies (accuracy-cost, stability, validation) and the
benchmarks all run their tasks through :func:`run_batch`:

* **cluster**: a local cluster by default (one single-threaded worker process per
  core, numba on one thread in each), or an existing one (``scheduler``: an address
  ``tcp://host:8786``, a ``distributed.Client`` or a cluster object);
  ``scheduler="inline"`` runs the tasks one after the other in this process
  (debugging, and benchmarks that must not share the machine);
* **resume**: ``done(task)`` returns the stored record of a task finished earlier
  (looked up by the task's :func:`~lubdyn.batch.keys.scene_key`), which is then
  not run again; ``force=True`` runs every task anyway;
* **failures**: a task that raises, or whose workers die repeatedly, becomes a
  record with status ``failed`` and the error text (``failed(task, message)``); the
  other tasks go on, and every record reaches ``on_record`` as soon as it exists,
  so a caller keeps partial results on disk; inside
  :func:`~lubdyn.batch.failures.collect_failures` the failed tasks (also those
  found failed by ``done``) are collected, so that a command can exit non-zero;
* **stopping**: SIGINT, SIGTERM or SIGHUP (main thread) writes ``stop_file`` (when
  given: tasks that watch it stop at their next step with a checkpoint) and waits
  at most ``grace`` seconds for the running tasks, or (without a stop file)
  cancels them at once; then :class:`~lubdyn.errors.Interrupted` is raised, after
  the finished records were passed on.

Examples
--------
>>> from lubdyn.batch import BatchTask, run_batch
>>> tasks = [BatchTask(id=str(k), fn=abs, arg=-k) for k in range(3)]
>>> recs = run_batch(tasks, scheduler="inline", progress=False,
...                  summary=lambda r: ("completed", None))
>>> [recs[t.id] for t in tasks]
[0, 1, 2]
"""

from __future__ import annotations

import datetime as _dt
import queue
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import Interrupted
from ..io import atomic_write_text
from ..signals import StopSignals
from .cluster import close, connect, count_running, has_bokeh
from .failures import note_failure, note_tasks
from .progress import Progress

__all__ = ["INLINE", "BatchTask", "run_batch", "failed_record"]

#: ``scheduler`` value that runs the tasks in this process, one after the other
INLINE = "inline"


@dataclass(frozen=True)
class BatchTask:
    """One task of a batch.

    Attributes
    ----------
    id : stable name of the task (its folder, row or file)
    fn : a module-level (picklable) function, ``fn(arg) -> record``
    arg : its picklable argument
    key : :func:`~lubdyn.batch.keys.scene_key` of the task's scene (resume checks)
    describe : a short text for progress lines (``"phi = 0.4"``)

    Examples
    --------
    >>> BatchTask(id="a", fn=abs, arg=-2, describe="abs(-2)").fn(-2)
    2
    """

    id: str
    fn: Callable
    arg: Any = None
    key: str | None = None
    describe: str = ""


def failed_record(task: BatchTask, message: str) -> dict:
    """The default record of a task that raised: ``run_id``, ``status`` ("failed"),
    ``error`` and ``scene_key``.

    Examples
    --------
    >>> failed_record(BatchTask("a", abs), "boom")["status"]
    'failed'
    """
    return {"run_id": task.id, "status": "failed", "error": message, "scene_key": task.key}


def _summary(rec) -> tuple[str, str | None]:
    if isinstance(rec, dict):
        return str(rec.get("status", "completed")), rec.get("error")
    return "completed", None


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _error_text(exc: BaseException | None, status: str) -> str:
    if exc is None:
        return f"the task was {status}"
    if type(exc).__name__ == "KilledWorker":
        return f"the workers running it died repeatedly (out of memory, or killed): {exc}"
    return f"{type(exc).__name__}: {exc}"


def run_batch(tasks, *, on_record: Callable | None = None, done: Callable | None = None,
              force: bool = False, failed: Callable = failed_record,
              summary: Callable = _summary, scheduler=None, n_workers: int | None = None,
              progress: bool = True, name: str = "batch", prefix: str = "lubdyn batch",
              unit: str = "task", stop_file=None, poll: float = 1.0, grace: float = 120.0,
              retries: int = 2, one_thread: bool = True) -> dict:
    """Run ``tasks`` and return ``{task.id: record}`` of all of them.

    Parameters
    ----------
    tasks : list of :class:`BatchTask`
    on_record : ``f(task, record)``, called in this process for every new record
        (finished or failed), in the order they arrive
    done : ``f(task) -> record or None``: the record of a task finished earlier
        (skipped unless ``force``)
    force : run every task, also the finished ones
    failed : ``f(task, message) -> record`` for a task that raised or was lost
    summary : ``f(record) -> (status, error)`` for the progress lines and the
        failure count (status ``"completed"`` counts as a success)
    scheduler : None (a local cluster), ``INLINE``, an address, a Client or a
        cluster object
    n_workers : workers of a local cluster (default: the cores, at most one per
        task); ignored with an existing cluster
    progress, name, prefix, unit : progress report on stderr
    stop_file : file written on a stop signal (tasks watching it stop early);
        without one, a stop signal cancels the running tasks
    poll : seconds between updates of the running count
    grace : seconds to wait for running tasks after a stop signal
    retries : how often dask runs a task again whose worker died
    one_thread : local workers run numba and BLAS on one thread

    Raises
    ------
    Interrupted
        After a stop signal, once the finished records were passed on.

    Examples
    --------
    A task that raises becomes a ``failed`` record; the others finish:

    >>> def inverse(x):
    ...     return {"status": "completed", "error": None, "value": 1 / x}
    >>> tasks = [BatchTask(id=str(x), fn=inverse, arg=x) for x in (1, 0, 2)]
    >>> recs = run_batch(tasks, scheduler="inline", progress=False)
    >>> recs["0"]["status"], recs["0"]["error"], recs["2"]["value"]
    ('failed', 'ZeroDivisionError: division by zero', 0.5)
    """
    tasks = list(tasks)
    ids = [t.id for t in tasks]
    if len(set(ids)) != len(ids):
        raise ValueError("the task ids of a batch must be unique")
    records: dict = {}
    todo = []
    for t in tasks:
        rec = None if (force or done is None) else done(t)
        if rec is not None:
            records[t.id] = rec
        else:
            todo.append(t)
    n_failed = sum(1 for r in records.values() if summary(r)[0] != "completed")
    note_tasks(len(tasks))
    for t in tasks:
        if t.id in records:
            _note_if_failed(t, records[t.id], summary)
    bar = Progress(len(tasks), len(records), n_failed, progress, name, prefix, unit)
    if records and todo:
        bar.line(f"{prefix}: {len(records)} of {len(tasks)} {unit}s already finished; "
                 f"running the other {len(todo)}")
    if not todo:
        if tasks:
            bar.line(f"{prefix}: all {len(tasks)} {unit}s already finished")
        bar.close()
        return records

    def finish(t: BatchTask, rec) -> None:
        records[t.id] = rec
        if on_record is not None:
            on_record(t, rec)
        status, error = summary(rec)
        if status == "failed":
            note_failure(t.id, t.key, error)
        bar.finished({"run_id": t.id, "status": status, "error": error}, t.describe)

    with StopSignals() as signals:
        try:
            if scheduler == INLINE:
                _run_inline(todo, finish, failed, signals)
            else:
                _run_dask(todo, finish, failed, signals, bar, scheduler, n_workers,
                          progress, poll, grace, stop_file, retries, one_thread, prefix, unit)
        finally:
            bar.close()
        if signals.requested:
            raise Interrupted(signals.signum)
    return records


def _note_if_failed(t: BatchTask, rec, summary) -> None:
    status, error = summary(rec)
    if status == "failed":
        note_failure(t.id, t.key, error)


def _run_inline(todo, finish, failed, signals) -> None:
    for t in todo:
        if signals.requested:
            return
        try:
            rec = t.fn(t.arg)
        except Interrupted:
            raise
        except Exception as exc:  # recorded, so that the other tasks go on
            rec = failed(t, _error_text(exc, "error"))
        finish(t, rec)


def _request_stop(stop_file, signals, bar, prefix) -> None:
    if stop_file is not None:
        try:
            atomic_write_text(Path(stop_file), f"stopped by {signals.name} at {_now()}\n")
        except OSError:  # pragma: no cover - the tasks then stop when the cluster closes
            pass
        bar.line(f"{prefix}: {signals.name}: stopping; the running tasks write a "
                 "checkpoint and stop (a second signal stops at once)")
    else:
        bar.line(f"{prefix}: {signals.name}: stopping; the running tasks are cancelled "
                 "(finished ones are kept)")


def _run_dask(todo, finish, failed, signals, bar, scheduler, n_workers, progress, poll,
              grace, stop_file, retries, one_thread, prefix, unit) -> None:
    client, owned = connect(scheduler, n_workers, len(todo), one_thread=one_thread)
    futures: dict = {}
    arrived: queue.Queue = queue.Queue()
    stop_since = None
    try:
        if signals.requested:  # stopped while the cluster started
            return
        if progress and scheduler is None:
            link = client.dashboard_link if has_bokeh() else None
            bar.line(f"{prefix}: {len(todo)} {unit}s on a local cluster of "
                     f"{len(client.scheduler_info().get('workers', {}))} workers"
                     + (f" (dashboard {link})" if link else ""))
        tag = prefix.split()[-1] if prefix else "batch"
        for t in todo:
            key = f"lubdyn-{tag}-{t.id}-{uuid.uuid4().hex[:8]}"
            fut = client.submit(t.fn, t.arg, key=key, retries=retries, pure=False)
            futures[fut] = t
            fut.add_done_callback(arrived.put)
        keys = {f.key for f in futures}
        remaining = set(futures)
        last_poll = 0.0
        while remaining:
            if signals.requested and stop_since is None:
                stop_since = time.monotonic()
                _request_stop(stop_file, signals, bar, prefix)
                if stop_file is None:
                    return
            if stop_since is not None and time.monotonic() - stop_since > grace:
                return
            got = []
            try:
                got.append(arrived.get(timeout=poll))
                while True:
                    got.append(arrived.get_nowait())
            except queue.Empty:
                pass
            for fut in got:
                if fut not in remaining:
                    continue
                remaining.discard(fut)
                t = futures[fut]
                if fut.status == "finished":
                    rec = fut.result()
                else:
                    exc = fut.exception() if fut.status == "error" else None
                    rec = failed(t, _error_text(exc, fut.status))
                bar.running = min(bar.running, len(remaining))
                finish(t, rec)
            now = time.monotonic()
            if progress and remaining and now - last_poll >= poll:
                last_poll = now
                n = count_running(client, keys & {f.key for f in remaining})
                if n is not None:
                    bar.set_running(n)
        bar.set_running(0)
    finally:
        for fut in futures:
            if not fut.done():
                fut.cancel()
        close(owned)

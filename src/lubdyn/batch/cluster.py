"""Connecting a batch to a dask cluster: a local one by default, or an existing one.

A local cluster has one single-threaded worker process per core (numba runs one
thread in each, so two workers on two cores use both without oversubscribing);
``scheduler`` names an existing cluster instead (an address such as
``tcp://10.0.0.5:8786``, a ``distributed.Client`` or a cluster object such as
dask-jobqueue's ``SLURMCluster``).

Examples
--------
>>> from lubdyn.batch.cluster import default_workers
>>> default_workers(wanted=1)
1
"""

from __future__ import annotations

import os

from ..errors import LubdynError

__all__ = ["connect", "close", "cores", "default_workers", "count_running", "has_bokeh"]

#: environment of the local workers: one numba / BLAS thread each
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def cores() -> int:
    """The cores this process may run on (its CPU affinity).

    Examples
    --------
    >>> cores() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def default_workers(n_workers: int | None = None, wanted: int | None = None) -> int:
    """Workers of a local cluster: ``n_workers`` if given, else the cores, but no
    more than the ``wanted`` tasks.

    Examples
    --------
    >>> default_workers(3)
    3
    """
    if n_workers is not None:
        if isinstance(n_workers, bool) or int(n_workers) != n_workers or n_workers < 1:
            raise LubdynError(f"the number of workers must be an integer >= 1, "
                              f"got {n_workers!r}.")
        return int(n_workers)
    n = cores()
    return max(1, min(n, wanted)) if wanted is not None else n


def has_bokeh() -> bool:
    """Whether the dashboard can be served (bokeh installed)."""
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


def connect(scheduler, n_workers: int | None, wanted: int, one_thread: bool = True):
    """``(client, owned)``: a client of a new local cluster (``scheduler`` None) or
    of the named one; the ``owned`` objects are closed by :func:`close`.

    ``one_thread``: the local workers get :data:`WORKER_ENV` (numba and BLAS on one
    thread each); False leaves the environment as it is (benchmarks that time
    several thread counts in subprocesses of the worker).

    Raises :class:`~lubdyn.errors.LubdynError` for a bad address or a scheduler
    that cannot be reached.
    """
    from distributed import Client, LocalCluster

    if scheduler is None:
        n = default_workers(n_workers, wanted)
        # one thread per worker, and numba's thread pool of one thread in each
        env = dict(WORKER_ENV) if one_thread else {}
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", env=env)
        client = Client(cluster, set_as_default=False)
        return client, [client, cluster]
    if isinstance(scheduler, Client):
        return scheduler, []
    address = getattr(scheduler, "scheduler_address", scheduler)  # a cluster object
    if not isinstance(address, str):
        raise LubdynError(f"scheduler must be an address like tcp://host:8786, a Client or a "
                          f"cluster, got {scheduler!r}.")
    try:
        client = Client(address, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise LubdynError(f"cannot connect to the dask scheduler at {address}: {exc}. Check "
                          "the address (the cluster prints it as scheduler_address) and that "
                          "the cluster is still running.") from None
    return client, [client]


def close(objs) -> None:
    """Close what :func:`connect` opened (errors ignored: the batch is over)."""
    for obj in objs:
        try:
            obj.close()
        except Exception:
            pass


def _executing(dask_worker) -> list[str]:
    """Keys of the tasks a worker is executing right now (run on each worker)."""
    return [str(ts.key) for ts in dask_worker.state.executing]


def count_running(client, keys: set) -> int | None:
    """How many of the task ``keys`` run right now (None if the cluster cannot say)."""
    try:
        per_worker = client.run(_executing, on_error="ignore")
        return sum(1 for ks in per_worker.values() for k in ks if k in keys)
    except Exception:  # an old distributed, or a worker going away
        return None

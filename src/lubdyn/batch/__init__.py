"""Batches of independent runs: one runner, one scene key, one strain -> steps rule.

* :mod:`lubdyn.batch.keys` -- :func:`scene_key` (content hash of a resolved scene)
  and :func:`steps_for_strain`; standard library only, usable from every layer.
* :mod:`lubdyn.batch.runner` -- :func:`run_batch`: tasks on a dask cluster (local
  by default, ``scheduler`` for an existing one), resume, ``force``, failures
  recorded per task, stop signals.

Sweeps (:mod:`lubdyn.sweep`), replicas, the studies (``lubdyn.studies``) and
the benchmarks (``lubdyn.bench``) are all built on these.

Examples
--------
>>> from lubdyn.batch import steps_for_strain
>>> steps_for_strain(1.0, 0.05, 1e-3)
20000
"""

from __future__ import annotations

from .keys import scene_key, steps_for_strain, steps_for_time

__all__ = ["BatchTask", "INLINE", "run_batch", "failed_record", "scene_key",
           "steps_for_strain", "steps_for_time"]


def __getattr__(name):  # the runner (dask, signals, io) only when asked for
    if name in ("BatchTask", "INLINE", "run_batch", "failed_record"):
        from . import runner

        return getattr(runner, name)
    raise AttributeError(f"module 'lubdyn.batch' has no attribute {name!r}")

"""Parameter sweeps: many variations of one scene, run in parallel on a dask cluster.

>>> from lubdyn.sweep import run_sweep                        # doctest: +SKIP
>>> df = run_sweep("examples/sweep_phi.toml")                 # doctest: +SKIP
>>> df[["particles.phi", "particles.seed", "status", "eta_r", "eta_r_err"]]  # doctest: +SKIP

A sweep file names a base scene and the values to vary (:mod:`lubdyn.sweep.spec`);
:func:`run_sweep` validates every variation, runs each as one task (in a local
cluster by default, or on an existing one such as a SLURM cluster) and writes the
tidy results table ``results.csv`` / ``results.parquet``. Started again, a sweep
skips the finished runs and continues the others from their checkpoints. The
command line is ``lubdyn sweep SWEEP.toml``; see ``docs/sweeps.md``.
"""

from .engine import RESULT_COLUMNS, execute_run, prepare_sweep
from .run import results_table, run_sweep
from .spec import (
    SweepError,
    SweepSpec,
    Variation,
    apply_override,
    load_sweep,
    parse_key,
    plan_sweep,
    run_id,
)

__all__ = [
    "RESULT_COLUMNS",
    "SweepError",
    "SweepSpec",
    "Variation",
    "apply_override",
    "execute_run",
    "load_sweep",
    "parse_key",
    "plan_sweep",
    "prepare_sweep",
    "results_table",
    "run_id",
    "run_sweep",
]

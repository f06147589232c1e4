"""Input/output: crash-safe files, sample tables, trajectories, checkpoints, plots.

The writers a :meth:`Simulation.run <lubdyn.simulation.Simulation.run>` user
attaches as callbacks (and :func:`lubdyn.runner.run_scene` uses):
:class:`TableWriter` (``observables.csv`` and ``.parquet``), :class:`FrameWriter`
(GSD trajectory), :class:`CheckpointWriter` (``checkpoint.npz``, continued with
:func:`restore_simulation`) and :class:`SummaryWriter` (``summary.json``); see
:mod:`lubdyn.io.writers` for an example.

Every writer in this package replaces or extends its file so that a crash
leaves a readable result, and every file that grows during a run can be cut
back to the step of the last checkpoint when the run is resumed:

>>> from lubdyn.io import SampleTable, TrajectoryWriter, load_state  # doctest: +SKIP
>>> state, extra, meta = load_state("run/checkpoint.npz")             # doctest: +SKIP
>>> SampleTable("run/samples.csv", columns).truncate_after(state.step)  # doctest: +SKIP
>>> TrajectoryWriter.truncate_after("run/traj.gsd", state.step)      # doctest: +SKIP
"""

from .atomic import (
    atomic_output,
    atomic_path,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    to_jsonable,
)
from .checkpoint import (
    CheckpointError,
    load_checkpoint,
    load_state,
    save_checkpoint,
    save_state,
    save_state_arrays,
    state_from_arrays,
)
from .sim_checkpoint import CheckpointWriter, restore_simulation, simulation_checkpoint
from .summary import SUMMARY_COLUMNS, SummaryWriter, simulation_summary, steady_window
from .table import SampleTable, export_parquet, read_table, truncate_table
from .trajectory import TrajectoryWriter, read_frames, truncate_trajectory
from .writers import FrameWriter, TableWriter

__all__ = [
    "CheckpointError",
    "CheckpointWriter",
    "FrameWriter",
    "SUMMARY_COLUMNS",
    "SampleTable",
    "SummaryWriter",
    "TableWriter",
    "TrajectoryWriter",
    "atomic_output",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "export_parquet",
    "load_checkpoint",
    "load_state",
    "plot_observables",
    "plot_velocity_profile",
    "read_frames",
    "read_table",
    "restore_simulation",
    "save_checkpoint",
    "save_state",
    "save_state_arrays",
    "simulation_checkpoint",
    "simulation_summary",
    "state_from_arrays",
    "steady_window",
    "to_jsonable",
    "truncate_table",
    "truncate_trajectory",
]

_LAZY = {"plot_observables", "plot_velocity_profile"}


def __getattr__(name):
    # matplotlib is imported only when a plot is requested.
    if name in _LAZY:
        from . import plots

        return getattr(plots, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

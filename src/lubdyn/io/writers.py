"""Writers a :meth:`Simulation.run <lubdyn.simulation.Simulation.run>` user attaches:
the sample table (CSV, Parquet at the end) and the GSD trajectory.

Each writer is a callback (``every``, ``__call__(sim)``, ``close(sim)``; see
:class:`lubdyn.simulation.Callback`) and a context manager that closes itself::

    from lubdyn.io import CheckpointWriter, FrameWriter, SummaryWriter, TableWriter
    from lubdyn.scene import build_simulation

    sim = build_simulation("examples/quickstart.toml")
    with TableWriter("out/observables.csv", sim, every=1000,
                     parquet="out/observables.parquet") as table, \\
            FrameWriter("out/trajectory.gsd", sim, every=500) as frames, \\
            SummaryWriter("out/summary.json", sim) as summary:
        checkpoints = CheckpointWriter("out/checkpoint.npz", every=5000, table=table)
        sim.run(steps=20000, callbacks=[table, frames, checkpoints])

:func:`lubdyn.runner.run_scene` writes its outputs with exactly these writers. The
values written are the simulation's, in reduced units (lengths in particle radii
a, times in the scene's time unit). A system error while writing (disk full,
read-only file system, ...) raises :class:`~lubdyn.errors.OutputError` naming the
output.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import OutputError
from .atomic import atomic_write_text
from .table import SampleTable, export_parquet
from .trajectory import TrajectoryWriter, truncate_trajectory

__all__ = ["FrameWriter", "TableWriter"]


class _Closing:
    """Context-manager support: ``with Writer(path, sim) as w:`` closes ``w``."""

    sim = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close(self.sim)


class TableWriter(_Closing):
    """Callback: the simulation's sample rows appended to a CSV table.

    One row per sample (the columns of ``sim.buffer``: ``step``, ``time``,
    ``strain`` and the observables' columns), floats with 17 significant digits;
    every flush appends the rows sampled since the last one with one ``write`` and
    ``fsync`` (see :class:`~lubdyn.io.SampleTable`), so a crash loses at most the
    rows since the last flush. ``close()`` flushes and writes the Parquet copy.

    Parameters
    ----------
    path : the CSV file (created with the header, or replaced)
    sim : the simulation whose samples are written
    every : flush interval [steps] (0: only on :meth:`flush` and :meth:`close`)
    parquet : path of a Parquet copy written by :meth:`close` (None: no copy)
    resume_step : continue an existing table instead: rows after this step are cut
        off and the table must hold exactly the simulation's samples up to it
        (otherwise it is rewritten from ``sim.buffer``)

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from lubdyn.io import TableWriter, read_table
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> sim = build_simulation(example_scene("periodic", size=10.0, sample_every=1))
    >>> with TableWriter(out / "samples.csv", sim, every=2) as table:
    ...     _ = sim.run(steps=4, callbacks=[table])
    >>> read_table(out / "samples.csv")["step"].tolist()
    [1, 2, 3, 4]
    """

    reads_gaps = False

    def __init__(self, path: str | os.PathLike, sim, every: int = 0,
                 parquet: str | os.PathLike | None = None, resume_step: int | None = None):
        self.path = Path(path)
        self.sim = sim
        self.every = int(every)
        self.parquet = None if parquet is None else Path(parquet)
        #: number of sample rows of ``sim.buffer`` already in the file
        self.flushed = 0
        cols = sim.buffer.columns
        with self._guard():
            self.table = SampleTable(self.path, cols)
            if resume_step is not None:
                kept = self.table.truncate_after(resume_step)
                if kept != sim.buffer.n:  # lost or gained rows: rewrite it from memory
                    atomic_write_text(self.path, "")
                    self.table = SampleTable(self.path, cols)
                    self.flushed = 0
                    self.flush(sim)
                self.flushed = sim.buffer.n

    def _guard(self):
        return _os_errors(self.path, "samples")

    def flush(self, sim=None) -> None:
        """Append the rows sampled since the last flush."""
        buf = (sim or self.sim).buffer
        if buf.n > self.flushed:
            with self._guard():
                self.table.append(buf.frame(self.flushed))
            self.flushed = buf.n

    def __call__(self, sim) -> None:
        if self.every > 0:
            self.flush(sim)

    def write_parquet(self) -> bool:
        """Write the Parquet copy of the table (True if written; False without a
        ``parquet`` path or without pyarrow)."""
        if self.parquet is None:
            return False
        return export_parquet(self.path, self.parquet)

    def close(self, sim=None) -> None:
        """Flush, then write the Parquet copy."""
        self.flush(sim)
        self.write_parquet()


class FrameWriter(_Closing):
    """Callback: GSD trajectory frames (HOOMD schema, readable by OVITO and
    :func:`~lubdyn.io.read_frames`) every ``every`` steps.

    A fresh file gets the current state as its first frame when the writer is made;
    ``append=True`` continues an existing file (after
    :func:`~lubdyn.io.truncate_trajectory` when a run is resumed). Positions are
    stored in the box-centred HOOMD convention [length], diameters ``2 a``.

    Parameters
    ----------
    path : the GSD file
    sim : the simulation (its box and radii go into every frame)
    every : interval [steps]
    append : continue the file instead of replacing it
    resume_step : with ``append``: first cut the file back to this step

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from lubdyn.io import FrameWriter, read_frames
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> sim = build_simulation(example_scene("periodic", size=10.0))
    >>> with FrameWriter(out / "traj.gsd", sim, every=2) as frames:
    ...     _ = sim.run(steps=4, callbacks=[frames])
    >>> [step for step, _, _ in read_frames(out / "traj.gsd")]
    [0, 2, 4]
    """

    reads_gaps = False

    def __init__(self, path: str | os.PathLike, sim, every: int, append: bool = False,
                 resume_step: int | None = None):
        self.path = Path(path)
        self.sim = sim
        self.every = int(every)
        with _os_errors(self.path, "trajectory"):
            if append and resume_step is not None and self.path.exists():
                truncate_trajectory(self.path, resume_step)
            self.writer = TrajectoryWriter(self.path, sim.state.box, sim.state.radii,
                                           mode="a" if append else "w")
            if not append:
                self.writer.write(sim.state)

    def __call__(self, sim) -> None:
        with _os_errors(self.path, "trajectory"):
            self.writer.write(sim.state)

    def close(self, sim=None) -> None:
        """Close the file (every frame written is complete)."""
        self.writer.close()


class _os_errors:
    """Context manager: an OSError inside becomes an OutputError naming ``what``."""

    def __init__(self, path: Path, what: str):
        self.path, self.what = path, what

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if kind is not None and issubclass(kind, OSError):
            raise OutputError.from_os_error(exc, self.path, self.what) from None
        return False

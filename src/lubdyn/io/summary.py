"""The summary of a run: ``summary.json``, the steady-state means and what was run.

:func:`simulation_summary` describes a simulation: its size and progress (``N``,
``steps``, ``time`` [time], ``strain``, ``dt`` [time]), its cost (wall and CPU time
[s], ms per step, Gauss-Seidel passes per step), the versions it ran with, the
steady-state means of the sample columns with blocking error bars
(:func:`lubdyn.analysis.steady.steady_state`) and which stress over which rate each
viscosity column is (``lubdyn.analysis.viscosity.DEFINITIONS``).
:class:`SummaryWriter` writes it (atomically) as a callback's ``close`` or on
:meth:`SummaryWriter.write`. A summary that cannot be written leaves no older
``summary.json`` behind, so that no file claims a state the run is not in.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import InstabilityError, OutputError
from .atomic import atomic_write_json

__all__ = ["SUMMARY_COLUMNS", "SummaryWriter", "simulation_summary", "steady_window"]

#: sample columns averaged over the steady state in summary.json
SUMMARY_COLUMNS = ("eta_r", "N1", "N2", "eta_r_in", "N1_in", "N2_in", "eta_r_wall",
                   "shear_rate_eff", "slip", "n_pass", "passes_spent", "n_neigh", "min_gap",
                   # stress control (observable stress_control)
                   "shear_rate_in", "shear_stress_measured", "wall_velocity_bottom",
                   "wall_velocity_top")


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _numba_version() -> str:
    try:
        import numba

        return numba.__version__
    except Exception:  # pragma: no cover
        return "unknown"


def steady_window(sim, columns: Iterable[str] = SUMMARY_COLUMNS, fraction: float = 0.5,
                  min_strain: float | None = None):
    """``(SteadyState, columns)`` of the simulation's samples so far: the window is
    decided from the data; ``min_strain`` / ``fraction`` only bound how early it may
    start (see :func:`lubdyn.analysis.steady.steady_state`). ``columns`` are those of
    the given ones the samples have (and ``eta_r_wall_eff``, derived).

    Examples
    --------
    >>> from lubdyn.io import steady_window
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> sim = build_simulation(example_scene("walls", sample_every=1))
    >>> _ = sim.run(steps=3)
    >>> found, cols = steady_window(sim)
    >>> "n_pass" in cols
    True
    """
    from ..analysis.steady import steady_state
    from ..analysis.viscosity import with_rate_columns

    df = with_rate_columns(sim.samples, sim.shear_rate)
    cols = [c for c in (*columns, "eta_r_wall_eff") if c in df.columns]
    return steady_state(df, cols, min_strain=min_strain, fraction=fraction), cols


def simulation_summary(sim, status: str = "completed", error: str | None = None,
                       steady=None, columns: Iterable[str] = SUMMARY_COLUMNS) -> dict:
    """The summary of ``sim`` (see the module docstring) with the given ``status``
    (``"completed"``, ``"interrupted"``, ``"unstable"``, ...) and ``error`` text.

    ``steady`` is a :func:`steady_window` result (computed here with its defaults
    when None).

    Examples
    --------
    >>> from lubdyn.io import simulation_summary
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> sim = build_simulation(example_scene("walls", sample_every=1))
    >>> _ = sim.run(steps=3)
    >>> s = simulation_summary(sim)
    >>> s["status"], s["steps"], s["N"] == sim.state.n
    ('completed', 3, True)
    """
    from ..analysis.viscosity import DEFINITIONS

    found, cols = steady if steady is not None else steady_window(sim, columns)
    means, window = found.to_summary(cols)
    st = sim.state
    s = {
        "status": status,
        "lubdyn_version": __version__,
        "numba_version": _numba_version(),
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "N": int(st.n),
        "steps": int(st.step),
        "time": float(st.time),
        "strain": float(sim.strain),
        "dt": float(sim.integrator.dt),
        "wall_time_s": float(sim.wall_time),
        # CPU time of this process (one core's work, robust to other load)
        "cpu_time_s": float(sim.cpu_time),
        "ms_per_step": sim.ms_per_step,
        "passes_per_step": (sim.passes_spent / st.step) if st.step else math.nan,
        # iterated semi-implicit step: Gauss-Seidel iterations per step (this process)
        "gs_iterations_per_step": (sim.integrator.iterations_done / sim.steps_run
                                   if sim.steps_run and
                                   hasattr(sim.integrator, "iterations_done")
                                   else None),
        # steps whose iterate needed plain passes to keep a gap above the floor, and
        # gap-limiter projections that ended without a certificate (this process)
        "gap_resolved_steps": getattr(sim.integrator, "gap_resolved", None),
        "uncertified_projections": getattr(sim.integrator, "uncertified", None),
        "steady": means,
        "steady_window": window,
        # which stress over which rate (README "Reading the outputs")
        "viscosities": {"shear_rate_in": float(sim.shear_rate),
                        **{c: DEFINITIONS[c] for c in cols if c in DEFINITIONS}},
        "finished": _now(),
    }
    if error:
        s["error"] = error
    prof = sim.results().get("velocity_profile")
    if prof is not None:
        s["velocity_profile"] = {k: np.asarray(v).tolist() for k, v in prof.items()}
    return s


class SummaryWriter:
    """Callback that writes ``summary.json`` when the run ends (``close()``, or the
    end of a ``with`` block), or whenever ``write()`` is called.

    In a ``with`` block the status is ``"completed"``, ``"unstable"`` after an
    :class:`~lubdyn.errors.InstabilityError`, ``"interrupted"`` after Ctrl-C and
    ``"failed"`` after any other error (the error is not swallowed).

    Parameters
    ----------
    path : the summary file
    sim : the simulation summarised
    columns : sample columns averaged over the steady state
    fraction, min_strain : bounds of the steady window (see :func:`steady_window`)
    extra : further fields written into the summary (e.g. the scene)

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from lubdyn.io import SummaryWriter
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> sim = build_simulation(example_scene("walls", sample_every=1))
    >>> with SummaryWriter(out / "summary.json", sim):
    ...     _ = sim.run(steps=3)
    >>> json.loads((out / "summary.json").read_text())["steps"]
    3
    """

    every = 0  # not called during the run
    reads_gaps = False

    def __init__(self, path: str | os.PathLike, sim, columns: Iterable[str] = SUMMARY_COLUMNS,
                 fraction: float = 0.5, min_strain: float | None = None,
                 extra: Mapping | None = None):
        self.path = Path(path)
        self.sim = sim
        self.columns = tuple(columns)
        self.fraction = fraction
        self.min_strain = min_strain
        self.extra = dict(extra or {})
        self.started = _now()

    def steady_window(self):
        """:func:`steady_window` of the simulation with this writer's bounds."""
        return steady_window(self.sim, self.columns, self.fraction, self.min_strain)

    def summary(self, status: str = "completed", error: str | None = None) -> dict:
        """The summary dict (not written): :func:`simulation_summary`, the start time
        and ``extra``."""
        s = simulation_summary(self.sim, status, error, steady=self.steady_window())
        s["started"] = self.started
        s.update(self.extra)
        return s

    def write(self, summary: dict | str = "completed", outputs: Iterable[str] | None = None,
              missing: Mapping[str, str] | None = None) -> dict:
        """Write ``summary`` (a dict, or a status for :meth:`summary`) and return it.

        ``outputs``: the file names to list as present (default: the files in the
        summary's folder); ``missing``: output name -> why it is missing (listed as
        ``missing_outputs`` and left out of ``outputs``). If the file cannot be
        written, an older one is removed and ``summary.json`` is named missing."""
        s = self.summary(summary) if isinstance(summary, str) else summary
        missing = dict(missing or {})
        name = self.path.name
        present = set(outputs) if outputs is not None else \
            {p.name for p in self.path.parent.iterdir()}
        present.add(name)
        s["outputs"] = sorted(present - set(missing))
        if missing:
            s["missing_outputs"] = dict(sorted(missing.items()))
        try:
            atomic_write_json(self.path, s)
        except OSError as exc:
            err = OutputError.from_os_error(exc, self.path, "summary")
            missing[name] = str(err)
            s["outputs"] = sorted(set(s["outputs"]) - {name})
            s["missing_outputs"] = dict(sorted(missing.items()))
            try:
                self.path.unlink()
            except OSError:
                pass
        self.missing = missing
        return s

    def __call__(self, sim) -> None:
        """Nothing during the run (the summary is written at the end)."""

    def close(self, sim=None, status: str = "completed") -> None:
        """Write the summary with ``status``."""
        self.write(status)

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            status = "completed"
        elif issubclass(kind, InstabilityError):
            status = "unstable"
        elif issubclass(kind, KeyboardInterrupt):
            status = "interrupted"
        else:
            status = "failed"
        self.write(self.summary(status, None if exc is None else str(exc)))

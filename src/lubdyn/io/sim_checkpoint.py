"""Checkpoints of a whole simulation: everything needed to continue it bit for bit.

A simulation checkpoint is a :func:`~lubdyn.io.checkpoint.save_checkpoint` archive
holding

* the state (positions [length], velocities [length/time], angular velocities
  [1/time], radii, step, time, Lees-Edwards offset [length]);
* the integrator's and every observable's ``state_dict()`` (nested dicts are
  flattened: arrays become archive members, everything else JSON metadata); the
  semi-implicit integrator's holds its resolved solver settings (``solver``: the
  acceleration, iteration cap, ... it chose), with which a resumed run continues;
* the sample buffer (all sample rows so far);
* the positions at which the neighbour list was last built (the list fixes the
  order of the pairwise passes, so a continued run must start from the same list).

:func:`simulation_checkpoint` gathers these from a simulation,
:func:`restore_simulation` puts them back into a freshly built one, and
:class:`CheckpointWriter` is the callback that writes them every ``every`` steps.
This module reads simulations only through their public attributes; it builds
nothing and computes no physics.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import OutputError
from ..legacy_names import COLUMNS as _RENAMED
from .checkpoint import save_checkpoint, save_state_arrays

__all__ = ["CHECKPOINT_FORMAT", "CheckpointWriter", "SolverSettingsWarning",
           "restore_simulation", "simulation_checkpoint"]

#: version of the layout below (``meta["format"]``)
CHECKPOINT_FORMAT = 1


class SolverSettingsWarning(UserWarning):
    """A checkpoint records no solver settings (written by an earlier version): the
    run continues with the plain iteration where its scene leaves the acceleration
    automatic (:mod:`lubdyn.integrators.solver_settings`)."""


def _flatten(d: dict, prefix: str, arrays: dict, meta: dict) -> None:
    """Split a nested state dict into npz arrays (ndarrays) and JSON meta (the rest)."""
    for k, v in d.items():
        key = f"{prefix}.{k}"
        if isinstance(v, dict):
            meta.setdefault("__dicts__", []).append(key)
            _flatten(v, key, arrays, meta)
        elif isinstance(v, np.ndarray):
            arrays[key] = v
        else:
            meta[key] = v.item() if isinstance(v, np.generic) else v


def _unflatten(prefix: str, arrays: dict, meta: dict) -> dict:
    """The nested dict :func:`_flatten` split under ``prefix``."""
    out: dict = {}
    items = [(k, v) for k, v in arrays.items() if k.startswith(prefix + ".")]
    items += [(k, v) for k, v in meta.get("values", {}).items() if k.startswith(prefix + ".")]
    for k in meta.get("dicts", []):
        if k.startswith(prefix + "."):
            node = out
            for part in k[len(prefix) + 1:].split("."):
                node = node.setdefault(part, {})
    for k, v in items:
        parts = k[len(prefix) + 1:].split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = v
    return out


def _neighbour_reference(sim):
    """``(positions, le_offset)`` at which the neighbour list was last built, or None.

    The list (which pairs, in which order) shapes the pairwise passes, so a resumed
    run must start from the same list as the uninterrupted run, not from one built
    afresh at the checkpoint."""
    nb = getattr(sim.model, "neighbours", None)
    ref = getattr(nb, "_ref_pos", None)
    if not isinstance(ref, np.ndarray) or ref.shape != sim.state.positions.shape:
        return None
    return np.ascontiguousarray(ref), float(getattr(nb, "_ref_offset", 0.0))


def _restore_neighbour_list(sim, arrays: dict, meta: dict) -> None:
    """Rebuild the neighbour list at the reference positions saved in a checkpoint."""
    ref = arrays.get("neighbours.ref_pos")
    nb = getattr(sim.model, "neighbours", None)
    if ref is None or nb is None or not hasattr(nb, "build") or \
            ref.shape != sim.state.positions.shape or not sim.model.has_pairs:
        return
    at = sim.state.copy()
    at.positions = np.array(ref, dtype=float)
    at.le_offset = float(meta.get("neighbours_ref_offset", 0.0))
    saved = meta.get("neighbours_state", {})
    if "skin" in saved and hasattr(nb, "load_state_dict"):
        nb.load_state_dict({"skin": saved["skin"]})  # the skin the list was built with
    nb.build(at)
    if saved and hasattr(nb, "load_state_dict"):
        nb.load_state_dict(saved)


def simulation_checkpoint(sim, meta: dict | None = None) -> tuple[dict, dict]:
    """``(arrays, meta)`` of a checkpoint of ``sim`` (see the module docstring).

    ``meta`` holds the format, the lubdyn version, the step, the sample columns,
    the Gauss-Seidel passes spent, the run's wall and CPU time [s] and step count
    (overridden by the entries of the ``meta`` argument, e.g. a runner's totals over
    several sessions), and the flattened non-array state.

    Examples
    --------
    >>> from lubdyn.io import simulation_checkpoint
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> sim = build_simulation(example_scene("periodic", size=10.0, steps=2))
    >>> arrays, meta = simulation_checkpoint(sim)
    >>> meta["step"], arrays["state_positions"].shape == sim.state.positions.shape
    (0, True)
    """
    arrays = save_state_arrays(sim.state)
    values: dict = {}
    _flatten(sim.integrator.state_dict(), "integrator", arrays, values)
    _flatten(sim.model.state_dict(), "model", arrays, values)  # contact history
    ctl = _stress_control(sim)
    _flatten(ctl.state_dict() if ctl is not None else {}, "stress_control", arrays, values)
    for k, ob in enumerate(sim.observables):
        _flatten(ob.state_dict(), f"observable{k}", arrays, values)
    buf = sim.buffer.state_dict()
    arrays["samples"] = np.ascontiguousarray(buf["data"])
    nb_ref = _neighbour_reference(sim)
    if nb_ref is not None:
        arrays["neighbours.ref_pos"] = nb_ref[0]
    dicts = values.pop("__dicts__", [])
    out = {
        "format": CHECKPOINT_FORMAT,
        "lubdyn_version": __version__,
        "step": int(sim.state.step),
        "sample_columns": list(buf["columns"]),
        "samples_flushed": int(sim.buffer.n),
        "wall_time_s": float(sim.wall_time),
        "cpu_time_s": float(sim.cpu_time),
        "steps_run": int(sim.steps_run),
        "passes_spent": int(sim.passes_spent),
        "values": values,
        "dicts": dicts,
        "observables": [type(ob).__name__ for ob in sim.observables],
    }
    out.update(meta or {})
    if nb_ref is not None:
        out["neighbours_ref_offset"] = nb_ref[1]
        nb = sim.model.neighbours
        if hasattr(nb, "state_dict"):
            out["neighbours_state"] = nb.state_dict()
    return arrays, out


def restore_simulation(sim, arrays: dict, meta: dict) -> None:
    """Put a checkpoint's integrator, observable, sample and neighbour-list state into
    ``sim``, a simulation built from the same scene and the checkpoint's state
    (``state_from_arrays(arrays)``).

    ``sim`` is set up first and then continues with the checkpoint's resolved solver
    settings (:mod:`lubdyn.integrators.solver_settings`). A checkpoint that records
    none (an earlier version's) continues with the plain iteration where the scene
    leaves the acceleration automatic, and with what the scene names; where that
    differs from this version's automatic choice (Anderson with contact laws), a
    :class:`SolverSettingsWarning` says so and how to choose.

    Raises
    ------
    ValueError
        The checkpoint's sample columns differ from the simulation's.
    lubdyn.integrators.solver_settings.SolverMismatchError
        The scene names a solver setting that differs from the checkpoint's.

    Examples
    --------
    >>> from lubdyn.io import restore_simulation, simulation_checkpoint, state_from_arrays
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> scene = example_scene("periodic", size=10.0, steps=2)
    >>> arrays, meta = simulation_checkpoint(build_simulation(scene))
    >>> sim = build_simulation(scene, state=state_from_arrays(arrays))
    >>> restore_simulation(sim, arrays, meta)
    >>> sim.state.step
    0
    """
    # a checkpoint written before the "sweep" -> "pass" rename names n_sweep, ...
    if [_RENAMED.get(c, c) for c in meta["sample_columns"]] != list(sim.buffer.columns):
        raise ValueError("the checkpoint's sample columns differ from the simulation's")
    sim.setup()  # first: the loaded settings override setup's automatic choices
    integ = _unflatten("integrator", arrays, meta)
    legacy = hasattr(sim.integrator, "solver_settings") and "solver" not in integ
    chosen = sim.integrator.solver_settings() if legacy else None  # the automatic ones
    sim.integrator.load_state_dict(integ)
    if legacy and sim.integrator.solver_settings() != chosen:
        _warn_legacy(sim.integrator.solver_settings(), chosen)
    sim.model.load_state_dict(_unflatten("model", arrays, meta))
    ctl = _stress_control(sim)
    if ctl is not None:
        ctl.load_state_dict(_unflatten("stress_control", arrays, meta))
    for k, ob in enumerate(sim.observables):
        ob.load_state_dict(_unflatten(f"observable{k}", arrays, meta))
    sim.buffer.load_state_dict({"data": arrays["samples"], "columns": sim.buffer.columns})
    _restore_neighbour_list(sim, arrays, meta)
    sim.passes_spent = int(meta.get("passes_spent", meta.get("sweeps_spent", 0)))


def _warn_legacy(now: dict, chosen: dict) -> None:
    """The :class:`SolverSettingsWarning` of a checkpoint without solver settings that
    continues with another solver than this version's automatic choice."""
    changed = ", ".join(f"{k} = {json.dumps(v)}" for k, v in now.items() if chosen[k] != v)
    auto = ", ".join(f"{k} = {json.dumps(v)}" for k, v in chosen.items() if now[k] != v)
    kept = ", ".join(f"{k} = {json.dumps(v)}" for k, v in now.items()
                     if chosen[k] == v and k != "control")
    warnings.warn(SolverSettingsWarning(
        "the checkpoint records no solver settings (written by an earlier version of "
        f"lubdyn); the run continues with {changed}, the plain iteration that was the "
        f"default before Anderson acceleration (this version would choose {auto}), and "
        f"with {kept} as resolved now. A run started by a version with Anderson as its "
        f"default but before the settings were recorded used {auto}: name it in "
        "[integrator] and the run resumes with it."), stacklevel=3)


class CheckpointWriter:
    """Callback: a checkpoint of the simulation every ``every`` steps (and on
    ``write()``), replacing the previous one atomically (``<path>.prev`` keeps the
    one before).

    A system error (disk full, read-only file system) raises
    :class:`~lubdyn.errors.OutputError` naming the checkpoint; the previous
    checkpoint is kept.

    Parameters
    ----------
    path : the checkpoint file (``checkpoint.npz``)
    every : interval [steps]; 0: only when :meth:`write` is called
    table : a :class:`~lubdyn.io.TableWriter` flushed first, so that the sample
        table on disk ends at the checkpoint's step
    meta : optional ``f(sim) -> dict`` of further metadata (overrides the defaults
        of :func:`simulation_checkpoint`)

    Examples
    --------
    >>> from lubdyn.io import CheckpointWriter, load_checkpoint
    >>> from lubdyn.scene import build_simulation
    >>> from lubdyn.testing import example_scene
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> sim = build_simulation(example_scene("periodic", size=10.0, steps=2))
    >>> _ = sim.run(steps=2, callbacks=[CheckpointWriter(out / "checkpoint.npz", every=2)])
    >>> load_checkpoint(out / "checkpoint.npz")[1]["step"]
    2
    """

    reads_gaps = False

    def __init__(self, path: str | os.PathLike, every: int = 0, table=None,
                 meta: Callable | None = None):
        self.path = Path(path)
        self.every = int(every)
        self.table = table
        self.meta = meta
        #: step of the last checkpoint written (None before the first)
        self.step: int | None = None

    def write(self, sim) -> None:
        """Write a checkpoint of ``sim`` now."""
        if self.table is not None:
            self.table.flush(sim)
        extra = dict(self.meta(sim)) if self.meta is not None else {}
        if self.table is not None:
            extra.setdefault("samples_flushed", int(self.table.flushed))
        arrays, meta = simulation_checkpoint(sim, extra)
        try:
            save_checkpoint(self.path, arrays, meta)
        except OSError as exc:
            raise OutputError.from_os_error(exc, self.path, "checkpoint") from None
        self.step = int(sim.state.step)

    def __call__(self, sim) -> None:
        if self.every > 0:
            self.write(sim)

    def close(self, sim) -> None:
        """Nothing to release (each checkpoint is complete when written)."""


def _stress_control(sim):
    """The controller of a stress-controlled boundary (its ``control`` with a state),
    or None under rate control."""
    ctl = getattr(getattr(sim, "boundary", None), "control", None)
    return ctl if hasattr(ctl, "state_dict") else None

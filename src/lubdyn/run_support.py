"""Pieces of :mod:`lubdyn.runner`: flattening nested state for checkpoints, the
neighbour-list reference, and the callbacks a run installs (progress bar, trajectory
frames, periodic checkpoints, the stop check at every step boundary).

Every callback that writes a file turns a system error (:class:`OSError`: disk full,
read-only file system, ...) into an :class:`~lubdyn.errors.OutputError` that names
the output, so that the runner can stop cleanly and say what is missing.
"""

from __future__ import annotations

import datetime as _dt
import math
import sys
from pathlib import Path

import numpy as np

from .errors import OutputError
from .io import TrajectoryWriter
from .simulation import Callback


class _Stop(Exception):
    """Raised by the stop check at a step boundary."""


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


def _scene_key(resolved: dict) -> str:
    """Hash of the parts of a scene that determine the trajectory (not run/output):
    the one scene key of :func:`lubdyn.batch.keys.scene_key`."""
    from .batch.keys import scene_key

    return scene_key(resolved)


def _numba_version() -> str:
    try:
        import numba

        return numba.__version__
    except Exception:  # pragma: no cover
        return "unknown"


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _last(sim, column: str) -> float:
    buf = sim.buffer
    idx = buf._index.get(column)
    if idx is None or buf.n == 0:
        return math.nan
    col = buf._data[idx, : buf.n]
    ok = np.isfinite(col)
    return float(col[ok][-1]) if ok.any() else math.nan


def _neighbour_reference(sim):
    """``(positions, le_offset)`` at which the neighbour list was last built, or None.

    The list (which pairs, in which order) shapes the pairwise sweeps, so a resumed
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


# ---------------------------------------------------------------------------- callbacks


class _Progress(Callback):
    """tqdm bar on stderr, updated about every 1 % of the run."""

    reads_gaps = False

    def __init__(self, start: int, target: int, enabled: bool, name: str):
        self.every = max(1, (target - start) // 100)
        self.bar = None
        self.shown = start
        if enabled and target > start:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=target, initial=start, unit="step", file=sys.stderr,
                            desc=name, dynamic_ncols=True, smoothing=0.1)

    def __call__(self, sim) -> None:
        if self.bar is None:
            return
        step = sim.state.step
        self.bar.update(step - self.shown)
        self.shown = step
        self.bar.set_postfix(ordered_dict={
            "strain": f"{sim.strain:.4g}", "eta_r": f"{_last(sim, 'eta_r'):.4g}",
            "nsweep": sim.last_info.n_sweep if sim.last_info else 0}, refresh=False)

    def close(self, sim) -> None:
        if self.bar is not None:
            self(sim)
            self.bar.close()
            self.bar = None


class _Trajectory(Callback):
    """A frame every ``every`` steps (and the initial one for a fresh run)."""

    reads_gaps = False

    def __init__(self, path: Path, every: int, sim, append: bool):
        self.every = every
        self.path = path
        try:
            self.writer = TrajectoryWriter(path, sim.state.box, sim.state.radii,
                                           mode="a" if append else "w")
            if not append:
                self.writer.write(sim.state)
        except OSError as exc:
            raise OutputError.from_os_error(exc, path, "trajectory") from None

    def __call__(self, sim) -> None:
        try:
            self.writer.write(sim.state)
        except OSError as exc:
            raise OutputError.from_os_error(exc, self.path, "trajectory") from None

    def close(self, sim) -> None:
        self.writer.close()


class _Checkpoint(Callback):
    reads_gaps = False

    def __init__(self, run, every: int):
        self.run = run
        self.every = every

    def __call__(self, sim) -> None:
        self.run.checkpoint()


class _StopCheck(Callback):
    """Stops the run at the next step boundary (state consistent) once a stop signal
    arrived (see :class:`lubdyn.signals.StopSignals`) or ``should_stop()`` is true."""

    every = 1
    reads_gaps = False

    def __init__(self, signals, should_stop=None):
        self.signals = signals
        self.should_stop = should_stop
        self.by_request = False

    def __call__(self, sim) -> None:
        if self.signals.requested:
            raise _Stop()
        if self.should_stop is not None and self.should_stop():
            self.by_request = True
            raise _Stop()

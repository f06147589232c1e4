"""Pieces of :mod:`lubdyn.runner`: the scene key of a checkpoint, and the callbacks a
run installs besides the writers of :mod:`lubdyn.io` (the progress bar and the stop
check at every step boundary).

The helpers that flatten nested state for checkpoints and save and restore the
neighbour list live in :mod:`lubdyn.io.sim_checkpoint`; their old names here stay
importable.
"""

from __future__ import annotations

import math
import sys
from itertools import combinations

import numpy as np

from .integrators.solver_settings import AUTOMATIC
from .io.sim_checkpoint import (  # noqa: F401 (the old names of these helpers)
    _flatten,
    _neighbour_reference,
    _restore_neighbour_list,
    _unflatten,
)
from .io.summary import _now, _numba_version  # noqa: F401
from .simulation import Callback


class _Stop(Exception):
    """Raised by the stop check at a step boundary."""


def _scene_key(resolved: dict) -> str:
    """Hash of the parts of a scene that determine the trajectory (not run/output):
    the one scene key of :func:`lubdyn.batch.keys.scene_key`."""
    from .batch.keys import scene_key

    return scene_key(resolved)


def _without(resolved: dict, names) -> dict:
    """``resolved`` without the ``[integrator]`` entries ``names``."""
    integ = resolved.get("integrator")
    if not isinstance(integ, dict) or not any(k in integ for k in names):
        return resolved
    return {**resolved, "integrator": {k: v for k, v in integ.items() if k not in names}}


def _solver_free_key(resolved: dict) -> str:
    """The scene key without the solver settings a scene may leave automatic
    (:data:`lubdyn.integrators.solver_settings.AUTOMATIC`): a checkpoint stores it
    beside its scene key, and resume compares it; the solver settings themselves are
    compared as the integrator resolved them (the checkpoint records those)."""
    return _scene_key(_without(resolved, AUTOMATIC))


def _legacy_key_match(stored: str, resolved: dict) -> tuple[str, ...] | None:
    """For a checkpoint without a solver-free key (written by an earlier version):
    the solver settings the scene names but the checkpoint's scene left automatic
    (possibly none), if the checkpoint's scene key is that of ``resolved`` without
    some of them; None if no such subset gives the stored key."""
    integ = resolved.get("integrator")
    named = [k for k in AUTOMATIC if isinstance(integ, dict) and k in integ]
    for r in range(len(named) + 1):
        for drop in combinations(named, r):
            if _scene_key(_without(resolved, drop)) == stored:
                return drop
    return None


def _checkpoint_matches(meta: dict, resolved: dict) -> bool:
    """Whether a checkpoint (its ``meta``) was written by the scene ``resolved``, up to
    the solver settings a scene may leave automatic: those are compared afterwards as
    the integrator resolved them (:mod:`lubdyn.integrators.solver_settings`). The
    scene key itself always matches (a tool that seeds a checkpoint for another
    scene, like the stress-flow study's chains, writes that scene's key); else the
    solver-free key decides; a checkpoint of an earlier version has only its scene
    key, which matches this scene without some of the solver settings it names."""
    if meta.get("scene_key") == _scene_key(resolved):
        return True
    if "solver_free_key" in meta:
        return meta["solver_free_key"] == _solver_free_key(resolved)
    return _legacy_key_match(meta.get("scene_key"), resolved) is not None


def _recorded_solver(meta: dict) -> dict | None:
    """The resolved solver settings a checkpoint's ``meta`` records
    (``integrator.solver.*``); None for a checkpoint of an earlier version."""
    pre = "integrator.solver."
    got = {k[len(pre):]: v for k, v in (meta.get("values") or {}).items()
           if k.startswith(pre)}
    return got or None


def _same_run(meta: dict, resolved: dict) -> tuple[str, object, object] | bool:
    """Whether the run that wrote the checkpoint ``meta`` is a run of ``resolved``,
    for a caller that does not resume it (the sweep planner: a finished run is not
    run again): :func:`_checkpoint_matches`, and where the scene keys differ, every
    solver setting the scene names must be the one the run recorded (a resume would
    refuse another one, :class:`~lubdyn.integrators.solver_settings.SolverMismatchError`).
    Returns True, False (another scene), or ``(name, named, recorded)`` for the first
    named setting that differs. A checkpoint without a record is trusted, as on resume.
    The named value is compared as written: ``acceleration = "anderson"`` where the
    integrator would fall back to the plain iteration counts as different."""
    if not _checkpoint_matches(meta, resolved):
        return False
    recorded = _recorded_solver(meta)
    integ = resolved.get("integrator")
    if meta.get("scene_key") == _scene_key(resolved) or not recorded or not isinstance(
            integ, dict):
        return True
    for name in AUTOMATIC:
        named = integ.get(name)
        if named is not None and name in recorded and named != recorded[name]:
            return name, named, recorded[name]
    return True


def _last(sim, column: str) -> float:
    buf = sim.buffer
    idx = buf._index.get(column)
    if idx is None or buf.n == 0:
        return math.nan
    col = buf._data[idx, : buf.n]
    ok = np.isfinite(col)
    return float(col[ok][-1]) if ok.any() else math.nan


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
            "passes": sim.last_info.n_sweep if sim.last_info else 0}, refresh=False)

    def close(self, sim) -> None:
        if self.bar is not None:
            self(sim)
            self.bar.close()
            self.bar = None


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

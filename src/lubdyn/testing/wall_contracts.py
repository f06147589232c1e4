"""Contracts of the one-body roles: wall resistances, wall forces and body forces
(see :mod:`lubdyn.testing.contracts`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..box import Box
from ..geometry import WallContacts
from ..interactions.base import (
    BODY_FORCE,
    WALL_FORCE,
    WALL_RESISTANCE,
    PairForces,
    WallResistances,
)
from ..state import State
from .conservation_contracts import _cluster
from .law_samples import (
    DEFAULT_WALL_RADII,
    _check_untouched,
    _close,
    _fail,
    _require_role,
    _state_snapshot,
)

# ----------------------------------------------------------------------------- walls


def _walls(h, a, wall) -> WallContacts:
    n = len(h)
    w = WallContacts()
    w.n = n
    w._p = np.arange(n, dtype=np.int64)
    w._w = np.asarray(wall, np.int64).copy()
    w._h = np.asarray(h, float).copy()
    w._nz = np.where(w._w == 0, 1.0, -1.0)
    w.a = np.asarray(a, float).copy()
    return w


def _wall_state(h, a, wall, lz=1000.0, rng=None) -> State:
    rng = np.random.default_rng(0) if rng is None else rng
    n = len(h)
    z = np.where(np.asarray(wall) == 0, a + h, lz - a - h)
    pos = np.stack([np.arange(n) * 10.0 % 900 + 5, np.full(n, 5.0), z], 1)
    vel = rng.normal(size=(n, 3))
    return State.from_arrays(pos, a, Box((1000.0, 1000.0, lz)), velocities=vel,
                             omegas=rng.normal(size=(n, 3)), rotation=True)


def _wall_call(law, role, walls, state, prefill=0.0):
    if role == WALL_RESISTANCE:
        out = WallResistances(np.full(walls.n, prefill), np.full(walls.n, prefill))
        law.add_wall_resistance(walls, state, out)
        return np.stack([out.normal, out.tangential])
    out = PairForces(np.full(walls.n, prefill), np.full(walls.n, prefill))
    law.add_wall_force(walls, state, out)
    return np.stack([out.force, out.stiffness])


def _wall_checks(law, role, gaps, wall_radii, seed) -> None:
    rng = np.random.default_rng(seed)
    reach = law.wall_reach()
    names = ("normal", "tangential") if role == WALL_RESISTANCE else ("force", "stiffness")
    if not reach > 0:
        _fail(law, "reach", f"wall_reach() = {reach!r}: no wall pair would be handed over.")
    for a in (DEFAULT_WALL_RADII if wall_radii is None else wall_radii):
        where = f"radius {a:g}"
        if gaps is None:
            x_in = np.geomspace(1e-5, min(reach, 10.0) * (1 - 1e-9), 20)
        else:
            x_in = np.asarray(gaps, float)
            x_in = x_in[(x_in > 0) & (x_in < reach)]
        n = x_in.size
        h = np.concatenate([x_in, x_in]) * a
        wall = np.repeat([0, 1], n)
        aa = np.full(2 * n, float(a))
        walls = _walls(h, aa, wall)
        state = _wall_state(h, aa, wall, rng=rng)
        snap = _state_snapshot(state)
        c = _wall_call(law, role, walls, state)
        _check_untouched(law, role, state, snap)
        if not np.all(np.isfinite(c)):
            _fail(law, "finite", f"{where}: non-finite values inside the wall reach.")
        if role == WALL_RESISTANCE:
            if np.any(c < 0):
                q, k = np.argwhere(c < 0)[0]
                _fail(law, "non-negative", f"{where}: {names[q]} = {c[q, k]:.6g} < 0 at "
                      f"gap {h[k] / a:.3g} a.")
            if not np.any(c > 0):
                _fail(law, "acts", f"{where}: every resistance is zero inside the reach.")
        if not np.all(_close(c[:, :n], c[:, n:], atol=1e-300)):
            _fail(law, "wall symmetry", f"{where}: bottom and top wall differ at equal gaps.")
        c1 = _wall_call(law, role, walls, state, prefill=1.0)
        if not np.all(_close(c1, c + 1.0, atol=1e-12)):
            _fail(law, "adds", f"{where}: values were assigned, not added.")
        if not law.velocity_dependent:
            still = State.from_arrays(state.positions, aa, state.box, rotation=True)
            if not np.all(_close(c, _wall_call(law, role, walls, still), atol=1e-300)):
                _fail(law, "velocity_dependent", f"{where}: values depend on the velocities "
                      "but the law does not declare velocity_dependent = True.")
        x_out = reach * np.array([1 + 1e-9, 1.001, 1.5, 3.0])
        wo = _walls(x_out * a, np.full(4, float(a)), [0, 1, 0, 1])
        co = _wall_call(law, role, wo, _wall_state(x_out * a, np.full(4, float(a)),
                                                   [0, 1, 0, 1]))
        if np.any(co != 0):
            _fail(law, "cut-off", f"{where}: nonzero beyond the wall reach {reach:g} a.")
        r_delta = getattr(law, "regularisation", None)
        if role == WALL_RESISTANCE and r_delta is not None:
            below = np.array([1.0, 0.999, 0.5, 0.1, 1e-3, 0.0, -0.5]) * float(r_delta) * a
            wb = _walls(below, np.full(below.size, float(a)), np.zeros(below.size))
            cb = _wall_call(law, role, wb, _wall_state(np.abs(below) + 1, np.full(
                below.size, float(a)), np.zeros(below.size)))
            if not np.all(_close(cb, cb[:, :1], rtol=1e-10, atol=1e-300)):
                _fail(law, "regularisation", f"{where}: not constant below the inner gap "
                      f"{float(r_delta):g} a.")
        if role == WALL_FORCE:
            xs = x_in[x_in > 1e-4]
            d = 1e-6 * xs * a
            hs = xs * a
            m = hs.size
            args = (np.full(m, float(a)), np.zeros(m))
            st = _wall_state(hs, *args)
            fp = _wall_call(law, role, _walls(hs + d, *args), st)[0]
            fm = _wall_call(law, role, _walls(hs - d, *args), st)[0]
            f0 = _wall_call(law, role, _walls(hs, *args), st)
            ok = (fp != 0) & (fm != 0) & (np.abs(f0[0]) > 1e-200)
            fd = -(fp - fm) / (2 * d)
            bad = ok & ~_close(f0[1], fd, rtol=1e-4, atol=1e-8 * np.abs(f0[0]) / a)
            if np.any(bad):
                k = int(np.argmax(bad))
                _fail(law, "stiffness", f"{where}: wall stiffness {f0[1, k]:.6g} but -df/dh "
                      f"= {fd[k]:.6g} at gap {xs[k]:.3g} a.")


def check_wall_resistance(law, gaps: Sequence[float] | None = None, radii=None,
                          seed: int = 0) -> None:
    """The ``wall_resistance`` contract (gaps in units of the particle radius)."""
    _require_role(law, WALL_RESISTANCE)
    _wall_checks(law, WALL_RESISTANCE, gaps, radii, seed)


def check_wall_force(law, gaps: Sequence[float] | None = None, radii=None,
                     seed: int = 0) -> None:
    """The ``wall_force`` contract (gaps in units of the particle radius)."""
    _require_role(law, WALL_FORCE)
    if law.wall_reach() <= 0:
        return  # wall role switched off by a parameter (e.g. walls = False)
    _wall_checks(law, WALL_FORCE, gaps, radii, seed)


# ----------------------------------------------------------------------------- body force


def check_body_force(law, seed: int = 0) -> None:
    """Body forces are finite and added to the per-particle array."""
    _require_role(law, BODY_FORCE)
    state = _cluster(seed=seed)
    snap = _state_snapshot(state)
    out = np.zeros((state.n, 3))
    law.add_body_force(state, out)
    _check_untouched(law, "body_force", state, snap)
    if not np.all(np.isfinite(out)):
        _fail(law, "finite", "non-finite body force.")
    out1 = np.ones((state.n, 3))
    law.add_body_force(state, out1)
    if not np.all(_close(out1, out + 1.0, atol=1e-12)):
        _fail(law, "adds", "the body force was assigned, not added.")



"""Samples the interaction contracts evaluate a law on: hand-built pairs and states,
and the helpers that call a law's kernels on them (:mod:`lubdyn.testing.contracts`).

Gaps are given in units of the pair's harmonic-mean radius
``a_e = 2 a_i a_j / (a_i + a_j)``; all quantities are in reduced units.
"""

from __future__ import annotations

import math

import numpy as np

from ..box import Box
from ..geometry import PairGeometry
from ..interactions.base import (
    PairForces,
    PairResistances,
    check_interaction,
)
from ..state import State

#: radius pairs (a_i, a_j) the pair checks use by default: equal, 2:1 and unequal
DEFAULT_RADII: tuple[tuple[float, float], ...] = ((1.0, 1.0), (1.0, 0.5), (0.6, 1.7))
#: wall radii used by default
DEFAULT_WALL_RADII: tuple[float, ...] = (1.0, 0.5, 2.0)
_COEFF = ("squeeze", "shear", "pump", "twist")
_BIG_BOX = 2000.0
_RTOL = 1e-12


def _fail(law, check: str, msg: str) -> None:
    raise AssertionError(f"{law.name}: {check}: {msg}")


def _close(a, b, rtol=_RTOL, atol=0.0) -> np.ndarray:
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    return np.abs(a - b) <= atol + rtol * np.maximum(np.abs(a), np.abs(b))


# ----------------------------------------------------------------------------- samples


class PairSample:
    """Hand-built pairs and a consistent state: pair k joins particle ``2k`` (i) and
    ``2k + 1`` (j), placed far from every other pair in a large periodic box.

    Attributes: ``geometry`` (:class:`~lubdyn.geometry.PairGeometry`), ``state``
    (:class:`~lubdyn.state.State`, rotation on), ``x`` (gaps in units of a_e).
    """

    def __init__(self, geometry: PairGeometry, state: State, x: np.ndarray):
        self.geometry = geometry
        self.state = state
        self.x = x

    @property
    def n(self) -> int:
        return self.geometry.n


def _geometry(i, j, r, e, s, ai, aj, shift) -> PairGeometry:
    n = len(i)
    g = PairGeometry()
    g.ensure(max(n, 1))
    g.n = n
    g._i[:n] = i
    g._j[:n] = j
    g._r[:n] = r
    g._e[:n] = e
    g._s[:n] = s
    g._ai[:n] = ai
    g._aj[:n] = aj
    g._shift[:n] = shift
    return g


def _unit_vectors(rng, n) -> np.ndarray:
    e = rng.normal(size=(n, 3))
    return e / np.linalg.norm(e, axis=1)[:, None]


def make_pair_sample(x, ai, aj, *, rng=None, velocity_scale: float = 1.0,
                     directions=None, velocities=None, omegas=None,
                     shift=None) -> PairSample:
    """Pairs with gaps ``s = x a_e`` and radii ``ai, aj`` (arrays of one length).

    Directions and velocities are random (``rng``) unless given; ``velocities`` /
    ``omegas`` are (2n, 3) arrays for the particles (2k, 2k+1) of pair k.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    x = np.atleast_1d(np.asarray(x, float))
    ai = np.broadcast_to(np.asarray(ai, float), x.shape).copy()
    aj = np.broadcast_to(np.asarray(aj, float), x.shape).copy()
    n = x.size
    ae = 2 * ai * aj / (ai + aj)
    s = x * ae
    r = ai + aj + s
    e = _unit_vectors(rng, n) if directions is None else np.asarray(directions, float)
    side = int(math.ceil(n ** (1 / 3))) or 1
    spacing = _BIG_BOX / (side + 1)
    k = np.arange(n)
    centres = spacing * (1 + np.stack([k % side, (k // side) % side, k // side ** 2], 1))
    pos = np.empty((2 * n, 3))
    pos[1::2] = centres
    pos[0::2] = centres + r[:, None] * e
    radii = np.empty(2 * n)
    radii[0::2] = ai
    radii[1::2] = aj
    vel = velocity_scale * rng.normal(size=(2 * n, 3)) if velocities is None else velocities
    om = velocity_scale * rng.normal(size=(2 * n, 3)) if omegas is None else omegas
    state = State.from_arrays(pos, radii, Box((_BIG_BOX,) * 3, periodic_z=True),
                              velocities=vel, omegas=om, rotation=True)
    sh = np.zeros(n) if shift is None else np.broadcast_to(np.asarray(shift, float), (n,))
    g = _geometry(2 * k, 2 * k + 1, r, e, s, ai, aj, sh)
    return PairSample(g, state, x)


def _swapped(sample: PairSample) -> PairGeometry:
    g = sample.geometry
    return _geometry(g.j.copy(), g.i.copy(), g.r.copy(), -g.e, g.s.copy(), g.aj.copy(),
                     g.ai.copy(), -g.shift)


def pair_coefficients(law, geometry: PairGeometry, state: State, prefill: float = 0.0
                      ) -> np.ndarray:
    """(4, n) array of the law's squeeze, shear, pump and twist for these pairs."""
    out = PairResistances(*(np.full(geometry.n, prefill) for _ in range(4)))
    law.add_pair_resistance(geometry, state, out)
    return np.stack([out.squeeze, out.shear, out.pump, out.twist])


def _pair_forces(law, geometry, state, prefill: float = 0.0) -> np.ndarray:
    out = PairForces(np.full(geometry.n, prefill), np.full(geometry.n, prefill))
    law.add_pair_force(geometry, state, out)
    return np.stack([out.force, out.stiffness])


def _radii(radii) -> list[tuple[float, float]]:
    return [tuple(map(float, p)) for p in (DEFAULT_RADII if radii is None else radii)]


def _gap_limit(law, ai: float, aj: float) -> float:
    """Largest gap (units of a_e) at which the pair is inside the law's reach."""
    ae = 2 * ai * aj / (ai + aj)
    s_reach = 0.5 * law.pair_reach() * (ai + aj) - ai - aj
    return min(s_reach / ae, law.max_gap())


def _inside_gaps(law, gaps, ai, aj) -> np.ndarray:
    lim = _gap_limit(law, ai, aj)
    if gaps is None:
        top = min(lim, 10.0) * (1 - 1e-9)
        return np.geomspace(1e-5, top, 24)
    g = np.asarray(gaps, float)
    return g[(g > 0) & (g < lim)]


def _outside_gaps(law, ai, aj) -> np.ndarray:
    ae = 2 * ai * aj / (ai + aj)
    s_reach = 0.5 * law.pair_reach() * (ai + aj) - ai - aj
    out = [s_reach / ae * (1 + d) + d for d in (1e-9, 1e-3, 0.1, 1.0)]
    if np.isfinite(law.max_gap()) and law.max_gap() * ae < s_reach:
        out += [law.max_gap() * (1 + d) for d in (1e-9, 1e-3, 0.2)]
    return np.array(out)


def _state_snapshot(state: State):
    return (state.positions.copy(), state.velocities.copy(),
            None if state.omegas is None else state.omegas.copy(), state.time, state.step)


def _check_untouched(law, check, state, snap) -> None:
    pos, vel, om, t, step = snap
    same = (np.array_equal(pos, state.positions) and np.array_equal(vel, state.velocities)
            and (om is None or np.array_equal(om, state.omegas)) and t == state.time
            and step == state.step)
    if not same:
        _fail(law, check, "the role method changed the state; interactions must only add "
              "to the output arrays.")


# ----------------------------------------------------------------------------- roles


def check_roles(law) -> None:
    """Declared roles are known and each has its method implemented."""
    try:
        check_interaction(law)
    except TypeError as exc:
        raise AssertionError(f"roles: {exc}") from None
    if not law.roles:
        _fail(law, "roles", "declares no role, so no integrator would ever call it.")


def _require_role(law, role: str) -> None:
    check_roles(law)
    if role not in law.roles:
        _fail(law, role, f"the law does not declare the role {role!r} (roles: "
              f"{sorted(law.roles)}).")



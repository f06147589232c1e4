"""Contract tests that any interaction, built-in or plugin, can run on itself.

Every interaction fills one or more *roles* (:mod:`lubdyn.interactions.base`). The
functions here check what the integrators rely on for each role, using only the
public calling convention, and raise :class:`AssertionError` with a message that
names the law, the check and the offending pair. They need no pytest::

    from lubdyn.testing.contracts import run_all_contracts
    run_all_contracts(MyLaw(viscosity=1.0))          # the checks of its roles

or, in a plugin's test suite, subclass :class:`InteractionContract`::

    class TestMyLaw(InteractionContract):
        def make_law(self):
            return MyLaw(viscosity=1.0)

What is checked
---------------
roles (:func:`check_roles`)
    Declared roles are known and implemented
    (:func:`lubdyn.interactions.base.check_interaction`).
pair resistances (:func:`check_pair_resistance`)
    Finite and non-negative inside the reach, some of them positive; zero beyond
    the centre-distance reach and beyond :meth:`~lubdyn.interactions.Interaction.max_gap`
    (several laws share one pair list, so a law sees pairs beyond its own reach);
    constant below the inner gap ``regularisation * a_e`` where the law exposes
    ``regularisation``; the same coefficients for the pair (i, j) and (j, i);
    coefficients *added* to the arrays, not assigned; the state left untouched;
    laws that do not declare ``velocity_dependent`` independent of the
    velocities, laws that do invariant under a uniform velocity and consistent
    with the Lees-Edwards image velocity ``pairs.shift``.
pair update (:func:`check_pair_update`)
    For the law's coefficients at random gaps, radii, orientations and velocities,
    the compiled pair update :func:`lubdyn.integrators.pair_algebra.sweep_pairs_rot`
    agrees with the direct 12 x 12 solve
    :func:`lubdyn.testing.reference.direct_pair_solve`.
conservation (:func:`check_conservation`)
    A small random cluster (no walls, a large periodic box) run for a few
    semi-implicit steps with the law conserves total linear momentum and total
    angular momentum (orbital plus spin) to round-off.
pair forces (:func:`check_pair_force`)
    Finite, zero beyond the reach, symmetric under swapping i and j, added, the
    stiffness equal to ``-df/dr`` (central differences), no velocity dependence.
wall resistances / forces (:func:`check_wall_resistance`, :func:`check_wall_force`)
    The one-body versions: finite, non-negative resistances, zero beyond
    :meth:`~lubdyn.interactions.Interaction.wall_reach`, the regularisation, the
    same values at the bottom and the top wall, stiffness ``-df/dh``.
body forces (:func:`check_body_force`)
    Finite and added.

Gaps are given in units of the pair's harmonic-mean radius
``a_e = 2 a_i a_j / (a_i + a_j)`` (the unit of ``regularisation`` and
``max_gap``), wall gaps in units of the particle radius. All quantities are in
reduced units.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from ..box import Box
from ..geometry import PairGeometry, WallContacts
from ..integrators.pair_algebra import sweep_pairs_rot
from ..interactions.base import (
    BODY_FORCE,
    PAIR_FORCE,
    PAIR_RESISTANCE,
    WALL_FORCE,
    WALL_RESISTANCE,
    PairForces,
    PairResistances,
    WallResistances,
    check_interaction,
)
from ..state import State
from .reference import direct_pair_solve

__all__ = [
    "DEFAULT_RADII", "check_roles", "check_pair_resistance", "check_pair_update",
    "check_conservation", "check_pair_force", "check_wall_resistance", "check_wall_force",
    "check_body_force", "run_all_contracts", "InteractionContract", "PairSample",
    "make_pair_sample", "pair_coefficients",
]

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


# ----------------------------------------------------------------------------- pair resistance


def check_pair_resistance(law, gaps: Sequence[float] | None = None,
                          radii: Iterable[tuple[float, float]] | None = None,
                          seed: int = 0) -> None:
    """The ``pair_resistance`` contract (see the module docstring).

    Parameters
    ----------
    law : Interaction declaring ``pair_resistance``
    gaps : gaps inside the reach to test, in units of a_e (default: 24 gaps
        from 1e-5 up to the reach, log-spaced); gaps outside the reach are ignored
        here, the beyond-reach gaps are chosen from the law's reach
    radii : pairs (a_i, a_j) (default :data:`DEFAULT_RADII`)
    seed : for the random orientations and velocities
    """
    _require_role(law, PAIR_RESISTANCE)
    rng = np.random.default_rng(seed)
    reach = law.pair_reach()
    if not reach > 2.0:
        _fail(law, "reach", f"pair_reach() = {reach!r} does not exceed the contact distance "
              "2 (in units of (a_i + a_j)/2): no pair would ever be handed to the law.")
    for ai, aj in _radii(radii):
        where = f"radii ({ai:g}, {aj:g})"
        x_in = _inside_gaps(law, gaps, ai, aj)
        if x_in.size == 0:
            _fail(law, "reach", f"{where}: no gap lies inside the reach.")
        sample = make_pair_sample(x_in, ai, aj, rng=rng)
        snap = _state_snapshot(sample.state)
        c = pair_coefficients(law, sample.geometry, sample.state)
        _check_untouched(law, "pair_resistance", sample.state, snap)
        for name, row in zip(_COEFF, c, strict=True):
            if not np.all(np.isfinite(row)):
                k = int(np.argmin(np.isfinite(row)))
                _fail(law, "finite", f"{where}: {name} = {row[k]!r} at gap {x_in[k]:.3g} a_e.")
            if np.any(row < 0):
                k = int(np.argmin(row))
                _fail(law, "non-negative", f"{where}: {name} = {row[k]:.6g} < 0 at gap "
                      f"{x_in[k]:.3g} a_e inside the reach; a negative resistance feeds "
                      "energy into the pair.")
        if not np.any(c > 0):
            _fail(law, "acts", f"{where}: every coefficient is zero inside the reach.")
        # accumulate, do not assign
        c1 = pair_coefficients(law, sample.geometry, sample.state, prefill=1.0)
        if not np.all(_close(c1, c + 1.0, rtol=1e-12, atol=1e-12)):
            _fail(law, "adds", f"{where}: the coefficients were assigned, not added, to the "
                  "output arrays (several laws add into the same arrays).")
        # symmetry under swapping i and j
        cs = pair_coefficients(law, _swapped(sample), sample.state)
        bad = ~_close(c, cs, atol=1e-300)
        if np.any(bad):
            q, k = np.argwhere(bad)[0]
            _fail(law, "symmetry", f"{where}: {_COEFF[q]} is {c[q, k]:.12g} for (i, j) but "
                  f"{cs[q, k]:.12g} for (j, i) at gap {x_in[k]:.3g} a_e.")
        # velocity (in)dependence
        _check_velocity_dependence(law, sample, c, where, rng)
        # zero beyond the reach
        x_out = _outside_gaps(law, ai, aj)
        out = make_pair_sample(x_out, ai, aj, rng=rng)
        co = pair_coefficients(law, out.geometry, out.state)
        if np.any(co != 0):
            q, k = np.argwhere(co != 0)[0]
            r = out.geometry.r[k]
            _fail(law, "cut-off", f"{where}: {_COEFF[q]} = {co[q, k]:.6g} at gap "
                  f"{x_out[k]:.6g} a_e (r = {r:.9g}), beyond the reach r < "
                  f"{0.5 * reach * (ai + aj):.9g} / gap <= {law.max_gap():.6g} a_e.")
        # regularisation: constant below the inner gap
        r_delta = getattr(law, "regularisation", None)
        if r_delta is not None:
            _check_pair_regularisation(law, float(r_delta), ai, aj, where, rng)


def _check_velocity_dependence(law, sample, c, where, rng) -> None:
    g, st = sample.geometry, sample.state
    if not law.velocity_dependent:
        still = make_pair_sample(sample.x, g.ai, g.aj, directions=g.e.copy(),
                                 velocities=np.zeros((2 * g.n, 3)),
                                 omegas=np.zeros((2 * g.n, 3)))
        c0 = pair_coefficients(law, still.geometry, still.state)
        if not np.all(_close(c, c0, atol=1e-300)):
            _fail(law, "velocity_dependent", f"{where}: the coefficients change with the "
                  "velocities, but the law does not declare velocity_dependent = True (the "
                  "semi-implicit sweep would not re-evaluate them).")
        return
    # a uniform velocity changes nothing
    u = rng.normal(size=3)
    moved = make_pair_sample(sample.x, g.ai, g.aj, directions=g.e.copy(),
                             velocities=st.velocities + u, omegas=st.omegas.copy())
    cu = pair_coefficients(law, moved.geometry, moved.state)
    if not np.all(_close(c, cu, rtol=1e-8, atol=1e-300)):
        _fail(law, "Galilean invariance", f"{where}: adding a uniform velocity {u} to every "
              "particle changed the coefficients.")
    # the Lees-Edwards image velocity enters as v_i - v_j - shift e_x
    shift = rng.normal()
    vel = st.velocities.copy()
    vel[1::2, 0] -= shift
    le = make_pair_sample(sample.x, g.ai, g.aj, directions=g.e.copy(), velocities=vel,
                          omegas=st.omegas.copy(), shift=shift)
    cl = pair_coefficients(law, le.geometry, le.state)
    if not np.all(_close(c, cl, rtol=1e-8, atol=1e-300)):
        _fail(law, "Lees-Edwards shift", f"{where}: the coefficients do not use "
              "pairs.shift: the relative velocity across the sheared boundary is "
              "v_i - v_j - shift e_x.")


def _check_pair_regularisation(law, r_delta, ai, aj, where, rng) -> None:
    lim = _gap_limit(law, ai, aj)
    if not 0 < r_delta < lim:
        _fail(law, "regularisation", f"{where}: regularisation = {r_delta!r} a_e is not "
              f"inside the reach (gap < {lim:.6g} a_e).")
    below = np.array([1.0, 0.999, 0.5, 0.1, 1e-3, 0.0, -0.5]) * r_delta
    n = below.size
    e = np.tile(_unit_vectors(rng, 1), (n, 1))
    v1 = rng.normal(size=(2, 3))
    w1 = rng.normal(size=(2, 3))
    sample = make_pair_sample(below, ai, aj, directions=e, velocities=np.tile(v1, (n, 1)),
                              omegas=np.tile(w1, (n, 1)))
    c = pair_coefficients(law, sample.geometry, sample.state)
    bad = ~_close(c, c[:, :1], rtol=1e-10, atol=1e-300)
    if np.any(bad):
        q, k = np.argwhere(bad)[0]
        _fail(law, "regularisation", f"{where}: {_COEFF[q]} is {c[q, k]:.12g} at gap "
              f"{below[k]:.3g} a_e but {c[q, 0]:.12g} at the inner gap {r_delta:g} a_e; "
              "below it the coefficients must stay constant.")
    if not np.all(np.isfinite(c)):
        _fail(law, "regularisation", f"{where}: non-finite coefficients at or below the "
              "inner gap.")


# ----------------------------------------------------------------------------- pair update


def check_pair_update(law, n_cases: int = 20, radii=None, seed: int = 1) -> None:
    """The compiled pair update with the law's coefficients agrees with the direct
    12 x 12 backward-Euler solve (random gaps inside the reach, orientations,
    velocities, sub-steps ``h``; the pair's momenta conserved)."""
    _require_role(law, PAIR_RESISTANCE)
    rng = np.random.default_rng(seed)
    pairs = _radii(radii)
    for case in range(n_cases):
        ai, aj = pairs[case % len(pairs)]
        lim = min(_gap_limit(law, ai, aj), 10.0)
        x = float(np.exp(rng.uniform(np.log(1e-4), np.log(lim * (1 - 1e-6)))))
        sample = make_pair_sample([x], ai, aj, rng=rng)
        g, st = sample.geometry, sample.state
        coef = [float(v) for v in pair_coefficients(law, g, st)[:, 0]]
        h = float(np.exp(rng.uniform(np.log(1e-6), 0.0)))
        mi, mj = st.masses[0], st.masses[1]
        Ii, Ij = st.inertia[0], st.inertia[1]
        vi, vj = st.velocities[0].copy(), st.velocities[1].copy()
        wi, wj = st.omegas[0].copy(), st.omegas[1].copy()
        vel = np.array([vi, vj])
        omg = np.array([wi, wj])
        e = g.e[0].copy()
        r = float(g.r[0])
        _one_pair_update(e, r, ai, aj, float(g.s[0]), coef, h, vel, omg,
                         1 / np.array([mi, mj]), 1 / np.array([Ii, Ij]))
        xi, xj, yi, yj, A, b = direct_pair_solve(e, r, ai, aj, mi, mj, Ii, Ij, vi, vj, wi, wj,
                                                 *coef, 0.0, 0.0, 0.0, h)
        got = np.concatenate([vel[0], vel[1], omg[0], omg[1]])
        want = np.concatenate([xi, xj, yi, yj])
        scale = np.abs(A).max() * max(np.abs(got).max(), 1.0) + np.abs(b).max()
        res = np.abs(A @ got - b).max()
        where = (f"radii ({ai:g}, {aj:g}), gap {x:.3g} a_e, h = {h:.3g}, coefficients "
                 f"{dict(zip(_COEFF, coef, strict=True))}")
        if not res <= 1e-11 * scale:
            _fail(law, "pair update", f"{where}: the compiled update leaves a residual "
                  f"{res:.3g} in the backward-Euler system (scale {scale:.3g}).")
        if not np.allclose(got, want, rtol=1e-7, atol=1e-9 * max(1.0, np.abs(want).max())):
            _fail(law, "pair update", f"{where}: compiled {got} vs direct solve {want}.")
        p0 = mi * vi + mj * vj
        p1 = mi * vel[0] + mj * vel[1]
        if not np.allclose(p0, p1, rtol=0, atol=1e-11 * (1 + np.abs(mi * vi).max()
                                                         + np.abs(mj * vj).max())):
            _fail(law, "pair update", f"{where}: pair momentum {p0} -> {p1}.")


def _one_pair_update(e, r, ai, aj, s, coef, h, vel, omg, inv_m, inv_i) -> None:
    """One sub-step of the compiled update for a single pair, no central force.

    Arguments are matched to :func:`sweep_pairs_rot` by name, so that optional
    features added to the kernel (gap limiter, iterated sweeps) are passed switched
    off; an unknown parameter makes the contract fail loudly rather than guess.
    """
    import inspect

    values = {
        "n": 1, "pi": np.array([0]), "pj": np.array([1]), "e": np.ascontiguousarray(e[None, :]),
        "r": np.array([r]), "ai": np.array([ai]), "aj": np.array([aj]), "shift": np.zeros(1),
        "sq": np.array([coef[0]]), "sh": np.array([coef[1]]), "pu": np.array([coef[2]]),
        "tw": np.array([coef[3]]), "f": np.zeros(1), "kst": np.zeros(1), "lookahead": 0.0,
        "h": h, "vel": vel, "omg": omg, "inv_m": inv_m, "inv_i": inv_i, "accumulate": False,
        "imp": np.zeros((1, 3)),
        # optional features, switched off
        "gap": np.array([s]), "limit": 0.0, "relax": 0.0, "store": np.zeros((1, 9)),
    }
    names = list(inspect.signature(sweep_pairs_rot.py_func).parameters)
    unknown = [p for p in names if p not in values]
    if unknown:
        raise AssertionError(f"pair update: sweep_pairs_rot has new parameters {unknown}; "
                             "lubdyn.testing.contracts must be taught their neutral values.")
    sweep_pairs_rot(*(values[p] for p in names))


# ----------------------------------------------------------------------------- conservation


def _cluster(law=None, n_side=(2, 2, 3), seed=0, velocity_scale=0.1, gap=0.02):
    """Jittered lattice of spheres (radii 0.8-1.0), neighbours ``gap`` apart (at most a
    quarter of the law's reach), random velocities and angular velocities."""
    rng = np.random.default_rng(seed)
    nx, ny, nz = n_side
    n = nx * ny * nz
    radii = rng.uniform(0.8, 1.0, n)
    gap0 = gap
    if law is not None and law.pair_reach() > 0:
        reach_gap = 0.5 * law.pair_reach() * 1.6 - 1.6  # smallest pair (0.8, 0.8)
        if np.isfinite(law.max_gap()):
            reach_gap = min(reach_gap, law.max_gap() * 0.8)
        if reach_gap > 0:
            gap0 = min(gap, 0.25 * reach_gap)
    d = 2.0 + gap0
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz),
                                indexing="ij"), -1).reshape(-1, 3).astype(float)
    length = 60.0
    pos = length / 2 + d * (grid - grid.mean(0)) + rng.uniform(-0.15, 0.15, (n, 3)) * gap0
    vel = velocity_scale * rng.normal(size=(n, 3))
    om = velocity_scale * rng.normal(size=(n, 3))
    box = Box((length,) * 3, periodic_z=True)
    return State.from_arrays(pos, radii, box, velocities=vel, omegas=om, rotation=True)


def check_conservation(law, steps: int = 5, dt: float = 1e-3, seed: int = 0,
                       rtol: float = 1e-11, gap: float = 0.02) -> None:
    """A free cluster run with the law (and only the law) for a few semi-implicit steps
    conserves total linear momentum and angular momentum (orbital + spin) about the
    cluster centre, relative to their scale, to ``rtol``.

    The cluster is a jittered 2 x 2 x 3 lattice of spheres (radii 0.8-1) whose
    neighbours are ``gap`` apart (capped at a quarter of the law's reach), with
    random velocities and angular velocities."""
    from ..integrators.semi_implicit import SemiImplicit
    from ..model import ForceModel
    from ..neighbours import BruteForce

    check_roles(law)
    if not ({PAIR_RESISTANCE, PAIR_FORCE} & set(law.roles)):
        _fail(law, "conservation", "only pair laws conserve momentum on their own; the law "
              f"has roles {sorted(law.roles)}.")
    state = _cluster(law, seed=seed, gap=gap)
    centre = state.positions.mean(0)
    model = ForceModel([law], BruteForce(skin=0.5), None)
    model.setup(state)
    integ = SemiImplicit(dt, control="fixed", n_sweep=2)
    integ.setup(model, state)

    def totals(st):
        m = st.masses[:, None]
        p = (m * st.velocities).sum(0)
        rel = st.positions - centre
        L = np.cross(rel, m * st.velocities).sum(0) + (st.inertia[:, None] * st.omegas).sum(0)
        ps = float(np.abs(m * st.velocities).sum())
        ls = float((np.linalg.norm(rel, axis=1) * np.linalg.norm(m * st.velocities, axis=1)
                    ).sum() + (st.inertia * np.linalg.norm(st.omegas, axis=1)).sum())
        return p, L, ps, ls

    p0, L0, ps0, ls0 = totals(state)
    v_start = state.velocities.copy()
    acted = False
    for k in range(steps):
        integ.step(state, model)
        acted = acted or model.geometry.n > 0
        if np.any(np.abs(state.positions - centre) > 0.4 * state.box.lengths[0]):
            _fail(law, "conservation", "the cluster left the middle of the box.")
        p1, L1, ps1, ls1 = totals(state)
        ptol = rtol * (1.0 + ps0 + ps1)
        ltol = rtol * (1.0 + ls0 + ls1)
        if np.abs(p1 - p0).max() > ptol:
            _fail(law, "conservation", f"total linear momentum {p0} -> {p1} after {k + 1} "
                  f"steps (tolerance {ptol:.3g}).")
        if np.abs(L1 - L0).max() > ltol:
            _fail(law, "conservation", f"total angular momentum {L0} -> {L1} after {k + 1} "
                  f"steps (tolerance {ltol:.3g}).")
    if not acted:
        _fail(law, "conservation", "no pair of the test cluster came within the reach.")
    if np.array_equal(v_start, state.velocities) and PAIR_RESISTANCE in law.roles:
        _fail(law, "conservation", "the law left every velocity unchanged.")


# ----------------------------------------------------------------------------- pair force


def check_pair_force(law, gaps: Sequence[float] | None = None, radii=None,
                     seed: int = 0) -> None:
    """The ``pair_force`` contract: finite, zero beyond the reach, symmetric, added,
    independent of the velocities, and ``stiffness = -df/dr``."""
    _require_role(law, PAIR_FORCE)
    rng = np.random.default_rng(seed)
    if not law.pair_reach() > 2.0:
        _fail(law, "reach", f"pair_reach() = {law.pair_reach()!r} does not exceed 2.")
    for ai, aj in _radii(radii):
        where = f"radii ({ai:g}, {aj:g})"
        ae = 2 * ai * aj / (ai + aj)
        x_in = _inside_gaps(law, gaps, ai, aj)
        sample = make_pair_sample(x_in, ai, aj, rng=rng)
        snap = _state_snapshot(sample.state)
        f = _pair_forces(law, sample.geometry, sample.state)
        _check_untouched(law, "pair_force", sample.state, snap)
        if not np.all(np.isfinite(f)):
            _fail(law, "finite", f"{where}: non-finite force or stiffness inside the reach.")
        f1 = _pair_forces(law, sample.geometry, sample.state, prefill=1.0)
        if not np.all(_close(f1, f + 1.0, atol=1e-12)):
            _fail(law, "adds", f"{where}: the force was assigned, not added.")
        fs = _pair_forces(law, _swapped(sample), sample.state)
        if not np.all(_close(f, fs, atol=1e-300)):
            _fail(law, "symmetry", f"{where}: force differs between (i, j) and (j, i).")
        still = make_pair_sample(x_in, ai, aj, directions=sample.geometry.e.copy(),
                                 velocities=np.zeros((2 * x_in.size, 3)))
        if not np.all(_close(f, _pair_forces(law, still.geometry, still.state), atol=1e-300)):
            _fail(law, "velocity", f"{where}: the central force depends on the velocities; "
                  "dissipative laws belong in the pair_resistance role.")
        out = make_pair_sample(_outside_gaps(law, ai, aj), ai, aj, rng=rng)
        fo = _pair_forces(law, out.geometry, out.state)
        if np.any(fo != 0):
            _fail(law, "cut-off", f"{where}: force or stiffness nonzero beyond the reach.")
        # stiffness = -df/dr by central differences (where f is smooth and nonzero)
        xs = x_in[x_in > 1e-4]
        d = 1e-6 * xs
        fp = _pair_forces(law, make_pair_sample(xs + d, ai, aj).geometry, sample.state)[0]
        fm = _pair_forces(law, make_pair_sample(xs - d, ai, aj).geometry, sample.state)[0]
        f0 = _pair_forces(law, make_pair_sample(xs, ai, aj).geometry, sample.state)
        ok = (fp != 0) & (fm != 0) & (np.abs(f0[0]) > 1e-200)
        fd = -(fp - fm) / (2 * d * ae)
        bad = ok & ~_close(f0[1], fd, rtol=1e-4, atol=1e-8 * np.abs(f0[0]) / ae)
        if np.any(bad):
            k = int(np.argmax(bad))
            _fail(law, "stiffness", f"{where}: stiffness {f0[1, k]:.6g} but -df/dr = "
                  f"{fd[k]:.6g} at gap {xs[k]:.3g} a_e.")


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


# ----------------------------------------------------------------------------- dispatch


def run_all_contracts(law, *, gaps=None, radii=None, conservation: bool = True,
                      seed: int = 0) -> list[str]:
    """Run every check that the law's declared roles call for; return their names.

    Raises AssertionError at the first failed check.
    """
    done = ["roles"]
    check_roles(law)
    roles = set(law.roles)
    if PAIR_RESISTANCE in roles:
        check_pair_resistance(law, gaps=gaps, radii=radii, seed=seed)
        check_pair_update(law, radii=radii, seed=seed + 1)
        done += ["pair_resistance", "pair_update"]
    if PAIR_FORCE in roles:
        check_pair_force(law, gaps=gaps, radii=radii, seed=seed)
        done.append("pair_force")
    if conservation and roles & {PAIR_RESISTANCE, PAIR_FORCE}:
        check_conservation(law, seed=seed)
        done.append("conservation")
    if WALL_RESISTANCE in roles:
        check_wall_resistance(law, seed=seed)
        done.append("wall_resistance")
    if WALL_FORCE in roles:
        check_wall_force(law, seed=seed)
        done.append("wall_force")
    if BODY_FORCE in roles:
        check_body_force(law, seed=seed)
        done.append("body_force")
    return done


# ----------------------------------------------------------------------------- pytest


class InteractionContract:
    """Reusable pytest base class: subclass it as ``TestSomething`` and define
    :meth:`make_law`; each role's contract becomes one test (roles the law does
    not declare are skipped). Override ``gaps`` / ``radii`` to change the samples.

    The class name does not start with ``Test``, so pytest collects only the
    subclasses.
    """

    gaps: Sequence[float] | None = None
    radii: Sequence[tuple[float, float]] | None = None
    seed: int = 0

    def make_law(self):  # pragma: no cover - interface
        raise NotImplementedError("define make_law() returning the interaction to check")

    def _law_with(self, role: str):
        import pytest

        law = self.make_law()
        if role not in law.roles:
            pytest.skip(f"{law.name} does not declare {role}")
        return law

    def test_roles(self):
        check_roles(self.make_law())

    def test_pair_resistance(self):
        check_pair_resistance(self._law_with(PAIR_RESISTANCE), gaps=self.gaps,
                              radii=self.radii, seed=self.seed)

    def test_pair_update(self):
        check_pair_update(self._law_with(PAIR_RESISTANCE), radii=self.radii,
                          seed=self.seed + 1)

    def test_pair_force(self):
        check_pair_force(self._law_with(PAIR_FORCE), gaps=self.gaps, radii=self.radii,
                         seed=self.seed)

    def test_conservation(self):
        import pytest

        law = self.make_law()
        if not {PAIR_RESISTANCE, PAIR_FORCE} & set(law.roles):
            pytest.skip(f"{law.name} has no pair role")
        check_conservation(law, seed=self.seed)

    def test_wall_resistance(self):
        check_wall_resistance(self._law_with(WALL_RESISTANCE), seed=self.seed)

    def test_wall_force(self):
        check_wall_force(self._law_with(WALL_FORCE), seed=self.seed)

    def test_body_force(self):
        check_body_force(self._law_with(BODY_FORCE), seed=self.seed)

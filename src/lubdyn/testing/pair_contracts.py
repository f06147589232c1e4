"""Contracts of the pair roles: pair resistances, the compiled pair update with a
law's coefficients, and pair forces (see :mod:`lubdyn.testing.contracts`)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..integrators.pair_algebra import sweep_pairs_rot
from ..interactions.base import (
    PAIR_FORCE,
    PAIR_RESISTANCE,
)
from .law_samples import (
    _COEFF,
    _check_untouched,
    _close,
    _fail,
    _gap_limit,
    _inside_gaps,
    _outside_gaps,
    _pair_forces,
    _radii,
    _require_role,
    _state_snapshot,
    _swapped,
    _unit_vectors,
    make_pair_sample,
    pair_coefficients,
)
from .reference import direct_pair_solve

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
    radii : pairs (a_i, a_j) (default ``DEFAULT_RADII``)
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



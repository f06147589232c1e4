"""The velocity solve of one semi-implicit step: passes, iterations, convergence.

:class:`~lubdyn.integrators.semi_implicit.SemiImplicit` calls these with itself as
``si`` (its settings and counters). :func:`solve_passes` runs ``n`` sub-steps of
``h = dt/n`` [time] from the start-of-step velocities ``v0`` [length/time] (and
angular velocities ``w0`` [1/time]): each sub-step applies the explicit body
accelerations ``accel`` (and pair torques ``alpha``), then one Gauss-Seidel pass
(:func:`~lubdyn.integrators.passes.one_pass`) or, with ``iterations > 1``, the
over-relaxed block Gauss-Seidel iteration of the coupled backward-Euler system,
optionally started from the previous step's impulses
(:mod:`lubdyn.integrators.warm_start`), until :func:`converged` (and, gap-aware,
until the gap limiter would not act); with ``si._anderson`` set (``acceleration =
"anderson"``) each iterate that has not converged is Anderson-mixed with the
previous pass results (:mod:`lubdyn.integrators.anderson`). When the gap-aware
iteration ends with the limiter still acting and a gap about to fall below the
floor ``si.gap_floor`` [length], plain (``omega = 1``) Gauss-Seidel passes follow
(:func:`resolve_plain`): an over-relaxed iterate leaves each pair a velocity error
of the order of the iteration tolerance, far larger than ``gap / dt`` at such gaps, so the limiter
would halve the gap every step until it rounds to zero; the plain pass solves the
pair exactly and the stiff repulsion opens the gap again. The gap-limiter
projection follows.
:func:`solve_lagged` repeats the solve for velocity-dependent resistances (Picard).

Each returns ``(v, w, (imp, wimp, certified))``: the new velocities, the pair and
wall impulses [force time] when asked to accumulate them, and the certified lower
bound of every post-step gap [length] (``-inf``: none).
"""

from __future__ import annotations

import numpy as np

from ..kernels.convergence import max_abs_change, max_abs_change_parallel
from .gap_limiter import limiter_would_act, projection_pass
from .pass_control import relative_l2
from .passes import one_pass

#: fewest entries for which the convergence norm runs on several threads (below it,
#: starting a parallel region costs more than the one pass over memory it splits)
PARALLEL_NORM_MIN = 200_000


def solve_passes(si, n, state, model, v0, w0, lookahead, accumulate, accel=None, alpha=None):
    v = v0.copy()
    w = None if w0 is None else w0.copy()
    h = si.dt / n
    g = model.geometry
    gn = g.n if model.has_pairs else 0
    imp = np.zeros((gn, 3)) if accumulate else np.zeros((1, 3))
    wimp = np.zeros((2, 3))
    wl = model.walls
    wn = wl.n if model.has_wall_pairs else 0
    inv_m = state.inv_m
    lim = si.gap_limit / si.dt
    iterate = si.iterations > 1
    relax = si.relaxation if iterate else 0.0
    if iterate:
        store = np.zeros((gn, 9 if w is not None else 3))
        wstore = np.zeros((wn, 3))
    else:
        store = np.zeros((1, 9))
        wstore = np.zeros((1, 3))
    nt = getattr(model, "threads", 1)
    coff = g.block_offsets if (gn and nt > 1) else None
    if iterate:  # the previous iterate, for the convergence test (reused buffers)
        v_prev = np.empty_like(v)
        w_prev = None if w is None else np.empty_like(w)
    wall_ctl = getattr(model.boundary, "wall_control", None)  # stress-controlled walls
    if wall_ctl is not None:
        wall_ctl.start_solve(model, v)
    acc = getattr(si, "_anderson", None) if (iterate and wall_ctl is None) else None
    for _ in range(n):
        last_b = np.inf  # certified bound of the last dry pass that would act
        if accel is not None:
            v += h * accel
        if alpha is not None and w is not None:
            w += h * alpha  # explicit pair torques (contact kicks)
        if iterate:
            store[:] = 0.0
            wstore[:] = 0.0
        warm = si._warm if (iterate and n == 1) else None
        if warm is not None:  # start from the previous step's impulses
            sched = (coff, g.n_domains, model.parallel_min_block) if coff is not None \
                else None
            warm.seed(g, gn, wl, wn, store, wstore, v, w, inv_m, state.inv_i, nt, sched)
        first = 0 if warm is not None else 1  # a seeded state may converge at once
        if acc is not None:
            state_arrays = [v] if w is None else [v, w]
            acc.begin(state_arrays + [store, wstore], len(state_arrays),
                      (si._iter_vscale, si._iter_wscale))
        cap = si.iterations
        it = -1
        while it + 1 < cap:
            it += 1
            if iterate and it >= first:
                np.copyto(v_prev, v)
                if w is not None:
                    np.copyto(w_prev, w)
            one_pass(model, state, gn, wn, coff, v, w, h, lookahead, accumulate, imp,
                     wimp, lim, relax, store, wstore)
            if wall_ctl is not None:  # the wall velocities: Gauss-Seidel unknowns
                wall_ctl.wall_pass(model, v)
            si.iterations_done += 1
            if not iterate:
                continue
            done = it >= first and converged(si, v, v_prev, w, w_prev, nt)
            dry_bound = None
            if (done or it + 1 == cap) and si.gap_aware and lim > 0.0 and (gn or wn):
                acts, b = limiter_would_act(si.dt, model, g, gn, wl, wn, v, inv_m,
                                            lim, coff)
                if acts:
                    # not resolved at the scale of the gaps: go on (up to twice the
                    # iterations) rather than let the limiter clamp
                    done = False
                    if cap == si.iterations:
                        cap = 2 * si.iterations
                        si.gap_extensions += 1
                    last_b = b
                else:
                    dry_bound = b  # these velocities need no projection
            if done:
                break
            if acc is not None and it + 1 < cap:
                acc.after()  # the next iterate: Anderson-mixed (lubdyn.integrators.anderson)
        # last_b is finite only after a gap-aware dry pass that would act (so only
        # when iterating, where dry_bound is defined)
        if last_b < si.gap_floor and dry_bound is None:
            dry_bound = resolve_plain(si, model, state, g, gn, wl, wn, coff, v, w, h,
                                      lookahead, accumulate, imp, wimp, lim, store, wstore)
        if warm is not None:
            warm.keep(g, gn, wl, wn, store, wstore, nt)
        if iterate and accumulate:
            if gn:
                imp += store[:, :3]
            if wn:
                np.add.at(wimp, wl.wall, -wstore)
    # a projection pass that corrects nothing certifies a lower bound on every
    # post-step gap (pairs and walls; -inf: no certificate)
    certified = -np.inf
    if iterate and dry_bound is not None:
        # the last iteration's dry pass corrected nothing: it is the projection
        if model.has_walls and not wn:
            dry_bound = -np.inf
        certified = float(dry_bound)
    elif lim > 0.0 and (gn or wn):
        bound = np.full(1, np.inf)
        for _ in range(si.max_projections):
            c = projection_pass(si.dt, model, g, gn, wl, wn, v, inv_m, lim, coff,
                                accumulate, imp, wimp, bound)
            si.limited += c
            if c == 0:
                # walls without wall pairs are not covered by the pass
                if model.has_walls and not wn:
                    bound[0] = -np.inf
                certified = float(bound[0])
                break
        else:
            si.uncertified += 1  # the passes ran out: the health check recomputes the gaps
    return v, w, (imp, wimp, certified)


def resolve_plain(si, model, state, g, gn, wl, wn, coff, v, w, h, lookahead, accumulate,
                  imp, wimp, lim, store, wstore):
    """Plain Gauss-Seidel passes (``omega = 1``: each pair and wall pair solved
    exactly, the impulses in ``store``/``wstore`` kept consistent) after an
    over-relaxed iteration that left a gap about to close below ``si.gap_floor``;
    at most ``si.iterations`` passes, until the gap limiter would not act or its
    bound is above the floor. Counts the step in ``si.gap_resolved``; returns the
    dry pass's bound when the limiter would not act, else None (the projection
    follows). Momentum is conserved pass by pass as in the iteration."""
    si.gap_resolved += 1
    for _ in range(si.iterations):
        one_pass(model, state, gn, wn, coff, v, w, h, lookahead, accumulate, imp, wimp,
                 lim, 1.0, store, wstore)
        si.iterations_done += 1
        acts, b = limiter_would_act(si.dt, model, g, gn, wl, wn, v, state.inv_m, lim, coff)
        if not acts:
            return b
        if b >= si.gap_floor:
            return None
    return None


def largest_change(nt: int, a: np.ndarray, b: np.ndarray) -> float:
    """``max |a - b|`` over every entry (NaN if any entry is NaN, so a blown-up
    iterate never converges); on ``nt`` threads only for arrays of at least
    ``PARALLEL_NORM_MIN`` entries (the same value for any ``nt``)."""
    if a.size == 0:
        return 0.0
    if nt > 1 and a.size >= PARALLEL_NORM_MIN:
        return float(max_abs_change_parallel(nt, a, b))
    return float(max_abs_change(a, b))


def converged(si, v, v_prev, w, w_prev, nt: int = 1) -> bool:
    """Gauss-Seidel convergence, particle by particle: the largest change of any
    velocity below ``iteration_tolerance * gdot a`` (angular: ``* gdot``); the
    relative L2 norm instead when nothing sets a velocity scale."""
    tol = si.iteration_tolerance
    vs = si._iter_vscale
    if vs > 0:
        ok = largest_change(nt, v, v_prev) < tol * vs
        if ok and w is not None:
            ok = largest_change(nt, w, w_prev) < tol * si._iter_wscale
        return ok
    cv = relative_l2(v, v_prev, si.control.velocity_floor)
    cw = 0.0 if w is None else relative_l2(w, w_prev, si.control.omega_floor)
    return cv < tol and cw < tol


def solve_lagged(si, n, state, model, v0, w0, lookahead, accumulate, accel=None,
                  alpha=None):
    """Picard iteration for velocity-dependent resistances."""
    v, w, extra = solve_passes(si, n, state, model, v0, w0, lookahead, accumulate, accel,
                               alpha)
    for it in range(si.max_picard):
        old = np.stack([model.res.squeeze.copy(), model.res.shear.copy(),
                        model.res.pump.copy(), model.res.twist.copy()])
        # the laws see the trial velocities through a view; the state is not written
        model.refresh_resistances(state.with_velocities(v, w))
        new = np.stack([model.res.squeeze, model.res.shear, model.res.pump,
                        model.res.twist])
        scale = max(float(np.max(np.abs(new))) if new.size else 0.0, 1e-300)
        change = float(np.max(np.abs(new - old))) / scale if new.size else 0.0
        si.picard_iterations = it + 1
        if change < si.picard_tolerance:
            break
        v, w, extra = solve_passes(si, n, state, model, v0, w0, lookahead, accumulate, accel,
                               alpha)
    return v, w, extra

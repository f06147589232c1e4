"""The gap limiter's projection kernels (pairs and particle-wall pairs).

A projection pass visits the pairs in list order and applies a central,
momentum-conserving impulse to every pair whose normal velocity would close
more than ``limit * gap`` per unit time (``limit = gap_limit/dt`` [1/time]); a
pass that corrects nothing certifies a lower bound [length] on every post-step
gap. The parallel variant runs in the slab-and-colour phases of
:mod:`lubdyn.kernels.schedule` (the count and the bound are exact reductions).

Examples
--------
>>> import numpy as np
>>> from lubdyn.kernels.gap_limit import project_gap_limits
>>> from lubdyn.kernels.records import Bodies, PairArrays, as_record
>>> vel = np.array([[-1.0, 0, 0], [1.0, 0, 0]])      # closing at 2 [length/time]
>>> bound = np.full(1, np.inf)
>>> pairs = as_record(PairArrays(np.array([0]), np.array([1]), np.array([[1.0, 0, 0]]),
...                              np.full(1, 2.1), np.ones(1), np.ones(1), np.zeros(1),
...                              np.array([0.1])))
>>> bodies = as_record(Bodies(vel, vel, np.ones(2), np.ones(2)))
>>> project_gap_limits(1, pairs, bodies, 5.0, 0.1, False, np.zeros((1, 3)), bound)
1
>>> vel[:, 0].tolist()       # now closing at limit * gap = 0.5
[-0.25, 0.25]
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .records import pairs_slice
from .schedule import schedule


@nb.njit(cache=True)
def project_gap_limits(n, pairs, bodies, limit, h_total, accumulate, imp, bound):
    """One projection pass of the gap limiter over the first ``n`` pairs (in pass order).

    ``pairs`` (``PairArrays``; ``r, ai, aj`` not read) and ``bodies`` (``Bodies``:
    ``vel`` updated in place, ``inv_m``; ``omg, inv_i`` not read) are records of
    ``lubdyn.kernels.records``; ``limit`` [1/time], ``h_total`` [time]; with
    ``accumulate`` the impulse on i of each corrected pair is added to ``imp[k]``.

    For every pair whose normal velocity would close more than ``limit * gap`` per
    unit time, apply the pair impulse along e that brings it to that bound; returns
    the number of pairs corrected. Momentum (linear and angular) is conserved: the
    impulse is central and equal and opposite.

    ``bound[0]`` is lowered to ``min(gap + h_total vn)`` over the pairs, vn the normal
    velocity the pass leaves: a pass that corrects nothing thereby certifies a lower
    bound on every gap after the position update ``r += h_total v`` (the new
    separation ``d + h dv`` is at least as long as its projection on e).
    """
    pi, pj, e, _r, _ai, _aj, shift, gap = pairs
    vel, _omg, inv_m, _inv_i = bodies
    count = 0
    b = bound[0]
    for k in range(n):
        i = pi[k]
        j = pj[k]
        ex = e[k, 0]
        ey = e[k, 1]
        ez = e[k, 2]
        vn = ((vel[i, 0] - vel[j, 0] - shift[k]) * ex + (vel[i, 1] - vel[j, 1]) * ey +
              (vel[i, 2] - vel[j, 2]) * ez)
        vmin = -limit * gap[k]
        if vn < vmin:
            count += 1
            jn = (vmin - vn) / (inv_m[i] + inv_m[j])  # impulse on i along e
            vel[i, 0] += jn * inv_m[i] * ex
            vel[i, 1] += jn * inv_m[i] * ey
            vel[i, 2] += jn * inv_m[i] * ez
            vel[j, 0] -= jn * inv_m[j] * ex
            vel[j, 1] -= jn * inv_m[j] * ey
            vel[j, 2] -= jn * inv_m[j] * ez
            if accumulate:
                imp[k, 0] += jn * ex
                imp[k, 1] += jn * ey
                imp[k, 2] += jn * ez
            vn = vmin
        g = gap[k] + h_total * vn
        if g < b:
            b = g
    bound[0] = b
    return count


@nb.njit(cache=True)
def project_wall_limits(n, walls, bodies, vwall, limit, h_total, accumulate, wall_imp, bound):
    """The gap limiter for the first ``n`` particle-wall pairs (``walls``: a
    ``WallArrays`` record; walls moving at ``vwall[w]``; see
    :func:`project_gap_limits`); with ``accumulate`` the impulse on each wall is
    added to ``wall_imp[w]``; ``bound[0]`` is lowered to the smallest wall gap after
    ``z += h_total v_z``."""
    wp, ww, wnz, gap = walls
    vel, _omg, inv_m, _inv_i = bodies
    count = 0
    b = bound[0]
    for k in range(n):
        p = wp[k]
        w = ww[k]
        vn = (vel[p, 2] - vwall[w, 2]) * wnz[k]
        vmin = -limit * gap[k]
        if vn < vmin:
            count += 1
            dv = (vmin - vn) * wnz[k]
            if accumulate:
                wall_imp[w, 2] -= dv / inv_m[p]
            vel[p, 2] += dv
            vn = vmin
        g = gap[k] + h_total * vn
        if g < b:
            b = g
    bound[0] = b
    return count


@nb.njit(parallel=True, cache=True)
def project_gap_limits_parallel(nt, sched, pairs, bodies, limit, h_total, accumulate, imp,
                                bound):
    """:func:`~lubdyn.kernels.gap_limit.project_gap_limits` in the phases of
    :func:`~lubdyn.kernels.schedule.schedule` (``sched``: a ``Schedule`` record);
    returns the number of pairs corrected and lowers ``bound[0]`` to the smallest
    certified post-step gap, as the serial pass does."""
    offsets, ndom, min_block = sched
    ranges, serial = schedule(offsets, ndom, min_block, nt)
    part = np.zeros(nt, np.int64)
    bounds = np.full((nt, 1), np.inf)
    for q in range(ranges.shape[0]):
        if serial[q]:  # no parallel region for a short or serial block
            a = ranges[q, 0, 0]
            b = ranges[q, 0, 1]
            part[0] += project_gap_limits(b - a, pairs_slice(pairs, a, b), bodies, limit,
                                          h_total, accumulate, imp[a:b], bounds[0])
            continue
        for t in nb.prange(nt):
            a = ranges[q, t, 0]
            b = ranges[q, t, 1]
            part[t] += project_gap_limits(b - a, pairs_slice(pairs, a, b), bodies, limit,
                                          h_total, accumulate, imp[a:b], bounds[t])
    count = 0
    for t in range(nt):
        count += part[t]
        if bounds[t, 0] < bound[0]:
            bound[0] = bounds[t, 0]
    return count

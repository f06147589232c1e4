"""Explicit pair and wall forces of the pair form, and the largest pair stiffness.

:func:`explicit_pair_forces` turns the per-pair resistances [force/velocity],
[torque/angular velocity] and central forces [force] into particle forces and
torques at given velocities (the conservative pair form of
:mod:`lubdyn.kernels.pair_pass`); its parallel variant accumulates in the
slab-and-colour phases, so every particle receives its contributions in list
order. :func:`max_stiffness` is the largest ``(squeeze + lookahead k)(1/m_i +
1/m_j)`` [1/time] (a maximum: exact in pieces).

Examples
--------
>>> import numpy as np
>>> from lubdyn.kernels.forces import max_stiffness
>>> from lubdyn.kernels.records import PairArrays, PairCoefficients, as_record
>>> one = np.ones(1)
>>> pairs = as_record(PairArrays(np.array([0]), np.array([1]), np.ones((1, 3)), *(one,) * 5))
>>> coef = as_record(PairCoefficients(np.array([2.0]), *(one,) * 4, np.array([10.0])))
>>> max_stiffness(1, pairs, coef, 0.1, np.array([0.5, 0.5]))  # (2 + 0.1 * 10) * (0.5 + 0.5)
3.0
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .records import coefficients_slice, pairs_slice
from .schedule import piece, schedule


@nb.njit(cache=True)
def explicit_pair_forces(n, pairs, coef, bodies, rotation, store, out):
    """Accumulate the pair-form forces (and torques) of the first ``n`` pairs at the
    current velocities.

    ``pairs`` (``PairArrays``), ``coef`` (``PairCoefficients``; ``stiffness`` not
    read), ``bodies`` (``Bodies``: ``vel``, and ``omg`` with ``rotation``; masses not
    read) are records of ``lubdyn.kernels.records``; ``out`` (``ForceSums``):
    ``force`` and, with ``rotation``, ``torque`` are added to; with ``store`` the
    force on i of each pair is written to ``pair_force[k]``.

    The loop is compiled once for each combination of ``rotation`` and ``store``
    (their branches folded away); all four perform the same operations in the
    same order as the loop with the flags tested per pair."""
    if rotation:
        if store:
            _pair_forces(n, pairs, coef, bodies, True, True, out)
        else:
            _pair_forces(n, pairs, coef, bodies, True, False, out)
    elif store:
        _pair_forces(n, pairs, coef, bodies, False, True, out)
    else:
        _pair_forces(n, pairs, coef, bodies, False, False, out)


@nb.njit(cache=True, inline="always")
def _pair_forces(n, pairs, coef, bodies, rotation, store, out):
    """The loop of :func:`explicit_pair_forces` (inlined into it, so that constant
    ``rotation`` and ``store`` fold its branches)."""
    pi, pj, e, r, ai, aj, shift, _gap = pairs
    sq, sh, pu, tw, f, _kst = coef
    vel, omg, _inv_m, _inv_i = bodies
    force, torque, pair_force = out
    for k in range(n):
        i = pi[k]
        j = pj[k]
        ex = e[k, 0]
        ey = e[k, 1]
        ez = e[k, 2]
        vx = vel[i, 0] - vel[j, 0] - shift[k]
        vy = vel[i, 1] - vel[j, 1]
        vz = vel[i, 2] - vel[j, 2]
        vn = vx * ex + vy * ey + vz * ez
        ux = vx - vn * ex
        uy = vy - vn * ey
        uz = vz - vn * ez
        asum = ai[k] + aj[k]
        li = r[k] * ai[k] / asum
        lj = r[k] * aj[k] / asum
        if rotation:
            sx = li * omg[i, 0] + lj * omg[j, 0]
            sy = li * omg[i, 1] + lj * omg[j, 1]
            sz = li * omg[i, 2] + lj * omg[j, 2]
            ux += ey * sz - ez * sy
            uy += ez * sx - ex * sz
            uz += ex * sy - ey * sx
        fn = f[k] - sq[k] * vn
        fx = fn * ex - sh[k] * ux
        fy = fn * ey - sh[k] * uy
        fz = fn * ez - sh[k] * uz
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
        force[j, 0] -= fx
        force[j, 1] -= fy
        force[j, 2] -= fz
        if store:
            pair_force[k, 0] = fx
            pair_force[k, 1] = fy
            pair_force[k, 2] = fz
        if rotation:
            cx = ey * fz - ez * fy
            cy = ez * fx - ex * fz
            cz = ex * fy - ey * fx
            dx = omg[i, 0] - omg[j, 0]
            dy = omg[i, 1] - omg[j, 1]
            dz = omg[i, 2] - omg[j, 2]
            dn = dx * ex + dy * ey + dz * ez
            tpx = pu[k] * (dx - dn * ex) + tw[k] * dn * ex
            tpy = pu[k] * (dy - dn * ey) + tw[k] * dn * ey
            tpz = pu[k] * (dz - dn * ez) + tw[k] * dn * ez
            torque[i, 0] += -li * cx - tpx
            torque[i, 1] += -li * cy - tpy
            torque[i, 2] += -li * cz - tpz
            torque[j, 0] += -lj * cx + tpx
            torque[j, 1] += -lj * cy + tpy
            torque[j, 2] += -lj * cz + tpz


@nb.njit(cache=True)
def explicit_wall_forces(n, walls, coef, vel, vwall, store, out):
    """Accumulate the forces of the first ``n`` particle-wall pairs at the velocities
    ``vel`` [length/time] (walls moving at ``vwall[w]``).

    ``walls`` (``WallArrays``; ``gap`` not read), ``coef`` (``WallCoefficients``;
    ``stiffness`` not read); ``out`` (``WallForceSums``): ``force`` [force] on the
    particles is added to, and with ``store`` the reaction on each wall to
    ``wall_force[w]``."""
    wp, ww, wnz, _gap = walls
    kn_arr, kt_arr, f, _kst = coef
    force, wall_force = out
    for k in range(n):
        p = wp[k]
        w = ww[k]
        nz = wnz[k]
        rx = vel[p, 0] - vwall[w, 0]
        ry = vel[p, 1] - vwall[w, 1]
        rz = vel[p, 2] - vwall[w, 2]
        fx = -kt_arr[k] * rx
        fy = -kt_arr[k] * ry
        fz = (f[k] - kn_arr[k] * rz * nz) * nz
        force[p, 0] += fx
        force[p, 1] += fy
        force[p, 2] += fz
        if store:
            wall_force[w, 0] -= fx
            wall_force[w, 1] -= fy
            wall_force[w, 2] -= fz


@nb.njit(cache=True)
def max_stiffness(n, pairs, coef, lookahead, inv_m):
    """``max_k (squeeze + lookahead k) (1/m_i + 1/m_j)`` [1/time] over the first ``n``
    pairs (``pairs``: ``PairArrays``, only ``i, j`` read; ``coef``:
    ``PairCoefficients``, only ``squeeze, stiffness`` read); ``lookahead`` [time],
    ``inv_m`` [1/mass]."""
    pi = pairs[0]
    pj = pairs[1]
    sq = coef[0]
    kst = coef[5]
    m = 0.0
    for k in range(n):
        x = (sq[k] + lookahead * kst[k]) * (inv_m[pi[k]] + inv_m[pj[k]])
        if x > m:
            m = x
    return m


@nb.njit(cache=True)
def max_wall_stiffness(n, walls, coef, lookahead, inv_m):
    """``max_k (normal + lookahead k) / m_p`` [1/time] over the first ``n`` wall pairs
    (``walls``: ``WallArrays``, only ``p`` read; ``coef``: ``WallCoefficients``,
    only ``normal, stiffness`` read)."""
    wp = walls[0]
    kn = coef[0]
    kst = coef[3]
    m = 0.0
    for k in range(n):
        x = (kn[k] + lookahead * kst[k]) * inv_m[wp[k]]
        if x > m:
            m = x
    return m


@nb.njit(parallel=True, cache=True)
def explicit_pair_forces_parallel(nt, sched, pairs, coef, bodies, rotation, store, out):
    """:func:`~lubdyn.kernels.forces.explicit_pair_forces` over the list in the phases
    of :func:`~lubdyn.kernels.schedule.schedule` (``sched``: a ``Schedule`` record;
    every particle receives its contributions in list order)."""
    offsets, ndom, min_block = sched
    force, torque, pair_force = out
    ranges, serial = schedule(offsets, ndom, min_block, nt)
    for q in range(ranges.shape[0]):
        if serial[q]:  # no parallel region for a short or serial block
            a = ranges[q, 0, 0]
            b = ranges[q, 0, 1]
            explicit_pair_forces(b - a, pairs_slice(pairs, a, b), coefficients_slice(coef, a, b),
                                 bodies, rotation, store,
                                 (force, torque, pair_force[a:b]))
            continue
        for t in nb.prange(nt):
            a = ranges[q, t, 0]
            b = ranges[q, t, 1]
            explicit_pair_forces(b - a, pairs_slice(pairs, a, b), coefficients_slice(coef, a, b),
                                 bodies, rotation, store,
                                 (force, torque, pair_force[a:b]))


@nb.njit(parallel=True, cache=True)
def max_stiffness_parallel(nt, n, pairs, coef, lookahead, inv_m):
    """:func:`~lubdyn.kernels.forces.max_stiffness` in equal pieces."""
    part = np.zeros(nt)
    for t in nb.prange(nt):
        s, b = piece(0, n, t, nt)
        part[t] = max_stiffness(b - s, pairs_slice(pairs, s, b), coefficients_slice(coef, s, b),
                                lookahead, inv_m)
    m = 0.0
    for t in range(nt):
        if part[t] > m:
            m = part[t]
    return m

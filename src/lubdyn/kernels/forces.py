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
>>> max_stiffness(1, np.array([0]), np.array([1]), np.array([2.0]), np.array([10.0]),
...               0.1, np.array([0.5, 0.5]))   # (2 + 0.1 * 10) * (0.5 + 0.5)
3.0
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .schedule import piece, schedule


@nb.njit(cache=True)
def explicit_pair_forces(n, pi, pj, e, r, ai, aj, shift, sq, sh, pu, tw, f, vel, omg,
                         rotation, force, torque, store, pair_force):
    """Accumulate the pair-form forces (and torques) at the current velocities."""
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
def explicit_wall_forces(n, wp, ww, wnz, kn_arr, kt_arr, f, vel, vwall, force, store,
                         wall_force):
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
def max_stiffness(n, pi, pj, sq, kst, lookahead, inv_m):
    """``max_k (squeeze + lookahead k) (1/m_i + 1/m_j)`` [1/time] over the pairs."""
    m = 0.0
    for k in range(n):
        x = (sq[k] + lookahead * kst[k]) * (inv_m[pi[k]] + inv_m[pj[k]])
        if x > m:
            m = x
    return m


@nb.njit(cache=True)
def max_wall_stiffness(n, wp, kn, kst, lookahead, inv_m):
    m = 0.0
    for k in range(n):
        x = (kn[k] + lookahead * kst[k]) * inv_m[wp[k]]
        if x > m:
            m = x
    return m


@nb.njit(parallel=True, cache=True)
def explicit_pair_forces_parallel(nt, offsets, ndom, min_block, pi, pj, e, r, ai, aj, shift,
                                  sq, sh, pu, tw, f, vel, omg, rotation, force, torque, store,
                                  pair_force):
    """:func:`~lubdyn.kernels.forces.explicit_pair_forces` in the phases
    of :func:`~lubdyn.kernels.schedule.schedule` (every particle receives its contributions in list
    order)."""
    ranges, serial = schedule(offsets, ndom, min_block, nt)
    for q in range(ranges.shape[0]):
        if serial[q]:  # no parallel region for a short or serial block
            a = ranges[q, 0, 0]
            b = ranges[q, 0, 1]
            explicit_pair_forces(b - a, pi[a:b], pj[a:b], e[a:b], r[a:b], ai[a:b], aj[a:b],
                                 shift[a:b], sq[a:b], sh[a:b], pu[a:b], tw[a:b], f[a:b],
                                 vel, omg, rotation, force, torque, store, pair_force[a:b])
            continue
        for t in nb.prange(nt):
            a = ranges[q, t, 0]
            b = ranges[q, t, 1]
            explicit_pair_forces(b - a, pi[a:b], pj[a:b], e[a:b], r[a:b], ai[a:b], aj[a:b],
                                 shift[a:b], sq[a:b], sh[a:b], pu[a:b], tw[a:b], f[a:b],
                                 vel, omg, rotation, force, torque, store, pair_force[a:b])


@nb.njit(parallel=True, cache=True)
def max_stiffness_parallel(nt, n, pi, pj, sq, kst, lookahead, inv_m):
    """:func:`~lubdyn.kernels.forces.max_stiffness` in equal pieces."""
    part = np.zeros(nt)
    for t in nb.prange(nt):
        s, b = piece(0, n, t, nt)
        part[t] = max_stiffness(b - s, pi[s:b], pj[s:b], sq[s:b], kst[s:b], lookahead, inv_m)
    m = 0.0
    for t in range(nt):
        if part[t] > m:
            m = part[t]
    return m

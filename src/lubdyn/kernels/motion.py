"""Position updates with periodic (Lees-Edwards aware) wrapping, and velocity kicks.

Per-particle kernels: ``x += dt v`` [length] (or the Velocity-Verlet
``x += dt v + dt^2 F/(2m)``), ``out = v + c F/m`` [length/time]; the parallel
variants run them on ``nt`` equal pieces of the particles (independent per
particle, so bit for bit), and report the largest squared speed with NaN
propagating as the serial kernels do.

Examples
--------
>>> import numpy as np
>>> from lubdyn.kernels.motion import advance_positions_kernel
>>> pos, vel = np.array([[9.9, 1.0, 1.0]]), np.array([[1.0, 0.0, 0.0]])
>>> box = (10.0, 10.0, 10.0, True, 0.0, 0.0)   # a BoxRecord (lubdyn.kernels.records)
>>> float(advance_positions_kernel(pos, vel, 0.2, box))
1.0
>>> pos.round(6).tolist()      # wrapped through the x face
[[0.1, 1.0, 1.0]]
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .schedule import piece


@nb.njit(cache=True, inline="always")
def _wrap(x, y, z, box):
    """A new position wrapped into the box (a ``BoxRecord``), and the x-velocity
    change of a particle crossing a Lees-Edwards boundary in z (shifted by the offset
    in x and by ``le_dv`` in v_x). Scalars only, so that it compiles into the caller's
    loop."""
    lx, ly, lz, periodic_z, le_offset, le_dv = box
    dvx = 0.0
    if periodic_z:
        if z >= lz:
            z -= lz
            x -= le_offset
            dvx = -le_dv
        elif z < 0.0:
            z += lz
            x += le_offset
            dvx = le_dv
    # a step moves far less than a box length: one conditional shift, no division
    # (the floor form only for positions that are far out, e.g. after an LE shift)
    if x >= lx or x < 0.0:
        x -= lx * np.floor(x / lx)
        if x >= lx:  # x / lx rounded up to the next integer: x was just below 0
            x -= lx
    if y >= ly or y < 0.0:
        y -= ly * np.floor(y / ly)
        if y >= ly:
            y -= ly
    return x, y, z, dvx


@nb.njit(cache=True)
def advance_positions_kernel(pos, vel, dt, box):
    """``x += dt v`` and wrap into the box (a ``BoxRecord`` of
    ``lubdyn.kernels.records``); returns the largest squared speed (NaN propagates).
    Crossing z with Lees-Edwards shifts x by the offset and v_x by ``le_dv = gdot
    Lz``."""
    vmax2 = 0.0
    for p in range(pos.shape[0]):
        v2 = vel[p, 0] * vel[p, 0] + vel[p, 1] * vel[p, 1] + vel[p, 2] * vel[p, 2]
        if not (v2 <= vmax2) and vmax2 == vmax2:  # a NaN speed sticks
            vmax2 = v2
        x, y, z, dvx = _wrap(pos[p, 0] + dt * vel[p, 0], pos[p, 1] + dt * vel[p, 1],
                             pos[p, 2] + dt * vel[p, 2], box)
        pos[p, 0] = x
        pos[p, 1] = y
        pos[p, 2] = z
        vel[p, 0] += dvx
    return vmax2


@nb.njit(cache=True)
def advance_positions_quadratic_kernel(pos, vel, force, inv_m, dt, box):
    """``x += dt v + dt^2/(2m) F`` (Velocity-Verlet position update) and wrap."""
    vmax2 = 0.0
    for p in range(pos.shape[0]):
        v2 = vel[p, 0] * vel[p, 0] + vel[p, 1] * vel[p, 1] + vel[p, 2] * vel[p, 2]
        if not (v2 <= vmax2) and vmax2 == vmax2:  # a NaN speed sticks
            vmax2 = v2
        c = 0.5 * dt * dt * inv_m[p]
        x, y, z, dvx = _wrap(pos[p, 0] + dt * vel[p, 0] + c * force[p, 0],
                             pos[p, 1] + dt * vel[p, 1] + c * force[p, 1],
                             pos[p, 2] + dt * vel[p, 2] + c * force[p, 2], box)
        pos[p, 0] = x
        pos[p, 1] = y
        pos[p, 2] = z
        vel[p, 0] += dvx
    return vmax2


@nb.njit(cache=True)
def kick_kernel(vel, force, inv_m, c, out):
    """``out = vel + c F / m`` (per particle)."""
    for p in range(vel.shape[0]):
        f = c * inv_m[p]
        out[p, 0] = vel[p, 0] + f * force[p, 0]
        out[p, 1] = vel[p, 1] + f * force[p, 1]
        out[p, 2] = vel[p, 2] + f * force[p, 2]


@nb.njit(cache=True)
def kick_average_kernel(vel, f0, f1, inv_m, c):
    """``vel += c (F0 + F1) / m`` in place."""
    for p in range(vel.shape[0]):
        f = c * inv_m[p]
        vel[p, 0] += f * (f0[p, 0] + f1[p, 0])
        vel[p, 1] += f * (f0[p, 1] + f1[p, 1])
        vel[p, 2] += f * (f0[p, 2] + f1[p, 2])


@nb.njit(cache=True, inline="always")
def _max_nan(part):
    """Largest entry; NaN if any is NaN (as the serial kernels report it)."""
    m = 0.0
    for t in range(part.shape[0]):
        if not (part[t] <= m) and m == m:
            m = part[t]
    return m


@nb.njit(parallel=True, cache=True)
def advance_positions_parallel(nt, pos, vel, dt, box):
    """:func:`~lubdyn.kernels.motion.advance_positions_kernel` in equal pieces."""
    part = np.zeros(nt)
    n = pos.shape[0]
    for t in nb.prange(nt):
        a, b = piece(0, n, t, nt)
        part[t] = advance_positions_kernel(pos[a:b], vel[a:b], dt, box)
    return _max_nan(part)


@nb.njit(parallel=True, cache=True)
def advance_positions_quadratic_parallel(nt, pos, vel, force, inv_m, dt, box):
    """:func:`~lubdyn.kernels.motion.advance_positions_quadratic_kernel` in
    equal pieces."""
    part = np.zeros(nt)
    n = pos.shape[0]
    for t in nb.prange(nt):
        a, b = piece(0, n, t, nt)
        part[t] = advance_positions_quadratic_kernel(pos[a:b], vel[a:b], force[a:b],
                                                     inv_m[a:b], dt, box)
    return _max_nan(part)


@nb.njit(parallel=True, cache=True)
def kick_parallel(nt, vel, force, inv_m, c, out):
    """:func:`~lubdyn.kernels.motion.kick_kernel` in equal pieces."""
    n = vel.shape[0]
    for t in nb.prange(nt):
        a, b = piece(0, n, t, nt)
        kick_kernel(vel[a:b], force[a:b], inv_m[a:b], c, out[a:b])


@nb.njit(parallel=True, cache=True)
def kick_average_parallel(nt, vel, f0, f1, inv_m, c):
    """:func:`~lubdyn.kernels.motion.kick_average_kernel` in equal pieces."""
    n = vel.shape[0]
    for t in nb.prange(nt):
        a, b = piece(0, n, t, nt)
        kick_average_kernel(vel[a:b], f0[a:b], f1[a:b], inv_m[a:b], c)

"""Position updates, periodic wrapping and the cheap per-step health checks."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def _wrap(x, y, z, lx, ly, lz, periodic_z, le_offset, le_dv):
    """A new position wrapped into the box, and the x-velocity change of a particle
    crossing a Lees-Edwards boundary in z (shifted by the offset in x and by
    ``le_dv`` in v_x). Scalars only, so that it compiles into the caller's loop."""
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
def advance_positions_kernel(pos, vel, dt, lx, ly, lz, periodic_z, le_offset, le_dv):
    """``x += dt v`` and wrap into the box; returns the largest squared speed (NaN
    propagates). Crossing z with Lees-Edwards shifts x by the offset and v_x by
    ``le_dv = gdot Lz``."""
    vmax2 = 0.0
    for p in range(pos.shape[0]):
        v2 = vel[p, 0] * vel[p, 0] + vel[p, 1] * vel[p, 1] + vel[p, 2] * vel[p, 2]
        if not (v2 <= vmax2) and vmax2 == vmax2:  # a NaN speed sticks
            vmax2 = v2
        x, y, z, dvx = _wrap(pos[p, 0] + dt * vel[p, 0], pos[p, 1] + dt * vel[p, 1],
                             pos[p, 2] + dt * vel[p, 2], lx, ly, lz, periodic_z, le_offset,
                             le_dv)
        pos[p, 0] = x
        pos[p, 1] = y
        pos[p, 2] = z
        vel[p, 0] += dvx
    return vmax2


@nb.njit(cache=True)
def advance_positions_quadratic_kernel(pos, vel, force, inv_m, dt, lx, ly, lz, periodic_z,
                                le_offset, le_dv):
    """``x += dt v + dt^2/(2m) F`` (Velocity-Verlet position update) and wrap."""
    vmax2 = 0.0
    for p in range(pos.shape[0]):
        v2 = vel[p, 0] * vel[p, 0] + vel[p, 1] * vel[p, 1] + vel[p, 2] * vel[p, 2]
        if not (v2 <= vmax2) and vmax2 == vmax2:  # a NaN speed sticks
            vmax2 = v2
        c = 0.5 * dt * dt * inv_m[p]
        x, y, z, dvx = _wrap(pos[p, 0] + dt * vel[p, 0] + c * force[p, 0],
                             pos[p, 1] + dt * vel[p, 1] + c * force[p, 1],
                             pos[p, 2] + dt * vel[p, 2] + c * force[p, 2],
                             lx, ly, lz, periodic_z, le_offset, le_dv)
        pos[p, 0] = x
        pos[p, 1] = y
        pos[p, 2] = z
        vel[p, 0] += dvx
    return vmax2


def le_params(state, boundary):
    """(le_offset, le_dv) for the position kernels."""
    from ..boundaries import LeesEdwards

    if isinstance(boundary, LeesEdwards):
        return state.le_offset, boundary.current_shear_rate() * state.box.lengths[2]
    return 0.0, 0.0


def advance_le_offset(state, boundary, dt) -> None:
    from ..boundaries import LeesEdwards

    if isinstance(boundary, LeesEdwards):
        lx, _, lz = state.box.lengths
        off = state.le_offset + boundary.current_shear_rate() * lz * dt
        state.le_offset = off - lx * np.floor(off / lx)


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


# ---------------------------------------------------------------------------- dispatch
# The integrators call these; ``threads > 1`` runs the per-particle kernels in equal
# pieces (:mod:`lubdyn.integrators.parallel_kernels`), with the same result.


def advance_positions(pos, vel, dt, lx, ly, lz, periodic_z, le_offset, le_dv, threads=1):
    """:func:`advance_positions_kernel` on ``threads`` threads."""
    if threads > 1:
        from .parallel_kernels import advance_positions_parallel

        return advance_positions_parallel(threads, pos, vel, dt, lx, ly, lz, periodic_z,
                                          le_offset, le_dv)
    return advance_positions_kernel(pos, vel, dt, lx, ly, lz, periodic_z, le_offset, le_dv)


def advance_positions_quadratic(pos, vel, force, inv_m, dt, lx, ly, lz, periodic_z,
                                le_offset, le_dv, threads=1):
    """:func:`advance_positions_quadratic_kernel` on ``threads`` threads."""
    if threads > 1:
        from .parallel_kernels import advance_positions_quadratic_parallel

        return advance_positions_quadratic_parallel(threads, pos, vel, force, inv_m, dt, lx,
                                                    ly, lz, periodic_z, le_offset, le_dv)
    return advance_positions_quadratic_kernel(pos, vel, force, inv_m, dt, lx, ly, lz,
                                              periodic_z, le_offset, le_dv)


def kick(vel, force, inv_m, c, out, threads=1):
    """:func:`kick_kernel` on ``threads`` threads."""
    if threads > 1:
        from .parallel_kernels import kick_parallel

        kick_parallel(threads, vel, force, inv_m, c, out)
    else:
        kick_kernel(vel, force, inv_m, c, out)


def kick_average(vel, f0, f1, inv_m, c, threads=1):
    """:func:`kick_average_kernel` on ``threads`` threads."""
    if threads > 1:
        from .parallel_kernels import kick_average_parallel

        kick_average_parallel(threads, vel, f0, f1, inv_m, c)
    else:
        kick_average_kernel(vel, f0, f1, inv_m, c)

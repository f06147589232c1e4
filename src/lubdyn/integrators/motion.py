"""Position updates and kicks as the integrators call them (``threads`` chooses
the serial or the parallel kernel of :mod:`lubdyn.kernels.motion`, with the same
result), and the Lees-Edwards offset and parameters of a step.

Positions are in [length], velocities in [length/time], the offset in [length].
"""

from __future__ import annotations

import numpy as np

from ..kernels.motion import (  # noqa: F401 (re-exported: the kernels' old home)
    advance_positions_kernel,
    advance_positions_parallel,
    advance_positions_quadratic_kernel,
    advance_positions_quadratic_parallel,
    kick_average_kernel,
    kick_average_parallel,
    kick_kernel,
    kick_parallel,
)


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


# ---------------------------------------------------------------------------- dispatch
# The integrators call these; ``threads > 1`` runs the per-particle kernels in equal
# pieces (the ``*_parallel`` kernels of lubdyn.kernels.motion), with the same result.


def advance_positions(pos, vel, dt, lx, ly, lz, periodic_z, le_offset, le_dv, threads=1):
    """:func:`advance_positions_kernel` on ``threads`` threads."""
    box = (lx, ly, lz, periodic_z, le_offset, le_dv)  # the kernels' Box record
    if threads > 1:
        return advance_positions_parallel(threads, pos, vel, dt, box)
    return advance_positions_kernel(pos, vel, dt, box)


def advance_positions_quadratic(pos, vel, force, inv_m, dt, lx, ly, lz, periodic_z,
                                le_offset, le_dv, threads=1):
    """:func:`advance_positions_quadratic_kernel` on ``threads`` threads."""
    box = (lx, ly, lz, periodic_z, le_offset, le_dv)  # the kernels' Box record
    if threads > 1:
        return advance_positions_quadratic_parallel(threads, pos, vel, force, inv_m, dt, box)
    return advance_positions_quadratic_kernel(pos, vel, force, inv_m, dt, box)


def kick(vel, force, inv_m, c, out, threads=1):
    """:func:`kick_kernel` on ``threads`` threads."""
    if threads > 1:
        kick_parallel(threads, vel, force, inv_m, c, out)
    else:
        kick_kernel(vel, force, inv_m, c, out)


def kick_average(vel, f0, f1, inv_m, c, threads=1):
    """:func:`kick_average_kernel` on ``threads`` threads."""
    if threads > 1:
        kick_average_parallel(threads, vel, f0, f1, inv_m, c)
    else:
        kick_average_kernel(vel, f0, f1, inv_m, c)

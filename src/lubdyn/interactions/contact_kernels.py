"""Per-contact kernels of the frictional contact law, with NumPy references.

A *contact* is an active pair whose surface gap ``s`` is below the roughness length
``delta_c a_e`` (``a_e = 2 a_i a_j/(a_i + a_j)``). The contact law works on the
index array ``k`` of its contacts in the pair geometry; every kernel here loops over
contacts independently (no contact reads or writes another's slot), so pieces of
the list can run in any order or in threads with the same result.

Notation (reduced units): ``e`` unit vector from j to i, ``l_i = r a_i/(a_i + a_j)``
and ``l_j = r - l_i`` the lever arms to the contact point, ``v = V_i - V_j - shift``
(Lees-Edwards image velocity removed), relative surface velocity at the contact
``u = v - (v.e) e + e x (l_i w_i + l_j w_j)`` [length/time] (the velocity of i's
surface relative to j's, tangential). A tangential force ``F`` on i (and ``-F`` on
j) at the contact point exerts the torques ``-l_i e x F`` on i and ``-l_j e x F``
on j: this is the conservative pair form of :mod:`lubdyn.interactions.base`, so
linear and angular momentum are conserved exactly.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def add_at_contacts(kidx, values, out):
    """``out[kidx[c]] += values[c]`` for every contact c (scalars)."""
    for c in range(kidx.shape[0]):
        out[kidx[c]] += values[c]


@nb.njit(cache=True)
def add_vectors_at_contacts(kidx, values, out):
    """``out[kidx[c], :] += values[c, :]`` for every contact c (3-vectors)."""
    for c in range(kidx.shape[0]):
        k = kidx[c]
        out[k, 0] += values[c, 0]
        out[k, 1] += values[c, 1]
        out[k, 2] += values[c, 2]


@nb.njit(cache=True)
def contact_velocities(kidx, pi, pj, e, r, ai, aj, shift, vel, omg, rotation, vn, ut):
    """Normal relative velocity ``vn[c] = v.e`` and tangential relative surface
    velocity ``ut[c] = u`` [length/time] of each contact (see the module docstring)."""
    for c in range(kidx.shape[0]):
        k = kidx[c]
        i = pi[k]
        j = pj[k]
        ex = e[k, 0]
        ey = e[k, 1]
        ez = e[k, 2]
        vx = vel[i, 0] - vel[j, 0] - shift[k]
        vy = vel[i, 1] - vel[j, 1]
        vz = vel[i, 2] - vel[j, 2]
        n = vx * ex + vy * ey + vz * ez
        ux = vx - n * ex
        uy = vy - n * ey
        uz = vz - n * ez
        if rotation:
            li = r[k] * ai[k] / (ai[k] + aj[k])
            lj = r[k] - li
            sx = li * omg[i, 0] + lj * omg[j, 0]
            sy = li * omg[i, 1] + lj * omg[j, 1]
            sz = li * omg[i, 2] + lj * omg[j, 2]
            ux += ey * sz - ez * sy
            uy += ez * sx - ex * sz
            uz += ex * sy - ey * sx
        vn[c] = n
        ut[c, 0] = ux
        ut[c, 1] = uy
        ut[c, 2] = uz


def contact_velocities_reference(kidx, pi, pj, e, r, ai, aj, shift, vel, omg):
    """NumPy restatement of :func:`contact_velocities` (``omg`` None: no rotation)."""
    i, j, ek = pi[kidx], pj[kidx], e[kidx]
    v = vel[i] - vel[j]
    v[:, 0] -= shift[kidx]
    vn = np.einsum("ca,ca->c", v, ek)
    u = v - vn[:, None] * ek
    if omg is not None:
        li = r[kidx] * ai[kidx] / (ai[kidx] + aj[kidx])
        lj = r[kidx] - li
        u = u + np.cross(ek, li[:, None] * omg[i] + lj[:, None] * omg[j])
    return vn, u


@nb.njit(cache=True)
def pair_kick_sums(n, pi, pj, e, r, ai, aj, kick, rotation, force, torque):
    """Per-particle force and torque of explicit pair force vectors ``kick[k]``
    (on i from j, acting at the contact point): ``F_i += kick``, ``F_j -= kick``,
    ``T_i -= l_i e x kick``, ``T_j -= l_j e x kick``. Serial, in pair order."""
    for k in range(n):
        fx = kick[k, 0]
        fy = kick[k, 1]
        fz = kick[k, 2]
        if fx == 0.0 and fy == 0.0 and fz == 0.0:
            continue
        i = pi[k]
        j = pj[k]
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
        force[j, 0] -= fx
        force[j, 1] -= fy
        force[j, 2] -= fz
        if rotation:
            ex = e[k, 0]
            ey = e[k, 1]
            ez = e[k, 2]
            li = r[k] * ai[k] / (ai[k] + aj[k])
            lj = r[k] - li
            cx = ey * fz - ez * fy
            cy = ez * fx - ex * fz
            cz = ex * fy - ey * fx
            torque[i, 0] -= li * cx
            torque[i, 1] -= li * cy
            torque[i, 2] -= li * cz
            torque[j, 0] -= lj * cx
            torque[j, 1] -= lj * cy
            torque[j, 2] -= lj * cz


def pair_kick_sums_reference(pi, pj, e, r, ai, aj, kick, n_particles):
    """NumPy restatement of :func:`pair_kick_sums` (with rotation)."""
    force = np.zeros((n_particles, 3))
    torque = np.zeros((n_particles, 3))
    li = r * ai / (ai + aj)
    lj = r - li
    c = np.cross(e, kick)
    np.add.at(force, pi, kick)
    np.add.at(force, pj, -kick)
    np.add.at(torque, pi, -li[:, None] * c)
    np.add.at(torque, pj, -lj[:, None] * c)
    return force, torque


def project_tangential(xi, e):
    """Rotate each spring stretch ``xi[c]`` into the plane normal to ``e[c]``,
    keeping its length (the contact normal turned since the stretch was stored)."""
    if not len(xi):
        return xi
    norm0 = np.linalg.norm(xi, axis=1)
    t = xi - np.einsum("ca,ca->c", xi, e)[:, None] * e
    norm1 = np.linalg.norm(t, axis=1)
    scale = np.divide(norm0, norm1, out=np.zeros_like(norm0), where=norm1 > 0)
    return t * scale[:, None]


def cap_to_cone(xi, limit):
    """Scale each ``xi[c]`` down to length ``limit[c]`` where it is longer (the
    Coulomb cone of the spring, ``k_t |xi| <= mu F_n``)."""
    if not len(xi):
        return xi
    norm = np.linalg.norm(xi, axis=1)
    over = norm > limit
    if np.any(over):
        xi = xi.copy()
        xi[over] *= (limit[over] / norm[over])[:, None]
    return xi

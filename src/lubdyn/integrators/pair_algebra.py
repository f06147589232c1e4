"""The conservative pair form and its exact backward-Euler update (the kernels'
old home; they live in :mod:`lubdyn.kernels` now).

Every implicit pair resistance is expressed through four scalars per pair
(``squeeze, shear, pump, twist`` [force/velocity], [torque/angular velocity]);
the force and torques they imply, the closed-form backward-Euler update of one
pair and the gap limiter are derived in :mod:`lubdyn.kernels.pair_pass`. This
module keeps the historical import names so that tests, plugins and notebooks
that import them from here keep working:

* :func:`pass_pairs_rot`, :func:`pass_pairs_trans`, :func:`pass_walls`: one
  Gauss-Seidel pass (:mod:`lubdyn.kernels.pair_pass`), taking typed records
  (:mod:`lubdyn.kernels.records`); :func:`sweep_pairs_rot`,
  :func:`sweep_pairs_trans` and :func:`sweep_walls` are the same passes under their
  old names, with the old positional arguments (the arrays one by one);
* :func:`explicit_pair_forces`, :func:`explicit_wall_forces`,
  :func:`max_stiffness`, :func:`max_wall_stiffness` (:mod:`lubdyn.kernels.forces`)
  and :func:`project_gap_limits`, :func:`project_wall_limits`
  (:mod:`lubdyn.kernels.gap_limit`), with their old positional arguments: each
  packs them into the kernel's records (the fields the kernel does not read are
  filled with any array of the right kind).

Examples
--------
>>> import inspect
>>> from lubdyn.integrators.pair_algebra import sweep_pairs_rot
>>> len(inspect.signature(sweep_pairs_rot.py_func).parameters)   # the old call
26
"""

from __future__ import annotations

import numba as nb

from ..kernels import forces, gap_limit
from ..kernels.pair_pass import pass_pairs_rot, pass_pairs_trans, pass_walls

# The old names and positional calls of the kernels ("sweep" now means only a
# parameter sweep; the kernels of lubdyn.kernels take typed records): each packs
# its arrays into the records (lubdyn.kernels.records) and runs the kernel.


@nb.njit(cache=True)
def sweep_pairs_rot(n, pi, pj, e, r, ai, aj, shift, sq, sh, pu, tw, f, kst, lookahead, h,
                    vel, omg, inv_m, inv_i, accumulate, imp, gap, limit, relax, store):
    """:func:`~lubdyn.kernels.pair_pass.pass_pairs_rot` with its arrays one by one."""
    pass_pairs_rot(n, (pi, pj, e, r, ai, aj, shift, gap),
                   (sq, sh, pu, tw, f, kst), (vel, omg, inv_m, inv_i),
                   (lookahead, h, limit, relax, accumulate), imp, store)


@nb.njit(cache=True)
def sweep_pairs_trans(n, pi, pj, e, shift, sq, sh, f, kst, lookahead, h, vel, inv_m,
                      accumulate, imp, gap, limit, relax, store):
    """:func:`~lubdyn.kernels.pair_pass.pass_pairs_trans` with its arrays one by one."""
    pass_pairs_trans(n, (pi, pj, e, gap, gap, gap, shift, gap),
                     (sq, sh, sq, sq, f, kst), (vel, vel, inv_m, inv_m),
                     (lookahead, h, limit, relax, accumulate), imp, store)


@nb.njit(cache=True)
def sweep_walls(n, wp, ww, wnz, kn_arr, kt_arr, f, kst, lookahead, h, vel, inv_m, vwall,
                accumulate, wall_imp, gap, limit, relax, store):
    """:func:`~lubdyn.kernels.pair_pass.pass_walls` with its arrays one by one."""
    pass_walls(n, (wp, ww, wnz, gap), (kn_arr, kt_arr, f, kst), (vel, vel, inv_m, inv_m),
               vwall, (lookahead, h, limit, relax, accumulate), wall_imp, store)


@nb.njit(cache=True)
def explicit_pair_forces(n, pi, pj, e, r, ai, aj, shift, sq, sh, pu, tw, f, vel, omg,
                         rotation, force, torque, store, pair_force):
    """:func:`~lubdyn.kernels.forces.explicit_pair_forces` with its arrays one by one."""
    forces.explicit_pair_forces(n, (pi, pj, e, r, ai, aj, shift, r),
                                (sq, sh, pu, tw, f, sq), (vel, omg, r, r), rotation, store,
                                (force, torque, pair_force))


@nb.njit(cache=True)
def explicit_wall_forces(n, wp, ww, wnz, kn_arr, kt_arr, f, vel, vwall, force, store,
                         wall_force):
    """:func:`~lubdyn.kernels.forces.explicit_wall_forces` with its arrays one by one."""
    forces.explicit_wall_forces(n, (wp, ww, wnz, f), (kn_arr, kt_arr, f, f), vel, vwall,
                                store, (force, wall_force))


@nb.njit(cache=True)
def max_stiffness(n, pi, pj, sq, kst, lookahead, inv_m):
    """:func:`~lubdyn.kernels.forces.max_stiffness` with its arrays one by one."""
    return forces.max_stiffness(n, (pi, pj, sq, sq, sq, sq, sq, sq), (sq, sq, sq, sq, sq, kst),
                                lookahead, inv_m)


@nb.njit(cache=True)
def max_wall_stiffness(n, wp, kn, kst, lookahead, inv_m):
    """:func:`~lubdyn.kernels.forces.max_wall_stiffness` with its arrays one by one."""
    return forces.max_wall_stiffness(n, (wp, wp, kn, kn), (kn, kn, kn, kst), lookahead, inv_m)


@nb.njit(cache=True)
def project_gap_limits(n, pi, pj, e, shift, gap, vel, inv_m, limit, accumulate, imp, h_total,
                       bound):
    """:func:`~lubdyn.kernels.gap_limit.project_gap_limits` with its arrays one by one."""
    return gap_limit.project_gap_limits(n, (pi, pj, e, gap, gap, gap, shift, gap),
                                        (vel, vel, inv_m, inv_m), limit, h_total, accumulate,
                                        imp, bound)


@nb.njit(cache=True)
def project_wall_limits(n, wp, ww, wnz, gap, vel, vwall, limit, accumulate, wall_imp, inv_m,
                        h_total, bound):
    """:func:`~lubdyn.kernels.gap_limit.project_wall_limits` with its arrays one by one."""
    return gap_limit.project_wall_limits(n, (wp, ww, wnz, gap), (vel, vel, inv_m, inv_m), vwall,
                                         limit, h_total, accumulate, wall_imp, bound)


__all__ = ["pass_pairs_rot", "pass_pairs_trans", "pass_walls", "sweep_pairs_rot",
           "sweep_pairs_trans", "sweep_walls", "explicit_pair_forces", "explicit_wall_forces",
           "max_stiffness", "max_wall_stiffness", "project_gap_limits", "project_wall_limits"]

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
  :func:`max_stiffness`, :func:`max_wall_stiffness` (:mod:`lubdyn.kernels.forces`);
* :func:`project_gap_limits`, :func:`project_wall_limits`
  (:mod:`lubdyn.kernels.gap_limit`).

Examples
--------
>>> import inspect
>>> from lubdyn.integrators.pair_algebra import sweep_pairs_rot
>>> len(inspect.signature(sweep_pairs_rot.py_func).parameters)   # the old call
26
"""

from __future__ import annotations

import numba as nb

from ..kernels.forces import (
    explicit_pair_forces,
    explicit_wall_forces,
    max_stiffness,
    max_wall_stiffness,
)
from ..kernels.gap_limit import project_gap_limits, project_wall_limits
from ..kernels.pair_pass import pass_pairs_rot, pass_pairs_trans, pass_walls

# The old names and positional calls of the pass kernels ("sweep" now means only a
# parameter sweep): each packs its arrays into the records (lubdyn.kernels.records)
# and runs the pass.


@nb.njit(cache=True)
def sweep_pairs_rot(n, pi, pj, e, r, ai, aj, shift, sq, sh, pu, tw, f, kst, lookahead, h,
                    vel, omg, inv_m, inv_i, accumulate, imp, gap, limit, relax, store):
    """:func:`~lubdyn.kernels.pair_pass.pass_pairs_rot` with its arrays one by one."""
    pass_pairs_rot(n, (pi, pj, e, r, ai, aj, shift, gap),
                   (sq, sh, pu, tw, f, kst), (vel, omg, inv_m, inv_i),
                   lookahead, h, limit, relax, accumulate, imp, store)


@nb.njit(cache=True)
def sweep_pairs_trans(n, pi, pj, e, shift, sq, sh, f, kst, lookahead, h, vel, inv_m,
                      accumulate, imp, gap, limit, relax, store):
    """:func:`~lubdyn.kernels.pair_pass.pass_pairs_trans` with its arrays one by one."""
    pass_pairs_trans(n, (pi, pj, e, gap, gap, gap, shift, gap),
                     (sq, sh, sq, sq, f, kst), (vel, vel, inv_m, inv_m),
                     lookahead, h, limit, relax, accumulate, imp, store)


@nb.njit(cache=True)
def sweep_walls(n, wp, ww, wnz, kn_arr, kt_arr, f, kst, lookahead, h, vel, inv_m, vwall,
                accumulate, wall_imp, gap, limit, relax, store):
    """:func:`~lubdyn.kernels.pair_pass.pass_walls` with its arrays one by one."""
    pass_walls(n, (wp, ww, wnz, gap), (kn_arr, kt_arr, f, kst), vel,
               inv_m, vwall, lookahead, h, limit, relax, accumulate, wall_imp, store)

__all__ = ["pass_pairs_rot", "pass_pairs_trans", "pass_walls", "sweep_pairs_rot",
           "sweep_pairs_trans", "sweep_walls", "explicit_pair_forces", "explicit_wall_forces",
           "max_stiffness", "max_wall_stiffness", "project_gap_limits", "project_wall_limits"]

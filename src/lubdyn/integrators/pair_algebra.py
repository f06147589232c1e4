"""The conservative pair form and its exact backward-Euler update (the kernels'
old home; they live in :mod:`lubdyn.kernels` now).

Every implicit pair resistance is expressed through four scalars per pair
(``squeeze, shear, pump, twist`` [force/velocity], [torque/angular velocity]);
the force and torques they imply, the closed-form backward-Euler update of one
pair and the gap limiter are derived in :mod:`lubdyn.kernels.pair_pass`. This
module keeps the historical import names so that tests, plugins and notebooks
that import them from here keep working:

* :func:`pass_pairs_rot`, :func:`pass_pairs_trans`, :func:`pass_walls`: one
  Gauss-Seidel pass (:mod:`lubdyn.kernels.pair_pass`); ``sweep_pairs_rot``,
  ``sweep_pairs_trans`` and ``sweep_walls`` are the same functions under their
  old names;
* :func:`explicit_pair_forces`, :func:`explicit_wall_forces`,
  :func:`max_stiffness`, :func:`max_wall_stiffness` (:mod:`lubdyn.kernels.forces`);
* :func:`project_gap_limits`, :func:`project_wall_limits`
  (:mod:`lubdyn.kernels.gap_limit`).

Examples
--------
>>> from lubdyn.integrators import pair_algebra
>>> from lubdyn.kernels import pair_pass
>>> pair_algebra.sweep_pairs_rot is pair_pass.pass_pairs_rot
True
"""

from __future__ import annotations

from ..kernels.forces import (
    explicit_pair_forces,
    explicit_wall_forces,
    max_stiffness,
    max_wall_stiffness,
)
from ..kernels.gap_limit import project_gap_limits, project_wall_limits
from ..kernels.pair_pass import pass_pairs_rot, pass_pairs_trans, pass_walls

#: old names of the pass kernels ("sweep" now means only a parameter sweep)
sweep_pairs_rot = pass_pairs_rot
sweep_pairs_trans = pass_pairs_trans
sweep_walls = pass_walls

__all__ = ["pass_pairs_rot", "pass_pairs_trans", "pass_walls", "sweep_pairs_rot",
           "sweep_pairs_trans", "sweep_walls", "explicit_pair_forces", "explicit_wall_forces",
           "max_stiffness", "max_wall_stiffness", "project_gap_limits", "project_wall_limits"]

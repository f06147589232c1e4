"""Old import path of the parallel kernels (they live in :mod:`lubdyn.kernels`).

Each parallel kernel now sits beside its serial one: the passes in
:mod:`lubdyn.kernels.pair_pass`, the explicit forces in
:mod:`lubdyn.kernels.forces`, the limiter in :mod:`lubdyn.kernels.gap_limit`, the
geometry pass in :mod:`lubdyn.kernels.geometry`, positions and kicks in
:mod:`lubdyn.kernels.motion`, the displacement check in
:mod:`lubdyn.kernels.neighbours`, the schedule and thread configuration in
:mod:`lubdyn.kernels.schedule`. The law kernels have no parallel variants any more:
the model's executor runs any law on pieces of the pair list. This module only
re-exports the kernels under their old names.

Examples
--------
>>> from lubdyn.integrators import parallel_kernels
>>> from lubdyn.kernels.pair_pass import pass_pairs_rot_parallel
>>> parallel_kernels.sweep_pairs_rot_parallel is pass_pairs_rot_parallel
True
"""

from __future__ import annotations

from ..kernels.forces import explicit_pair_forces_parallel, max_stiffness_parallel
from ..kernels.gap_limit import project_gap_limits_parallel
from ..kernels.geometry import active_pairs_parallel
from ..kernels.motion import (
    advance_positions_parallel,
    advance_positions_quadratic_parallel,
    kick_average_parallel,
    kick_parallel,
)
from ..kernels.neighbours import max_displacement_sq_parallel
from ..kernels.pair_pass import pass_pairs_rot_parallel, pass_pairs_trans_parallel
from ..kernels.schedule import (
    DEFAULT_MIN_BLOCK,
    OVERFLOW_COLOUR,
    check_threads,
    configure_threads,
    max_threads,
    zero_rows_parallel,
)

sweep_pairs_rot_parallel = pass_pairs_rot_parallel
sweep_pairs_trans_parallel = pass_pairs_trans_parallel

__all__ = ["DEFAULT_MIN_BLOCK", "OVERFLOW_COLOUR", "active_pairs_parallel",
           "advance_positions_parallel", "advance_positions_quadratic_parallel",
           "check_threads", "configure_threads", "explicit_pair_forces_parallel",
           "kick_average_parallel", "kick_parallel", "max_displacement_sq_parallel",
           "max_stiffness_parallel", "max_threads", "pass_pairs_rot_parallel",
           "pass_pairs_trans_parallel", "project_gap_limits_parallel",
           "sweep_pairs_rot_parallel", "sweep_pairs_trans_parallel", "zero_rows_parallel"]

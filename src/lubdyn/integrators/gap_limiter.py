"""The gap limiter's passes, as the semi-implicit step calls them.

A pass visits the pairs, then the particle-wall pairs, and applies a central,
momentum-conserving impulse to every pair (or wall pair) whose gap would close by
more than the fraction ``gap_limit`` within the step at the current velocities
(``lim = gap_limit / dt`` [1/time]); the kernels are in
:mod:`lubdyn.kernels.gap_limit`. A pass that corrects nothing certifies a
lower bound [length] on every post-step gap.
"""

from __future__ import annotations

import numpy as np

from ..kernels.gap_limit import (
    project_gap_limits,
    project_gap_limits_parallel,
    project_wall_limits,
)

_DUMMY_IMP = np.zeros((1, 3))
_DUMMY_WIMP = np.zeros((2, 3))


def projection_pass(dt, model, g, gn, wl, wn, v, inv_m, lim, coff, accumulate, imp, wimp,
                    bound) -> int:
    """One gap-limiter pass over the pairs, then the wall pairs, on ``v`` in place;
    returns the corrections made and lowers ``bound[0]`` to the certified post-step
    gap. ``coff``: block offsets of the parallel pass (None: serial)."""
    bound[0] = np.inf
    c = 0
    bodies = (v, v, inv_m, inv_m)  # Bodies record: the angular fields are not read
    if gn and coff is not None:
        c += project_gap_limits_parallel(model.threads,
                                         (coff, g.n_domains, model.parallel_min_block),
                                         g.record(), bodies, lim, dt, accumulate, imp, bound)
    elif gn:
        c += project_gap_limits(gn, g.record(), bodies, lim, dt, accumulate, imp, bound)
    if wn:
        c += project_wall_limits(wn, wl.record(), bodies, model.vwall, lim, dt, accumulate,
                                 wimp, bound)
    return c


def limiter_would_act(dt, model, g, gn, wl, wn, v, inv_m, lim, coff) -> tuple[bool, float]:
    """Whether the gap limiter would correct the velocities ``v`` (a dry pass of the
    projection on a copy), and the certified gap bound of that pass."""
    bound = np.full(1, np.inf)
    c = projection_pass(dt, model, g, gn, wl, wn, v.copy(), inv_m, lim, coff, False,
                        _DUMMY_IMP, _DUMMY_WIMP, bound)
    return c > 0, float(bound[0])

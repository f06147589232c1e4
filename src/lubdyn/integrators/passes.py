"""One Gauss-Seidel pass of the semi-implicit step, as :class:`SemiImplicit` calls it.

A pass visits the active particle pairs once, in the list order of the
neighbour finder, and applies the exact backward-Euler update of each pair in
place (:mod:`lubdyn.kernels.pair_pass`); then it visits the particle-wall pairs.
With rotation the pair update couples velocities [length/time] and angular
velocities [1/time]; without, only the translational block is solved. When the
model runs threads and the geometry carries its block offsets, the pairs go
through the block-parallel kernel, bit for bit the serial pass.

"Pass" (or "iteration") always means this; "sweep" means a parameter sweep.
"""

from __future__ import annotations

from ..kernels.pair_pass import (
    pass_pairs_rot,
    pass_pairs_rot_parallel,
    pass_pairs_trans,
    pass_pairs_trans_parallel,
    pass_walls,
)


def one_pass(model, state, gn, wn, coff, v, w, h, lookahead, accumulate, imp, wimp, lim,
             relax, store, wstore) -> None:
    """One pass over the first ``gn`` pairs of ``model.geometry`` and the first ``wn``
    wall pairs of ``model.walls``, updating ``v`` (and ``w`` unless None) in place.

    ``h`` is the sub-step [time], ``lookahead`` the linearisation time of the
    central forces [time], ``lim`` the gap limiter's rate [1/time] (0: off),
    ``relax``/``store``/``wstore`` the over-relaxed block Gauss-Seidel weight and
    the impulses of the previous pass (see :func:`~lubdyn.kernels.pair_pass.
    pass_pairs_rot`); with ``accumulate`` the impulses [force time] are added to
    ``imp`` (per pair) and ``wimp`` (per wall). ``coff``: block offsets of the
    active list for the block-parallel pass, or None (serial).
    """
    g = model.geometry
    res, frc = model.res, model.forces
    params = (lookahead, h, lim, relax, accumulate)                              # PassParams
    if gn:
        # the records of lubdyn.kernels.records, built as plain tuples (fields in order)
        pairs = (g.i, g.j, g.e, g.r, g.ai, g.aj, g.shift, g.s)                 # PairArrays
        coef = (res.squeeze, res.shear, res.pump, res.twist, frc.force,
                frc.stiffness)                                                   # PairCoefficients
        # without rotation the angular fields are not read: any (N, 3) / (N,) arrays
        bodies = ((v, w, state.inv_m, state.inv_i) if w is not None else
                  (v, v, state.inv_m, state.inv_m))                              # Bodies
        run = pass_pairs_rot if w is not None else pass_pairs_trans
        if coff is not None:
            run = pass_pairs_rot_parallel if w is not None else pass_pairs_trans_parallel
            run(model.threads, (coff, g.n_domains, model.parallel_min_block),   # Schedule
                pairs, coef, bodies, params, imp, store)
        else:
            run(gn, pairs, coef, bodies, params, imp, store)
    if wn:
        wl = model.walls
        pass_walls(wn, (wl.p, wl.wall, wl.nz, wl.h),                            # WallArrays
                   (model.wres.normal, model.wres.tangential, model.wforces.force,
                    model.wforces.stiffness),                                    # WallCoefficients
                   (v, v, state.inv_m, state.inv_m), model.vwall, params, wimp,  # Bodies
                   wstore)

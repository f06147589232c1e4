"""How laws with history (frictional contacts) enter the semi-implicit step.

The explicit tangential pair forces of the ``pair_kick`` laws become per-particle
force and torque kicks, applied with the body forces before each pass
(``V += h F/m``, ``w += h T/I``), so the pass kernels are unchanged. After each
solve the contact laws compare every contact with the Coulomb return map at the
solved velocities (:mod:`lubdyn.interactions.contact_slip`): sticking contacts whose
force would leave the cone slide, sliding ones whose trial force falls short of the
bound along their friction force stick again, and the step is solved again (the
resistances and kicks refreshed) while any change. Re-sticking is allowed in the
first ``RESTICK_ROUNDS`` rounds of a step, then contacts only switch from sticking
to sliding, so this ends, after at most ``MAX_SLIP_ROUNDS`` rounds.
"""

from __future__ import annotations

#: largest number of re-solves of one step for contacts that change state
MAX_SLIP_ROUNDS = 20


def contact_kicks(model, state, accel):
    """``[accel, alpha]``: the body-force acceleration plus the pair kicks
    [length/time^2], and the angular acceleration of the kick torques
    [1/time^2] (None without rotation)."""
    kick = model.pair_kicks(state)
    if kick is None:
        return [accel, None]
    f, t = kick
    a = f * state.inv_m[:, None]
    if accel is not None:
        a = a + accel
    alpha = None if t is None else t * state.inv_i[:, None]
    return [a, alpha]


def solve_slip(model, state, control, run, stiffness, kicks, accel, res, spent, checked,
               lookahead):
    """Re-solve while contacts switch between sticking and sliding; returns the final (res, spent,
    checked) with the sweeps of every round counted."""
    if lookahead <= 0.0:
        return res, spent, checked
    for _ in range(MAX_SLIP_ROUNDS):
        if not model.update_slip(state, res.v, res.w):
            break
        model.refresh_resistances(state)
        kicks[:] = contact_kicks(model, state, accel)
        res, more, checked = control.solve(run, stiffness)
        spent += more
    return res, spent, checked

"""The Coulomb return map of the frictional springs in the semi-implicit step.

A frictional spring (the tangential spring of a contact, or a rolling spring) with
stretch ``xi`` [length, or rad] at the start of the step, stiffness ``k`` and bound
``L`` on its force (``mu F_n``) is, in the backward-Euler step of length ``h``,
the radial return of its *trial* force at the solved velocities ``u'``:

    F_tr = -k (xi + h u') - gamma u'
    F    = F_tr                     if |F_tr| <= L   (sticks)
    F    = L F_tr / |F_tr|          otherwise        (slides)

(the elastic-plastic spring integrated by backward Euler; ``gamma`` the dashpot).
``F`` depends on the velocities the step solves for, and those on ``F``. The
semi-implicit step finds this fixed point by an active set: a sticking spring
enters the solve implicitly (``k h`` in the resistance, ``-k xi`` explicit), a
sliding one as the explicit force ``L f`` along its direction ``f``; after each
solve :func:`switch` compares every spring with the return map at the solved
velocities and the step is solved again while any changes:

* a sticking spring whose trial force leaves the cone, ``|F_tr| > L``, slides
  along ``F_tr``;
* a sliding spring whose trial force no longer reaches the bound along its own
  force, ``F_tr . f < L``, sticks again. For a spring on the cone this is
  ``u' . f > 0``: the solved slip no longer runs against the friction force (the
  driving fell below ``L`` or turned). The magnitude ``|F_tr|`` alone is not a test
  here: with ``k h`` large against the resistance of the contact the term
  ``-k h u'`` of the *sliding* velocity carries ``|F_tr|`` beyond ``L`` whatever
  the direction of ``u'`` (a reversed or sideways slip), and a contact that once
  slid would slide for ever, back and forth;
* a spring that goes on sliding keeps the direction it has in this step (that of
  its stretch at the start, or of its trial force when it started to slide); the
  return map's direction at the final velocities is the one it starts the next
  step with (below). Turning the sliders to their trial at every re-solve made
  the rounds churn (at phi = 0.56, three times the solves) for no gain.

For a single spring loaded along its force the two tests are exact complements
(``|F_stick| <= L`` of the sticking solve if and only if ``F_tr . f < L`` of the
sliding one), so the map settles in one extra solve. Coupled springs may need
more, and a spring can be pushed back and forth by its neighbours' switches:
each spring may stick again once per step, and only in the first
``RESTICK_ROUNDS`` rounds; after that it only switches from sticking to sliding
(as the earlier one-way scheme did), so the rounds end (at most three switches
per spring; in the dense Lees-Edwards box at phi = 0.56 about 4-5 solves per
step).

At the end of the step the stretch is the return map at the final velocities:
sticking ``xi + h u'`` (cut back to the cone), sliding the stretch of the bound
along the trial force, ``-(L/k) F_tr/|F_tr|``; the spring starts the next step in
the state it ended in.
"""

from __future__ import annotations

import numpy as np

#: solve rounds of a step in which a sliding spring may stick again (then only
#: sticking -> sliding, so that the rounds end)
RESTICK_ROUNDS = 10
#: relative margin of the cone tests (round-off)
MARGIN = 1e-12


def _norm(v):
    return np.sqrt(np.einsum("ca,ca->c", v, v))


def switch(trial, active, slide, slide_force, limit, restick: bool, restuck=None) -> int:
    """One round of the return map at the solved velocities.

    ``trial`` (m, 3): the trial force of each spring at the velocities just solved
    [force]; ``active`` (m,) bool: friction acts; ``slide`` (m,) bool and
    ``slide_force`` (m, 3) [force]: the state the solve used, updated in place;
    ``limit`` (m,): the bound L [force]; ``restick``: sliding springs may stick;
    ``restuck`` (m,) bool or None: the springs that already stuck again in this
    step (updated in place); each may do so once per step, so that a spring that
    is pushed back and forth by its neighbours' switches ends sliding.
    Returns how many springs changed state (0: the solve is consistent, nothing is
    touched). A spring that goes on sliding keeps its direction for the step."""
    if not len(limit):
        return 0
    mag = _norm(trial)
    stick = active & ~slide
    over = stick & (mag > limit * (1.0 + MARGIN))
    back = np.zeros_like(over)
    if restick:
        safe = np.where(limit > 0.0, limit, 1.0)
        along = np.einsum("ca,ca->c", trial, slide_force) / safe
        back = active & slide & (along < limit * (1.0 - MARGIN))
        if restuck is not None:
            back &= ~restuck
            restuck |= back
    changed = int(over.sum() + back.sum())
    if not changed:
        return 0
    go = over & (mag > 0.0)
    slide_force[go] = trial[go] * (limit[go] / mag[go])[:, None]
    slide[over] = True
    slide[back] = False
    slide_force[back] = 0.0
    return changed


def advance(step_stretch, trial, stiffness, active, slide, slide_force, limit):
    """The stretch each spring ends the step with and whether it slides then.

    ``step_stretch`` (m, 3): ``xi + h u'``, the stretch a sticking spring reaches
    over the step [length]; ``trial`` (m, 3): its trial force [force];
    ``stiffness`` k (scalar or (m,)) [force/length]. Sticking: ``step_stretch``
    cut back to the cone; sliding: ``-(L/k) F_tr/|F_tr|``, or along the applied
    force where the trial does not point along it (a state the rounds did not
    settle). Inactive springs: zero. Returns ``(xi_new, next_slide)``."""
    k = np.broadcast_to(np.asarray(stiffness, float), limit.shape)
    ksafe = np.where(k > 0.0, k, 1.0)
    m = len(limit)
    xi_new = np.zeros((m, 3))
    stick = active & ~slide
    xi_new[stick] = step_stretch[stick]
    mag = _norm(step_stretch)
    cone = limit / ksafe
    over = stick & (mag > cone)
    xi_new[over] *= (cone[over] / mag[over])[:, None]
    sl = active & slide
    tmag = _norm(trial)
    fmag = _norm(slide_force)
    along = np.einsum("ca,ca->c", trial, slide_force)
    use_trial = sl & (tmag > 0.0) & (along > 0.0)
    use_force = sl & ~use_trial & (fmag > 0.0)
    xi_new[use_trial] = -trial[use_trial] * (cone[use_trial] / tmag[use_trial])[:, None]
    xi_new[use_force] = -slide_force[use_force] * (cone[use_force]
                                                   / fmag[use_force])[:, None]
    return xi_new, sl.copy()

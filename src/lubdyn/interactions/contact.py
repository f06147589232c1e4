"""Frictional contacts between particles: spring-dashpot, Coulomb slip, critical load.

Two spheres touch when their surface gap ``s`` falls below the roughness length
``delta_c a_e`` (``a_e = 2 a_i a_j/(a_i + a_j)``; asperities meet before the smooth
surfaces would). At a contact (Cundall and Strack 1979, as used for suspensions by
Mari, Seto, Morris and Denn, J. Rheol. 58, 1693, 2014):

* normal: a linear spring ``F_n = k_n (delta_c a_e - s)`` [force] (repulsive, along
  e) and a dashpot ``-gamma_n v_n``;
* tangential: a spring ``-k_t xi`` on the stretch ``xi`` [length], the time
  integral of the relative surface velocity ``u`` while the contact lasts, kept in
  the tangent plane, and a dashpot ``-gamma_t u``;
* Coulomb: ``|F_t| <= mu F_n``. A contact whose tangential force would exceed it
  slides with ``|F_t| = mu F_n``, and its spring is cut back to ``k_t |xi| = mu F_n``;
* critical load model (Seto et al., PRL 111, 218301, 2013; Mari et al. 2014):
  friction acts only at contacts with ``F_n > f_cl``; others are frictionless
  (normal force only). Above it the Coulomb bound is ``mu (F_n - f_cl)`` (the
  default ``cap = "excess"``, as in the authors' own code, LF-DEM: the tangential
  force grows from zero as the load passes F_CL) or ``mu F_n`` (``cap = "full"``,
  the bound jumps to ``mu F_CL`` there). ``f_cl = 0`` is constant friction (both
  caps agree), ``mu = 0`` frictionless.

``F_n`` in the Coulomb and critical-load tests is the normal spring force of the
contact at the start of the step (not its dashpot, not the repulsion). Lubrication
keeps acting at the gap ``s`` (its own
regularisation), so contact begins where the lubrication resistance is still
finite, as with the regularised lubrication of Mari et al.; the default
``delta_c = 1e-3`` is their regularisation length.

How the law enters the semi-implicit step (see docs/friction.md): the normal spring
is a ``pair_force`` with stiffness ``k_n`` (implicit through the integrator's
lookahead), the dashpots add to ``squeeze`` and ``shear``, and the tangential spring
is backward Euler, ``F_t = -k_t (xi + h u')``: it adds ``k_t h`` to ``shear``
(``h`` the lookahead, ``dt``) and an explicit ``pair_kick`` ``-k_t xi`` (a sliding
contact: its Coulomb force and no implicit part). After each solve the contacts
are compared with the Coulomb return map at the solved velocities
(:mod:`lubdyn.interactions.contact_slip`): sticking ones whose force would leave
the cone slide, sliding ones whose trial force no longer reaches the bound along
their friction force stick again, and the step is solved again while any change.
Then the stretches are advanced with the converged velocities and stored by
particle pair (:mod:`lubdyn.interactions.contact_history`).
"""

from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np

from ..errors import SceneError
from ..units import param
from ._validators import non_negative, positive
from .base import PAIR_FORCE, PAIR_KICK, PAIR_RESISTANCE
from .contact_history import ContactHistory
from .contact_kernels import (
    add_at_contacts,
    add_vectors_at_contacts,
    cap_to_cone,
    contact_velocities,
    project_tangential,
)
from .contact_params import CAPS, ContactParameters
from .contact_rolling import RollingFriction
from .contact_slip import RESTICK_ROUNDS, advance, switch

__all__ = ["CAPS", "FrictionalContact"]



class _StepContacts:
    """The contacts of the current step (indices into the pair geometry) and their
    per-contact arrays; rebuilt by :meth:`FrictionalContact.begin_step`."""

    def __init__(self):
        self.k = np.zeros(0, np.int64)
        self.fn = np.zeros(0)          # normal spring force at the start [force]
        self.fric = np.zeros(0, bool)  # friction acts (mu > 0 and F_n > f_cl)
        self.limit = np.zeros(0)       # Coulomb bound on |F_t| [force]
        self.slide = np.zeros(0, bool)
        self.restuck = np.zeros(0, bool)  # stuck again in this step (once at most)
        self.xi = np.zeros((0, 3))     # spring stretch, pair orientation [length]
        self.slide_force = np.zeros((0, 3))
        self.lookahead = 0.0
        self.rounds = 0                # solves of this step checked by update_slip
        self.n_particles = 0
        self.record = None             # the last step's contact forces (observables)


@attrs.frozen
class FrictionalContact(ContactParameters):
    """Frictional particle contacts (registered as ``type = "contact"``).

    Parameters
    ----------
    kn : normal spring stiffness k_n [force/length]
    kt : tangential spring stiffness k_t [force/length] (default ``kn / 2``)
    mu : friction coefficient [dimensionless] (0: frictionless contacts)
    f_cl : critical load F_CL [force]: friction only where ``F_n > f_cl`` (0:
        constant friction)
    cap : the Coulomb bound above the critical load: ``"excess"`` (default,
        ``|F_t| <= mu (F_n - f_cl)``, Seto et al. 2013 and Mari et al. 2014 as
        implemented in their code) or ``"full"`` (``|F_t| <= mu F_n``)
    gamma_n, gamma_t : normal and tangential dashpots [force/velocity] (default 0;
        the lubrication already damps)
    delta_c : roughness length, in units of a_e [dimensionless] (default 1e-3)
    mu_r : rolling friction coefficient [dimensionless] (default 0: none): a rolling
        torque capped at ``mu_r L a_e`` (``lubdyn.interactions.contact_rolling``)
    kr : rolling stiffness k_r [force/length] (default k_t): torque ``-k_r a_e^2
        theta`` on the rolling angle theta

    Examples
    --------
    Two spheres a tenth of the roughness length apart push each other apart with
    ``k_n (delta_c - s)``:

    >>> import numpy as np
    >>> from lubdyn import Box, State
    >>> from lubdyn.geometry import PairGeometry
    >>> from lubdyn.interactions import PairForces
    >>> from lubdyn.interactions.contact import FrictionalContact
    >>> st = State.from_arrays([[5, 5, 5], [7.0001, 5, 5]], radii=1.0, box=Box((20,) * 3))
    >>> g = PairGeometry()
    >>> g.update(st, np.array([1]), np.array([0]), 1, 3.0, np.inf, 0.0)
    >>> law = FrictionalContact(kn=1e4, mu=0.5, delta_c=1e-3)
    >>> law.begin_step(g, st, 0.0)
    >>> out = PairForces.zeros(1)
    >>> law.add_pair_force(g, st, out)
    >>> round(float(out.force[0]), 6), float(out.stiffness[0])
    (9.0, 10000.0)
    """

    roles: ClassVar[frozenset[str]] = frozenset({PAIR_FORCE, PAIR_RESISTANCE, PAIR_KICK})
    described: ClassVar[tuple[str, ...]] = (*ContactParameters.described, "mu_r", "kr")

    delta_c: float = param("dimensionless", default=1e-3, converter=float, validator=positive,
                           doc="roughness length (contact below s = delta_c a_e)")
    mu_r: float = param("dimensionless", default=0.0, converter=float, validator=non_negative,
                        doc="rolling friction coefficient (0: no rolling resistance)")
    kr: float | None = param("stiffness", default=None,
                             converter=attrs.converters.optional(float),
                             doc="rolling stiffness k_r (default kt)")
    history: ContactHistory = attrs.field(init=False, factory=ContactHistory, eq=False,
                                          repr=False)
    rolling: RollingFriction | None = attrs.field(init=False, default=None, eq=False,
                                                  repr=False)
    _now: _StepContacts = attrs.field(init=False, factory=_StepContacts, eq=False, repr=False)

    def __attrs_post_init__(self):
        if self.mu_r > 0.0:
            k_r = self.k_t if self.kr is None else self.kr
            object.__setattr__(self, "rolling", RollingFriction(self.mu_r, k_r))

    def check(self, field: str) -> None:
        super().check(field)
        if self.kr is not None and not (np.isfinite(self.kr) and self.kr > 0):
            raise SceneError(f"{field}.kr", f"must be a positive stiffness, got {self.kr}.")

    def pair_reach(self) -> float:
        return 2.0 + self.delta_c

    def max_gap(self) -> float:
        return self.delta_c

    # -- once per step: the contacts and their history ----------------------------
    def begin_step(self, pairs, state, lookahead: float) -> None:
        """Find the contacts among ``pairs`` (gap below ``delta_c a_e``), their normal
        spring force, whether friction acts, and their stretch from the history
        (rotated into the current tangent plane and cut back to the Coulomb cone).
        ``lookahead`` [time] is the implicit horizon of the tangential spring
        (``dt`` in the semi-implicit step, 0 for explicit integrators)."""
        now = self._now
        n = pairs.n
        s, ai, aj = pairs.s[:n], pairs.ai[:n], pairs.aj[:n]
        depth = self.delta_c * 2.0 * ai * aj / (ai + aj) - s
        k = np.flatnonzero(depth > 0.0).astype(np.int64)
        now.k = k
        now.fn = self.kn * depth[k]
        now.fric = (now.fn > self.f_cl) & (self.mu > 0.0)
        now.limit = self.coulomb_limit(now.fn)
        now.slide = np.zeros(len(k), bool)
        now.restuck = np.zeros(len(k), bool)
        now.slide_force = np.zeros((len(k), 3))
        now.lookahead = float(lookahead)
        now.rounds = 0
        now.n_particles = state.n
        xi, slide = self.history.match(pairs.i[k], pairs.j[k], state.n)
        xi[~now.fric] = 0.0
        xi = project_tangential(xi, pairs.e[k])
        now.xi = cap_to_cone(xi, now.limit / self.k_t)
        # a contact that slid goes on sliding, against its stretch, until it sticks
        norm = np.linalg.norm(now.xi, axis=1)
        now.slide = slide & now.fric & (norm > 0.0)
        sl = now.slide
        now.slide_force[sl] = -now.xi[sl] * (now.limit[sl] / norm[sl])[:, None]
        if self.rolling is not None:
            load = now.fn - self.f_cl if self.cap == "excess" else now.fn
            self.rolling.begin(pairs, k, now.fric, load, state)

    # -- the roles -------------------------------------------------------------------
    def add_pair_force(self, pairs, state, out) -> None:
        now = self._now
        add_at_contacts(now.k, now.fn, out.force)
        add_at_contacts(now.k, np.full(len(now.k), self.kn), out.stiffness)

    def add_pair_resistance(self, pairs, state, out) -> None:
        now = self._now
        if self.gamma_n:
            add_at_contacts(now.k, np.full(len(now.k), self.gamma_n), out.squeeze)
        stick = now.fric & ~now.slide
        shear = np.where(stick, self.gamma_t + self.k_t * now.lookahead, 0.0)
        add_at_contacts(now.k, shear, out.shear)
        if self.rolling is not None:
            add_at_contacts(now.k, self.rolling.pump(now.lookahead), out.pump)

    def add_particle_kicks(self, model, state, force, torque, wall_force) -> None:
        """The explicit rolling torques (equal and opposite on i and j) [torque]."""
        if self.rolling is None or torque is None or not len(self._now.k):
            return
        t = self.rolling.explicit_torque()
        g, k = model.geometry, self._now.k
        np.add.at(torque, g.i[k], t)
        np.add.at(torque, g.j[k], -t)

    def add_pair_kick(self, pairs, state, out) -> None:
        """Add the explicit tangential force on i from j [force] of each contact: the
        spring ``-k_t xi`` if it sticks, its Coulomb force if it slides."""
        now = self._now
        f = np.where(now.slide[:, None], now.slide_force, -self.k_t * now.xi)
        f[~now.fric] = 0.0
        add_vectors_at_contacts(now.k, f, out)

    # -- after the solve ---------------------------------------------------------------
    def _velocities(self, pairs, vel, omg):
        now = self._now
        m = len(now.k)
        vn = np.zeros(m)
        ut = np.zeros((m, 3))
        rot = omg is not None
        contact_velocities(now.k, pairs.i, pairs.j, pairs.e, pairs.r, pairs.ai, pairs.aj,
                           pairs.shift, vel, omg if rot else vel, rot, vn, ut)
        return vn, ut

    def _stick_force(self, ut):
        now = self._now
        return -self.k_t * (now.xi + now.lookahead * ut) - self.gamma_t * ut

    def update_slip(self, pairs, state, vel, omg) -> int:
        """One round of the Coulomb return map at the solved velocities
        (:func:`lubdyn.interactions.contact_slip.switch`): sticking contacts whose
        trial force leaves the cone slide along it, sliding contacts whose trial
        force falls short of the bound along their friction force stick again (in
        the first ``RESTICK_ROUNDS`` rounds of the step). Returns how many changed
        (the integrator then solves again)."""
        now = self._now
        now.rounds += 1
        restick = now.rounds <= RESTICK_ROUNDS
        rolled = 0
        if self.rolling is not None:
            rolled = self.rolling.update_roll(pairs, now.k, omg, now.lookahead, restick)
        if not np.any(now.fric):
            return rolled
        _, ut = self._velocities(pairs, vel, omg)
        changed = switch(self._stick_force(ut), now.fric, now.slide, now.slide_force,
                         now.limit, restick, now.restuck)
        return changed + rolled

    def advance_history(self, pairs, state, vel, omg, dt: float) -> None:
        """Advance the stretches over the step with the solved velocities (sticking:
        ``xi + dt u``; sliding: the stretch of the Coulomb force), cut them back to
        the cone, store them by particle pair and keep the contact forces applied in
        the step for the observables."""
        now = self._now
        k = now.k
        vn, ut = self._velocities(pairs, vel, omg)
        stick = now.fric & ~now.slide
        sl = now.slide
        ft = np.zeros((len(k), 3))
        ft[stick] = self._stick_force(ut)[stick]
        ft[sl] = now.slide_force[sl]
        limit = now.limit
        if now.lookahead > 0.0:  # semi-implicit: the return map at the final velocities
            xi, next_slide = advance(now.xi + dt * ut, self._stick_force(ut), self.k_t,
                                     now.fric, now.slide, now.slide_force, limit)
        else:  # explicit integrators: the forward trial from the Coulomb stretch
            xi = np.zeros((len(k), 3))
            xi[stick] = now.xi[stick] + dt * ut[stick]
            xi[sl] = -now.slide_force[sl] / self.k_t + dt * ut[sl]
            trial = np.linalg.norm(self.k_t * xi + self.gamma_t * ut, axis=1)
            next_slide = sl & (trial > limit)
            xi = cap_to_cone(xi, limit / self.k_t)
        fnormal = now.fn - (self.kn * now.lookahead + self.gamma_n) * vn
        e = pairs.e[k]
        i, j = pairs.i[k].copy(), pairs.j[k].copy()
        # only frictional contacts carry a stretch worth keeping
        keep = now.fric
        self.history.store(i[keep], j[keep], xi[keep], state.n, next_slide[keep])
        if self.rolling is not None:
            self.rolling.advance(pairs, k, omg, now.lookahead, dt, state.n)
        ai, aj = pairs.ai[k], pairs.aj[k]
        capacity = self.kn * self.delta_c * 2.0 * ai * aj / (ai + aj)
        now.record = {"i": i, "j": j, "r": pairs.r[k].copy(), "e": e.copy(),
                      "load": now.fn / capacity,
                      "force": fnormal[:, None] * e + ft, "fn": now.fn.copy(),
                      "ft": ft, "ut": ut, "fric": now.fric.copy(), "slide": now.slide.copy(),
                      "n_particles": state.n, "lookahead": now.lookahead}
        if self.rolling is not None:
            rn = self.rolling.now
            now.record.update(rolling_torque=rn.torque.copy(), rolling=rn.roll.copy(),
                              rolling_limit=rn.limit.copy())

    @property
    def contact_record(self):
        """The contacts of the last completed step: particle indices ``i, j``, centre
        distance ``r``, normal ``e``, the contact force on i [force] (normal spring
        and dashpot plus tangential), ``fn``, ``ft``, the solved tangential velocity
        ``ut``, the ``fric``/``slide`` flags and ``load``, the normal spring force as
        a fraction of what the spring holds within the roughness layer,
        ``F_n / (k_n delta_c a_e)`` (at 1 the surfaces touch); None before the first
        step."""
        return self._now.record

    # -- checkpoints ----------------------------------------------------------------
    def state_dict(self) -> dict:
        """The contact history (bit-exact arrays; with rolling friction, the rolling
        angles under ``"rolling"``)."""
        d = self.history.state_dict()
        if self.rolling is not None:
            d["rolling"] = self.rolling.history.state_dict()
        return d

    def load_state_dict(self, d: dict) -> None:
        """Restore the contact history."""
        self.history.load_state_dict(d)
        if self.rolling is not None and "rolling" in d:
            self.rolling.history.load_state_dict(d["rolling"])

"""Frictional contacts between particles and the flat walls.

The wall variant of :mod:`lubdyn.interactions.contact`: a sphere of radius ``a``
touches a wall when its surface gap ``h`` falls below the roughness length
``delta_c a``. With ``n`` the unit normal from the wall to the sphere, ``V_w`` the
wall's velocity and ``u = (V - V_w)_t - a w x n`` the tangential velocity of the
sphere's surface at the contact point relative to the wall (``_t``: the part
normal to ``n``), the wall exerts on the sphere

* normal: a spring ``k_n (delta_c a - h) n`` and a dashpot ``-gamma_n v_n n``;
* tangential: a spring ``-k_t xi`` on the stretch ``xi`` [length] (the time
  integral of ``u`` while the contact lasts) and a dashpot ``-gamma_t u``;
* Coulomb, with the critical load model as for particle pairs
  (:meth:`FrictionalContact.coulomb_limit`);

all at the contact point ``x - a n``: the tangential force ``F`` exerts the torque
``-a n x F`` on the sphere, and the wall receives ``-F`` there, so the momentum and
the angular momentum of particles plus walls are conserved exactly.

In the semi-implicit step the normal spring is a ``wall_force`` with stiffness
``k_n`` (linearised over the step), the dashpots and ``k_t h`` (``h`` the
lookahead, ``dt``) are ``wall_resistance`` (the sphere-wall pass), and the rest is
an explicit per-particle kick: ``-k_t xi`` and, since the wall pass has no
rotation, the rotational part of ``-(k_t h + gamma_t) u`` at the spins of the start
of the step; the torque of the implicit part is added after the solve
(:meth:`WallContact.advance_history`), so the torque always matches the force.
The explicit integrators (lookahead 0) get the whole tangential force, dashpot
included, as the kick at the current velocities. The history is kept per
(particle, wall) (:class:`ContactHistory` keyed by the pair (wall, p + 2)), is in
checkpoints, and starts from zero for a new contact.
"""

from __future__ import annotations

from typing import ClassVar

import attrs
import numpy as np

from ..units import param
from ._validators import positive
from .base import PAIR_KICK, WALL_FORCE, WALL_RESISTANCE
from .contact_history import ContactHistory
from .contact_kernels import cap_to_cone
from .contact_params import ContactParameters
from .contact_slip import RESTICK_ROUNDS, advance, switch


class _WallStep:
    """The wall contacts of the current step (indices into the wall pairs)."""

    def __init__(self):
        self.k = np.zeros(0, np.int64)
        self.p = np.zeros(0, np.int64)
        self.wall = np.zeros(0, np.int64)
        self.n = np.zeros((0, 3))        # unit normal from the wall to the sphere
        self.a = np.zeros(0)
        self.fn = np.zeros(0)
        self.limit = np.zeros(0)
        self.fric = np.zeros(0, bool)
        self.slide = np.zeros(0, bool)
        self.restuck = np.zeros(0, bool)  # stuck again in this step (once at most)
        self.xi = np.zeros((0, 3))
        self.slide_force = np.zeros((0, 3))
        self.urot0 = np.zeros((0, 3))    # rotational slip velocity at the start spins
        self.lookahead = 0.0
        self.rounds = 0                  # solves of this step checked by update_slip
        self.vwall = np.zeros((2, 3))    # the model's wall velocities (a reference)
        self.wres = None                 # the model's wall resistances (a reference)
        self.record = None


def _rot_slip(omg, p, n, a):
    """``-a w x n`` [length/time] per contact (zero without rotation)."""
    if omg is None or not len(p):
        return np.zeros((len(p), 3))
    return -a[:, None] * np.cross(omg[p], n)


@attrs.frozen
class WallContact(ContactParameters):
    """Frictional sphere-wall contacts (registered as ``type = "wall_contact"``).

    The parameters are those of
    :class:`~lubdyn.interactions.contact.FrictionalContact`.

    Parameters
    ----------
    kn : float
        normal spring stiffness [force/length]
    kt : float or None
        tangential spring stiffness [force/length] (default kn/2)
    mu : float
        friction coefficient [dimensionless]
    f_cl : float
        critical load [force]: friction only where F_n > f_cl (0: constant friction)
    cap : str
        the Coulomb bound above it ("excess": mu (F_n - f_cl), "full": mu F_n)
    gamma_n, gamma_t : float
        normal and tangential dashpots [force/velocity] (default 0)
    delta_c : float
        roughness length in units of the sphere radius (default 1e-3)

    Examples
    --------
    >>> from lubdyn.interactions.wall_contact import WallContact
    >>> law = WallContact(kn=1e4, mu=0.5)
    >>> law.wall_reach(), law.k_t, law.coulomb_limit([2.0]).tolist()
    (0.001, 5000.0, [1.0])
    """

    roles: ClassVar[frozenset[str]] = frozenset({WALL_RESISTANCE, WALL_FORCE, PAIR_KICK})
    #: acts only at walls (a scene refuses it without ``boundary = "walls"``)
    wall_only: ClassVar[bool] = True
    radius_name: ClassVar[str] = "a"

    delta_c: float = param("dimensionless", default=1e-3, converter=float, validator=positive,
                           doc="roughness length (contact below h = delta_c a)")
    history: ContactHistory = attrs.field(init=False, factory=ContactHistory, eq=False,
                                          repr=False)
    _now: _WallStep = attrs.field(init=False, factory=_WallStep, eq=False, repr=False)

    def pair_reach(self) -> float:
        return 0.0

    def max_gap(self) -> float:
        return 0.0

    def wall_reach(self) -> float:
        return self.delta_c

    # -- once per step ------------------------------------------------------------------
    def begin_step(self, pairs, state, lookahead: float) -> None:
        """Start a step: no wall contacts until the wall pairs are known (they are
        found in :meth:`add_wall_resistance`, which the model calls next)."""
        now = self._now
        now.__init__()
        now.lookahead = float(lookahead)

    def add_wall_resistance(self, walls, state, out) -> None:
        """Find the contacts among the wall pairs, their normal force, friction and
        stretch (from the history, cut back to the cone), and add the normal dashpot
        and the implicit tangential part ``k_t h + gamma_t`` of sticking contacts."""
        now = self._now
        nw = walls.n
        depth = self.delta_c * walls.a[:nw] - walls.h[:nw]
        k = np.flatnonzero(depth > 0.0).astype(np.int64)
        now.k, now.p, now.wall = k, walls.p[k].copy(), walls.wall[k].copy()
        now.a = walls.a[k].copy()
        now.n = np.zeros((len(k), 3))
        now.n[:, 2] = walls.nz[k]
        now.fn = self.kn * depth[k]
        now.fric = (now.fn > self.f_cl) & (self.mu > 0.0)
        now.limit = self.coulomb_limit(now.fn)
        xi, slide = self.history.match(now.wall, now.p + 2, state.n + 2)
        xi[~now.fric] = 0.0
        xi[:, 2] = 0.0  # the tangent plane of a flat wall does not turn
        now.xi = cap_to_cone(xi, now.limit / self.k_t)
        norm = np.linalg.norm(now.xi, axis=1)
        now.slide = slide & now.fric & (norm > 0.0)
        now.restuck = np.zeros(len(k), bool)
        now.slide_force = np.zeros((len(k), 3))
        sl = now.slide
        now.slide_force[sl] = -now.xi[sl] * (now.limit[sl] / norm[sl])[:, None]
        now.urot0 = _rot_slip(state.omegas, now.p, now.n, now.a)
        if self.gamma_n:
            np.add.at(out.normal, k, self.gamma_n)
        self._add_tangential(out)

    def _add_tangential(self, out) -> None:
        now = self._now
        now.wres = out
        if not now.lookahead:  # explicit integrators: all of it in the kick
            return
        stick = now.fric & ~now.slide
        g = np.where(stick, self.k_t * now.lookahead, 0.0) + self.gamma_t
        np.add.at(out.tangential, now.k, g)

    def add_wall_force(self, walls, state, out) -> None:
        now = self._now
        np.add.at(out.force, now.k, now.fn)
        np.add.at(out.stiffness, now.k, self.kn)

    # -- the explicit part ----------------------------------------------------------------
    def add_pair_kick(self, pairs, state, out) -> None:
        """Nothing between particles (the wall kick is :meth:`add_particle_kicks`)."""

    def add_particle_kicks(self, model, state, force, torque, wall_force) -> None:
        """Add the explicit contact force on each sphere [force] (and its torque
        ``-a n x F`` [torque] when ``torque`` is given) and its reaction to
        ``wall_force`` (2, 3), the force on each wall [force]."""
        now = self._now
        now.vwall = model.vwall
        if not len(now.k):
            return
        h = now.lookahead
        if h:
            stick = -self.k_t * now.xi - (self.k_t * h + self.gamma_t) * now.urot0
        else:  # explicit integrators: spring and dashpot at the current velocities
            stick = -self.k_t * now.xi - self.gamma_t * self._slip(state.velocities, None)
        f = np.where(now.slide[:, None], now.slide_force, stick)
        f[~now.fric] = 0.0
        np.add.at(force, now.p, f)
        if torque is not None:
            np.add.at(torque, now.p, -now.a[:, None] * np.cross(now.n, f))
        np.add.at(wall_force, now.wall, -f)

    def _slip(self, vel, omg):
        """Tangential slip velocity ``u`` at the solved velocities, with the rotational
        part at the start spins (as the step applies it)."""
        now = self._now
        rel = vel[now.p] - now.vwall[now.wall]
        rel[:, 2] = 0.0
        return rel + now.urot0

    def _stick_force(self, u):
        now = self._now
        return -self.k_t * (now.xi + now.lookahead * u) - self.gamma_t * u

    def update_slip(self, pairs, state, vel, omg) -> int:
        """One round of the Coulomb return map at the solved velocities, as for
        pairs (:func:`lubdyn.interactions.contact_slip.switch`); return how many
        wall contacts changed between sticking and sliding."""
        now = self._now
        now.rounds += 1
        if not np.any(now.fric):
            return 0
        before = now.slide.copy()
        changed = switch(self._stick_force(self._slip(vel, omg)), now.fric, now.slide,
                         now.slide_force, now.limit, now.rounds <= RESTICK_ROUNDS,
                         now.restuck)
        if changed and now.wres is not None and now.lookahead:
            # only a sticking contact has the implicit part: move it in or out of the
            # wall resistances the re-solve uses (the model refreshes only the pair ones)
            went, back = now.slide & ~before, before & ~now.slide
            np.subtract.at(now.wres.tangential, now.k[went], self.k_t * now.lookahead)
            np.add.at(now.wres.tangential, now.k[back], self.k_t * now.lookahead)
        return changed

    def advance_history(self, pairs, state, vel, omg, dt: float) -> None:
        """Advance and store the stretches, add the torque of the implicit tangential
        force to the solved spins ``omg`` (in place), keep the record."""
        now = self._now
        m = len(now.k)
        u = self._slip(vel, omg) if m else np.zeros((0, 3))
        stick = now.fric & ~now.slide
        sl = now.slide
        ft = np.zeros((m, 3))
        ft[stick] = self._stick_force(u)[stick]
        ft[sl] = now.slide_force[sl]
        if omg is not None and m and now.lookahead:
            vt = vel[now.p] - now.vwall[now.wall]
            vt[:, 2] = 0.0
            g = np.where(stick, self.k_t * now.lookahead, 0.0) + self.gamma_t
            implicit = -g[:, None] * vt
            tq = -now.a[:, None] * np.cross(now.n, implicit)
            np.add.at(omg, now.p, dt * tq * state.inv_i[now.p][:, None])
        if now.lookahead > 0.0:  # semi-implicit: the return map at the final velocities
            xi, next_slide = advance(now.xi + dt * u, self._stick_force(u), self.k_t,
                                     now.fric, now.slide, now.slide_force, now.limit)
        else:  # explicit integrators: the forward trial from the Coulomb stretch
            xi = np.zeros((m, 3))
            xi[stick] = now.xi[stick] + dt * u[stick]
            xi[sl] = -now.slide_force[sl] / self.k_t + dt * u[sl]
            trial = np.linalg.norm(self.k_t * xi + self.gamma_t * u, axis=1)
            next_slide = sl & (trial > now.limit)
            xi = cap_to_cone(xi, now.limit / self.k_t)
        keep = now.fric
        self.history.store(now.wall[keep], now.p[keep] + 2, xi[keep], state.n + 2,
                           next_slide[keep])
        vn = np.einsum("ca,ca->c", vel[now.p] - now.vwall[now.wall], now.n) if m else \
            np.zeros(0)
        fnormal = now.fn - (self.kn * now.lookahead + self.gamma_n) * vn
        now.record = {"p": now.p.copy(), "wall": now.wall.copy(), "n": now.n.copy(),
                      "a": now.a.copy(), "fn": now.fn.copy(), "ft": ft, "u": u,
                      "force": fnormal[:, None] * now.n + ft, "fric": now.fric.copy(),
                      "slide": now.slide.copy()}

    @property
    def contact_record(self):
        """None: wall contacts are not particle pairs (see :attr:`wall_record`)."""
        return None

    @property
    def wall_record(self):
        """The wall contacts of the last step: particle ``p``, ``wall`` (0 bottom, 1
        top), normal ``n``, radius ``a``, ``fn``, the tangential force ``ft`` and the
        total contact force on the sphere ``force`` [force], the slip velocity ``u``
        and the ``fric``/``slide`` flags; None before the first step."""
        return self._now.record

    # -- checkpoints ----------------------------------------------------------------------
    def state_dict(self) -> dict:
        """The contact history (bit-exact arrays)."""
        return self.history.state_dict()

    def load_state_dict(self, d: dict) -> None:
        """Restore the contact history."""
        self.history.load_state_dict(d)

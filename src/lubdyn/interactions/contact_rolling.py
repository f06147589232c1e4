"""Rolling friction at frictional contacts: a rolling spring with a Coulomb-like cap.

At a frictional contact between spheres i and j (normal ``e`` from j to i,
``a_e = 2 a_i a_j/(a_i + a_j)``) the relative rolling rotation is the tangential
part of the relative angular velocity, ``W = (1 - ee)(w_i - w_j)``. Its time
integral while the contact lasts is the rolling angle ``theta`` [rad] (a vector in
the tangent plane), and the contact resists it with the torque

    T_i = -k_r a_e^2 theta,   T_j = -T_i,   |T_i| <= mu_r L a_e

(``k_r`` [force/length], ``L`` the contact's normal load of the Coulomb bound:
``F_n - F_CL`` with ``cap = "excess"``, ``F_n`` with ``"full"``). Beyond the cap the
contact rolls with a torque of magnitude ``mu_r L a_e`` (the angle is cut back to
the cap, as the sliding spring is). The torques are equal and opposite and there is
no force, so linear and angular momentum are conserved exactly.

This is the rolling resistance of Luding (Granular Matter 10, 235, 2008), a spring
on the relative rolling displacement with a Coulomb limit ``mu_r F_n``, written as
a torque with lever ``a_e`` (for equal spheres, the radius); it is the form used
for dense suspensions by Singh, Ness, Seto, de Pablo and Jaeger (Phys. Rev. Lett.
124, 248005, 2020), where rolling friction lowers the jamming fraction further.

In the semi-implicit step the spring is backward Euler, ``T_i = -k_r a_e^2 (theta
+ h W')``: ``k_r a_e^2 h`` adds to the ``pump`` resistance (which resists exactly
``(1 - ee)(w_i - w_j)`` with equal and opposite torques) and ``-k_r a_e^2 theta``
is an explicit torque kick; after each solve the springs are compared with the
return map at the solved spins (:mod:`lubdyn.interactions.contact_slip`: those whose
torque would exceed the cap roll, rolling ones whose slip no longer runs against
their torque stick again) and the step is solved again while any change.
"""

from __future__ import annotations

import numpy as np

from .contact_history import ContactHistory
from .contact_kernels import cap_to_cone, project_tangential
from .contact_slip import advance as return_map_advance
from .contact_slip import switch


class RollingState:
    """Per-step arrays of the rolling springs of a contact law's contacts."""

    def __init__(self):
        self.on = np.zeros(0, bool)       # rolling resistance acts (frictional contact)
        self.theta = np.zeros((0, 3))     # rolling angle, pair orientation [rad]
        self.roll = np.zeros(0, bool)     # rolls at the cap
        self.restuck = np.zeros(0, bool)  # stuck again in this step (once at most)
        self.roll_torque = np.zeros((0, 3))
        self.limit = np.zeros(0)          # torque cap mu_r L a_e [torque]
        self.stiff = np.zeros(0)          # k_r a_e^2 [torque/rad]
        self.torque = np.zeros((0, 3))    # torque on i applied in the last step


class RollingFriction:
    """Rolling springs of the contacts of one law; ``history`` keyed by pair."""

    def __init__(self, mu_r: float, k_r: float):
        self.mu_r = float(mu_r)
        self.k_r = float(k_r)
        self.history = ContactHistory()
        self.now = RollingState()

    def begin(self, pairs, k, fric, load, state) -> None:
        """The rolling springs of the contacts ``k`` (indices into ``pairs``):
        stored angles rotated into the tangent plane and cut back to the cap."""
        now = self.now
        ai, aj = pairs.ai[k], pairs.aj[k]
        ae = 2.0 * ai * aj / (ai + aj)
        now.on = fric & (state.omegas is not None)
        now.stiff = self.k_r * ae * ae
        now.limit = np.where(now.on, self.mu_r * np.maximum(load, 0.0) * ae, 0.0)
        theta, roll = self.history.match(pairs.i[k], pairs.j[k], state.n)
        theta[~now.on] = 0.0
        theta = project_tangential(theta, pairs.e[k])
        now.theta = cap_to_cone(theta, now.limit / now.stiff)
        norm = np.linalg.norm(now.theta, axis=1)
        now.roll = roll & now.on & (norm > 0.0)
        now.restuck = np.zeros(len(k), bool)
        now.roll_torque = np.zeros((len(k), 3))
        r = now.roll
        now.roll_torque[r] = -now.theta[r] * (now.limit[r] / norm[r])[:, None]
        now.torque = np.zeros((len(k), 3))

    def pump(self, lookahead: float) -> np.ndarray:
        """The implicit rolling resistance ``k_r a_e^2 h`` of each contact (0 where
        it rolls or does not act) [torque/angular velocity]."""
        now = self.now
        return np.where(now.on & ~now.roll, now.stiff * lookahead, 0.0)

    def explicit_torque(self) -> np.ndarray:
        """The explicit torque on i of each contact [torque] (on j: minus it)."""
        now = self.now
        t = np.where(now.roll[:, None], now.roll_torque, -now.stiff[:, None] * now.theta)
        t[~now.on] = 0.0
        return t

    @staticmethod
    def rolling_velocity(pairs, k, omg):
        """``W = (1 - ee)(w_i - w_j)`` [1/time] per contact."""
        e = pairs.e[k]
        dw = omg[pairs.i[k]] - omg[pairs.j[k]]
        return dw - np.einsum("ca,ca->c", dw, e)[:, None] * e

    def update_roll(self, pairs, k, omg, lookahead: float, restick: bool = True) -> int:
        """One round of the return map (:func:`lubdyn.interactions.contact_slip.switch`)
        at the solved spins: sticking rolling springs whose torque would exceed the
        cap roll, rolling ones whose trial torque falls short of the cap along their
        torque stick again (if ``restick``); return how many changed."""
        now = self.now
        if omg is None or not np.any(now.on):
            return 0
        w = self.rolling_velocity(pairs, k, omg)
        t = -now.stiff[:, None] * (now.theta + lookahead * w)
        return switch(t, now.on, now.roll, now.roll_torque, now.limit, restick, now.restuck)

    def advance(self, pairs, k, omg, lookahead: float, dt: float, n_particles: int) -> None:
        """Advance the angles with the solved spins and store them by pair; keep the
        torques applied in the step (``now.torque``)."""
        now = self.now
        m = len(k)
        w = self.rolling_velocity(pairs, k, omg) if (omg is not None and m) else \
            np.zeros((m, 3))
        stick = now.on & ~now.roll
        r = now.roll
        torque = np.zeros((m, 3))
        torque[stick] = (-now.stiff[:, None] * (now.theta + lookahead * w))[stick]
        torque[r] = now.roll_torque[r]
        now.torque = torque
        stiff = np.where(now.stiff > 0, now.stiff, 1.0)
        if lookahead > 0.0:  # semi-implicit: the return map at the final spins
            trial = -now.stiff[:, None] * (now.theta + lookahead * w)
            theta, next_roll = return_map_advance(now.theta + dt * w, trial, stiff, now.on,
                                                  now.roll, now.roll_torque, now.limit)
        else:  # explicit integrators: the forward trial from the capped angle
            theta = np.zeros((m, 3))
            theta[stick] = now.theta[stick] + dt * w[stick]
            theta[r] = -now.roll_torque[r] / stiff[r, None] + dt * w[r]
            next_roll = r & (np.linalg.norm(stiff[:, None] * theta, axis=1) > now.limit)
            theta = cap_to_cone(theta, now.limit / stiff)
        keep = now.on
        self.history.store(pairs.i[k][keep], pairs.j[k][keep], theta[keep], n_particles,
                           next_roll[keep])

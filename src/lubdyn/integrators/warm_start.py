"""Warm start of the iterated semi-implicit step from the previous step's impulses.

The iterated step (:class:`~lubdyn.integrators.semi_implicit.SemiImplicit` with
``iterations > 1``) is block Gauss-Seidel on the *impulses* of the pairs: the
velocities are ``V = V0 + M^-1 sum_k B_k^T P_k`` (``V0`` the start-of-step
velocities, ``P_k`` the impulse of pair k [mass length/time]: linear on i, angular
on i and on j, as the sweep kernels store it), and each pair in turn takes back its
impulse and solves its own block again. The fixed point, the coupled
backward-Euler step, does not depend on where the iteration starts. Starting from
``P = 0`` (the previous default) rebuilds the whole impulse field, of order
``dt F`` per pair, every step. Starting from the impulses the same pairs had at
the end of the previous step (pairs matched by their particle indices) leaves only
the change of the impulses over one step to converge, which is small where the
pair resistances change slowly.

A seeded state is consistent: ``store`` holds the carried impulses and ``v`` (and
``w``) are ``V0`` plus those impulses over the masses (and moments of inertia), so
the first iteration takes back exactly what was put in. Pairs (or particle-wall
pairs) that were not active in the previous step start from zero. A pair found in
the other orientation (j, i) gets its impulse mirrored (linear impulse negated,
angular impulses of i and j exchanged). Linear and angular momentum are conserved
by the seeding, as by every pair update.

Each kernel has a plain NumPy reference (``*_reference``) used by the tests.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def carry_pair_impulses(n_old, old_i, old_j, old_store, n_new, new_i, new_j, n_particles,
                        new_store):
    """Copy ``old_store[k]`` of each old pair (i, j) to the new pair with the same
    particles; new pairs without a match get zeros. Returns the number matched.

    A match in the other orientation (new pair (j, i)) is mirrored: the linear
    impulse on the first particle changes sign and the angular impulses of the two
    particles (columns 3-5 and 6-8, if present) are exchanged."""
    head = np.full(n_particles, -1, np.int64)
    nxt = np.empty(max(n_old, 1), np.int64)
    for k in range(n_old):
        i = old_i[k]
        nxt[k] = head[i]
        head[i] = k
    ncol = new_store.shape[1]
    found = 0
    for k in range(n_new):
        i = new_i[k]
        j = new_j[k]
        m = head[i]
        while m >= 0 and old_j[m] != j:
            m = nxt[m]
        if m >= 0:
            for c in range(ncol):
                new_store[k, c] = old_store[m, c]
            found += 1
            continue
        m = head[j]
        while m >= 0 and old_j[m] != i:
            m = nxt[m]
        if m >= 0:
            for c in range(3):
                new_store[k, c] = -old_store[m, c]
            if ncol == 9:
                for c in range(3):
                    new_store[k, 3 + c] = old_store[m, 6 + c]
                    new_store[k, 6 + c] = old_store[m, 3 + c]
            found += 1
            continue
        for c in range(ncol):
            new_store[k, c] = 0.0
    return found


@nb.njit(cache=True)
def apply_pair_impulses(n, pi, pj, store, vel, omg, inv_m, inv_i, rotation):
    """Add the stored pair impulses to the velocities (and angular velocities):
    ``V_i += P/m_i``, ``V_j -= P/m_j``, ``w_i += Q_i/I_i``, ``w_j += Q_j/I_j``."""
    for k in range(n):
        i = pi[k]
        j = pj[k]
        for c in range(3):
            vel[i, c] += inv_m[i] * store[k, c]
            vel[j, c] -= inv_m[j] * store[k, c]
        if rotation:
            for c in range(3):
                omg[i, c] += inv_i[i] * store[k, 3 + c]
                omg[j, c] += inv_i[j] * store[k, 6 + c]


def carry_pair_impulses_reference(old_i, old_j, old_store, new_i, new_j, ncol):
    """NumPy reference of :func:`carry_pair_impulses` (a dictionary lookup)."""
    table = {(int(a), int(b)): old_store[k] for k, (a, b) in enumerate(zip(old_i, old_j))}
    out = np.zeros((len(new_i), ncol))
    for k, (a, b) in enumerate(zip(new_i, new_j)):
        a, b = int(a), int(b)
        if (a, b) in table:
            out[k] = table[(a, b)][:ncol]
        elif (b, a) in table:
            s = table[(b, a)]
            out[k, :3] = -s[:3]
            if ncol == 9:
                out[k, 3:6] = s[6:9]
                out[k, 6:9] = s[3:6]
    return out


def carry_wall_impulses(old_p, old_w, old_store, new_p, new_w, n_particles):
    """The impulse of each particle-wall pair (particle p, wall w) of the previous
    step, for the new list of particle-wall pairs (zeros where there is none)."""
    dense = np.zeros((n_particles, 2, 3))
    dense[old_p, old_w] = old_store
    return dense[new_p, new_w]


class ImpulseWarmStart:
    """Carries the converged impulses of one step into the next (see the module).

    Only the single-sub-step iterated step uses it (``control = "fixed"``,
    ``n_sweep = 1``, ``iterations > 1``). Its state (the last step's pair and wall
    lists and impulses) is part of the integrator's checkpoint, so a resumed run
    continues bit for bit.

    Examples
    --------
    >>> ws = ImpulseWarmStart()
    >>> ws.state_dict()["n_pairs"]
    0
    """

    def __init__(self):
        self.clear()

    def clear(self) -> None:
        """Forget the previous step (the next step starts from zero impulses)."""
        self.pi = np.zeros(0, np.int64)
        self.pj = np.zeros(0, np.int64)
        self.store = np.zeros((0, 9))
        self.wp = np.zeros(0, np.int64)
        self.ww = np.zeros(0, np.int64)
        self.wstore = np.zeros((0, 3))
        self.matched = 0

    def seed(self, g, gn, wl, wn, store, wstore, v, w, inv_m, inv_i) -> None:
        """Fill ``store``/``wstore`` with the carried impulses and add them to ``v``
        (and ``w``) in place, so that the iteration starts from a consistent state."""
        if gn and len(self.pi):
            self.matched = carry_pair_impulses(len(self.pi), self.pi, self.pj, self.store,
                                               gn, g.i, g.j, len(v), store)
            apply_pair_impulses(gn, g.i, g.j, store, v, w if w is not None else v, inv_m,
                                inv_i if inv_i is not None else inv_m, w is not None)
        if wn and len(self.wp):
            wstore[:wn] = carry_wall_impulses(self.wp, self.ww, self.wstore, wl.p[:wn],
                                              wl.wall[:wn], len(v))
            v[wl.p[:wn]] += inv_m[wl.p[:wn], None] * wstore[:wn]

    def keep(self, g, gn, wl, wn, store, wstore) -> None:
        """Remember this step's pairs and converged impulses."""
        self.pi = np.array(g.i[:gn]) if gn else np.zeros(0, np.int64)
        self.pj = np.array(g.j[:gn]) if gn else np.zeros(0, np.int64)
        self.store = np.array(store[:gn]) if gn else np.zeros((0, store.shape[1]))
        self.wp = np.array(wl.p[:wn]) if wn else np.zeros(0, np.int64)
        self.ww = np.array(wl.wall[:wn]) if wn else np.zeros(0, np.int64)
        self.wstore = np.array(wstore[:wn]) if wn else np.zeros((0, 3))

    def state_dict(self) -> dict:
        """The carried lists and impulses (arrays), for checkpoints."""
        return {"n_pairs": int(len(self.pi)), "pi": self.pi, "pj": self.pj,
                "store": self.store, "wp": self.wp, "ww": self.ww, "wstore": self.wstore}

    def load_state_dict(self, d: dict) -> None:
        """Restore what :meth:`state_dict` saved (an empty dict: start from zero)."""
        if not d or "pi" not in d:
            self.clear()
            return
        self.pi = np.asarray(d["pi"], np.int64)
        self.pj = np.asarray(d["pj"], np.int64)
        self.store = np.asarray(d["store"], float).reshape(len(self.pi), -1)
        self.wp = np.asarray(d["wp"], np.int64)
        self.ww = np.asarray(d["ww"], np.int64)
        self.wstore = np.asarray(d["wstore"], float).reshape(len(self.wp), 3)


def warm_start_for(integrator) -> ImpulseWarmStart | None:
    """The warm start of a semi-implicit integrator: an :class:`ImpulseWarmStart`
    when it asks for one (``warm_start``) and iterates one fixed sub-step per step
    (otherwise None: every step starts from zero impulses)."""
    from .sweep_control import FixedControl

    if not getattr(integrator, "warm_start", False) or integrator.iterations < 2:
        return None
    if not isinstance(integrator.control, FixedControl) or integrator.control.n != 1:
        return None
    return ImpulseWarmStart()

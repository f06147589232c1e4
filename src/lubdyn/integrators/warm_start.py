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

What is carried per pair is the linear impulse ``P`` on i and the torque impulse
``tau`` of the pump and twist terms; the angular impulses are rebuilt on the new
geometry, ``Q_i = -l_i e x P - tau``, ``Q_j = -l_j e x P + tau``, so that every
seeded pair impulse conserves linear and angular momentum about the current
positions, like every pair update. A seeded state is consistent: ``store`` holds
the seeded impulses and ``v`` (and ``w``) are ``V0`` plus those impulses over the
masses (and moments of inertia), so the first iteration takes back exactly what
was put in. Pairs (or particle-wall pairs) that were not active in the previous
step start from zero; a pair found in the other orientation (j, i) gets ``P`` and
``tau`` negated.

Each kernel has a plain NumPy reference (``*_reference``) used by the tests.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..kernels.schedule import piece, schedule


@nb.njit(cache=True, inline="always")
def _pair_chains(n_old, old_i, n_particles):
    """Per-particle linked lists of the old pairs: ``head[i]`` the last old pair with
    first particle i, ``nxt[k]`` the one before pair k (-1: none)."""
    head = np.full(n_particles, -1, np.int64)
    nxt = np.empty(max(n_old, 1), np.int64)
    for k in range(n_old):
        i = old_i[k]
        nxt[k] = head[i]
        head[i] = k
    return head, nxt


@nb.njit(cache=True, inline="always")
def _carry_range(lo, hi, head, nxt, old_j, old_rec, new_i, new_j, new_rec):
    """The records of new pairs ``lo:hi`` (see :func:`carry_pair_impulses`); returns
    how many were matched."""
    ncol = new_rec.shape[1]
    found = 0
    for k in range(lo, hi):
        i = new_i[k]
        j = new_j[k]
        m = head[i]
        while m >= 0 and old_j[m] != j:
            m = nxt[m]
        sign = 1.0
        if m < 0:
            sign = -1.0
            m = head[j]
            while m >= 0 and old_j[m] != i:
                m = nxt[m]
        if m >= 0:
            for c in range(ncol):
                new_rec[k, c] = sign * old_rec[m, c]
            found += 1
        else:
            for c in range(ncol):
                new_rec[k, c] = 0.0
    return found


@nb.njit(cache=True)
def carry_pair_impulses(n_old, old_i, old_j, old_rec, n_new, new_i, new_j, n_particles,
                        new_rec):
    """Copy the record ``old_rec[k]`` of each old pair (i, j) to the new pair with the
    same particles; new pairs without a match get zeros. Returns the number matched.

    A record is the pair's linear impulse on i and (with rotation) its torque
    impulse (see :func:`record_pair_impulses`); a match in the other orientation
    (new pair (j, i)) gets both negated."""
    head, nxt = _pair_chains(n_old, old_i, n_particles)
    return _carry_range(0, n_new, head, nxt, old_j, old_rec, new_i, new_j, new_rec)


@nb.njit(cache=True)
def record_pair_impulses(n, e, r, ai, aj, store, rec, rotation):
    """The geometry-free part of each pair's impulses: the linear impulse ``P`` on i
    and, with rotation, the torque impulse ``tau`` of the pump and twist terms,
    from the stored ``(P, Q_i, Q_j)`` with ``Q_i = -l_i e x P - tau``,
    ``Q_j = -l_j e x P + tau``."""
    for k in range(n):
        for c in range(3):
            rec[k, c] = store[k, c]
        if rotation:
            li = r[k] * ai[k] / (ai[k] + aj[k])
            lj = r[k] - li
            ex = e[k, 0]
            ey = e[k, 1]
            ez = e[k, 2]
            px = store[k, 0]
            py = store[k, 1]
            pz = store[k, 2]
            cx = ey * pz - ez * py
            cy = ez * px - ex * pz
            cz = ex * py - ey * px
            d = 0.5 * (li - lj)
            rec[k, 3] = 0.5 * (store[k, 6] - store[k, 3]) - d * cx
            rec[k, 4] = 0.5 * (store[k, 7] - store[k, 4]) - d * cy
            rec[k, 5] = 0.5 * (store[k, 8] - store[k, 5]) - d * cz


@nb.njit(cache=True)
def seed_pair_impulses(n, pi, pj, e, r, ai, aj, rec, store, vel, omg, inv_m, inv_i,
                       rotation):
    """Rebuild each pair's stored impulses from its record on the current geometry
    (so every pair's impulse conserves linear and angular momentum about the
    current positions) and add them to the velocities: ``V_i += P/m_i``,
    ``V_j -= P/m_j``, ``w_i += Q_i/I_i``, ``w_j += Q_j/I_j``."""
    for k in range(n):
        i = pi[k]
        j = pj[k]
        px = rec[k, 0]
        py = rec[k, 1]
        pz = rec[k, 2]
        store[k, 0] = px
        store[k, 1] = py
        store[k, 2] = pz
        vel[i, 0] += inv_m[i] * px
        vel[i, 1] += inv_m[i] * py
        vel[i, 2] += inv_m[i] * pz
        vel[j, 0] -= inv_m[j] * px
        vel[j, 1] -= inv_m[j] * py
        vel[j, 2] -= inv_m[j] * pz
        if rotation:
            li = r[k] * ai[k] / (ai[k] + aj[k])
            lj = r[k] - li
            ex = e[k, 0]
            ey = e[k, 1]
            ez = e[k, 2]
            cx = ey * pz - ez * py
            cy = ez * px - ex * pz
            cz = ex * py - ey * px
            store[k, 3] = -li * cx - rec[k, 3]
            store[k, 4] = -li * cy - rec[k, 4]
            store[k, 5] = -li * cz - rec[k, 5]
            store[k, 6] = -lj * cx + rec[k, 3]
            store[k, 7] = -lj * cy + rec[k, 4]
            store[k, 8] = -lj * cz + rec[k, 5]
            for c in range(3):
                omg[i, c] += inv_i[i] * store[k, 3 + c]
                omg[j, c] += inv_i[j] * store[k, 6 + c]


@nb.njit(parallel=True, cache=True)
def carry_pair_impulses_parallel(nt, n_old, old_i, old_j, old_rec, n_new, new_i, new_j,
                                 n_particles, new_rec):
    """:func:`carry_pair_impulses` with the lookups of ``nt`` equal pieces of the new
    pairs at once (each new record depends only on the old list: the same result
    for any ``nt``)."""
    head, nxt = _pair_chains(n_old, old_i, n_particles)
    found = np.zeros(max(nt, 1), np.int64)
    for t in nb.prange(nt):
        lo, hi = piece(0, n_new, t, nt)
        found[t] = _carry_range(lo, hi, head, nxt, old_j, old_rec, new_i, new_j, new_rec)
    return found.sum()


@nb.njit(parallel=True, cache=True)
def record_pair_impulses_parallel(nt, n, e, r, ai, aj, store, rec, rotation):
    """:func:`record_pair_impulses` on ``nt`` equal pieces at once (per pair: the same
    result for any ``nt``)."""
    for t in nb.prange(nt):
        lo, hi = piece(0, n, t, nt)
        record_pair_impulses(hi - lo, e[lo:hi], r[lo:hi], ai[lo:hi], aj[lo:hi],
                             store[lo:hi], rec[lo:hi], rotation)


@nb.njit(parallel=True, cache=True)
def seed_pair_impulses_parallel(nt, sched, pi, pj, e, r, ai, aj, rec, store, vel, omg,
                                inv_m, inv_i, rotation):
    """:func:`seed_pair_impulses` in the slab-and-colour phases of
    :func:`~lubdyn.kernels.schedule.schedule` (``sched``: the active list's block
    offsets, slab count and shortest parallel block): every particle receives its
    pair impulses in list order, so the velocities are bit for bit the serial ones."""
    offsets, ndom, min_block = sched
    ranges, serial = schedule(offsets, ndom, min_block, nt)
    for q in range(ranges.shape[0]):
        if serial[q]:
            a = ranges[q, 0, 0]
            b = ranges[q, 0, 1]
            seed_pair_impulses(b - a, pi[a:b], pj[a:b], e[a:b], r[a:b], ai[a:b], aj[a:b],
                               rec[a:b], store[a:b], vel, omg, inv_m, inv_i, rotation)
            continue
        for t in nb.prange(nt):
            a = ranges[q, t, 0]
            b = ranges[q, t, 1]
            seed_pair_impulses(b - a, pi[a:b], pj[a:b], e[a:b], r[a:b], ai[a:b], aj[a:b],
                               rec[a:b], store[a:b], vel, omg, inv_m, inv_i, rotation)


def carry_pair_impulses_reference(old_i, old_j, old_rec, new_i, new_j):
    """NumPy reference of :func:`carry_pair_impulses` (a dictionary lookup)."""
    pairs = enumerate(zip(old_i, old_j, strict=True))
    table = {(int(a), int(b)): old_rec[k] for k, (a, b) in pairs}
    out = np.zeros((len(new_i), old_rec.shape[1]))
    for k, (a, b) in enumerate(zip(new_i, new_j, strict=True)):
        a, b = int(a), int(b)
        if (a, b) in table:
            out[k] = table[(a, b)]
        elif (b, a) in table:
            out[k] = -table[(b, a)]
    return out


def seed_pair_impulses_reference(pi, pj, e, r, ai, aj, rec, vel, omg, inv_m, inv_i):
    """NumPy reference of :func:`seed_pair_impulses` (with rotation): returns the
    stored impulses and the new velocities and angular velocities."""
    li = (r * ai / (ai + aj))[:, None]
    lj = r[:, None] - li
    p, tau = rec[:, :3], rec[:, 3:6]
    c = np.cross(e, p)
    store = np.hstack([p, -li * c - tau, -lj * c + tau])
    v, w = vel.copy(), omg.copy()
    np.add.at(v, pi, inv_m[pi, None] * p)
    np.add.at(v, pj, -inv_m[pj, None] * p)
    np.add.at(w, pi, inv_i[pi, None] * store[:, 3:6])
    np.add.at(w, pj, inv_i[pj, None] * store[:, 6:9])
    return store, v, w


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
        self.rec = np.zeros((0, 6))
        self.wp = np.zeros(0, np.int64)
        self.ww = np.zeros(0, np.int64)
        self.wstore = np.zeros((0, 3))
        self.matched = 0

    def seed(self, g, gn, wl, wn, store, wstore, v, w, inv_m, inv_i, nt: int = 1,
             sched=None) -> None:
        """Fill ``store``/``wstore`` with the carried impulses and add them to ``v``
        (and ``w``) in place, so that the iteration starts from a consistent state.

        ``nt > 1`` with ``sched`` (the active list's ``(block_offsets, n_domains,
        min_block)``) runs the pair kernels on ``nt`` threads, bit for bit the
        serial result."""
        rot = w is not None
        if gn and len(self.pi):
            rec = np.empty((gn, self.rec.shape[1]))
            wv, im_w = (w, inv_i) if rot else (v, inv_m)
            if nt > 1 and sched is not None:
                self.matched = carry_pair_impulses_parallel(
                    nt, len(self.pi), self.pi, self.pj, self.rec, gn, g.i, g.j, len(v), rec)
                seed_pair_impulses_parallel(nt, sched, g.i, g.j, g.e, g.r, g.ai, g.aj, rec,
                                            store, v, wv, inv_m, im_w, rot)
            else:
                self.matched = carry_pair_impulses(len(self.pi), self.pi, self.pj, self.rec,
                                                   gn, g.i, g.j, len(v), rec)
                seed_pair_impulses(gn, g.i, g.j, g.e, g.r, g.ai, g.aj, rec, store, v,
                                   wv, inv_m, im_w, rot)
        if wn and len(self.wp):
            wstore[:wn] = carry_wall_impulses(self.wp, self.ww, self.wstore, wl.p[:wn],
                                              wl.wall[:wn], len(v))
            v[wl.p[:wn]] += inv_m[wl.p[:wn], None] * wstore[:wn]

    def keep(self, g, gn, wl, wn, store, wstore, nt: int = 1) -> None:
        """Remember this step's pairs and converged impulses (the records on ``nt``
        threads: the same values for any ``nt``)."""
        rot = store.shape[1] == 9
        self.pi = np.array(g.i[:gn]) if gn else np.zeros(0, np.int64)
        self.pj = np.array(g.j[:gn]) if gn else np.zeros(0, np.int64)
        self.rec = np.empty((gn, 6 if rot else 3))
        if gn and nt > 1:
            record_pair_impulses_parallel(nt, gn, g.e, g.r, g.ai, g.aj, store, self.rec, rot)
        elif gn:
            record_pair_impulses(gn, g.e, g.r, g.ai, g.aj, store, self.rec, rot)
        self.wp = np.array(wl.p[:wn]) if wn else np.zeros(0, np.int64)
        self.ww = np.array(wl.wall[:wn]) if wn else np.zeros(0, np.int64)
        self.wstore = np.array(wstore[:wn]) if wn else np.zeros((0, 3))

    def state_dict(self) -> dict:
        """The carried lists and impulses (arrays), for checkpoints."""
        return {"n_pairs": int(len(self.pi)), "pi": self.pi, "pj": self.pj,
                "rec": self.rec, "wp": self.wp, "ww": self.ww, "wstore": self.wstore}

    def load_state_dict(self, d: dict) -> None:
        """Restore what :meth:`state_dict` saved (an empty dict: start from zero)."""
        if not d or "pi" not in d:
            self.clear()
            return
        self.pi = np.asarray(d["pi"], np.int64)
        self.pj = np.asarray(d["pj"], np.int64)
        rec = np.asarray(d["rec"], float)
        # no pairs carried (a checkpoint before the first step): as after clear()
        self.rec = rec.reshape(len(self.pi), -1) if len(self.pi) else np.zeros((0, 6))
        self.wp = np.asarray(d["wp"], np.int64)
        self.ww = np.asarray(d["ww"], np.int64)
        self.wstore = np.asarray(d["wstore"], float).reshape(len(self.wp), 3)


def warm_start_for(integrator) -> ImpulseWarmStart | None:
    """The warm start of a semi-implicit integrator: an :class:`ImpulseWarmStart`
    when it asks for one (``warm_start``) and iterates one fixed sub-step per step
    (otherwise None: every step starts from zero impulses)."""
    from .pass_control import FixedControl

    if not getattr(integrator, "warm_start", False) or integrator.iterations < 2:
        return None
    if not isinstance(integrator.control, FixedControl) or integrator.control.n != 1:
        return None
    return ImpulseWarmStart()

"""The conservative pair form and its exact backward-Euler update.

Every implicit pair resistance is expressed through four scalars per pair
(``squeeze, shear, pump, twist``; see :mod:`lubdyn.interactions.base`). For a pair
(i, j) with ``e = (r_i - r_j)/r``, lever arms ``l_i = r a_i/(a_i+a_j)``,
``l_j = r a_j/(a_i+a_j)``, relative velocity ``v = V_i - V_j``, relative surface
velocity ``u = v_t + e x (l_i w_i + l_j w_j)`` and ``dw = w_i - w_j``:

    F_i = (f - K_n v.e) e - shear u_t                 F_j = -F_i
    T_i = -l_i e x F_i - pump dw_t - twist (dw.e) e
    T_j = -l_j e x F_i + pump dw_t + twist (dw.e) e

with ``K_n = squeeze + k * lookahead``: an explicit central force ``f`` [force] with
stiffness ``k = -df/dr`` is linearised about the start of the step,
``f(r + lookahead * v_n') ~ f(r) - k lookahead v_n'`` (``lookahead = 0`` is the
paper's explicit repulsion, ``lookahead = dt`` treats it linearly implicitly since
positions then advance by ``dt V'``).

Pair update (one sub-step ``h``, positions frozen). Backward Euler of
``m_i V_i' = m_i V_i + h F_i(V', w')`` etc. is a 12 x 12 linear system; it separates
into independent blocks, solved here in closed form (derived afresh, not taken
from the paper's printed Eqs. 11-29, which contain misprints):

* normal:      ``v_n' = (v_n + h c_m f) / (1 + h c_m K_n)``,  c_m = 1/m_i + 1/m_j
* twist:       ``dw_n' = dw_n / (1 + h twist c_0)``,          c_0 = 1/I_i + 1/I_j
* tangential:  with ``J x = e x x``, c_1 = l_i/I_i - l_j/I_j, c_2 = l_i^2/I_i + l_j^2/I_j,
  ``A = 1 + h shear (c_m + c_2)``, ``B = 1 + h pump c_0``, ``p = h pump c_1``,
  ``q = h shear c_1``:

      u'    = (B u - p J dw_t) / (A B - p q)
      dw_t' = (dw_t + q J u') / B

The forces and torques at the new velocities then follow from the pair form, and
the update applies them as impulses, which conserves the pair's linear momentum and
angular momentum (orbital plus spin) to round-off. For equal spheres ``c_1 = 0``
and the blocks decouple. Particle-wall pairs are the one-body version with the
wall velocity held fixed.

Gap limiter (optional, ``limit > 0``): when the solved normal velocity would
close the gap by more than ``limit * gap`` per unit time (``limit = theta/dt``:
more than the fraction theta within the step), it is set to that bound and the
normal force becomes the impulse that achieves it. This is the hard-sphere limit
of a repulsion too stiff to resolve in one step; it acts along e on both spheres,
so momentum stays conserved. It never acts in resolved runs (the
``limited_pairs`` diagnostic counts it).

One *pass* (:func:`pass_pairs_rot`, :func:`pass_pairs_trans`, :func:`pass_walls`)
visits the pairs once in list order (Gauss-Seidel); the kernels take the pairs,
their coefficients, the particles, the pass's scalars (and the schedule) as the
typed records of ``lubdyn.kernels.records``; the ``*_parallel`` variants run
the same pass in the slab-and-colour phases of :mod:`lubdyn.kernels.schedule`, bit
for bit. Each serial kernel has a plain NumPy reference in
:mod:`lubdyn.testing.reference` used by the tests.
"""

from __future__ import annotations

import numba as nb

from .records import coefficients_slice, pairs_slice
from .schedule import schedule


@nb.njit(cache=True)
def pass_pairs_rot(n, pairs, coef, bodies, params, imp, store):
    """One Gauss-Seidel pass over the first ``n`` pairs, in order, with rotation.

    ``pairs`` (``lubdyn.kernels.records.PairArrays``), ``coef``
    (``lubdyn.kernels.records.PairCoefficients``) and ``bodies``
    (``lubdyn.kernels.records.Bodies``) are the typed records of the pair
    list, its coefficients and the particles; ``params``
    (``lubdyn.kernels.records.PassParams``) holds the pass's scalars: ``h`` the
    sub-step [time], ``lookahead`` the linearisation time of the central force
    [time], ``limit`` the gap limiter's rate [1/time] (0: off), ``relax`` and
    ``accumulate`` (below). ``shift[k]`` is the x-velocity of
    j's Lees-Edwards image relative to j. Velocities ``vel`` and angular
    velocities ``omg`` are updated in place. With ``accumulate`` the impulse
    ``h F_i`` of each pair is added to ``imp[k]``.

    With ``relax`` non-zero the pass is one block Gauss-Seidel iteration on the
    coupled backward-Euler system: each pair first takes back the impulses it applied in
    the previous iteration (``store[k]``: linear impulse on i, angular impulses on
    i and j), then solves its own block against the current velocities of the
    others and stores the new impulses. Starting from ``store = 0`` the first
    iteration is the plain pass; at convergence the result is the fully implicit
    step of the whole system. ``relax`` is the over-relaxation weight omega of the
    impulses (1: plain Gauss-Seidel; the stored impulse becomes
    ``old + omega (new - old)``; the fixed point is the same for 0 < omega < 2).
    ``relax = 0`` is the single pass of the paper (no store).

    Compiled for ``relax = 0`` with and without ``accumulate`` and in general (same operations).
    """
    lookahead, h, limit, relax, accumulate = params
    if relax == 0.0 and not accumulate:
        _pass_rot(n, pairs, coef, bodies, (lookahead, h, limit, 0.0, False), imp, store)
    elif relax == 0.0:
        _pass_rot(n, pairs, coef, bodies, (lookahead, h, limit, 0.0, True), imp, store)
    else:
        _pass_rot(n, pairs, coef, bodies, params, imp, store)


@nb.njit(cache=True, inline="always")
def _pass_rot(n, pairs, coef, bodies, params, imp, store):
    """The loop of :func:`pass_pairs_rot`, inlined there (constant flags fold)."""
    lookahead, h, limit, relax, accumulate = params
    pi, pj, e, r, ai, aj, shift, gap = pairs
    sq, sh, pu, tw, f, kst = coef
    vel, omg, inv_m, inv_i = bodies
    for k in range(n):
        i = pi[k]
        j = pj[k]
        mi = inv_m[i]
        mj = inv_m[j]
        ii = inv_i[i]
        ij = inv_i[j]
        if relax:
            for c in range(3):
                vel[i, c] -= mi * store[k, c]
                vel[j, c] += mj * store[k, c]
                omg[i, c] -= ii * store[k, 3 + c]
                omg[j, c] -= ij * store[k, 6 + c]
        ex = e[k, 0]
        ey = e[k, 1]
        ez = e[k, 2]
        rk = r[k]
        asum = ai[k] + aj[k]
        li = rk * ai[k] / asum
        lj = rk - li
        cm = mi + mj
        c0 = ii + ij
        c1 = li * ii - lj * ij
        c2 = li * li * ii + lj * lj * ij
        ksh = sh[k]
        kpu = pu[k]
        kn = sq[k] + kst[k] * lookahead
        fk = f[k]
        # relative velocity and its normal part
        vx = vel[i, 0] - vel[j, 0] - shift[k]
        vy = vel[i, 1] - vel[j, 1]
        vz = vel[i, 2] - vel[j, 2]
        vn = vx * ex + vy * ey + vz * ez
        vnp = (vn + h * cm * fk) / (1.0 + h * cm * kn)
        fn = fk - kn * vnp
        if limit > 0.0 and vnp < -limit * gap[k]:
            # gap limiter: the gap may shrink by at most the fraction limit * dt
            vnp = -limit * gap[k]
            fn = (vnp - vn) / (h * cm)
        # tangential relative surface velocity u = v_t + e x S
        sx = li * omg[i, 0] + lj * omg[j, 0]
        sy = li * omg[i, 1] + lj * omg[j, 1]
        sz = li * omg[i, 2] + lj * omg[j, 2]
        ux = vx - vn * ex + (ey * sz - ez * sy)
        uy = vy - vn * ey + (ez * sx - ex * sz)
        uz = vz - vn * ez + (ex * sy - ey * sx)
        dx = omg[i, 0] - omg[j, 0]
        dy = omg[i, 1] - omg[j, 1]
        dz = omg[i, 2] - omg[j, 2]
        dn = dx * ex + dy * ey + dz * ez
        dtx = dx - dn * ex
        dty = dy - dn * ey
        dtz = dz - dn * ez
        dnp = dn / (1.0 + h * tw[k] * c0)
        a_ = 1.0 + h * ksh * (cm + c2)
        b_ = 1.0 + h * kpu * c0
        p_ = h * kpu * c1
        q_ = h * ksh * c1
        idet = 1.0 / (a_ * b_ - p_ * q_)
        ib = 1.0 / b_
        # J dw_t = e x dw_t
        jdx = ey * dtz - ez * dty
        jdy = ez * dtx - ex * dtz
        jdz = ex * dty - ey * dtx
        upx = (b_ * ux - p_ * jdx) * idet
        upy = (b_ * uy - p_ * jdy) * idet
        upz = (b_ * uz - p_ * jdz) * idet
        jux = ey * upz - ez * upy
        juy = ez * upx - ex * upz
        juz = ex * upy - ey * upx
        dtpx = (dtx + q_ * jux) * ib
        dtpy = (dty + q_ * juy) * ib
        dtpz = (dtz + q_ * juz) * ib
        # force on i at the new velocities
        fx = fn * ex - ksh * upx
        fy = fn * ey - ksh * upy
        fz = fn * ez - ksh * upz
        # e x F (only the tangential part contributes)
        cx = ey * fz - ez * fy
        cy = ez * fx - ex * fz
        cz = ex * fy - ey * fx
        tpx = kpu * dtpx + tw[k] * dnp * ex
        tpy = kpu * dtpy + tw[k] * dnp * ey
        tpz = kpu * dtpz + tw[k] * dnp * ez
        # impulses of this pair: linear on i (minus on j), angular on i and on j
        pix = h * fx
        piy = h * fy
        piz = h * fz
        qix = h * (-li * cx - tpx)
        qiy = h * (-li * cy - tpy)
        qiz = h * (-li * cz - tpz)
        qjx = h * (-lj * cx + tpx)
        qjy = h * (-lj * cy + tpy)
        qjz = h * (-lj * cz + tpz)
        if relax and relax != 1.0:
            # over-relaxed block Gauss-Seidel: old + relax (new - old)
            pix = store[k, 0] + relax * (pix - store[k, 0])
            piy = store[k, 1] + relax * (piy - store[k, 1])
            piz = store[k, 2] + relax * (piz - store[k, 2])
            qix = store[k, 3] + relax * (qix - store[k, 3])
            qiy = store[k, 4] + relax * (qiy - store[k, 4])
            qiz = store[k, 5] + relax * (qiz - store[k, 5])
            qjx = store[k, 6] + relax * (qjx - store[k, 6])
            qjy = store[k, 7] + relax * (qjy - store[k, 7])
            qjz = store[k, 8] + relax * (qjz - store[k, 8])
        vel[i, 0] += mi * pix
        vel[i, 1] += mi * piy
        vel[i, 2] += mi * piz
        vel[j, 0] -= mj * pix
        vel[j, 1] -= mj * piy
        vel[j, 2] -= mj * piz
        omg[i, 0] += ii * qix
        omg[i, 1] += ii * qiy
        omg[i, 2] += ii * qiz
        omg[j, 0] += ij * qjx
        omg[j, 1] += ij * qjy
        omg[j, 2] += ij * qjz
        if relax:
            store[k, 0] = pix
            store[k, 1] = piy
            store[k, 2] = piz
            store[k, 3] = qix
            store[k, 4] = qiy
            store[k, 5] = qiz
            store[k, 6] = qjx
            store[k, 7] = qjy
            store[k, 8] = qjz
        elif accumulate:
            imp[k, 0] += pix
            imp[k, 1] += piy
            imp[k, 2] += piz


@nb.njit(cache=True)
def pass_pairs_trans(n, pairs, coef, bodies, params, imp, store):
    """One pass without rotation: squeeze and shear act on the relative velocity
    (records, ``relax``/``store`` as in :func:`pass_pairs_rot`, linear impulses
    only; the fields ``r, ai, aj``, ``pump, twist``, ``omg, inv_i`` are not read)."""
    pi, pj, e, _r, _ai, _aj, shift, gap = pairs
    sq, sh, _pu, _tw, f, kst = coef
    vel, _omg, inv_m, _inv_i = bodies
    lookahead, h, limit, relax, accumulate = params
    for k in range(n):
        i = pi[k]
        j = pj[k]
        if relax:
            for c in range(3):
                vel[i, c] -= inv_m[i] * store[k, c]
                vel[j, c] += inv_m[j] * store[k, c]
        ex = e[k, 0]
        ey = e[k, 1]
        ez = e[k, 2]
        cm = inv_m[i] + inv_m[j]
        kn = sq[k] + kst[k] * lookahead
        vx = vel[i, 0] - vel[j, 0] - shift[k]
        vy = vel[i, 1] - vel[j, 1]
        vz = vel[i, 2] - vel[j, 2]
        vn = vx * ex + vy * ey + vz * ez
        vnp = (vn + h * cm * f[k]) / (1.0 + h * cm * kn)
        fn = f[k] - kn * vnp
        if limit > 0.0 and vnp < -limit * gap[k]:
            vnp = -limit * gap[k]
            fn = (vnp - vn) / (h * cm)
        g = sh[k] / (1.0 + h * cm * sh[k])
        fx = fn * ex - g * (vx - vn * ex)
        fy = fn * ey - g * (vy - vn * ey)
        fz = fn * ez - g * (vz - vn * ez)
        pix = h * fx
        piy = h * fy
        piz = h * fz
        if relax and relax != 1.0:
            pix = store[k, 0] + relax * (pix - store[k, 0])
            piy = store[k, 1] + relax * (piy - store[k, 1])
            piz = store[k, 2] + relax * (piz - store[k, 2])
        vel[i, 0] += inv_m[i] * pix
        vel[i, 1] += inv_m[i] * piy
        vel[i, 2] += inv_m[i] * piz
        vel[j, 0] -= inv_m[j] * pix
        vel[j, 1] -= inv_m[j] * piy
        vel[j, 2] -= inv_m[j] * piz
        if relax:
            store[k, 0] = pix
            store[k, 1] = piy
            store[k, 2] = piz
        elif accumulate:
            imp[k, 0] += pix
            imp[k, 1] += piy
            imp[k, 2] += piz


@nb.njit(cache=True)
def pass_walls(n, walls, coef, bodies, vwall, params, wall_imp, store):
    """One pass over the first ``n`` particle-wall pairs (``walls``:
    ``lubdyn.kernels.records.WallArrays``, ``coef``:
    ``lubdyn.kernels.records.WallCoefficients``, ``bodies``:
    ``lubdyn.kernels.records.Bodies``, only ``vel`` and ``inv_m`` read, ``params``:
    ``lubdyn.kernels.records.PassParams``, as in :func:`pass_pairs_rot`);
    ``vwall[w]`` is the velocity of wall w [length/time].

    The wall is not moved by the reaction (prescribed velocity); with
    ``accumulate`` the impulse on each wall (minus that on the particle) is summed
    into ``wall_imp[w]``.
    """
    wp, ww, wnz, gap = walls
    kn_arr, kt_arr, f, kst = coef
    vel, _omg, inv_m, _inv_i = bodies
    lookahead, h, limit, relax, accumulate = params
    for k in range(n):
        p = wp[k]
        w = ww[k]
        nz = wnz[k]
        im = inv_m[p]
        if relax:
            for c in range(3):
                vel[p, c] -= im * store[k, c]
        rx = vel[p, 0] - vwall[w, 0]
        ry = vel[p, 1] - vwall[w, 1]
        rz = vel[p, 2] - vwall[w, 2]
        vn = rz * nz
        kn = kn_arr[k] + kst[k] * lookahead
        vnp = (vn + h * im * f[k]) / (1.0 + h * im * kn)
        if limit > 0.0 and vnp < -limit * gap[k]:
            vnp = -limit * gap[k]
        gt = 1.0 / (1.0 + h * im * kt_arr[k])
        nvx = vwall[w, 0] + rx * gt
        nvy = vwall[w, 1] + ry * gt
        nvz = vwall[w, 2] + vnp * nz
        if relax and relax != 1.0:
            # over-relaxed: the impulse old + relax (new - old)
            px = store[k, 0] + relax * ((nvx - vel[p, 0]) / im - store[k, 0])
            py = store[k, 1] + relax * ((nvy - vel[p, 1]) / im - store[k, 1])
            pz = store[k, 2] + relax * ((nvz - vel[p, 2]) / im - store[k, 2])
            store[k, 0] = px
            store[k, 1] = py
            store[k, 2] = pz
            vel[p, 0] += im * px
            vel[p, 1] += im * py
            vel[p, 2] += im * pz
            continue
        if relax:
            store[k, 0] = (nvx - vel[p, 0]) / im
            store[k, 1] = (nvy - vel[p, 1]) / im
            store[k, 2] = (nvz - vel[p, 2]) / im
        elif accumulate:
            wall_imp[w, 0] -= (nvx - vel[p, 0]) / im
            wall_imp[w, 1] -= (nvy - vel[p, 1]) / im
            wall_imp[w, 2] -= (nvz - vel[p, 2]) / im
        vel[p, 0] = nvx
        vel[p, 1] = nvy
        vel[p, 2] = nvz


@nb.njit(parallel=True, cache=True)
def pass_pairs_rot_parallel(nt, sched, pairs, coef, bodies, params, imp, store):
    """:func:`pass_pairs_rot` over the active pairs (``sched``: a
    ``lubdyn.kernels.records.Schedule`` record, the active block offsets, the
    first ``n_domains`` blocks slabs), in the phases of
    :func:`~lubdyn.kernels.schedule.schedule`: bit for bit the serial pass."""
    offsets, ndom, min_block = sched
    ranges, serial = schedule(offsets, ndom, min_block, nt)
    for q in range(ranges.shape[0]):
        if serial[q]:  # no parallel region for a short or serial block
            a = ranges[q, 0, 0]
            b = ranges[q, 0, 1]
            pass_pairs_rot(b - a, pairs_slice(pairs, a, b), coefficients_slice(coef, a, b),
                           bodies, params, imp[a:b], store[a:b])
            continue
        for t in nb.prange(nt):
            a = ranges[q, t, 0]
            b = ranges[q, t, 1]
            pass_pairs_rot(b - a, pairs_slice(pairs, a, b), coefficients_slice(coef, a, b),
                           bodies, params, imp[a:b], store[a:b])


@nb.njit(parallel=True, cache=True)
def pass_pairs_trans_parallel(nt, sched, pairs, coef, bodies, params, imp, store):
    """:func:`pass_pairs_trans` in the phases of
    :func:`~lubdyn.kernels.schedule.schedule`: bit for bit the serial pass."""
    offsets, ndom, min_block = sched
    ranges, serial = schedule(offsets, ndom, min_block, nt)
    for q in range(ranges.shape[0]):
        if serial[q]:  # no parallel region for a short or serial block
            a = ranges[q, 0, 0]
            b = ranges[q, 0, 1]
            pass_pairs_trans(b - a, pairs_slice(pairs, a, b), coefficients_slice(coef, a, b),
                             bodies, params, imp[a:b], store[a:b])
            continue
        for t in nb.prange(nt):
            a = ranges[q, t, 0]
            b = ranges[q, t, 1]
            pass_pairs_trans(b - a, pairs_slice(pairs, a, b), coefficients_slice(coef, a, b),
                             bodies, params, imp[a:b], store[a:b])

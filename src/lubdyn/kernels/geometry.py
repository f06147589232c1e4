"""Kernels of the per-step pair geometry: minimum image, active pairs, wall pairs, gaps.

The active pairs are the candidates (from the neighbour list) within the
interaction reach, kept in candidate order: centre distance ``r`` [length], unit
vector ``e = (r_i - r_j)/r`` (minimum image, Lees-Edwards aware), surface gap
``s = r - a_i - a_j`` [length], radii and the x-velocity ``shift`` [length/time]
of j's Lees-Edwards image relative to j. :func:`active_pairs_parallel` is
:func:`active_pairs_kernel` on ``nt`` candidate ranges at once, with the same list.
The kernels take the records of :mod:`lubdyn.kernels.records` (the candidates as a
``Candidates`` record, the box as a ``BoxRecord``, and write a ``PairArrays`` or
``WallArrays`` record); the Python class over them is
:class:`lubdyn.geometry.PairGeometry`, which builds those records.

Examples
--------
>>> from lubdyn.kernels.geometry import minimum_image
>>> minimum_image(9.0, 0.0, 0.0, 10.0, 10.0, 10.0, True, 0.0)   # through the x face
(-1.0, 0.0, 0.0)
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .records import candidates_slice, pairs_tail
from .schedule import piece


@nb.njit(cache=True, inline="always")
def minimum_image(dx, dy, dz, lx, ly, lz, periodic_z, le_offset):
    """Minimum-image separation; z periodic with Lees-Edwards offset if asked.

    Inputs are differences of wrapped positions (``|d| < L``), so one conditional shift
    per direction suffices, except after a Lees-Edwards shift in x.
    """
    if periodic_z:
        kz = np.floor(dz / lz + 0.5)
        dz -= kz * lz
        dx -= kz * le_offset
        dx -= lx * np.floor(dx / lx + 0.5)
    elif dx > 0.5 * lx:
        dx -= lx
    elif dx < -0.5 * lx:
        dx += lx
    if dy > 0.5 * ly:
        dy -= ly
    elif dy < -0.5 * ly:
        dy += ly
    return dx, dy, dz


@nb.njit(cache=True, inline="always")
def _active_pairs(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out, end,
                  backwards):
    """:func:`_active_loop` compiled once for walls and once for a box periodic in
    z (``box.periodic_z`` folded into the loop; the same operations either way)."""
    lx, ly, lz, periodic_z, le_offset, le_dv = box
    if periodic_z:
        return _active_loop(n_cand, cand, pos, radii, (lx, ly, lz, True, le_offset, le_dv),
                            reach_factor, max_gap_factor, out, end, backwards)
    return _active_loop(n_cand, cand, pos, radii, (lx, ly, lz, False, le_offset, le_dv),
                        reach_factor, max_gap_factor, out, end, backwards)


@nb.njit(cache=True, inline="always")
def _active_loop(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out, end,
                 backwards):
    """The one loop that computes a pair's geometry: test the first ``n_cand``
    candidates (``cand``: a ``Candidates`` record) and write the active ones to
    ``out`` (a ``PairArrays`` record) in candidate order, from slot 0 on, or, with
    ``backwards``, visiting the candidates last to first so that they end at slot
    ``end``; returns their count.

    The records are unpacked once, before the loop: taking an array out of a
    record inside the loop (a helper called per candidate) made it four times
    slower."""
    cand_i, cand_j = cand
    lx, ly, lz, periodic_z, le_offset, le_dv = box
    out_i, out_j, out_e, out_r, out_ai, out_aj, out_shift, out_s = out
    n = 0
    for q in range(n_cand):
        k = n_cand - 1 - q if backwards else q
        i = cand_i[k]
        j = cand_j[k]
        dz0 = pos[i, 2] - pos[j, 2]
        dx, dy, dz = minimum_image(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1],
                                   dz0, lx, ly, lz, periodic_z, le_offset)
        r2 = dx * dx + dy * dy + dz * dz
        ai = radii[i]
        aj = radii[j]
        rc = 0.5 * reach_factor * (ai + aj)
        if r2 >= rc * rc:
            continue
        r = np.sqrt(r2)
        s = r - ai - aj
        if s * (ai + aj) > max_gap_factor * 2.0 * ai * aj:
            continue
        w = end - 1 - n if backwards else n
        out_i[w] = i
        out_j[w] = j
        out_r[w] = r
        inv = 1.0 / r
        out_e[w, 0] = dx * inv
        out_e[w, 1] = dy * inv
        out_e[w, 2] = dz * inv
        out_s[w] = s
        out_ai[w] = ai
        out_aj[w] = aj
        out_shift[w] = np.floor(dz0 / lz + 0.5) * le_dv if periodic_z else 0.0
        n += 1
    return n


@nb.njit(cache=True)
def active_pairs_kernel(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out):
    """Keep the first ``n_cand`` candidates (``cand``: ``Candidates``) with ``r <
    reach_factor (a_i + a_j)/2`` and gap below ``max_gap_factor * a_e`` (a_e = 2 a_i
    a_j / (a_i + a_j)), in candidate order, at the head of ``out`` (``PairArrays``);
    return the count. ``pos`` (N, 3) [length], ``radii`` [length], ``box`` a ``BoxRecord``
    record (the records of ``lubdyn.kernels.records``).

    ``out.shift`` receives the x-velocity of j's image relative to j (Lees-Edwards:
    ``k_z le_dv`` for a pair across the z boundary, else 0)."""
    return _active_pairs(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out, 0,
                         False)


@nb.njit(cache=True)
def active_pairs_tail_kernel(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, end,
                             out):
    """As :func:`active_pairs_kernel`, but the active pairs end at output slot
    ``end`` (they fill ``[end - count, end)``, still in candidate order); return
    the count. The candidates are visited last to first."""
    return _active_pairs(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out, end,
                         True)


@nb.njit(cache=True)
def wall_contacts_kernel(pos, radii, lz, gap_factor, out):
    """Particle-wall pairs with surface gap ``h < gap_factor * a``, written to the
    head of ``out`` (a ``WallArrays`` record); returns their count.

    Wall 0 is the bottom (z = 0, normal +z), wall 1 the top (z = Lz, normal -z).
    ``out.nz`` is the z component of the unit normal pointing from wall to particle.
    """
    out_p, out_w, out_nz, out_h = out
    n = 0
    for p in range(pos.shape[0]):
        a = radii[p]
        z = pos[p, 2]
        hb = z - a
        if hb < gap_factor * a:
            out_p[n] = p
            out_w[n] = 0
            out_h[n] = hb
            out_nz[n] = 1.0
            n += 1
        ht = lz - z - a
        if ht < gap_factor * a:
            out_p[n] = p
            out_w[n] = 1
            out_h[n] = ht
            out_nz[n] = -1.0
            n += 1
    return n


@nb.njit(cache=True)
def current_min_gap(n, pairs, pos, radii, box):
    """Smallest surface gap [length] over the first ``n`` pairs (``pairs``: a
    ``Candidates`` record of their indices) at the positions ``pos``, and the index
    of that pair (-1 if none)."""
    pi, pj = pairs
    lx, ly, lz, periodic_z, le_offset, _le_dv = box
    best = np.inf
    arg = -1
    for k in range(n):
        i = pi[k]
        j = pj[k]
        dx, dy, dz = minimum_image(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1],
                                   pos[i, 2] - pos[j, 2], lx, ly, lz, periodic_z, le_offset)
        g = np.sqrt(dx * dx + dy * dy + dz * dz) - radii[i] - radii[j]
        if g < best:
            best = g
            arg = k
    return best, arg


@nb.njit(cache=True)
def _geometry_pieces(cand_offsets, n_cand, nt):
    """Cut ``[0, n_cand)`` at the block offsets and at ``nt`` equal thread ranges.

    Returns (starts, ends, colour start flags, first piece of each thread range).
    """
    ncol = cand_offsets.shape[0] - 1
    cap = ncol + nt + 2
    starts = np.empty(cap, np.int64)
    ends = np.empty(cap, np.int64)
    first = np.zeros(nt + 1, np.int64)
    q = 0
    ic = 0
    pos = 0
    for t in range(nt):
        hi = (n_cand * (t + 1)) // nt
        first[t] = q
        while pos < hi:
            while ic <= ncol and cand_offsets[ic] <= pos:
                ic += 1
            stop = hi
            if ic <= ncol and cand_offsets[ic] < stop:
                stop = cand_offsets[ic]
            starts[q] = pos
            ends[q] = stop
            q += 1
            pos = stop
    first[nt] = q
    return starts[:q], ends[:q], first


@nb.njit(parallel=True, cache=True)
def active_pairs_parallel(nt, cand_offsets, cand, pos, radii, box, reach_factor,
                          max_gap_factor, out, tmp):
    """:func:`~lubdyn.kernels.geometry.active_pairs_kernel` on ``nt`` equal candidate ranges
    at once; returns ``(start, count, offsets)``: the active list is ``out[start:start
    + count]`` (every field of the ``PairArrays`` record ``out``), in candidate order,
    and ``offsets`` its block offsets.

    Threads work in pairs that meet: the even thread of a pair fills its active
    pairs backwards so that they end where its candidate range ends
    (:func:`~lubdyn.kernels.geometry.active_pairs_tail_kernel`), the odd thread forwards
    from there, so the two results touch and nothing is moved. With two threads
    the list is thus complete in place; further pairs of threads fill ``tmp``
    (a ``PairArrays`` record of candidate capacity), copied behind the first pair's
    list afterwards. ``cand_offsets`` are the candidate block offsets (int64,
    ending at the candidate count); the returned ``offsets`` (same length) are those
    of the active list, relative to ``start``.
    """
    n_cand = cand_offsets[cand_offsets.shape[0] - 1]
    out_offsets = np.zeros(cand_offsets.shape[0], np.int64)
    out_i, out_j, out_e, out_r, out_ai, out_aj, out_shift, out_s = out
    tmp_i, tmp_j, tmp_e, tmp_r, tmp_ai, tmp_aj, tmp_shift, tmp_s = tmp
    ncol = cand_offsets.shape[0] - 1
    starts, ends, first = _geometry_pieces(cand_offsets, n_cand, nt)
    npc = starts.shape[0]
    kept = np.zeros(npc, np.int64)     # active pairs of each piece
    total = np.zeros(nt, np.int64)
    for t in nb.prange(nt):
        lo = (n_cand * t) // nt
        hi = (n_cand * (t + 1)) // nt
        # thread pair 0 writes the final list; later pairs write the scratch
        o = out if t < 2 else tmp
        run = 0
        if t % 2 == 0:  # pieces last to first, the list ending at hi
            for q in range(first[t + 1] - 1, first[t] - 1, -1):
                a = starts[q]
                b = ends[q]
                kept[q] = active_pairs_tail_kernel(
                    b - a, candidates_slice(cand, a, b), pos, radii, box, reach_factor,
                    max_gap_factor, hi - run, o)
                run += kept[q]
        else:  # pieces first to last, the list starting at lo
            for q in range(first[t], first[t + 1]):
                a = starts[q]
                b = ends[q]
                w = lo + run
                kept[q] = active_pairs_kernel(
                    b - a, candidates_slice(cand, a, b), pos, radii, box, reach_factor,
                    max_gap_factor, pairs_tail(o, w))
                run += kept[q]
        total[t] = run
    # list position of each thread's first pair (relative to the list start)
    dest = np.zeros(nt + 1, np.int64)
    for t in range(nt):
        dest[t + 1] = dest[t] + total[t]
    start = (n_cand // nt) - total[0]  # thread pair 0 meets at thread 1's range start
    # thread pairs 1.. (in tmp) behind pair 0, each copy split among the threads
    for p in range(1, (nt + 1) // 2):
        meet = (n_cand * (2 * p + 1)) // nt
        src = meet - total[2 * p]
        m = dest[min(2 * p + 2, nt)] - dest[2 * p]
        dst = start + dest[2 * p]
        for u in nb.prange(nt):
            a, b = piece(0, m, u, nt)
            for k in range(a, b):
                out_i[dst + k] = tmp_i[src + k]
                out_j[dst + k] = tmp_j[src + k]
                out_r[dst + k] = tmp_r[src + k]
                out_e[dst + k, 0] = tmp_e[src + k, 0]
                out_e[dst + k, 1] = tmp_e[src + k, 1]
                out_e[dst + k, 2] = tmp_e[src + k, 2]
                out_s[dst + k] = tmp_s[src + k]
                out_ai[dst + k] = tmp_ai[src + k]
                out_aj[dst + k] = tmp_aj[src + k]
                out_shift[dst + k] = tmp_shift[src + k]
    # block offsets of the active list: every block offset starts a piece
    # (or is n_cand)
    ic = 0
    for t in range(nt):
        run = dest[t]
        for q in range(first[t], first[t + 1]):
            while ic <= ncol and cand_offsets[ic] <= starts[q]:
                if cand_offsets[ic] == starts[q]:
                    out_offsets[ic] = run
                ic += 1
            run += kept[q]
    while ic <= ncol:
        out_offsets[ic] = dest[nt]
        ic += 1
    return start, dest[nt], out_offsets

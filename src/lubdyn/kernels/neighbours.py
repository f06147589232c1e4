"""Kernels of the neighbour list: the displacement check and the list order.

:func:`max_displacement_sq` is the largest squared minimum-image displacement
[length^2] since the last build (its parallel variant: a maximum over pieces,
exact). :func:`order_pairs` puts the candidate pairs in the slab-and-colour
order documented in :mod:`lubdyn.neighbours.base` (the pass order, the same for
every thread count); :func:`colour_pairs` is its greedy edge colouring.

Examples
--------
>>> import numpy as np
>>> from lubdyn.kernels.neighbours import colour_pairs
>>> order, offsets = colour_pairs(np.array([0, 1, 0]), np.array([1, 2, 2]), 3, 3)
>>> order.tolist(), offsets.tolist()     # a triangle needs three colours
([0, 1, 2], [0, 1, 2, 3])
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .schedule import piece


@nb.njit(cache=True)
def max_displacement_sq(pos, ref, lx, ly, lz, periodic_z):
    """Largest squared minimum-image displacement [length^2] of the positions
    ``pos`` from ``ref`` (box lengths ``lx, ly, lz`` [length]; z periodic if
    ``periodic_z``): the neighbour list's rebuild test.

    Examples
    --------
    >>> import numpy as np
    >>> pos, ref = np.array([[0.1, 0.0, 0.0]]), np.array([[9.9, 0.0, 0.0]])
    >>> round(float(max_displacement_sq(pos, ref, 10.0, 10.0, 10.0, True)), 12)
    0.04
    """
    m = 0.0
    for p in range(pos.shape[0]):
        dx = pos[p, 0] - ref[p, 0]
        dy = pos[p, 1] - ref[p, 1]
        dz = pos[p, 2] - ref[p, 2]
        dx -= lx * np.floor(dx / lx + 0.5)
        dy -= ly * np.floor(dy / ly + 0.5)
        if periodic_z:
            dz -= lz * np.floor(dz / lz + 0.5)
        d = dx * dx + dy * dy + dz * dz
        if d > m:
            m = d
    return m


@nb.njit(parallel=True, cache=True)
def max_displacement_sq_parallel(nt, pos, ref, lx, ly, lz, periodic_z):
    """:func:`~lubdyn.kernels.neighbours.max_displacement_sq` in equal pieces (a
    maximum: exact)."""
    part = np.zeros(nt)
    n = pos.shape[0]
    for t in nb.prange(nt):
        a, b = piece(0, n, t, nt)
        part[t] = max_displacement_sq(pos[a:b], ref[a:b], lx, ly, lz, periodic_z)
    m = 0.0
    for t in range(nt):
        if part[t] > m:
            m = part[t]
    return m


@nb.njit(cache=True)
def colour_pairs(pi, pj, n, npart):
    """Greedy edge colouring in list order; returns (order, colour_offsets).

    Pair ``k`` joins particles ``pi[k]`` and ``pj[k]`` (of ``npart``); each pair
    takes the smallest colour neither particle has yet, so pairs of one colour
    share no particle (indices only: dimensionless). Colour 256, if present, is an
    overflow block whose pairs may share particles.

    Examples
    --------
    >>> import numpy as np
    >>> order, offsets = colour_pairs(np.array([0, 1, 0]), np.array([1, 2, 2]), 3, 3)
    >>> order.tolist(), offsets.tolist()     # a triangle needs three colours
    ([0, 1, 2], [0, 1, 2, 3])
    """
    col = np.empty(n, np.int64)
    nwords = 1
    used = np.zeros((npart, 4), np.uint64)  # up to 256 colours
    ncol = 0
    one = np.uint64(1)
    for k in range(n):
        a = pi[k]
        b = pj[k]
        c = -1
        for w in range(4):
            m = used[a, w] | used[b, w]
            if m != np.uint64(0xFFFFFFFFFFFFFFFF):
                bit = 0
                while (m >> np.uint64(bit)) & one:
                    bit += 1
                c = 64 * w + bit
                used[a, w] |= one << np.uint64(bit)
                used[b, w] |= one << np.uint64(bit)
                if w + 1 > nwords:
                    nwords = w + 1
                break
        if c < 0:
            # more than 256 colours (only in unphysically dense lists): an overflow
            # block, swept last and sequentially
            c = 256
        col[k] = c
        if c + 1 > ncol:
            ncol = c + 1
    counts = np.zeros(ncol + 1, np.int64)
    for k in range(n):
        counts[col[k] + 1] += 1
    for c in range(ncol):
        counts[c + 1] += counts[c]
    offsets = counts.copy()
    pos = counts[:-1].copy()
    order = np.empty(n, np.int64)
    for k in range(n):
        order[pos[col[k]]] = k
        pos[col[k]] += 1
    return order, offsets


@nb.njit(cache=True)
def order_pairs(pi, pj, n, npart, y, ly, ndom):
    """The list order of the module docstring; returns (order, block_offsets).

    ``y``: the particles' y coordinates [length], ``ly`` the box length in y
    [length], ``ndom`` the number of slabs. ``block_offsets`` has
    ``ndom + 1 + n_colours`` entries; a cross-slab colour 256, if present, is an
    overflow block whose pairs may share particles.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.array([1.0, 2.0, 6.0, 7.0])     # two slabs of a box 10 long in y
    >>> order, offsets = order_pairs(np.array([0, 1, 2]), np.array([1, 2, 3]), 3, 4,
    ...                              y, 10.0, 2)
    >>> order.tolist(), offsets.tolist()    # slab pairs first, then the cross pair
    ([0, 2, 1], [0, 1, 2, 3])
    """
    if ndom <= 1:
        order = np.arange(n)
        offsets = np.empty(2, np.int64)
        offsets[0] = 0
        offsets[1] = n
        return order, offsets
    # slab of each particle: cuts at equal shares of the pair ends, in y order
    ends = np.zeros(npart)
    for k in range(n):
        ends[pi[k]] += 1.0
        ends[pj[k]] += 1.0
    yy = np.empty(npart)
    for p in range(npart):
        yy[p] = y[p] - ly * np.floor(y[p] / ly)
    by_y = np.argsort(yy, kind="mergesort")
    total = 2.0 * n
    dom = np.empty(npart, np.int64)
    cum = 0.0
    for q in range(npart):
        p = by_y[q]
        if total > 0:
            d = int((cum + 0.5 * ends[p]) * ndom / total)
        else:
            d = (q * ndom) // npart
        dom[p] = min(ndom - 1, d)
        cum += ends[p]
    # slab blocks in list order, then the cross pairs coloured
    counts = np.zeros(ndom + 1, np.int64)
    n_cross = 0
    for k in range(n):
        d = dom[pi[k]]
        if d == dom[pj[k]]:
            counts[d + 1] += 1
        else:
            n_cross += 1
    for d in range(ndom):
        counts[d + 1] += counts[d]
    order = np.empty(n, np.int64)
    fill = counts[:-1].copy()
    cross = np.empty(n_cross, np.int64)
    m = 0
    for k in range(n):
        d = dom[pi[k]]
        if d == dom[pj[k]]:
            order[fill[d]] = k
            fill[d] += 1
        else:
            cross[m] = k
            m += 1
    corder, coffsets = colour_pairs(pi[cross], pj[cross], n_cross, npart)
    base = counts[ndom]
    for q in range(n_cross):
        order[base + q] = cross[corder[q]]
    nc = coffsets.shape[0] - 1
    offsets = np.empty(ndom + 1 + max(nc, 0), np.int64)
    offsets[: ndom + 1] = counts
    for c in range(nc):
        offsets[ndom + 1 + c] = base + coffsets[c + 1]
    return order, offsets

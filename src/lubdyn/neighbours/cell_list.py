"""Linked-cell neighbour finder with a skin, O(N).

Cells of side at least the list radius; each particle i scans the (deduplicated)
neighbouring cells for j > i. Across a Lees-Edwards boundary in z the x-range of
cells scanned is widened by one cell on each side to cover the offset. Each
particle's partners are then sorted so that the list is lexicographic, identical to
the brute-force finder's.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..kernels.geometry import minimum_image
from .base import NeighbourFinder


@nb.njit(cache=True)
def _cell_pairs(pos, rl, lx, ly, lz, periodic_z, le_offset, out_i, out_j):
    npart = pos.shape[0]
    ncx = max(1, int(lx / rl))
    ncy = max(1, int(ly / rl))
    ncz = max(1, int(lz / rl))
    if ncx < 3 or ncy < 3 or ncz < 3:
        # too few cells to separate neighbours from images: scan everything
        ncx = 1
        ncy = 1
        ncz = 1
    csx = lx / ncx
    csy = ly / ncy
    csz = lz / ncz
    ncell = ncx * ncy * ncz
    head = -np.ones(ncell, np.int64)
    nxt = -np.ones(npart, np.int64)
    cell_of = np.empty(npart, np.int64)
    for p in range(npart):
        cx = int(np.floor(pos[p, 0] / csx)) % ncx
        cy = int(np.floor(pos[p, 1] / csy)) % ncy
        cz = int(np.floor(pos[p, 2] / csz))
        if periodic_z:
            cz = cz % ncz
        else:
            cz = min(max(cz, 0), ncz - 1)
        c = (cz * ncy + cy) * ncx + cx
        cell_of[p] = c
        nxt[p] = head[c]
        head[c] = p
    rl2 = rl * rl
    n = 0
    cap = out_i.shape[0]
    seen = -np.ones(ncell, np.int64)
    buf = np.empty(npart, np.int64)
    for i in range(npart):
        c = cell_of[i]
        cx = c % ncx
        cy = (c // ncx) % ncy
        cz = c // (ncx * ncy)
        nb_found = 0
        for dz in range(-1, 2):
            z2 = cz + dz
            wrapped = False
            if z2 < 0 or z2 >= ncz:
                if not periodic_z:
                    continue
                wrapped = True
                z2 = z2 % ncz
            xr = 1
            if wrapped and le_offset != 0.0:
                xr = 2
            for dy in range(-1, 2):
                y2 = (cy + dy) % ncy
                for dx in range(-xr, xr + 1):
                    x2 = cx + dx
                    if wrapped and le_offset != 0.0:
                        # image across z: shift by the offset in cells
                        shift = int(np.floor(le_offset / csx + 0.5))
                        if dz > 0:
                            x2 = x2 - shift
                        else:
                            x2 = x2 + shift
                    x2 = x2 % ncx
                    c2 = (z2 * ncy + y2) * ncx + x2
                    if seen[c2] == i:
                        continue
                    seen[c2] = i
                    j = head[c2]
                    while j >= 0:
                        if j > i:
                            ddx, ddy, ddz = minimum_image(
                                pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1],
                                pos[i, 2] - pos[j, 2], lx, ly, lz, periodic_z, le_offset)
                            if ddx * ddx + ddy * ddy + ddz * ddz < rl2:
                                buf[nb_found] = j
                                nb_found += 1
                        j = nxt[j]
        # insertion sort of i's partners: lexicographic pair order
        for a in range(1, nb_found):
            v = buf[a]
            b = a - 1
            while b >= 0 and buf[b] > v:
                buf[b + 1] = buf[b]
                b -= 1
            buf[b + 1] = v
        for a in range(nb_found):
            if n < cap:
                out_i[n] = i
                out_j[n] = buf[a]
            n += 1
    return n


class CellList(NeighbourFinder):
    """Linked-cell list with a skin; rebuilt when a particle moved more than skin/2.

    Note: with Lees-Edwards images the x shift is approximate to within one cell,
    covered by scanning one extra cell on each side.

    The box is cut into cells at least the list radius ``reach + skin`` [length]
    wide, so every listed pair lies in the same or a neighbouring cell: the build
    costs O(N) instead of the O(N^2) of :class:`BruteForce` (a box fewer than
    three cells across in some direction is scanned pair by pair). The parameters
    (``skin`` [length], ``rebuild_target`` [steps], ``domain_width`` [reach]) are
    those of :class:`~lubdyn.neighbours.NeighbourFinder`.

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.neighbours import CellList
    >>> st = State.from_arrays([[1, 1, 1], [3.5, 1, 1], [7, 7, 7]], radii=1.0,
    ...                        box=Box((10, 10, 10), periodic_z=True))
    >>> nl = CellList(skin=0.5)
    >>> nl.setup(reach=3.0)
    >>> nl.build(st)
    >>> [p.tolist() for p in nl.pairs]
    [[0], [1]]
    """

    def _build(self, state) -> None:
        lx, ly, lz = state.box.lengths
        rl = self.list_radius
        if self.pairs_i.shape[0] == 0:
            guess = int(8 * state.n) + 64
            self.pairs_i = np.zeros(guess, np.int64)
            self.pairs_j = np.zeros(guess, np.int64)
        while True:
            n = _cell_pairs(state.positions, rl, lx, ly, lz, state.box.periodic_z,
                            state.le_offset, self.pairs_i, self.pairs_j)
            if n <= self.pairs_i.shape[0]:
                break
            self.pairs_i = np.zeros(int(n * 1.25) + 64, np.int64)
            self.pairs_j = np.zeros(int(n * 1.25) + 64, np.int64)
        self.n_pairs = n

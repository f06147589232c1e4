"""O(N^2) reference neighbour finder."""

from __future__ import annotations

import numba as nb
import numpy as np

from ..kernels.geometry import minimum_image
from .base import NeighbourFinder


@nb.njit(cache=True)
def _count_pairs(pos, rl, lx, ly, lz, periodic_z, le_offset, out_i, out_j):
    n = 0
    cap = out_i.shape[0]
    npart = pos.shape[0]
    rl2 = rl * rl
    for i in range(npart):
        for j in range(i + 1, npart):
            dx, dy, dz = minimum_image(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1],
                                       pos[i, 2] - pos[j, 2], lx, ly, lz, periodic_z,
                                       le_offset)
            if dx * dx + dy * dy + dz * dz < rl2:
                if n < cap:
                    out_i[n] = i
                    out_j[n] = j
                n += 1
    return n


class BruteForce(NeighbourFinder):
    """Checks every pair; exact reference for tests (and tiny systems).

    Lists every pair with minimum-image centre distance below ``reach + skin``
    [length], in O(N^2). The parameters (``skin`` [length], ``rebuild_target``
    [steps], ``domain_width`` [reach]) are those of
    :class:`~lubdyn.neighbours.NeighbourFinder`.

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.neighbours import BruteForce
    >>> st = State.from_arrays([[0.5, 1, 1], [9.5, 1, 1]], radii=1.0,
    ...                        box=Box((10, 10, 10), periodic_z=True))
    >>> nf = BruteForce(skin=0.0)
    >>> nf.setup(reach=2.5)   # the pair is 1 apart through the periodic x face
    >>> nf.build(st)
    >>> nf.n_pairs
    1
    """

    def _build(self, state) -> None:
        lx, ly, lz = state.box.lengths
        rl = self.list_radius
        while True:
            n = _count_pairs(state.positions, rl, lx, ly, lz, state.box.periodic_z,
                             state.le_offset, self.pairs_i, self.pairs_j)
            if n <= self.pairs_i.shape[0]:
                break
            self.pairs_i = np.zeros(int(n * 1.2) + 16, np.int64)
            self.pairs_j = np.zeros(int(n * 1.2) + 16, np.int64)
        self.n_pairs = n

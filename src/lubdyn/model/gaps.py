"""The smallest pair and wall gaps a :class:`~lubdyn.model.ForceModel` reports.

The simulation's health check and the diagnostics ask the model for the smallest
surface gap [length] between two particles and between a particle and a wall,
either at the current positions (:meth:`GapQueries.gaps_now`, one pass over the
pairs of the last ``prepare``) or from the geometry ``prepare`` already computed
(:meth:`GapQueries.prepared_min_gaps`). The last answer is kept, with one writer
(the model), until :meth:`GapQueries.forget_gaps` says the positions moved on.
"""

from __future__ import annotations

import numpy as np

from ..geometry import box_record
from ..kernels.geometry import current_min_gap


class GapQueries:
    """Gap queries of :class:`~lubdyn.model.ForceModel` (a base class: it reads the
    model's ``geometry``, ``walls``, ``has_pairs``, ``has_walls`` and
    ``has_wall_pairs``, and owns ``_last_gaps``).

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.interactions import DLVORepulsion
    >>> from lubdyn.model import ForceModel
    >>> from lubdyn.neighbours import BruteForce
    >>> st = State.from_arrays([[2, 2, 2], [4.5, 2, 2]], radii=1.0, box=Box((8, 8, 8)))
    >>> model = ForceModel([DLVORepulsion(f0=1e-3, tau=100)], BruteForce())
    >>> model.setup(st); model.prepare(st)
    >>> (gap, pair), _ = model.gaps_now(st)
    >>> round(gap, 6), pair
    (0.5, (0, 1))
    """

    _last_gaps = None

    def gaps_now(self, state):
        """(min pair gap, pair), (min wall gap, particle) at the *current* positions,
        over the pairs of the last :meth:`prepare` (any pair that can overlap within
        one step is among them) and all particles for the walls. Also kept as
        :attr:`last_gaps` for the diagnostics."""
        out_pair = (np.inf, (-1, -1))
        g = self.geometry
        if self.has_pairs and g.n:
            gap, k = current_min_gap(g.n, (g.i, g.j), state.positions, state.radii,
                                     box_record(state))
            if k >= 0:
                out_pair = (float(gap), (int(g.i[k]), int(g.j[k])))
        out_wall = self._min_wall_gap_all(state) if self.has_walls else (np.inf, -1)
        self._last_gaps = (out_pair, out_wall)
        return out_pair, out_wall

    @staticmethod
    def _min_wall_gap_all(state):
        """(smallest sphere-wall gap over all particles, its particle)."""
        z = state.positions[:, 2]
        h = np.minimum(z - state.radii, state.box.lengths[2] - z - state.radii)
        p = int(np.argmin(h))
        return float(h[p]), p

    def prepared_min_gaps(self, state):
        """As :meth:`gaps_now`, from the geometry of the last :meth:`prepare`: valid
        when that ran at the current positions (no second pass over the pairs)."""
        out_pair = (np.inf, (-1, -1))
        g = self.geometry
        if self.has_pairs and g.n:
            k = int(np.argmin(g.s))
            out_pair = (float(g.s[k]), (int(g.i[k]), int(g.j[k])))
        out_wall = (np.inf, -1)
        if self.has_walls:
            if self.has_wall_pairs:
                # every particle closer than the wall reach is a wall pair
                if self.walls.n:
                    k = int(np.argmin(self.walls.h))
                    out_wall = (float(self.walls.h[k]), int(self.walls.p[k]))
            else:
                out_wall = self._min_wall_gap_all(state)
        self._last_gaps = (out_pair, out_wall)
        return out_pair, out_wall

    @property
    def last_gaps(self):
        """The smallest gaps [length] the model last computed at the current
        positions (:meth:`gaps_now`, :meth:`prepared_min_gaps`), or None once
        :meth:`forget_gaps` said the positions moved on. The model alone writes it."""
        return self._last_gaps

    def forget_gaps(self) -> None:
        """The positions changed since the gaps were last computed (the health
        check skipped them): :meth:`min_gaps` falls back to the last geometry."""
        self._last_gaps = None

    def min_gaps(self):
        """(min pair gap, its pair (i, j)), (min wall gap, its particle): at the
        current positions when the simulation has checked them, else at the
        positions of the last :meth:`prepare`."""
        if self._last_gaps is not None:
            return self._last_gaps
        out_pair = (np.inf, (-1, -1))
        if self.has_pairs and self.geometry.n:
            k = int(np.argmin(self.geometry.s))
            out_pair = (float(self.geometry.s[k]), (int(self.geometry.i[k]),
                                                    int(self.geometry.j[k])))
        out_wall = (np.inf, -1)
        if self.has_wall_pairs and self.walls.n:
            k = int(np.argmin(self.walls.h))
            out_wall = (float(self.walls.h[k]), int(self.walls.p[k]))
        return out_pair, out_wall

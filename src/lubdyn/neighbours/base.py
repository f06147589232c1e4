"""Neighbour finders: candidate pairs within ``r_list = r_reach + skin``.

A finder keeps a candidate list of pairs ``(i, j)``, ``i < j``. The list order is the
documented Gauss-Seidel order of the semi-implicit pass and is the same for every
finder and every thread count:

1. The box is cut into ``n_domains`` slabs across y (a power of two, as many as
   keep every slab at least ``domain_width`` times the reach wide; 1 in small
   boxes). The cuts are placed at positions of the particles at the build that
   give every slab the same number of pair ends, and every particle belongs to
   the slab it was in at the build.
2. The pairs whose two particles lie in the same slab come first, slab by slab,
   each slab's pairs in lexicographic order (neighbouring indices are
   neighbouring particles in space, so a pass streams through memory).
3. The pairs that join two slabs follow, greedily *edge-coloured* in
   lexicographic order (each pair takes the smallest colour used by neither of
   its particles), sorted by colour and lexicographically within a colour.

``block_offsets`` gives the start of each block: the ``n_domains`` slab blocks,
then the colour blocks. Two slab blocks share no particle, and neither do two
pairs of one colour, so the slab blocks can be swept concurrently and a colour
block split among threads, with results that do not depend on the thread count
(:mod:`lubdyn.kernels.schedule`). The kernels of the order and of the
displacement check are in ``lubdyn.kernels.neighbours``.

The finder rebuilds the list when some particle has moved by more than half the
skin since the last build, or, with a Lees-Edwards offset, when twice the largest
displacement plus the change of the offset exceeds the skin (the distance of a pair
across the sheared boundary changes by up to that much), so between rebuilds no
pair within ``r_reach`` is missed.

The skin is fixed when given. By default it adapts: it starts at a tenth of the
reach and, at every rebuild, is set so that the next rebuild comes after about
``rebuild_target`` steps at the displacement rate just observed, within
[reach/30, reach/6]. Small time steps get a thin skin (fewer candidate pairs),
large ones a thick skin (fewer rebuilds). The choice depends on the trajectory
only, so runs stay reproducible; checkpoints carry it.
"""

from __future__ import annotations

import abc

import numpy as np

from ..kernels.neighbours import (  # noqa: F401 (re-exported: the kernels' old home)
    colour_pairs,
    max_displacement_sq,
    max_displacement_sq_parallel,
    order_pairs,
)
from ..units import Param

#: most slabs the pair list is cut into (see the module docstring)
MAX_DOMAINS = 16

#: default narrowest slab, in units of the reach
DEFAULT_DOMAIN_WIDTH = 5.0


def domain_count(ly: float, reach: float, width: float = DEFAULT_DOMAIN_WIDTH,
                 max_domains: int = MAX_DOMAINS) -> int:
    """Slabs across y: the largest power of two ``k <= max_domains`` with
    ``ly / k >= width * reach`` (at least 1); ``ly`` and ``reach`` [length],
    ``width`` [reach].

    Examples
    --------
    >>> domain_count(100.0, 3.0)     # 100/4 = 25 >= 5 * 3, 100/8 = 12.5 is not
    4
    """
    k = 1
    while 2 * k <= max_domains and reach > 0 and ly / (2 * k) >= width * reach:
        k *= 2
    return k


class NeighbourFinder(abc.ABC):
    """Base class: maintains candidate pairs for a maximum reach.

    A pair (i, j) is listed when its centre distance is below the list radius
    ``r_list = reach + skin`` [length]. The list stays valid while

        2 max_i |r_i - r_i(build)| + |offset - offset(build)| <= skin

    (a pair's distance changes by at most twice the largest displacement, plus
    the change of the Lees-Edwards offset across the sheared boundary). The
    adaptive skin aims at a rebuild every ``rebuild_target`` steps, within
    reach/30 to reach/6.

    Parameters
    ----------
    skin : extra list radius [length]; None (default): adaptive, see the module
        docstring
    rebuild_target : steps between rebuilds the adaptive skin aims at (default 100)
    domain_width : narrowest slab of the list order [reach] (default 5, so that
        the paper's 32 a box at rc = 3 a has two slabs; see the module docstring)

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.neighbours import BruteForce
    >>> st = State.from_arrays([[1, 1, 1], [3.5, 1, 1], [7, 7, 7]], radii=1.0,
    ...                        box=Box((10, 10, 10), periodic_z=True))
    >>> nf = BruteForce(skin=0.5)
    >>> nf.setup(reach=3.0)   # pairs within r < 3 [length] interact
    >>> nf.build(st)
    >>> nf.list_radius, nf.n_pairs
    (3.5, 1)
    """

    registered_name = ""
    #: scene parameters and their kinds (lubdyn.units.Param)
    parameters = {
        "skin": Param("length", "extra list radius (default: adaptive)"),
        "rebuild_target": Param("integer", "steps between rebuilds the adaptive skin aims at",
                                low=1),
        "domain_width": Param("dimensionless", "narrowest slab of the list order, in reaches"),
    }

    def __init__(self, skin: float | None = None, rebuild_target: int = 100,
                 domain_width: float = DEFAULT_DOMAIN_WIDTH):
        if skin is not None and not (np.isfinite(skin) and skin >= 0):
            raise ValueError(f"skin must be a non-negative number, got {skin!r}")
        if int(rebuild_target) < 1:
            raise ValueError(f"rebuild_target must be >= 1, got {rebuild_target!r}")
        self.adaptive = skin is None
        self.skin = 0.3 if skin is None else float(skin)
        self.rebuild_target = int(rebuild_target)
        if not (np.isfinite(domain_width) and domain_width > 0):
            raise ValueError(f"domain_width must be a positive number, got {domain_width!r}")
        self.domain_width = float(domain_width)
        self._since = 0       # list updates since the last build
        self._consumed = 0.0  # skin used up when the rebuild was triggered
        self.pairs_i = np.zeros(0, np.int64)
        self.pairs_j = np.zeros(0, np.int64)
        self.n_pairs = 0
        self.n_builds = 0
        self.block_offsets = np.zeros(1, np.int64)
        self.n_domains = 1
        #: threads for the displacement check (set by the force model)
        self.threads = 1
        self.colour_overflow = False
        self._ref_pos: np.ndarray | None = None
        self._ref_offset = 0.0
        self._reach = 0.0

    def setup(self, reach: float) -> None:
        """Set the largest centre distance [length] at which any pair interacts."""
        self._reach = float(reach)
        self._ref_pos = None
        if self.adaptive:
            self.skin = 0.1 * self._reach
            self._since = 0

    @property
    def list_radius(self) -> float:
        """Centre distance [length] below which pairs are listed: reach + skin."""
        return self._reach + self.skin

    def needs_rebuild(self, state) -> bool:
        """Whether the particles moved far enough since the last build that a pair
        within the reach could be missing (see the class docstring)."""
        if self._ref_pos is None or self._ref_pos.shape != state.positions.shape:
            return True
        lx, ly, lz = state.box.lengths
        if self.threads > 1:
            d2 = max_displacement_sq_parallel(self.threads, state.positions, self._ref_pos,
                                              lx, ly, lz, state.box.periodic_z)
        else:
            d2 = max_displacement_sq(state.positions, self._ref_pos, lx, ly, lz,
                                     state.box.periodic_z)
        # a pair's distance changes by at most 2 d_max, and across the sheared z
        # boundary also by the change of the offset; that must stay <= skin
        used = 2.0 * float(np.sqrt(d2)) + abs(state.le_offset - self._ref_offset)
        self._consumed = used
        return used > self.skin

    def update(self, state) -> bool:
        """Rebuild if needed; return True when the list was rebuilt."""
        self._since += 1
        if not self.needs_rebuild(state):
            return False
        if self.adaptive and self._ref_pos is not None and self._since > 0:
            rate = self._consumed / self._since  # skin used per step
            lo, hi = self._reach / 30.0, self._reach / 6.0
            self.skin = float(min(hi, max(lo, rate * self.rebuild_target)))
        self.build(state)
        return True

    def build(self, state) -> None:
        """Rebuild the list from the current positions [length] and put it in the
        list order (y slabs of at least ``domain_width`` reaches)."""
        self._build(state)
        n = self.n_pairs
        self.n_domains = domain_count(state.box.lengths[1], self._reach, self.domain_width)
        order, self.block_offsets = order_pairs(self.pairs_i, self.pairs_j, n, state.n,
                                                state.positions[:, 1], state.box.lengths[1],
                                                self.n_domains)
        self.colour_overflow = len(self.block_offsets) > self.n_domains + 257
        self.pairs_i[:n] = self.pairs_i[:n][order]
        self.pairs_j[:n] = self.pairs_j[:n][order]
        self._ref_pos = state.positions.copy()
        self._ref_offset = state.le_offset
        self._since = 0
        self.n_builds += 1

    @abc.abstractmethod
    def _build(self, state) -> None:
        """Fill ``pairs_i``, ``pairs_j`` and ``n_pairs`` in lexicographic order, i < j
        (the base class then puts them in the list order)."""

    @property
    def pairs(self):
        """``(i, j)`` index arrays of the listed pairs (views of length n_pairs)."""
        return self.pairs_i[: self.n_pairs], self.pairs_j[: self.n_pairs]

    def state_dict(self) -> dict:
        """What a checkpoint needs besides the reference positions: the skin of the
        current list and the steps since it was built."""
        return {"skin": self.skin, "since": self._since}

    def load_state_dict(self, d: dict) -> None:
        """Restore the skin [length] and the step count since the last build from
        :meth:`state_dict`."""
        if "skin" in d:
            self.skin = float(d["skin"])
        if "since" in d:
            self._since = int(d["since"])

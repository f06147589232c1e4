"""Per-step pair geometry: the interacting particle pairs and particle-wall pairs.

The neighbour finder supplies candidate pairs (within the list radius); the kernels
here keep those within the interaction reach and compute, for each active pair in
a fixed order (the order of the candidate list), the centre distance ``r``, the unit
vector ``e = (r_i - r_j)/r`` (minimum image, Lees-Edwards aware) and the surface gap
``s = r - a_i - a_j``. All arrays are float64 in reduced units. The numba kernels
are in :mod:`lubdyn.kernels.geometry` (re-exported here under their old names);
this module holds the classes laws receive, and builds the kernels' typed records
(:mod:`lubdyn.kernels.records`) from them: :meth:`PairGeometry.record`,
:meth:`WallContacts.record`, :func:`box_record`.
"""

from __future__ import annotations

import attrs
import numpy as np

from .kernels.geometry import (  # noqa: F401 (re-exported: the kernels' old home)
    active_pairs_kernel,
    active_pairs_parallel,
    active_pairs_tail_kernel,
    current_min_gap,
    minimum_image,
    wall_contacts_kernel,
)


def box_record(state, le_dv: float = 0.0) -> tuple:
    """The ``BoxRecord`` (:mod:`lubdyn.kernels.records`) of ``state``'s box, as the
    plain tuple the kernels take: ``(lx, ly, lz, periodic_z, le_offset, le_dv)``;
    ``le_dv`` [length/time] is the x-velocity of the Lees-Edwards image one box up
    (the model's ``le_dv``; 0 without Lees-Edwards)."""
    lx, ly, lz = state.box.lengths
    return (lx, ly, lz, state.box.periodic_z, state.le_offset, le_dv)


def _grow(arr: np.ndarray, n: int) -> np.ndarray:
    shape = (n,) + arr.shape[1:]
    return np.zeros(shape, dtype=arr.dtype)


@attrs.define(eq=False)
class PairGeometry:
    """Active particle pairs of the current step (views of length ``n``).

    Attributes: ``i, j`` (int64), ``r`` [length], ``e`` (n, 3) unit vectors from j
    to i, ``s`` gap [length], ``ai, aj`` radii [length], ``shift`` the x-velocity
    [length/time] of j's Lees-Edwards image relative to j (0 without).
    """

    capacity: int = 0
    n: int = 0
    #: where the active list starts in the work arrays (the parallel pass
    #: builds it in place around the thread boundary; 0 for the serial pass)
    start: int = 0
    _i: np.ndarray = attrs.field(factory=lambda: np.zeros(0, np.int64))
    _j: np.ndarray = attrs.field(factory=lambda: np.zeros(0, np.int64))
    _r: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    _e: np.ndarray = attrs.field(factory=lambda: np.zeros((0, 3)))
    _s: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    _ai: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    _aj: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    _shift: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    #: threads of the geometry pass (> 1: the parallel pass); laws never read it
    threads: int = 1
    #: block offsets of the active list (parallel pass only, else None; see
    #: :mod:`lubdyn.neighbours.base`)
    block_offsets: np.ndarray | None = None
    #: slab blocks at the head of the list (as the candidate list's ``n_domains``)
    n_domains: int = 1
    _tmp: tuple | None = attrs.field(default=None, repr=False)

    def ensure(self, cap: int) -> None:
        if cap > self.capacity:
            cap = int(cap * 1.25) + 16
            self._i = _grow(self._i, cap)
            self._j = _grow(self._j, cap)
            self._r = _grow(self._r, cap)
            self._e = _grow(self._e, cap)
            self._s = _grow(self._s, cap)
            self._ai = _grow(self._ai, cap)
            self._aj = _grow(self._aj, cap)
            self._shift = _grow(self._shift, cap)
            self.capacity = cap

    def update(self, state, cand_i, cand_j, n_cand, reach_factor, max_gap_factor,
               le_dv: float = 0.0, cand_offsets: np.ndarray | None = None,
               n_domains: int = 1) -> None:
        """Filter the candidates. With ``threads > 1`` and the candidate block
        offsets given, the parallel pass runs and also fills ``block_offsets``."""
        self.n_domains = int(n_domains)
        self.ensure(n_cand)
        if self.threads > 1 and cand_offsets is not None:
            self._update_parallel(state, cand_i, cand_j, n_cand, reach_factor,
                                  max_gap_factor, le_dv, cand_offsets)
            return
        self.block_offsets = None
        self.start = 0
        self.n = active_pairs_kernel(n_cand, (cand_i, cand_j), state.positions, state.radii,
                                     box_record(state, le_dv), reach_factor, max_gap_factor,
                                     self._work())

    def _update_parallel(self, state, cand_i, cand_j, n_cand, reach_factor, max_gap_factor,
                         le_dv, cand_offsets) -> None:
        # scratch for the thread pairs after the first (none with two threads)
        need = self.capacity if self.threads > 2 else 0
        if self._tmp is None or self._tmp[0].shape[0] != need:
            self._tmp = tuple(_grow(a, need) for a in self._work())
        if int(cand_offsets[-1]) != n_cand:
            raise ValueError(f"candidate block offsets end at {int(cand_offsets[-1])}, "
                             f"not at the {n_cand} candidates")
        self.start, self.n, self.block_offsets = active_pairs_parallel(
            self.threads, cand_offsets, (cand_i, cand_j), state.positions, state.radii,
            box_record(state, le_dv), reach_factor, max_gap_factor, self._work(), self._tmp)

    def _work(self) -> tuple:
        """The work arrays (full capacity) as a ``PairArrays`` record."""
        return (self._i, self._j, self._e, self._r, self._ai, self._aj, self._shift, self._s)

    def record(self) -> tuple:
        """The active pairs as the ``PairArrays`` record the kernels take (views):
        ``(i, j, e, r, ai, aj, shift, gap)``."""
        s, t = self.start, self.start + self.n
        return (self._i[s:t], self._j[s:t], self._e[s:t], self._r[s:t], self._ai[s:t],
                self._aj[s:t], self._shift[s:t], self._s[s:t])

    def view(self, a: int, b: int) -> PairView:
        """The active pairs ``a:b`` as a :class:`PairView` (views, no copies): what
        the model's executor hands a law for one piece of the list."""
        s = self.start
        return PairView(b - a, self._i[s + a: s + b], self._j[s + a: s + b],
                        self._r[s + a: s + b], self._e[s + a: s + b], self._s[s + a: s + b],
                        self._ai[s + a: s + b], self._aj[s + a: s + b],
                        self._shift[s + a: s + b])

    i = property(lambda self: self._i[self.start: self.start + self.n])
    j = property(lambda self: self._j[self.start: self.start + self.n])
    r = property(lambda self: self._r[self.start: self.start + self.n])
    e = property(lambda self: self._e[self.start: self.start + self.n])
    s = property(lambda self: self._s[self.start: self.start + self.n])
    ai = property(lambda self: self._ai[self.start: self.start + self.n])
    aj = property(lambda self: self._aj[self.start: self.start + self.n])
    shift = property(lambda self: self._shift[self.start: self.start + self.n])


@attrs.frozen(eq=False)
class PairView:
    """A contiguous piece of the active pair list, with the attributes of
    :class:`PairGeometry` a law reads (arrays of length ``n``, views into the
    model's work arrays; particle indices ``i, j`` stay global).

    Attributes: ``n``; ``i, j`` (int64); ``r`` [length]; ``e`` (n, 3) unit vectors
    from j to i; ``s`` gap [length]; ``ai, aj`` radii [length]; ``shift`` the
    x-velocity [length/time] of j's Lees-Edwards image relative to j.

    Examples
    --------
    >>> import numpy as np
    >>> g = PairGeometry()
    >>> g.ensure(4)
    >>> g.n = 4
    >>> g._s[:4] = [0.1, 0.2, 0.3, 0.4]
    >>> v = g.view(1, 3)
    >>> v.n, v.s.tolist()
    (2, [0.2, 0.3])
    """

    n: int
    i: np.ndarray
    j: np.ndarray
    r: np.ndarray
    e: np.ndarray
    s: np.ndarray
    ai: np.ndarray
    aj: np.ndarray
    shift: np.ndarray


@attrs.define(eq=False)
class WallContacts:
    """Particle-wall pairs of the current step (views of length ``n``).

    Attributes: ``p`` particle index, ``wall`` (0 bottom, 1 top), ``h`` surface gap
    [length], ``nz`` z component of the normal from wall to particle, ``a`` radius.
    """

    n: int = 0
    _p: np.ndarray = attrs.field(factory=lambda: np.zeros(0, np.int64))
    _w: np.ndarray = attrs.field(factory=lambda: np.zeros(0, np.int64))
    _h: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    _nz: np.ndarray = attrs.field(factory=lambda: np.zeros(0))
    a: np.ndarray = attrs.field(factory=lambda: np.zeros(0))

    def update(self, state, gap_factor: float) -> None:
        cap = 2 * state.n
        if self._p.shape[0] < cap:
            self._p = np.zeros(cap, np.int64)
            self._w = np.zeros(cap, np.int64)
            self._h = np.zeros(cap)
            self._nz = np.zeros(cap)
        self.n = wall_contacts_kernel(state.positions, state.radii, state.box.lengths[2],
                                      gap_factor, (self._p, self._w, self._nz, self._h))
        self.a = state.radii[self.p]

    def record(self) -> tuple:
        """The wall pairs as the ``WallArrays`` record the kernels take (views):
        ``(p, wall, nz, gap)``."""
        n = self.n
        return (self._p[:n], self._w[:n], self._nz[:n], self._h[:n])

    p = property(lambda self: self._p[: self.n])
    wall = property(lambda self: self._w[: self.n])
    h = property(lambda self: self._h[: self.n])
    nz = property(lambda self: self._nz[: self.n])

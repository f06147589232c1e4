"""Typed records of kernel arguments: tuples of arrays in a fixed field order.

Kernels take records, not long lists of positional arrays: the pair list, its
coefficients, the particles, the box, the schedule of a parallel pass and the
arrays a kernel writes each travel as one argument (no kernel of this package
takes more than about ten). Each record is a named tuple class here (its field
names and order, for building it by keyword), but a kernel is *called* with a
plain tuple in that order (``as_record(PairArrays(...))``, or the tuple written
out, as the semi-implicit step does every pass): numba types a plain tuple on
its fast path, as fast as positional arguments, a named tuple about three times
slower per call, which a pass repeated 30 times per step would feel. Inside the
kernels a record is unpacked by position, so both work, and once, before the loop
over the pairs: arrays taken out of a record inside that loop (in a helper called
per pair) cost reference counting on every item, which made the active-pair pass
2.6 times slower. The fields, all in
reduced units (indices int64, everything else float64 unless said):

:class:`PairArrays`
    ``i, j`` particle indices; ``e`` (n, 3) unit vectors from j to i; ``r``
    centre distances [length]; ``ai, aj`` radii [length]; ``shift`` the
    x-velocity [length/time] of j's Lees-Edwards image relative to j; ``gap``
    surface gaps [length]. Also the output of the active-pair kernels.
:class:`PairCoefficients`
    ``squeeze, shear`` [force/velocity]; ``pump, twist`` [torque/angular
    velocity]; central ``force`` [force] and its ``stiffness`` -df/dr
    [force/length].
:class:`Bodies`
    ``vel`` (N, 3) [length/time]; ``omg`` (N, 3) [1/time] (any (N, 3) float array
    where rotation is not simulated or not read); ``inv_m`` [1/mass]; ``inv_i``
    [1/(mass length^2)] (any float array without rotation).
:class:`WallArrays`, :class:`WallCoefficients`
    particle-wall pairs: particle ``p``, ``wall`` (0 bottom, 1 top), normal ``nz``
    (z component of the unit normal from the wall to the particle), ``gap``
    [length]; ``normal, tangential`` [force/velocity], ``force`` [force],
    ``stiffness`` [force/length].
:class:`BoxRecord`
    the periodic box as the kernels see it: edge lengths ``lx, ly, lz`` [length];
    ``periodic_z`` (bool: z periodic, Lees-Edwards images, else walls at z = 0
    and z = lz); ``le_offset`` the x offset [length] and ``le_dv`` the x-velocity
    [length/time] of the image one box up in z (0 without Lees-Edwards).
:class:`Candidates`
    ``i, j`` the particle indices of candidate pairs (from the neighbour list; the
    arrays may be longer than the count passed beside them).
:class:`Schedule`
    the block structure a parallel kernel splits among its threads
    (:func:`lubdyn.kernels.schedule.schedule`): ``offsets`` the block offsets of
    the pair list (int64, ending at its length), ``n_domains`` the slab blocks at
    its head, ``min_block`` the shortest block split among threads [pairs].
:class:`PassParams`
    the scalars of one Gauss-Seidel pass: ``lookahead`` the linearisation time of
    the central force [time], ``h`` the sub-step [time], ``limit`` the gap
    limiter's rate [1/time] (0: off), ``relax`` the over-relaxation weight of the
    block Gauss-Seidel iteration (0: the single pass, no store), ``accumulate``
    (bool: add the impulses up).
:class:`ForceSums`
    what the explicit pair forces write: ``force`` (N, 3) [force] and ``torque``
    (N, 3) [torque] per particle (added to; ``torque`` any (1, 3) array without
    rotation), ``pair_force`` (n, 3) [force] on i of each pair (written when
    stored, else any (1, 3) array).
:class:`WallForceSums`
    what the explicit wall forces write: ``force`` (N, 3) [force] per particle
    (added to), ``wall_force`` (2, 3) [force] on each wall (added to when stored).

The ``*_slice`` helpers cut a record to the items ``a:b`` (views, plain tuple)
inside a parallel kernel.

Examples
--------
>>> import numpy as np
>>> from lubdyn.kernels.records import PairCoefficients, as_record
>>> c = PairCoefficients(*(np.zeros(3) for _ in range(6)))
>>> c._fields[:2], type(as_record(c)).__name__, len(as_record(c))
(('squeeze', 'shear'), 'tuple', 6)
"""

from __future__ import annotations

from collections import namedtuple

import numba as nb

PairArrays = namedtuple("PairArrays", ("i", "j", "e", "r", "ai", "aj", "shift", "gap"))
PairCoefficients = namedtuple("PairCoefficients",
                              ("squeeze", "shear", "pump", "twist", "force", "stiffness"))
Bodies = namedtuple("Bodies", ("vel", "omg", "inv_m", "inv_i"))
WallArrays = namedtuple("WallArrays", ("p", "wall", "nz", "gap"))
WallCoefficients = namedtuple("WallCoefficients", ("normal", "tangential", "force", "stiffness"))
BoxRecord = namedtuple("BoxRecord", ("lx", "ly", "lz", "periodic_z", "le_offset", "le_dv"))
Candidates = namedtuple("Candidates", ("i", "j"))
Schedule = namedtuple("Schedule", ("offsets", "n_domains", "min_block"))
PassParams = namedtuple("PassParams", ("lookahead", "h", "limit", "relax", "accumulate"))
ForceSums = namedtuple("ForceSums", ("force", "torque", "pair_force"))
WallForceSums = namedtuple("WallForceSums", ("force", "wall_force"))


def as_record(rec) -> tuple:
    """The plain tuple a kernel is called with (same fields, same order)."""
    return tuple(rec)


@nb.njit(cache=True, inline="always")
def pairs_slice(p, a, b):
    """The pairs ``a:b`` of a :class:`PairArrays` record (views)."""
    return (p[0][a:b], p[1][a:b], p[2][a:b], p[3][a:b], p[4][a:b], p[5][a:b], p[6][a:b],
            p[7][a:b])


@nb.njit(cache=True, inline="always")
def pairs_tail(p, a):
    """The pairs from ``a`` on of a :class:`PairArrays` record (views)."""
    return (p[0][a:], p[1][a:], p[2][a:], p[3][a:], p[4][a:], p[5][a:], p[6][a:], p[7][a:])


@nb.njit(cache=True, inline="always")
def coefficients_slice(c, a, b):
    """The pairs ``a:b`` of a :class:`PairCoefficients` record (views)."""
    return (c[0][a:b], c[1][a:b], c[2][a:b], c[3][a:b], c[4][a:b], c[5][a:b])


@nb.njit(cache=True, inline="always")
def candidates_slice(c, a, b):
    """The candidates ``a:b`` of a :class:`Candidates` record (views)."""
    return (c[0][a:b], c[1][a:b])

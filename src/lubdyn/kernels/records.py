"""Typed records of kernel arguments: tuples of arrays in a fixed field order.

The pass kernels take the pair list, the per-pair coefficients and the particle
arrays as three records instead of some twenty positional arrays. Each record is
a named tuple class here (its field names and order, for building it by
keyword), but a kernel is *called* with a plain tuple in that order
(``as_record(PairArrays(...))``, or the tuple written out, as the semi-implicit
step does every pass): numba types a plain tuple of arrays on its fast path, as
fast as positional arrays, a named tuple about three times slower per call, which
a pass repeated 30 times per step would feel. Inside the kernels a record is unpacked by
position, so both work. The fields, all in reduced units:

:class:`PairArrays`
    ``i, j`` particle indices (int64); ``e`` (n, 3) unit vectors from j to i;
    ``r`` centre distances [length]; ``ai, aj`` radii [length]; ``shift`` the
    x-velocity [length/time] of j's Lees-Edwards image relative to j; ``gap``
    surface gaps [length].
:class:`PairCoefficients`
    ``squeeze, shear`` [force/velocity]; ``pump, twist`` [torque/angular
    velocity]; central ``force`` [force] and its ``stiffness`` -df/dr
    [force/length].
:class:`Bodies`
    ``vel`` (N, 3) [length/time]; ``omg`` (N, 3) [1/time] (any (N, 3) float array
    where rotation is not simulated); ``inv_m`` [1/mass]; ``inv_i`` [1/(mass
    length^2)] (any float array without rotation).
:class:`WallArrays`, :class:`WallCoefficients`
    particle-wall pairs: particle ``p``, ``wall`` (0 bottom, 1 top), normal ``nz``,
    ``gap`` [length]; ``normal, tangential`` [force/velocity], ``force`` [force],
    ``stiffness`` [force/length].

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


def as_record(rec) -> tuple:
    """The plain tuple a kernel is called with (same fields, same order)."""
    return tuple(rec)


@nb.njit(cache=True, inline="always")
def pairs_slice(p, a, b):
    """The pairs ``a:b`` of a :class:`PairArrays` record (views)."""
    return (p[0][a:b], p[1][a:b], p[2][a:b], p[3][a:b], p[4][a:b], p[5][a:b], p[6][a:b],
            p[7][a:b])


@nb.njit(cache=True, inline="always")
def coefficients_slice(c, a, b):
    """The pairs ``a:b`` of a :class:`PairCoefficients` record (views)."""
    return (c[0][a:b], c[1][a:b], c[2][a:b], c[3][a:b], c[4][a:b], c[5][a:b])

"""The convergence norm of the iterated semi-implicit step: the largest change of
any velocity component over one Gauss-Seidel pass.

``max_abs_change(a, b)`` is ``max |a - b|`` over all entries of two equal-shape
float64 arrays (velocities [length/time] or angular velocities [1/time]) in one
pass over memory, without the temporaries of the NumPy expression. The parallel
variant takes the maximum of ``nt`` equal pieces: a maximum does not depend on
the order of its operands, so it is bit for bit the serial value for any
``nt``. Both return 0 for empty arrays and NaN if any entry of ``a - b`` is NaN
(so that a blown-up iterate never counts as converged).

Examples
--------
>>> import numpy as np
>>> from lubdyn.kernels.convergence import max_abs_change, max_abs_change_parallel
>>> a = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])
>>> b = a.copy(); b[1, 2] -= 0.25
>>> float(max_abs_change(a, b)), float(max_abs_change_parallel(2, a, b))
(0.25, 0.25)
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .schedule import piece


@nb.njit(cache=True, inline="always")
def _max_abs_range(fa, fb, lo, hi):
    m = 0.0
    for k in range(lo, hi):
        d = abs(fa[k] - fb[k])
        if d > m:
            m = d
        elif d != d:  # NaN: stop, the iterate is not finite
            return d
    return m


@nb.njit(cache=True)
def max_abs_change(a, b):
    """``max |a - b|`` over every entry (0 for empty arrays; NaN if any is NaN)."""
    fa = a.reshape(-1)
    fb = b.reshape(-1)
    return _max_abs_range(fa, fb, 0, fa.shape[0])


@nb.njit(parallel=True, cache=True)
def max_abs_change_parallel(nt, a, b):
    """:func:`max_abs_change` as the maximum over ``nt`` equal pieces (the same value
    for every ``nt``)."""
    fa = a.reshape(-1)
    fb = b.reshape(-1)
    n = fa.shape[0]
    part = np.zeros(max(nt, 1))
    for t in nb.prange(nt):
        lo, hi = piece(0, n, t, nt)
        part[t] = _max_abs_range(fa, fb, lo, hi)
    m = 0.0
    for t in range(nt):
        d = part[t]
        if d != d:
            return d
        if d > m:
            m = d
    return m

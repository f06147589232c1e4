"""The active-pair kernels against a NumPy reference, bit for bit.

:func:`lubdyn.kernels.geometry.active_pairs_kernel` and its tail form must give
exactly what a NumPy reference gives that spells out the kernel's operations in
its order (the minimum image by conditional shifts, ``r2`` as ``(dx dx + dy dy)
+ dz dz``, ``e = d (1 / r)``, ``s = (r - a_i) - a_j``), walls and Lees-Edwards
alike, with candidates dropped by the reach and by the gap limit. Any rewrite
of the loop that claims to be bit for bit (the split loops of
``benchmarks/vector_levers.py`` were one) is held to this.
"""

import numpy as np
import pytest

from lubdyn.kernels import geometry


def _reference(ci, cj, pos, radii, box, reach, max_gap):
    """The active pairs as ``PairArrays`` fields in candidate order (NumPy, the
    kernel's operations in its order)."""
    lx, ly, lz, periodic_z, le_offset, le_dv = box
    dx = pos[ci, 0] - pos[cj, 0]
    dy = pos[ci, 1] - pos[cj, 1]
    dz0 = pos[ci, 2] - pos[cj, 2]
    dz = dz0.copy()
    if periodic_z:
        kz = np.floor(dz / lz + 0.5)
        dz = dz - kz * lz
        dx = dx - kz * le_offset
        dx = dx - lx * np.floor(dx / lx + 0.5)
    else:
        dx = np.where(dx > 0.5 * lx, dx - lx, np.where(dx < -0.5 * lx, dx + lx, dx))
    dy = np.where(dy > 0.5 * ly, dy - ly, np.where(dy < -0.5 * ly, dy + ly, dy))
    r2 = dx * dx + dy * dy + dz * dz
    ai, aj = radii[ci], radii[cj]
    rc = 0.5 * reach * (ai + aj)
    r = np.sqrt(r2)
    s = r - ai - aj
    keep = ~((r2 >= rc * rc) | (s * (ai + aj) > max_gap * 2.0 * ai * aj))
    inv = 1.0 / r
    e = np.stack([dx * inv, dy * inv, dz * inv], axis=1)
    shift = np.floor(dz0 / lz + 0.5) * le_dv if periodic_z else np.zeros(len(ci))
    return tuple(a[keep] for a in (ci, cj, e, r, ai, aj, shift, s))


def _scene(seed, n=80, size=5.0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, size, (n, 3))
    radii = rng.uniform(0.3, 0.7, n)
    ci, cj = (a.astype(np.int64) for a in np.triu_indices(n, 1))
    return pos, radii, ci, cj


def _empty(cap):
    return (np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros((cap, 3)),
            *(np.zeros(cap) for _ in range(5)))


@pytest.mark.parametrize("periodic_z", [False, True])
@pytest.mark.parametrize("max_gap", [np.inf, 0.3])
def test_active_pairs_are_the_reference_bit_for_bit(periodic_z, max_gap):
    pos, radii, ci, cj = _scene(7)
    box = (5.0, 5.0, 5.0, periodic_z, 1.3 if periodic_z else 0.0, 0.45 if periodic_z else 0.0)
    ref = _reference(ci, cj, pos, radii, box, 3.0, max_gap)
    nc = len(ci)
    # both tests drop candidates: some beyond the reach, some (finite max_gap) by the gap
    assert 0 < len(ref[0]) < nc
    if periodic_z:
        assert np.count_nonzero(ref[6]) > 0  # pairs across the Lees-Edwards boundary
    out = _empty(nc)
    n = geometry.active_pairs_kernel(nc, (ci, cj), pos, radii, box, 3.0, max_gap, out)
    assert n == len(ref[0])
    for a, b in zip(out, ref, strict=True):
        np.testing.assert_array_equal(a[:n], b)
    # the tail form: the same list, ending at the given slot
    end = nc + 3
    tail = _empty(end)
    m = geometry.active_pairs_tail_kernel(nc, (ci, cj), pos, radii, box, 3.0, max_gap, end, tail)
    assert m == n
    for a, b in zip(tail, ref, strict=True):
        np.testing.assert_array_equal(a[end - n:end], b)


def test_a_prefix_of_the_candidates_and_none():
    pos, radii, ci, cj = _scene(8)
    box = (5.0, 5.0, 5.0, False, 0.0, 0.0)
    out = _empty(len(ci))
    assert geometry.active_pairs_kernel(0, (ci, cj), pos, radii, box, 3.0, np.inf, out) == 0
    k = 500  # only the first k candidates are read (the arrays may be longer)
    ref = _reference(ci[:k], cj[:k], pos, radii, box, 3.0, np.inf)
    n = geometry.active_pairs_kernel(k, (ci, cj), pos, radii, box, 3.0, np.inf, out)
    assert n == len(ref[0]) > 0
    for a, b in zip(out, ref, strict=True):
        np.testing.assert_array_equal(a[:n], b)


"""The list order of the neighbour finders: slab blocks, then cross-slab colours."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lubdyn.neighbours.base import colour_pairs, domain_count, order_pairs


def _random_pairs(rng, npart, n):
    i = rng.integers(0, npart, n)
    j = rng.integers(0, npart, n)
    keep = i != j
    i, j = np.minimum(i[keep], j[keep]), np.maximum(i[keep], j[keep])
    key = np.unique(i * npart + j)  # sorted: lexicographic, as the finders give them
    return (key // npart).astype(np.int64), (key % npart).astype(np.int64)


@given(seed=st.integers(0, 2**32 - 1), npart=st.integers(2, 80), density=st.floats(0.1, 6),
       ndom=st.sampled_from([1, 2, 4, 8]))
def test_blocks_are_what_the_sweeps_rely_on(seed, npart, density, ndom):
    rng = np.random.default_rng(seed)
    pi, pj = _random_pairs(rng, npart, int(density * npart))
    n = len(pi)
    ly = 20.0
    y = rng.uniform(-ly, 2 * ly, npart)  # not yet wrapped
    order, off = order_pairs(pi, pj, n, npart, y, ly, ndom)
    assert np.array_equal(np.sort(order), np.arange(n))  # a permutation
    assert off[0] == 0 and off[-1] == n and np.all(np.diff(off) >= 0)
    assert len(off) >= min(ndom, 1 if ndom == 1 else ndom) + 1
    qi, qj = pi[order], pj[order]
    slabs = []
    for d in range(ndom):
        a, b = off[d], off[d + 1]
        keys = qi[a:b] * npart + qj[a:b]
        assert np.all(np.diff(keys) > 0)  # lexicographic within a slab
        slabs.append(set(qi[a:b]) | set(qj[a:b]))
    for a in range(ndom):  # slabs share no particle
        for b in range(a):
            assert not slabs[a] & slabs[b]
    for c in range(ndom, len(off) - 1):
        a, b = off[c], off[c + 1]
        parts = np.concatenate([qi[a:b], qj[a:b]])
        if c - ndom < 256:  # one colour: no shared particle
            assert len(np.unique(parts)) == len(parts)
        for k in range(a, b):  # a cross pair joins two slabs
            assert not any(qi[k] in s and qj[k] in s for s in slabs)
    if ndom == 1:
        assert np.array_equal(order, np.arange(n)) and list(off) == [0, n]


def test_slabs_cut_a_packing_into_equal_halves_in_y():
    """On a lattice, the two slabs hold equal shares of the pairs and few pairs cross."""
    g = np.arange(40, dtype=float) * 2.1
    x, y, z = (a.ravel() for a in np.meshgrid(g[:10], g, g[:10], indexing="ij"))
    pos = np.c_[x, y, z]
    ly = 40 * 2.1
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 1] -= ly * np.round(d[..., 1] / ly)
    i, j = np.nonzero(np.triu(np.linalg.norm(d, axis=2) < 4.3, 1))
    order, off = order_pairs(i.astype(np.int64), j.astype(np.int64), len(i), len(pos),
                             pos[:, 1], ly, 2)
    slab = np.diff(off[:3])
    assert abs(slab[0] - slab[1]) <= 0.05 * slab.mean()
    cross = len(i) - slab.sum()
    # two cuts (periodic y), pairs reach up to 2 lattice planes across each
    assert cross < 0.15 * len(i)


def test_domain_count():
    assert domain_count(29.0, 3.0) == 1
    assert domain_count(32.0, 3.0) == 2   # the paper's box: two slabs, two threads
    assert domain_count(59.0, 3.0) == 2
    assert domain_count(61.0, 3.0) == 4
    assert domain_count(181.0, 3.0) == 8
    assert domain_count(1e6, 3.0) == 16  # capped
    assert domain_count(12.0, 3.0, width=0.9) == 4
    assert domain_count(12.0, 0.0) == 1


def test_order_matches_the_plain_colouring_of_the_cross_pairs():
    rng = np.random.default_rng(3)
    pi, pj = _random_pairs(rng, 50, 200)
    y = rng.uniform(0, 10, 50)
    order, off = order_pairs(pi, pj, len(pi), 50, y, 10.0, 2)
    a = off[2]
    cross = np.sort(order[a:])
    corder, coff = colour_pairs(pi[cross], pj[cross], len(cross), 50)
    assert np.array_equal(order[a:], cross[corder])
    assert np.array_equal(off[2:], a + coff)


def test_finder_rejects_a_bad_domain_width():
    from lubdyn.neighbours import CellList

    with pytest.raises(ValueError, match="domain_width"):
        CellList(domain_width=0.0)

"""Microstructure analysis: g(r) and the Steinhardt bond order Q6."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn import Box
from lubdyn.analysis import q6_global, radial_distribution, steinhardt_global
from lubdyn.analysis.structure import bond_vectors, spherical_harmonics


def fcc(cells: int, a_lat: float, origin=0.1):
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = ((grid[:, None, :] + base[None]) * a_lat).reshape(-1, 3) + origin
    return pos % (cells * a_lat), Box((cells * a_lat,) * 3, periodic_z=True)


def test_scipy_offers_sph_harm_y():
    import scipy.special as sp

    assert hasattr(sp, "sph_harm_y")  # SciPy 1.17 has no sph_harm any more


@given(st.integers(0, 2**31), st.sampled_from([0, 1, 2, 4, 6, 8]))
@settings(max_examples=20)
def test_numpy_harmonics_match_scipy(seed, l):
    v = np.random.default_rng(seed).normal(size=(40, 3))
    v[0] = [0, 0, 1.0]   # the poles
    v[1] = [0, 0, -2.0]
    a = spherical_harmonics(l, v, "scipy")
    b = spherical_harmonics(l, v, "numpy")
    assert np.allclose(a, b, rtol=1e-12, atol=1e-13)


def test_harmonics_are_orthonormal():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(200000, 3))
    y = spherical_harmonics(6, v, "numpy")
    gram = 4 * np.pi * (y @ y.conj().T) / v.shape[0]
    assert np.allclose(gram, np.eye(7), atol=0.02)


@pytest.mark.parametrize("backend", ["scipy", "numpy"])
def test_q6_of_fcc(backend):
    pos, box = fcc(4, 2 * math.sqrt(2))  # nearest neighbours at 2 (touching radius-1 spheres)
    q6 = q6_global(pos, box, r_cut=2.4, backend=backend)
    assert q6 == pytest.approx(0.57452, abs=5e-5)
    assert steinhardt_global(pos, box, 2.4, l=4, backend=backend) == pytest.approx(0.19094,
                                                                                 abs=5e-5)
    # orientation of the crystal does not matter (Q_l is rotation invariant)
    th = 0.7
    rot = np.array([[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0],
                    [0, 0, 1.0]])
    i, j, d = bond_vectors(pos, box, 2.4)
    y = spherical_harmonics(6, d @ rot.T, backend).mean(axis=1)
    q_rot = math.sqrt(4 * math.pi / 13 * (abs(y[0]) ** 2 + 2 * np.sum(np.abs(y[1:]) ** 2)))
    assert q_rot == pytest.approx(q6, rel=1e-10)
    assert i.size == 12 * pos.shape[0] // 2


def test_q6_of_fcc_with_polydisperse_cutoff():
    pos, box = fcc(3, 2 * math.sqrt(2) * 1.2)   # spheres of radius 1.2 at contact
    radii = np.full(len(pos), 1.2)
    # r_cut in units of (a_i + a_j)/2: 2.4 is 1.2 contact distances, as for radius 1
    assert q6_global(pos, box, 2.4, radii=radii) == pytest.approx(0.57452, abs=5e-5)
    assert math.isnan(q6_global(pos, box, 1.9, radii=radii))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_q6_of_an_ideal_gas_is_small(seed):
    rng = np.random.default_rng(seed)
    n, L = 500, 10.0
    box = Box((L, L, L), periodic_z=True)
    pos = rng.uniform(0, L, (n, 3))
    r_cut = (12 / (n / L ** 3) / (4 / 3 * math.pi)) ** (1 / 3)  # 12 neighbours on average
    q6 = q6_global(pos, box, r_cut)
    assert q6 < 0.1
    # ~ 1 / sqrt(bonds) for independent bond directions
    nb = bond_vectors(pos, box, r_cut)[0].size
    assert q6 < 4 / math.sqrt(nb)


def test_q6_slab_and_walls():
    pos, box = fcc(4, 2 * math.sqrt(2))
    wall_box = Box(box.lengths, periodic_z=False)
    inner = pos[:, 2] > 0.5
    # with walls no bond goes through z = 0; the bonds with midpoints in a central slab
    # see the crystal (up to the slab cutting the stack of bond midpoints unevenly)
    n_wall = bond_vectors(pos, wall_box, 2.4)[0].size
    assert n_wall < bond_vectors(pos, box, 2.4)[0].size == 6 * len(pos)
    q_slab = q6_global(pos[inner], wall_box, 2.4, slab=(3.0, 8.0))
    assert q_slab == pytest.approx(0.57452, abs=2e-3)
    assert math.isnan(q6_global(pos, box, 0.5))  # no bond


def test_gr_of_an_ideal_gas_is_one():
    rng = np.random.default_rng(5)
    L = 14.0
    pos = rng.uniform(0, L, (3000, 3))
    r, g = radial_distribution(pos, Box((L, L, L), periodic_z=True), 5.0, bins=10)
    assert np.allclose(r, np.arange(10) * 0.5 + 0.25)
    assert np.allclose(g[2:], 1.0, atol=0.06)
    # walls: z not periodic, reference particles from the central slab, still 1
    r, g = radial_distribution(pos, Box((L, L, L)), 4.0, bins=8)
    assert np.allclose(g[2:], 1.0, atol=0.08)


def test_gr_of_a_lattice_counts_its_shells():
    pos, box = fcc(4, 2 * math.sqrt(2))
    r, g = radial_distribution(pos, box, 4.0, bins=40)
    rho = len(pos) / box.volume
    dr = r[1] - r[0]
    counts = g * rho * 4 * np.pi * r ** 2 * dr  # neighbours per particle per bin (approx)
    first = (r > 1.8) & (r < 2.2)
    second = (r > 2.6) & (r < 3.0)
    assert np.sum(g[first] * rho * 4 / 3 * np.pi * ((r[first] + dr / 2) ** 3 -
                                                    (r[first] - dr / 2) ** 3)) == \
        pytest.approx(12.0)
    assert np.sum(g[second] * rho * 4 / 3 * np.pi * ((r[second] + dr / 2) ** 3 -
                                                     (r[second] - dr / 2) ** 3)) == \
        pytest.approx(6.0)
    assert counts[r < 1.8].sum() == 0


def test_lees_edwards_offset_is_used():
    L = 10.0
    box = Box((L, L, L), periodic_z=True)
    pos = np.array([[5.0, 5.0, 9.5], [2.0, 5.0, 0.5]])   # image of 1 at x = 2 + 3 = 5
    i, j, d = bond_vectors(pos, box, 1.5, le_offset=3.0)
    assert i.size == 1 and np.allclose(d[0], [0.0, 0.0, -1.0])
    assert bond_vectors(pos, box, 1.5)[0].size == 0


def test_bad_arguments():
    box = Box((10.0, 10.0, 10.0), periodic_z=True)
    pos = np.zeros((3, 3))
    with pytest.raises(ValueError):
        bond_vectors(pos, box, 6.0)          # beyond half the box
    with pytest.raises(ValueError):
        radial_distribution(pos, Box((10.0, 10.0, 10.0)), 4.0, slab=(6.0, 5.0))
    with pytest.raises(ValueError):
        spherical_harmonics(6, np.zeros((1, 3)))

"""The compiled Irving-Kirkwood sums against the NumPy reference and by hand."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn.observables.stress import irving_kirkwood, irving_kirkwood_reference


def _sample(seed, n, m, periodic_z):
    rng = np.random.default_rng(seed)
    lz = 10.0
    pos = rng.uniform(0, lz, size=(n, 3))
    # some particles exactly on the slab faces, some pairs with dz = 0
    pos[: n // 5, 2] = rng.choice([2.5, 7.5], size=n // 5)
    vel = rng.normal(size=(n, 3))
    mass = rng.uniform(0.5, 2.0, size=n)
    i = rng.integers(0, n, size=m)
    j = rng.integers(0, n, size=m)
    e = rng.normal(size=(m, 3))
    e[: m // 4, 2] = 0.0
    e /= np.linalg.norm(e, axis=1)[:, None]
    r = rng.uniform(1.8, 3.2, size=m)
    f = rng.normal(size=(m, 3))
    return pos, vel, mass, i, j, r, e, f, periodic_z


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60), m=st.integers(0, 200),
       periodic_z=st.booleans(), rate=st.floats(-2, 2))
def test_kernel_matches_the_reference(seed, n, m, periodic_z, rate):
    pos, vel, mass, i, j, r, e, f, pz = _sample(seed, n, m, periodic_z)
    args = (pos, vel, mass, i, j, r, e, f, 2.5, 7.5, 12.0, rate, 5.0, pz)
    ref = irving_kirkwood_reference(*args)
    got = irving_kirkwood(*args)
    scale = np.abs(ref).max() + 1.0
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * scale)


def test_without_pair_forces_only_the_kinetic_part_counts():
    pos, vel, mass, i, j, r, e, f, _ = _sample(3, 40, 50, False)
    a = irving_kirkwood(pos, vel, mass, i, j, r, e, None, 2.5, 7.5, 12.0, 0.3, 5.0, False)
    b = irving_kirkwood_reference(pos, vel, mass, i, j, r, e, None, 2.5, 7.5, 12.0, 0.3,
                                  5.0, False)
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-15)
    assert np.allclose(a, a.T)


@pytest.mark.parametrize("z_a, frac", [(5.0, 1.0), (8.0, 1.0), (9.0, 0.5), (9.5, 0.25),
                                       (11.0, 0.0), (3.0, 0.5)])
def test_one_pair_by_hand(z_a, frac):
    """A vertical pair of length 2 ending at z_a: the slab [2, 8] holds ``frac`` of it;
    particles at rest on the profile, so only the virial -w r F / V remains."""
    pos = np.array([[1.0, 1.0, z_a], [1.0, 1.0, z_a - 2.0]])
    rate = 0.1
    vel = np.zeros((2, 3))
    vel[:, 0] = rate * (pos[:, 2] - 5.0)
    f = np.array([[0.3, -0.2, 1.5]])
    e = np.array([[0.0, 0.0, 1.0]])
    sig = irving_kirkwood(pos, vel, np.ones(2), np.array([0]), np.array([1]), np.array([2.0]),
                          e, f, 2.0, 8.0, 4.0, rate, 5.0, False)
    expect = np.zeros((3, 3))
    expect[:, 2] = -frac * f[0] * 2.0 / (4.0 * 6.0)   # sigma_ab = -w F_a r_b / V
    np.testing.assert_allclose(sig, expect, rtol=1e-14, atol=1e-16)

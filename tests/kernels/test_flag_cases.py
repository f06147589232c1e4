"""The kernels compiled once per case of their flags agree with each other.

``explicit_pair_forces`` (``rotation``, ``store``), ``pass_pairs_rot`` (``relax = 0``
with and without ``accumulate``, and the general loop) and the active-pair loop
(walls or periodic z) fold their flags at compile time; every case must do the
same arithmetic as the others where they overlap, bit for bit.
"""

import numpy as np
import pytest

from lubdyn.kernels import forces, geometry, pair_pass
from lubdyn.testing.reference import pair_form_force_torque


def _problem(seed=11, npart=12, n=30):
    rng = np.random.default_rng(seed)
    pi = rng.integers(0, npart, n)
    pj = (pi + rng.integers(1, npart, n)) % npart
    e = rng.normal(size=(n, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    ai, aj = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, n)
    gap = rng.uniform(1e-3, 0.5, n)
    r = ai + aj + gap
    pairs = (pi, pj, e, r, ai, aj, rng.normal(size=n) * 0.1, gap)
    coef = tuple(rng.uniform(0.1, 5.0, n) for _ in range(6))
    bodies = (rng.normal(size=(npart, 3)), rng.normal(size=(npart, 3)),
              rng.uniform(0.5, 2.0, npart), rng.uniform(0.5, 2.0, npart))
    return pairs, coef, bodies


@pytest.mark.parametrize("rotation", [True, False])
def test_explicit_forces_do_not_depend_on_store(rotation):
    pairs, coef, bodies = _problem()
    n, npart = len(pairs[0]), bodies[0].shape[0]
    got = {}
    for store in (True, False):
        out = (np.zeros((npart, 3)), np.zeros((npart, 3)), np.zeros((n if store else 1, 3)))
        forces.explicit_pair_forces(n, pairs, coef, bodies, rotation, store, out)
        got[store] = out
    assert np.array_equal(got[True][0], got[False][0])
    assert np.array_equal(got[True][1], got[False][1])
    if not rotation:
        assert not got[True][1].any()  # no torque without rotation
    # the stored pair forces are the reference pair form
    pi, pj, e, r, ai, aj, shift, _ = pairs
    vel, omg = bodies[0], bodies[1]
    for k in range(n):
        vj = bodies[0][pj[k]] + np.array([shift[k], 0.0, 0.0])
        wi, wj = (omg[pi[k]], omg[pj[k]]) if rotation else (np.zeros(3), np.zeros(3))
        fi, _, _ = pair_form_force_torque(e[k], r[k], ai[k], aj[k], vel[pi[k]], vj, wi, wj,
                                          *(c[k] for c in coef[:5]))
        np.testing.assert_allclose(got[True][2][k], fi, rtol=1e-12, atol=1e-12)


def test_the_pass_cases_are_one_pass():
    """relax = 0 without and with accumulate, and the first relaxed iteration (relax
    = 1 from a zero store), are the same pass: the same velocities bit for bit, and
    the accumulated impulses are the stored ones."""
    pairs, coef, bodies = _problem()
    n = len(pairs[0])
    runs = {}
    for name, relax, acc in (("plain", 0.0, False), ("accumulate", 0.0, True),
                             ("relaxed", 1.0, False)):
        b = (bodies[0].copy(), bodies[1].copy(), bodies[2], bodies[3])
        imp, store = np.zeros((n, 3)), np.zeros((n, 9))
        pair_pass.pass_pairs_rot(n, pairs, coef, b, (1e-3, 1e-2, 0.5, relax, acc), imp, store)
        runs[name] = (b, imp, store)
    for name in ("accumulate", "relaxed"):
        assert np.array_equal(runs[name][0][0], runs["plain"][0][0])
        assert np.array_equal(runs[name][0][1], runs["plain"][0][1])
    assert not runs["plain"][1].any() and not runs["plain"][2].any()
    assert np.array_equal(runs["accumulate"][1], runs["relaxed"][2][:, :3])
    assert runs["accumulate"][1].any()


@pytest.mark.parametrize("periodic_z", [True, False])
def test_active_pairs_case_matches_a_direct_computation(periodic_z):
    rng = np.random.default_rng(4)
    npart, lx = 60, 8.0
    pos = rng.uniform(0, lx, (npart, 3))
    radii = rng.uniform(0.4, 0.6, npart)
    ci, cj = np.triu_indices(npart, 1)
    ci, cj = ci.astype(np.int64), cj.astype(np.int64)
    nc = len(ci)
    out = (np.zeros(nc, np.int64), np.zeros(nc, np.int64), np.zeros((nc, 3)), np.zeros(nc),
           np.zeros(nc), np.zeros(nc), np.zeros(nc), np.zeros(nc))
    box = (lx, lx, lx, periodic_z, 0.0, 0.0)
    n = geometry.active_pairs_kernel(nc, (ci, cj), pos, radii, box, 3.0, np.inf, out)
    d = pos[ci] - pos[cj]
    d[:, :2] -= lx * np.round(d[:, :2] / lx)
    if periodic_z:
        d[:, 2] -= lx * np.round(d[:, 2] / lx)
    r = np.linalg.norm(d, axis=1)
    keep = r < 1.5 * (radii[ci] + radii[cj])
    assert n == keep.sum() > 0
    np.testing.assert_array_equal(out[0][:n], ci[keep])
    np.testing.assert_allclose(out[3][:n], r[keep], rtol=1e-14)

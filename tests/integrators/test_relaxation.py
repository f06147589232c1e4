"""Over-relaxed block Gauss-Seidel reaches the same backward-Euler step.

The iterated semi-implicit step solves ``(M + h R) x' = M x0`` (pair resistances
R, x the translational and angular velocities of all particles). Whatever the
over-relaxation weight omega in (0, 2), the fixed point of the pairwise iteration
must be that solution; here R is assembled independently, by probing the explicit
force kernel with unit velocities, and the system solved with numpy.
"""

import numpy as np
import pytest

from lubdyn.integrators.pair_algebra import explicit_pair_forces, sweep_pairs_rot
from lubdyn.integrators.semi_implicit import SemiImplicit


def _cluster(seed=3, npart=7, npairs=12):
    rng = np.random.default_rng(seed)
    pairs = set()
    while len(pairs) < npairs:
        i, j = rng.choice(npart, 2, replace=False)
        pairs.add((min(i, j), max(i, j)))
    pairs = sorted(pairs)
    pi = np.array([p[0] for p in pairs])
    pj = np.array([p[1] for p in pairs])
    e = rng.normal(size=(npairs, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    radii = rng.uniform(0.7, 1.3, npart)
    ai, aj = radii[pi], radii[pj]
    gap = 10.0 ** rng.uniform(-4, -1, npairs)
    r = ai + aj + gap
    # stiff and soft resistances side by side (lubrication-like range)
    sq = 1.0 / gap
    sh = rng.uniform(0.5, 5.0, npairs) * np.log(1.0 / gap)
    pu = rng.uniform(0.1, 1.0, npairs) * np.log(1.0 / gap)
    tw = rng.uniform(0.1, 1.0, npairs) * np.log(1.0 / gap)
    inv_m = 1.0 / (4.19 * radii ** 3)
    inv_i = 1.0 / (1.68 * radii ** 5)
    return dict(n=npairs, pi=pi, pj=pj, e=e, r=r, ai=ai, aj=aj, gap=gap, sq=sq, sh=sh,
                pu=pu, tw=tw, inv_m=inv_m, inv_i=inv_i, npart=npart, rng=rng)


def _forces(c, vel, omg):
    n, npart = c["n"], c["npart"]
    force = np.zeros((npart, 3))
    torque = np.zeros((npart, 3))
    explicit_pair_forces(n, c["pi"], c["pj"], c["e"], c["r"], c["ai"], c["aj"], np.zeros(n),
                         c["sq"], c["sh"], c["pu"], c["tw"], np.zeros(n), vel, omg, True,
                         force, torque, False, np.zeros((1, 3)))
    return np.concatenate([force.ravel(), torque.ravel()])


def _direct_solve(c, v0, w0, h):
    npart = c["npart"]
    dim = 6 * npart
    R = np.zeros((dim, dim))
    for k in range(dim):
        x = np.zeros(dim)
        x[k] = 1.0
        R[:, k] = -_forces(c, x[:3 * npart].reshape(npart, 3), x[3 * npart:].reshape(npart, 3))
    mass = np.concatenate([np.repeat(1.0 / c["inv_m"], 3), np.repeat(1.0 / c["inv_i"], 3)])
    x0 = np.concatenate([v0.ravel(), w0.ravel()])
    x = np.linalg.solve(np.diag(mass) + h * R, mass * x0)
    return x[:3 * npart].reshape(npart, 3), x[3 * npart:].reshape(npart, 3)


def _iterate(c, v0, w0, h, relax, max_it=20000, tol=1e-14):
    n = c["n"]
    v, w = v0.copy(), w0.copy()
    store = np.zeros((n, 9))
    for it in range(max_it):
        vp, wp = v.copy(), w.copy()
        sweep_pairs_rot(n, c["pi"], c["pj"], c["e"], c["r"], c["ai"], c["aj"], np.zeros(n),
                        c["sq"], c["sh"], c["pu"], c["tw"], np.zeros(n), np.zeros(n), 0.0, h,
                        v, w, c["inv_m"], c["inv_i"], False, np.zeros((1, 3)), c["gap"], 0.0,
                        relax, store)
        if max(np.abs(v - vp).max(), np.abs(w - wp).max()) < tol:
            return v, w, it + 1
    raise AssertionError(f"no convergence in {max_it} iterations (omega {relax})")


@pytest.mark.parametrize("relax", [1.0, 1.4, 1.8])
def test_relaxed_iteration_converges_to_the_direct_backward_euler_solve(relax):
    c = _cluster()
    v0 = c["rng"].normal(size=(c["npart"], 3))
    w0 = c["rng"].normal(size=(c["npart"], 3))
    h = 0.05
    v_ref, w_ref = _direct_solve(c, v0, w0, h)
    v, w, _ = _iterate(c, v0, w0, h, relax)
    scale = np.abs(v0).max() + np.abs(w0).max()
    assert np.abs(v - v_ref).max() < 1e-9 * scale
    assert np.abs(w - w_ref).max() < 1e-9 * scale


def test_relaxation_is_validated():
    with pytest.raises(ValueError, match="relaxation"):
        SemiImplicit(1e-3, iterations=5, relaxation=2.0)
    with pytest.raises(ValueError, match="relaxation"):
        SemiImplicit(1e-3, iterations=5, relaxation=0.0)
    assert SemiImplicit(1e-3, iterations=5, relaxation=1.4).describe()["relaxation"] == 1.4

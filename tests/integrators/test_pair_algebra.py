"""The closed-form pair and wall updates against direct linear solves."""

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from lubdyn.integrators.pair_algebra import (
    explicit_pair_forces,
    sweep_pairs_rot,
    sweep_pairs_trans,
    sweep_walls,
)
from lubdyn.interactions.lubrication import ball_melrose_reference
from lubdyn.testing.reference import (
    direct_pair_solve,
    direct_wall_solve,
    pair_form_force_torque,
    paper_pair_force_torque,
)

finite = st.floats(-3, 3, allow_nan=False)
vec = st.tuples(finite, finite, finite).map(np.array)
unit = vec.filter(lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))


def _one_pair(e, r, ai, aj, mi, mj, Ii, Ij, vi, vj, wi, wj, coef, f, k, look, h, rot=True):
    gap = r - ai - aj
    vel = np.array([vi, vj], float)
    omg = np.array([wi, wj], float)
    inv_m = 1 / np.array([mi, mj])
    inv_i = 1 / np.array([Ii, Ij])
    imp = np.zeros((1, 3))
    args = (np.array([0]), np.array([1]), e[None, :].copy())
    sq, sh, pu, tw = (np.array([c], float) for c in coef)
    if rot:
        sweep_pairs_rot(1, *args, np.array([r]), np.array([ai]), np.array([aj]), np.zeros(1),
                        sq, sh, pu, tw,
                        np.array([f]), np.array([k]), look, h, vel, omg, inv_m, inv_i, True, imp,
                        np.array([gap]), 0.0, 0.0, np.zeros((1, 9)))
    else:
        sweep_pairs_trans(1, *args, np.zeros(1), sq, sh, np.array([f]), np.array([k]), look, h,
                          vel, inv_m, True, imp, np.array([r - ai - aj]), 0.0, False,
                          np.zeros((1, 3)))
    return vel, omg, imp[0]


@given(e=unit, gap=st.floats(1e-4, 1.0), ai=st.floats(0.5, 2.0), aj=st.floats(0.5, 2.0),
       vi=vec, vj=vec, wi=vec, wj=vec, h=st.floats(1e-6, 1.0),
       f=st.floats(0, 10), k=st.floats(0, 1e4), look=st.sampled_from([0.0, 1e-3]))
@example(e=np.array([0.0, 0.0, 1.0]), gap=1e-3, ai=1.0, aj=1.0, vi=np.array([1.0, 0, 0]),
         vj=np.zeros(3), wi=np.zeros(3), wj=np.array([0, 1.0, 0]), h=1e-4, f=0.0, k=0.0,
         look=0.0)
def test_closed_form_matches_direct_solve(e, gap, ai, aj, vi, vj, wi, wj, h, f, k, look):
    r = ai + aj + gap
    mi, mj = 4 / 3 * np.pi * ai**3, 4 / 3 * np.pi * aj**3
    Ii, Ij = 0.4 * mi * ai**2, 0.4 * mj * aj**2
    coef = [float(c[0]) for c in ball_melrose_reference([gap], ai, aj, 8.46, 10.0, 1e-3)]
    vel, omg, imp = _one_pair(e, r, ai, aj, mi, mj, Ii, Ij, vi, vj, wi, wj, coef, f, k, look, h)
    xi, xj, yi, yj, A, b = direct_pair_solve(e, r, ai, aj, mi, mj, Ii, Ij, vi, vj, wi, wj,
                                             *coef, f, k, look, h)
    got = np.concatenate([vel[0], vel[1], omg[0], omg[1]])
    want = np.concatenate([xi, xj, yi, yj])
    # residual of the linear system at round-off relative to its scale
    scale = np.abs(A).max() * max(np.abs(got).max(), 1.0) + np.abs(b).max()
    assert np.abs(A @ got - b).max() <= 1e-12 * scale
    assert np.allclose(got, want, rtol=1e-8, atol=1e-10 * max(1.0, np.abs(want).max()))
    # the pair's linear and angular momentum (about the midpoint of centres)
    p0 = mi * vi + mj * vj
    p1 = mi * vel[0] + mj * vel[1]
    assert np.allclose(p0 + h * 0, p1, atol=1e-11 * (1 + np.abs(p0).max() + h * f))
    ri = 0.5 * r * e
    rj = -0.5 * r * e
    L0 = np.cross(ri, mi * vi) + np.cross(rj, mj * vj) + Ii * wi + Ij * wj
    L1 = np.cross(ri, mi * vel[0]) + np.cross(rj, mj * vel[1]) + Ii * omg[0] + Ij * omg[1]
    assert np.allclose(L0, L1, atol=1e-10 * (1 + np.abs(L0).max()))


@given(e=unit, gap=st.floats(1e-4, 1.0), vi=vec, vj=vec, h=st.floats(1e-6, 1.0),
       f=st.floats(0, 10))
def test_translational_closed_form(e, gap, vi, vj, h, f):
    m = 4 / 3 * np.pi
    coef = [float(c[0]) for c in ball_melrose_reference([gap], 1.0, 1.0, 8.46, 10.0, 1e-3)]
    vel, _, _ = _one_pair(e, 2 + gap, 1, 1, m, m, 1, 1, vi, vj, np.zeros(3), np.zeros(3),
                          [coef[0], coef[1], 0, 0], f, 0.0, 0.0, h, rot=False)
    # direct: pump/twist zero and no rotation coupling -> solve with huge inertia
    xi, xj, *_ = direct_pair_solve(e, 2 + gap, 1, 1, m, m, 1e300, 1e300, vi, vj, np.zeros(3),
                                   np.zeros(3), coef[0], coef[1], 0, 0, f, 0, 0, h)
    assert np.allclose(vel[0], xi, rtol=1e-9, atol=1e-12)
    assert np.allclose(vel[1], xj, rtol=1e-9, atol=1e-12)


@given(v=vec, vw=st.floats(-2, 2), nz=st.sampled_from([1.0, -1.0]), kn=st.floats(0, 1e5),
       kt=st.floats(0, 1e3), f=st.floats(0, 5), k=st.floats(0, 1e4), h=st.floats(1e-6, 1))
def test_wall_closed_form(v, vw, nz, kn, kt, f, k, h):
    m = 4 / 3 * np.pi
    vel = v[None, :].copy()
    vwall = np.array([[-vw, 0, 0], [vw, 0, 0]])
    wall = 0 if nz > 0 else 1
    wimp = np.zeros((2, 3))
    sweep_walls(1, np.array([0]), np.array([wall]), np.array([nz]), np.array([kn]),
                np.array([kt]), np.array([f]), np.array([k]), 1e-3, h, vel, np.array([1 / m]),
                vwall, True, wimp, np.array([1.0]), 0.0, 0.0, np.zeros((1, 3)))
    want = direct_wall_solve(nz, m, v, vwall[wall], kn, kt, f, k, 1e-3, h)
    assert np.allclose(vel[0], want, rtol=1e-9, atol=1e-12 * (1 + np.abs(want).max()))
    # impulse on the wall balances the particle's momentum change
    assert np.allclose(wimp[wall], -m * (vel[0] - v), atol=1e-9 * (1 + m * np.abs(v).max()))


@given(e=unit, gap=st.floats(1e-3, 1.0), vi=vec, vj=vec, wi=vec, wj=vec)
def test_pair_form_is_ball_melrose_for_equal_spheres(e, gap, vi, vj, wi, wj):
    """Eqs. (1)-(3) of the paper written literally agree with the general form."""
    r = 2 + gap
    sq, sh, pu, tw = (float(c[0]) for c in ball_melrose_reference([gap], 1, 1, 1.0, 10, 1e-3))
    ash = sh * (r / 2) ** 2  # a_sh of the paper: shear = a_sh (2/r)^2
    fa, ta, tb = paper_pair_force_torque(e, r, vi, vj, wi, wj, sq, ash, pu, tw)
    gi, ti, tj = pair_form_force_torque(e, r, 1, 1, vi, vj, wi, wj, sq, sh, pu, tw)
    s = 1 + np.abs(fa).max() + np.abs(ta).max()
    assert np.allclose(fa, gi, atol=1e-10 * s)
    assert np.allclose(ta, ti, atol=1e-10 * s)
    assert np.allclose(tb, tj, atol=1e-10 * s)
    # angular momentum balance r e x F_a + T_a + T_b = 0
    assert np.allclose(r * np.cross(e, fa) + ta + tb, 0, atol=1e-10 * s)


@given(e=unit, gap=st.floats(1e-3, 1.0), ai=st.floats(0.5, 2), aj=st.floats(0.5, 2),
       vi=vec, vj=vec, wi=vec, wj=vec)
def test_explicit_kernel_matches_reference(e, gap, ai, aj, vi, vj, wi, wj):
    r = ai + aj + gap
    coef = [np.array([float(c[0])]) for c in ball_melrose_reference([gap], ai, aj, 2.0, 10, 1e-3)]
    force = np.zeros((2, 3))
    torque = np.zeros((2, 3))
    pf = np.zeros((1, 3))
    explicit_pair_forces(1, np.array([0]), np.array([1]), e[None, :].copy(), np.array([r]),
                         np.array([ai]), np.array([aj]), np.zeros(1), *coef, np.array([0.3]),
                         np.array([vi, vj], float), np.array([wi, wj], float), True, force,
                         torque, True, pf)
    fi, ti, tj = pair_form_force_torque(e, r, ai, aj, vi, vj, wi, wj,
                                        *(c[0] for c in coef), f=0.3)
    s = 1 + np.abs(fi).max()
    assert np.allclose(force[0], fi, atol=1e-10 * s) and np.allclose(force[1], -fi, atol=1e-10 * s)
    assert np.allclose(torque[0], ti, atol=1e-9 * s) and np.allclose(torque[1], tj, atol=1e-9 * s)
    assert np.allclose(pf[0], fi, atol=1e-10 * s)
    # angular momentum: r e x F_i + l-weighted torques sum to zero
    assert np.allclose(r * np.cross(e, fi) + ti + tj, 0, atol=1e-9 * s * r)

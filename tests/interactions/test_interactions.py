"""Interaction laws against the paper's printed equations."""

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from lubdyn.errors import SceneError
from lubdyn.geometry import PairGeometry
from lubdyn.interactions import BallMelroseLubrication, DLVORepulsion, WallLubrication
from lubdyn.interactions.base import PairForces, PairResistances, WallResistances
from lubdyn.interactions.lubrication import ball_melrose_kernel, ball_melrose_reference
from lubdyn.interactions.repulsion import dlvo_kernel, dlvo_reference
from lubdyn.interactions.wall import wall_lubrication_kernel, wall_lubrication_reference

ETA = 8.46


def paper_eq4(s, a=1.0, eta=ETA):
    """Eq. (4) as printed (18/40, 9/168); a_sh converted to the shear resistance."""
    L = math.log(a / s)
    asq = 3 * math.pi * eta * a * (a / (2 * s) + 18 / 40 * L + 9 / 168 * s / a * L)
    ash = math.pi * eta * a * (2 * a + s) ** 2 / 4 * L
    apu = math.pi * eta * a**3 * (3 / 20 * L + 63 / 500 * s / a * L)
    atw = math.pi * eta * a**3 * (s / a * L)
    r = 2 * a + s
    return asq, ash * (2 / r) ** 2, apu, atw


def _kernel(s, ai=1.0, aj=1.0, reach=3.0, rdelta=1e-3):
    s = np.atleast_1d(np.asarray(s, float))
    out = [np.zeros_like(s) for _ in range(4)]
    ball_melrose_kernel(s, np.full_like(s, ai), np.full_like(s, aj), len(s), ETA, reach, rdelta,
                        *out)
    return out


@given(st.floats(1e-3, 0.999))
@example(1e-3)
@example(0.999)
def test_ball_melrose_matches_eq4(s):
    got = [c[0] for c in _kernel(s)]
    want = paper_eq4(s)
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12)


def test_regularisation_holds_coefficients_below_r_delta():
    below = _kernel([1e-5, 5e-4, 1e-3])
    for c in below:
        assert c[0] == pytest.approx(c[2], rel=1e-14) and c[1] == pytest.approx(c[2], rel=1e-14)
    assert [c[0] for c in _kernel(1e-3)] == pytest.approx(paper_eq4(1e-3), rel=1e-12)


def test_zero_beyond_cutoff_and_positive_inside():
    s = np.array([0.4, 0.49999, 0.5, 0.7])
    sq, sh, pu, tw = _kernel(s, reach=2.5)
    assert np.all(sq[:2] > 0) and np.all(sq[2:] == 0)
    # with rc = 3 everything up to s < 1 is positive
    c = _kernel(np.linspace(1e-3, 0.9999, 200))
    assert all(np.all(x >= 0) for x in c)


def test_kernel_matches_numpy_reference_polydisperse(rng):
    s = rng.uniform(-0.01, 1.5, 500)
    ai = rng.uniform(0.5, 2, 500)
    aj = rng.uniform(0.5, 2, 500)
    out = [np.zeros(500) for _ in range(4)]
    ball_melrose_kernel(s, ai, aj, 500, ETA, 3.0, 1e-3, *out)
    ref = ball_melrose_reference(s, ai, aj, ETA, 3.0, 1e-3)
    for a, b in zip(out, ref, strict=True):
        # where ln(a_e/s) -> 0 the terms cancel: compare against the coefficient scale
        assert np.allclose(a, b, rtol=1e-12, atol=1e-13 * np.abs(b).max())
    assert all(np.all(x >= 0) for x in out)


def test_cutoff_beyond_three_rejected():
    with pytest.raises(SceneError, match="negative"):
        BallMelroseLubrication(ETA, cutoff=3.5).check("interactions[0]")
    BallMelroseLubrication(ETA, cutoff=3.0).check("interactions[0]")
    with pytest.raises(SceneError):
        WallLubrication(ETA, gap_cutoff=1.5).check("interactions[2]")
    with pytest.raises(ValueError):
        BallMelroseLubrication(-1.0)


@given(st.floats(1e-4, 0.5), st.sampled_from([100.0, 1000.0]))
def test_dlvo_matches_eq5_and_stiffness_is_derivative(h, tau):
    f0 = 8.4318e-3
    f = np.zeros(1)
    k = np.zeros(1)
    dlvo_kernel(np.array([h]), np.ones(1), np.ones(1), 1, f0, tau, 3.0, f, k)
    want = f0 * tau * math.exp(-tau * h) / (1 - math.exp(-tau * h))
    assert f[0] == pytest.approx(want, rel=1e-10)
    # stiffness = -df/ds by central differences
    d = 1e-7 * h
    fp, _ = dlvo_reference(h + d, 1.0, f0, tau)
    fm, _ = dlvo_reference(h - d, 1.0, f0, tau)
    assert k[0] == pytest.approx(-(fp - fm) / (2 * d), rel=1e-5)


def test_wall_lubrication_matches_appendix_a():
    h = np.array([1e-4, 1e-3, 0.01, 0.5, 0.999, 1.2])
    kn = np.zeros(6)
    kt = np.zeros(6)
    wall_lubrication_kernel(h, np.ones(6), 6, ETA, 1.0, 1e-3, 0.971264, kn, kt)
    for x, n_, t_ in zip(h, kn, kt, strict=True):
        if x >= 1.0:
            assert n_ == 0 and t_ == 0
            continue
        g = max(x, 1e-3)
        f = -6 * math.pi * ETA * (1 / g + 1 / 5 * math.log(1 / g) + 0.971264)
        gg = -16 / 5 * math.pi * ETA * math.log(1 / g)
        assert n_ == pytest.approx(-f, rel=1e-12) and t_ == pytest.approx(-gg, rel=1e-12)
    ref = wall_lubrication_reference(h, 1.0, ETA, 1.0, 1e-3)
    assert np.allclose(ref[0], kn) and np.allclose(ref[1], kt)


def test_interaction_objects_fill_by_role():
    class P:  # minimal PairGeometry stand-in
        pass

    g = PairGeometry()
    g.ensure(3)
    g.n = 3
    g._s[:3] = [1e-3, 0.2, 0.9]
    g._ai[:3] = 1.0
    g._aj[:3] = 1.0
    res = PairResistances.zeros(3)
    BallMelroseLubrication(ETA).add_pair_resistance(g, None, res)
    assert np.all(res.squeeze > 0)
    fr = PairForces.zeros(3)
    DLVORepulsion(8.4318e-3).add_pair_force(g, None, fr)
    assert fr.force[0] > 0 and np.all(fr.force >= 0) and np.all(np.diff(fr.force) <= 0)
    w = P()
    w.h = np.array([0.01, 2.0])
    w.a = np.ones(2)
    w.n = 2
    wr = WallResistances.zeros(2)
    WallLubrication(ETA).add_wall_resistance(w, None, wr)
    assert wr.normal[0] > 0 and wr.normal[1] == 0

"""The built-in pair-law kernels against their references, to round-off.

The kernels are written for speed (one exponential and one reciprocal per DLVO
pair, the cut at ``tau h > 40``); these tests pin that the rewritten arithmetic
stays within a few units in the last place of the law (an extended-precision
evaluation) and within 1e-13 of the plain NumPy references, and that what the cut
drops is below the rounding of a force of the law's scale ``F0 tau``.
"""

from __future__ import annotations

import numpy as np
import pytest

from lubdyn.interactions.lubrication import ball_melrose_kernel, ball_melrose_reference
from lubdyn.interactions.repulsion import TAU_H_CUT, dlvo_kernel, dlvo_reference

F0 = 8.4318e-3


def _dlvo(s, ai, aj, tau):
    f, k = np.zeros_like(s), np.zeros_like(s)
    dlvo_kernel(s, ai, aj, len(s), F0, tau, 3.0, f, k)
    return f, k


def _pairs(rng, n, th_lo, th_hi, tau, equal=False):
    """Pairs with ``tau h`` log-uniform in [th_lo, th_hi] (radii 0.5-2 unless equal)."""
    ai = np.ones(n) if equal else rng.uniform(0.5, 2.0, n)
    aj = np.ones(n) if equal else rng.uniform(0.5, 2.0, n)
    ae = 2 * ai * aj / (ai + aj)
    th = np.exp(rng.uniform(np.log(th_lo), np.log(th_hi), n))
    return th * ae / tau, ai, aj, ae


@pytest.mark.parametrize("tau", [100.0, 1000.0])
@pytest.mark.parametrize("equal", [True, False])
def test_dlvo_kernel_is_the_law_to_a_few_ulp(tau, equal):
    """Both branches (expm1 for tau h <= 1, exp - 1 above) against Eq. (5) and its
    stiffness in extended precision, and against the NumPy reference (1e-13)."""
    rng = np.random.default_rng(7)
    s, ai, aj, ae = _pairs(rng, 20000, 1e-4, TAU_H_CUT, tau, equal)
    f, k = _dlvo(s, ai, aj, tau)
    ld = np.longdouble
    th = ld(tau) * s.astype(ld) * (ai + aj).astype(ld) / (2 * ai.astype(ld) * aj.astype(ld))
    em = np.expm1(th)
    f_x = ld(F0) * ld(tau) / em
    k_x = f_x * ld(tau) / (2 * ai.astype(ld) * aj.astype(ld) / (ai + aj).astype(ld)) \
        * (1 + 1 / em)
    # relative error within 8 (1 + tau h) u: tau h is the condition number of
    # exp(-tau h) and carries the rounding of tau h itself
    bound = 8 * (1 + np.asarray(th, float)) * 2.0 ** -53
    assert np.all(np.abs(np.asarray(f / f_x - 1, float)) < bound)
    assert np.all(np.abs(np.asarray(k / k_x - 1, float)) < bound)
    # the reference's 1 - exp(-tau h) is itself inexact below tau h ~ 0.05
    ok = np.asarray(th, float) > 0.05
    fr, kr = dlvo_reference(s[ok], ae[ok], F0, tau)
    np.testing.assert_allclose(f[ok], fr, rtol=1e-13, atol=0)
    np.testing.assert_allclose(k[ok], kr, rtol=1e-13, atol=0)


def test_dlvo_cut_drops_less_than_rounding_of_the_force_scale():
    """Beyond tau h = 40 nothing is added; what is dropped is below 4.25e-18 F0 tau,
    under 1/26 of the rounding unit 2^-53 of F0 tau."""
    tau = 1000.0
    s = np.array([0.0399, 0.04001, 0.5]) * 1.0
    f, k = _dlvo(s, np.ones(3), np.ones(3), tau)
    assert f[0] > 0 and k[0] > 0
    assert f[1] == 0 and k[1] == 0 and f[2] == 0
    dropped, _ = dlvo_reference(TAU_H_CUT / tau, 1.0, F0, tau)
    assert dropped < 4.25e-18 * F0 * tau < 2.0 ** -53 * F0 * tau / 26


@pytest.mark.parametrize("equal", [True, False])
def test_ball_melrose_kernel_against_its_reference(equal):
    rng = np.random.default_rng(3)
    n = 20000
    ai = np.ones(n) if equal else rng.uniform(0.5, 2.0, n)
    aj = np.ones(n) if equal else rng.uniform(0.5, 2.0, n)
    ae = 2 * ai * aj / (ai + aj)
    # up to s = 0.9 a_e: nearer a_e the logarithm's own condition number 1/ln(a_e/s)
    # exceeds 10 and both sides round differently
    s = np.exp(rng.uniform(np.log(1e-4), np.log(0.9), n)) * ae
    out = [np.zeros(n) for _ in range(4)]
    ball_melrose_kernel(s, ai, aj, n, 8.46, 3.0, 1e-3, *out, 4.0)
    ref = ball_melrose_reference(s, ai, aj, 8.46, 3.0, 1e-3, 4.0)
    for got, want in zip(out, ref, strict=True):
        on = want != 0
        assert on.sum() > n // 2
        np.testing.assert_allclose(got[on], want[on], rtol=1e-13, atol=0)

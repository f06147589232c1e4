"""The near-field laws against exact two-sphere and sphere-wall results.

Independent references: Brenner's (1961) bispherical series for two equal spheres
approaching each other (a free-slip symmetry plane) and for a sphere approaching a
wall; Stimson & Jeffery's (1926) series for two spheres translating together along
their line of centres; Jeffery's (1915) series for a sphere spinning about the
normal of a no-slip plane (= two equal counter-twisting spheres). Each is summed here
from its textbook formula and compared with the Jeffrey-Onishi functions of
:mod:`lubdyn.interactions.two_sphere`, which the near-field law is built from.
"""

import math

import numpy as np
import pytest

import lubdyn
from lubdyn.errors import SceneError
from lubdyn.interactions import two_sphere as ts
from lubdyn.interactions.lubrication import BallMelroseLubrication
from lubdyn.interactions.near_field import (
    NearFieldLubrication,
    constants_grid,
    near_field_kernel,
    near_field_reference,
    projected,
)
from lubdyn.interactions.near_field_wall import (
    BRENNER_K_NORMAL,
    GCB_K_TANGENTIAL,
    NearFieldWallLubrication,
    near_field_wall_kernel,
    near_field_wall_reference,
)
from lubdyn.testing.contracts import run_all_contracts

ZETA3 = 1.2020569031595942


def _bispherical(alpha, kind):
    n = np.arange(1, int(300 / alpha) + 2, dtype=float)
    n = n[(2 * n + 1) * alpha < 600]
    a = alpha
    pre = n * (n + 1) / ((2 * n - 1) * (2 * n + 3))
    if kind == "wall":  # Brenner 1961, rigid plane
        br = (2 * np.sinh((2 * n + 1) * a) + (2 * n + 1) * np.sinh(2 * a)) / (
            4 * np.sinh((n + 0.5) * a) ** 2 - (2 * n + 1) ** 2 * np.sinh(a) ** 2) - 1
    elif kind == "free":  # Brenner 1961, free surface = two spheres approaching
        br = (4 * np.cosh((n + 0.5) * a) ** 2 + (2 * n + 1) ** 2 * np.sinh(a) ** 2) / (
            2 * np.sinh((2 * n + 1) * a) - (2 * n + 1) * np.sinh(2 * a)) - 1
    else:  # Stimson & Jeffery 1926, two spheres moving together
        br = 1 - (4 * np.sinh((n + 0.5) * a) ** 2 - (2 * n + 1) ** 2 * np.sinh(a) ** 2) / (
            2 * np.sinh((2 * n + 1) * a) + (2 * n + 1) * np.sinh(2 * a))
    return 4 / 3 * np.sinh(a) * np.sum(pre * br)


def _jeffery_twist(alpha, sign):
    """Torque / (8 pi eta a^3 W) on a sphere spinning about the normal of a no-slip
    (sign +1) or free-slip (sign -1) plane, cosh(alpha) = centre distance / a."""
    k = np.arange(0, min(4000, int(600 / alpha)), dtype=float)
    return float(np.sum(sign ** k * (np.sinh(alpha) / np.sinh((k + 1) * alpha)) ** 3))


@pytest.mark.parametrize("xi", [1e-3, 1e-2, 0.1, 0.5, 1.0])
def test_squeeze_functions_match_brenner_and_stimson_jeffery(xi):
    alpha = math.acosh(1 + xi / 2)
    x11, x12 = ts.exact("XA11", xi, 1.0), ts.exact("XA12", xi, 1.0)
    # approach: the difference is large; 1e-6 relative
    assert x11 - x12 == pytest.approx(_bispherical(alpha, "free"), rel=1e-6)
    # rigid doublet: O(1) left after the singular parts cancel; the multipole
    # truncation (100 orders) leaves 3e-4 absolute at contact
    assert x11 + x12 == pytest.approx(_bispherical(alpha, "sj"), abs=3e-4)


def test_constants_match_jeffrey_onishi_tables():
    # J&O 1984 tables for equal spheres (4 figures)
    want = {"XA11": 0.9954, "YA11": 0.9983, "YC11": 0.7028, "YB11": 0.2390}
    for name, value in want.items():
        assert ts.constant(name, 1.0) == pytest.approx(value, abs=1.5e-4)
    # twist at contact: 7 zeta(3)/8 and -zeta(3)/8
    assert ts.constant("XC11", 1.0) == pytest.approx(7 * ZETA3 / 8, rel=1e-9)
    assert ts.constant("XC12", 1.0) == pytest.approx(-ZETA3 / 8, rel=1e-12)


@pytest.mark.parametrize("lam", [0.25, 0.5, 2.0])
def test_cross_functions_are_reciprocal(lam):
    """A12 = A21 dimensionally: F12(lam) = lam^k F12(1/lam) (k = 1, 1, 3)."""
    xi = np.array([1e-3, 0.1, 1.0])
    for name, k in (("XA12", 1), ("YA12", 1), ("YC12", 3)):
        assert np.allclose(ts.exact(name, xi, lam), lam**k * ts.exact(name, xi, 1 / lam),
                           rtol=1e-10)


@pytest.mark.parametrize("xi", [1e-3, 1e-2, 0.05])
def test_twist_against_jeffery_series(xi):
    """Near-field twist = 4 pi eta a^3 (zeta(3) - xi L / 4) + O(xi): the exact twist of
    counter-rotating equal spheres is a sphere spinning at a no-slip plane."""
    law = NearFieldLubrication(1.0)
    tw = law.coefficients(xi)[3][0]
    exact = 4 * math.pi * _jeffery_twist(math.acosh(1 + xi / 2), +1)
    assert tw == pytest.approx(exact, rel=2 * xi)
    # the co-rotating (free-slip) series is the rigid doublet's X11 + X12
    co = _jeffery_twist(math.acosh(1 + xi / 2), -1)
    assert ts.near_field("XC11", xi, 1.0) + ts.near_field("XC12", xi, 1.0) == pytest.approx(
        co, rel=2 * xi)
    # Ball-Melrose has no O(1) twist: it is xi L / (4 zeta(3)) of the exact
    bm = BallMelroseLubrication(1.0).coefficients(xi)[3]
    assert bm < 0.05 * exact


@pytest.mark.parametrize("xi", [1e-4, 1e-3, 1e-2])
def test_near_field_law_matches_exact_to_its_asymptotic_order(xi):
    law = NearFieldLubrication(1.0, regularisation=1e-6)
    got = np.array([c[0] for c in law.coefficients(xi)])
    ex = projected(lambda n, lam: ts.exact(n, xi, lam) if not n.startswith("XC")
                   else ts.near_field(n, xi, lam), xi, 1.0, 1.0)
    L = math.log(1 / xi)
    # the neglected terms are O(xi) (O(xi^2 L) for squeeze relative to 1/xi);
    # plus 2e-4 from the multipole truncation of the constants
    for k in range(3):
        assert got[k] == pytest.approx(ex[k], rel=2 * xi + 1e-4)
    assert got[1] > 1.08 * math.pi * L  # Ball-Melrose's pi eta a L is >= 8 % low here


def test_pump_correction_is_the_exact_singular_term():
    """The exact pump's ln(1/xi) coefficient is 3/5 pi eta a^3: four times the
    printed 3/20; the corrected built-in law carries it, the paper's form a quarter."""
    xi1, xi2 = 1e-6, 1e-5

    def exact_pump(xi):
        return projected(lambda n, lam: ts.near_field(n, xi, lam), xi, 1.0, 1.0)[2]

    slope = (exact_pump(xi1) - exact_pump(xi2)) / math.log(xi2 / xi1)
    # the x L terms shift a finite-difference slope by 4e-5
    assert slope / math.pi == pytest.approx(0.6, rel=1e-4)
    corrected = BallMelroseLubrication(1.0, regularisation=1e-7)
    paper = BallMelroseLubrication(1.0, regularisation=1e-7, pump_form="paper")
    bm = [(corrected.coefficients(x)[2], paper.coefficients(x)[2]) for x in (xi1, xi2)]
    c_slope = (bm[0][0] - bm[1][0]) / math.log(xi2 / xi1)
    p_slope = (bm[0][1] - bm[1][1]) / math.log(xi2 / xi1)
    assert c_slope == pytest.approx(slope, rel=1e-4)
    assert p_slope == pytest.approx(slope / 4, rel=1e-4)
    with pytest.raises(SceneError):
        BallMelroseLubrication(1.0, pump_form="printed").check("interactions[0]")


def test_unequal_spheres_keep_the_exact_leading_squeeze():
    # s * squeeze -> 6 pi eta (a_i a_j/(a_i + a_j))^2
    for ai, aj in ((1.0, 0.5), (2.0, 0.7)):
        s = 1e-6
        sq = NearFieldLubrication(1.0, regularisation=1e-9).coefficients(s, ai, aj)[0][0]
        assert s * sq == pytest.approx(6 * math.pi * (ai * aj / (ai + aj)) ** 2, rel=1e-4)


def test_kernel_matches_reference():
    rng = np.random.default_rng(3)
    n = 40
    ai = rng.uniform(0.5, 2.0, n)
    aj = rng.uniform(0.5, 2.0, n)
    ae = 2 * ai * aj / (ai + aj)
    s = ae * 10 ** rng.uniform(-4, 0.0, n)
    s[-3:] = 1.2 * ae[-3:]  # beyond s = a_e: no resistance
    out = [np.zeros(n) for _ in range(4)]
    x0, dx, tab = constants_grid()
    near_field_kernel(s, ai, aj, n, 2.5, 3.0, 1e-3, tab, x0, dx, *out)
    ref = near_field_reference(s, ai, aj, 2.5, 3.0, 1e-3)
    for got, want in zip(out, ref[:4], strict=True):
        # the kernel interpolates the O(1) constants in ln(size ratio)
        assert np.allclose(got, want, rtol=1e-5, atol=1e-9)
    assert np.all(out[0][ref[0] > 0] > 0) and np.any(ref[0] == 0)


@pytest.mark.parametrize("beta", [1.0, 0.5, 0.2])
def test_coefficients_positive_over_the_reach(beta):
    law = NearFieldLubrication(1.0)
    ae = 2 * beta / (1 + beta)
    gaps = ae * np.geomspace(1e-3, 0.999, 60)
    for c in law.coefficients(gaps, 1.0, beta):
        assert np.all(c > 0)


@pytest.mark.parametrize("h", [1e-3, 1e-2, 0.05])
def test_wall_normal_against_brenner_series(h):
    law = NearFieldWallLubrication(1.0, regularisation=1e-6)
    kn = law.coefficients(h)[0]
    exact = 6 * math.pi * _bispherical(math.acosh(1 + h), "wall")
    # Cox-Brenner: the next term is O(h ln h) relative to the O(1) constant
    bound = 3 * h * math.log(1 / h) + 1e-6
    assert kn / (6 * math.pi) - exact / (6 * math.pi) == pytest.approx(0.0, abs=bound)


def test_wall_kernel_matches_reference_and_adds_the_tangential_constant():
    h = np.array([1e-4, 1e-3, 0.3, 0.99, 1.2])
    a = np.ones_like(h)
    kn, kt = np.zeros_like(h), np.zeros_like(h)
    near_field_wall_kernel(h, a, len(h), 2.0, 1.0, 1e-3, BRENNER_K_NORMAL, GCB_K_TANGENTIAL,
                           kn, kt)
    rn, rt = near_field_wall_reference(h, a, 2.0, 1.0, 1e-3)
    assert np.allclose(kn, rn, rtol=1e-13) and np.allclose(kt, rt, rtol=1e-13)
    assert kn[-1] == 0 and kt[-1] == 0
    # GCB: kt = 6 pi eta a (8/15 ln(a/h) + 0.9588); the paper's law drops 0.9588
    assert kt[1] == pytest.approx(6 * math.pi * 2.0 * (8 / 15 * math.log(1e3) + 0.9588))


@pytest.mark.parametrize("name, params", [
    ("lubrication_near_field", {"viscosity": 8.46}),
    ("lubrication_near_field", {"viscosity": 1.0, "cutoff": 2.5}),
    ("wall_lubrication_near_field", {"viscosity": 8.46}),
    ("lubrication", {"viscosity": 8.46, "pump_form": "paper"}),
])
def test_registered_and_pass_the_contracts(name, params):
    law = lubdyn.interactions.get(name)(**params)
    law.check("interactions[0]")
    done = run_all_contracts(law, radii=[(1.0, 1.0), (1.0, 0.5)] if "wall" not in name else None)
    assert len(done) >= 2


def test_checks_refuse_bad_parameters():
    with pytest.raises(SceneError):
        NearFieldLubrication(1.0, cutoff=3.5).check("interactions[0]")
    with pytest.raises(SceneError):
        NearFieldWallLubrication(1.0, gap_cutoff=1.5).check("interactions[0]")

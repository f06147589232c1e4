"""The constants of the near-field laws against published, independently computed numbers.

* Pair: Townsend's near-field tables (the data file of his Stokesian Dynamics code,
  github.com/Pecnut/stokesian-dynamics, ``find_resistance_scalars/
  scalars_general_resistance_text_nearfield_mathematica_text.txt``, generated from
  the corrected Jeffrey-Onishi forms of arXiv:1802.08226 in Mathematica). His
  normalisation differs from Jeffrey & Onishi's for Y^B (6 pi mu a^2 instead of
  4 pi mu a^2) and for X^C, Y^C (6 pi mu a^3 instead of 8 pi mu a^3).
* Wall, normal: Brenner's (1961) exact bispherical series, summed here and
  extrapolated to contact.
* Wall, tangential and coupling: O'Neill's (1964) exact bispherical values as
  tabulated by Goldman, Cox & Brenner (1967, Part I, Tables 1 and 2).
"""

import math

import numpy as np
import pytest

from lubdyn.interactions import two_sphere as ts
from lubdyn.interactions.near_field_wall import (
    BRENNER_K_NORMAL,
    GCB_COUPLING,
    GCB_K_TANGENTIAL,
    NearFieldWallLubrication,
)

# (s' = 2 + xi, lambda, "11"/"12") -> X^A, Y^A, Y^B, X^C, Y^C in Townsend's normalisation
TOWNSEND = {
    (2.001, 1.0, "11"): (252.54984913291267, 2.1496096594972482, -0.9925884765344485,
                         1.401248427806363, 2.780911908511952),
    (2.001, 1.0, "12"): (-251.9045834581164, -1.4249445591538268, 1.1507864049966854,
                         -0.19919152464676876, 0.4244694379992831),
    (2.0001, 1.0, "11"): (2503.0677704149275, 2.533373841662552, -1.3758537652629372,
                          1.4022462146799932, 3.3934339285184985),
    (2.0001, 1.0, "12"): (-2502.422504740131, -1.8087087413191307, 1.5340516937251742,
                          -0.20018931152039912, 0.5774802085760841),
    (2.001, 0.1, "11"): (16.243843305624907, 1.2806767840068374, -0.28535989298416004,
                         1.3342656375274828, 1.6266271599854258),
    (2.001, 0.1, "12"): (-15.247376892381046, -0.2977008500224371, 0.3012755308280394,
                         -0.0011832315987384675, 0.004795310707008203),
}
#: Townsend's value / Jeffrey-Onishi's value for each family
SCALE = {"XA": 1.0, "YA": 1.0, "YB": 2 / 3, "XC": 4 / 3, "YC": 4 / 3}


@pytest.mark.parametrize("key", sorted(TOWNSEND))
def test_pair_forms_match_townsends_tables(key):
    """Singular terms and O(1) constants together, at xi = 1e-3 and 1e-4: the
    difference is the multipole truncation of the constants (stated as 1e-4)."""
    s, lam, which = key
    for value, family in zip(TOWNSEND[key], SCALE, strict=True):
        ours = float(ts.near_field(family + which, s - 2.0, lam))
        assert value / SCALE[family] == pytest.approx(ours, abs=1e-4), family + which


def test_equal_sphere_constants_to_four_figures():
    """The equal-sphere constants quoted in docs/near_field.md (Jeffrey & Onishi's four
    figures), each against Townsend's table with its singular part removed."""
    xi, lg = 1e-3, math.log(1e3)
    t11, t12 = TOWNSEND[(2.001, 1.0, "11")], TOWNSEND[(2.001, 1.0, "12")]
    rows = {"XA11": (t11[0], "xa", 1.0), "YA11": (t11[1], "ya", 1.0),
            "YB11": (t11[2] * 1.5, "yb", 1.0), "YC11": (t11[4] * 0.75, "yc11", 1.0),
            "XA12": (t12[0], "xa", -1.0), "YA12": (t12[1], "ya", -1.0),
            "YC12": (t12[4] * 0.75, "yc12", 1.0)}
    quoted = {"XA11": 0.9954, "YA11": 0.9983, "YB11": 0.2390, "YC11": 0.7028,
              "XA12": -0.3502, "YA12": -0.2737, "YC12": -0.0275}
    for name, (value, gname, sign) in rows.items():
        g1, g2, g3 = ts.g_coefficients(gname, 1.0)
        const = value - sign * (g1 / xi + g2 * lg + g3 * xi * lg)
        assert const == pytest.approx(quoted[name], abs=1e-4), name
        assert ts.constant(name, 1.0) == pytest.approx(quoted[name], abs=1.2e-4), name


def _brenner_series(eps):
    """F / (6 pi eta a U) of a sphere approaching a rigid plane at gap eps a (Brenner 1961)."""
    alpha = math.acosh(1 + eps)
    n = np.arange(1, int(800 / alpha) + 2, dtype=float)
    n = n[(2 * n + 1) * alpha < 700]
    br = (2 * np.sinh((2 * n + 1) * alpha) + (2 * n + 1) * np.sinh(2 * alpha)) / (
        4 * np.sinh((n + 0.5) * alpha) ** 2 - (2 * n + 1) ** 2 * np.sinh(alpha) ** 2) - 1
    return 4 / 3 * np.sinh(alpha) * np.sum(n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * br)


def test_wall_normal_constant_is_the_limit_of_brenners_series():
    """f - 1/eps - L/5 = K_N + c1 eps L + c2 eps: the fit gives K_N = 0.97128 and
    c1 = 1/21 (Cox & Brenner's next term). The paper's 0.971264 is 1.6e-5 off."""
    eps = np.geomspace(1e-5, 3e-3, 16)
    lg = np.log(1 / eps)
    y = np.array([_brenner_series(e) for e in eps]) - 1 / eps - lg / 5
    fit = np.linalg.lstsq(np.stack([np.ones_like(eps), eps * lg, eps], 1), y, rcond=None)[0]
    assert fit[1] == pytest.approx(1 / 21, rel=0.02)
    assert BRENNER_K_NORMAL == pytest.approx(fit[0], abs=3e-6)


# O'Neill (1964), via Goldman, Cox & Brenner (1967) Tables 1-2: centre height / a,
# F/(6 pi eta a U), T/(8 pi eta a^2 U) for translation; F/(6 pi eta a^2 W),
# T/(8 pi eta a^3 W) for rotation (magnitudes)
ONEILL = {1.003202: (4.0223, 0.38494, 0.51326, 2.6793),
          1.005004: (3.7863, 0.34187, 0.45582, 2.5056)}


def test_near_field_wall_law_against_oneills_exact_tangential_force():
    """The law's tangential resistance against the exact values: at h = 0.003202 a
    to 1e-5 relative; at 0.005004 a the O(h) terms the law neglects (2e-3 absolute
    in F / 6 pi eta a U, 6e-4 relative) show."""
    law = NearFieldWallLubrication(1.0, regularisation=1e-6)
    for height, rel in ((1.003202, 2e-5), (1.005004, 1e-3)):
        kt = float(law.coefficients(height - 1.0)[1])
        assert kt / (6 * math.pi) == pytest.approx(ONEILL[height][0], rel=rel)


def test_goldman_cox_brenner_constants_to_their_printed_figures():
    """At the smallest tabulated gap the exact values minus the singular terms give
    the printed constants to their last figure (the O(h) terms are below 1e-4)."""
    lg = math.log(1 / 0.003202)
    f_t, t_t, f_r, t_r = ONEILL[1.003202]
    assert f_t - 8 / 15 * lg == pytest.approx(GCB_K_TANGENTIAL, abs=1e-4)
    got = (t_t - 0.1 * lg, f_r - 2 / 15 * lg, t_r - 0.4 * lg)
    for (_, c_0), value in zip(GCB_COUPLING.values(), got, strict=True):
        assert value == pytest.approx(c_0, abs=1e-4)

"""Two-sphere Stokes resistance functions (Jeffrey & Onishi 1984, Jeffrey 1992).

Dimensionless scalar resistance functions of two rigid spheres of radii ``a1`` and
``a2 = lam a1`` at scaled surface gap ``xi = 2 s / (a1 + a2)`` in the normalisation
where every "11" and "12" function of a family is scaled by the same one-sphere
factor: ``6 pi mu a1`` (X^A, Y^A), ``4 pi mu a1^2`` (Y^B), ``8 pi mu a1^3``
(X^C, Y^C). Their near-contact forms are

    F(xi) = G1/xi + G2 ln(1/xi) + A(lam) + G3 xi ln(1/xi) + O(xi)

with analytic ``G_k(lam)`` and constants ``A(lam)`` that follow from the twin
multipole coefficients of Jeffrey & Onishi's recurrences (their Sects. 3-7, in the
corrected form of Townsend, arXiv:1802.08226). This module computes

* the recurrences once (they do not depend on ``lam``), the far-field coefficients
  ``c_m(lam)`` of ``F = sum_m c_m t^m``, ``t = 2 / (2 + xi)``;
* the uniformly valid ("exact") functions: the singular parts written as closed
  functions of ``t`` (``1/(1-t^2)``, ``-ln(1-t^2)``, ...) plus the rapidly
  convergent remainder of the multipole series; with ``M = 100`` terms this is
  exact to about 1e-4 relative at every gap (the truncation error is largest at
  contact and is the precision quoted in the tests);
* the near-field constants ``A(lam)`` (the limit of the same representation).

X^C (twisting about the line of centres) has no singular term; its near-contact
form is the closed form ``lam^3/(1+lam)^3 zeta(3, lam/(1+lam)) - lam^2 xi ln(1/xi)
/ (4 (1+lam))`` for X^C_11 and ``-lam^3/(1+lam)^3 zeta(3) + ...`` for X^C_12.

Sources and checks of the numbers (table in docs/near_field.md): the singular
coefficients ``G_k`` are Jeffrey & Onishi's (1984) and Jeffrey's (1992) as corrected
by Townsend (arXiv:1802.08226); the near-contact forms, constants included, agree
with Townsend's tabulated values (the data file of his Stokesian Dynamics code) to
1e-13 for X^A, Y^A and within 7e-5 for Y^B, Y^C at size ratios 1 and 0.1, and the
equal-sphere constants with the four-figure values quoted from J&O (0.9954, -0.3502,
0.9983, -0.2737, 0.2390, 0.7028): ``tests/test_near_field_constants.py``.

Plain NumPy / numba, no units; used to build the near-field law's tables and by the
tests and the documentation scripts as the exact reference.
"""

from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np

ORDER = 100  #: number of multipole orders kept (as in Townsend's tables)


@nb.njit(cache=True)
def _binomials(nmax):
    c = np.zeros((nmax + 1, nmax + 1))
    for n in range(nmax + 1):
        c[n, 0] = 1.0
        for k in range(1, n + 1):
            c[n, k] = c[n - 1, k - 1] + (c[n - 1, k] if k <= n - 1 else 0.0)
    return c


@nb.njit(cache=True)
def _get(a, n, p, q):
    if p < 0 or q < 0 or n < 1 or n >= a.shape[0] or p >= a.shape[1] or q >= a.shape[2]:
        return 0.0
    return a[n, p, q]


@nb.njit(cache=True)
def _recur_xa(m):
    """P, V of the axisymmetric translation problem (J&O Sect. 3)."""
    size = m + 2
    P = np.zeros((size, m + 1, m + 1))
    V = np.zeros((size, m + 1, m + 1))
    C = _binomials(2 * size + 2)
    P[1, 0, 0] = 1.0
    V[1, 0, 0] = 1.0
    for tot in range(1, m + 1):
        for n in range(1, m + 2 - tot + 1):
            if n >= size:
                continue
            for q in range(0, tot + 1):
                p = tot - q
                acc = 0.0
                for s in range(1, q + 1):
                    b = C[n + s, n]
                    acc += b * (n * (2 * n + 1) * (2 * n * s - n - s + 2)
                                / (2.0 * (n + 1) * (2 * s - 1) * (n + s))
                                * _get(P, s, q - s, p - n + 1)
                                - n * (2 * n - 1) / (2.0 * (n + 1)) * _get(P, s, q - s, p - n - 1)
                                - n * (4 * n * n - 1) / (2.0 * (n + 1) * (2 * s + 1))
                                * _get(V, s, q - s - 2, p - n + 1))
                P[n, p, q] = acc
            for q in range(0, tot + 1):
                p = tot - q
                acc = 0.0
                for s in range(1, q + 1):
                    acc += C[n + s, n] * _get(P, s, q - s, p - n - 1)
                V[n, p, q] = P[n, p, q] - 2.0 * n / ((n + 1) * (2 * n + 3)) * acc
    return P


@nb.njit(cache=True)
def _recur_y(m, rotation):
    """P, V, Q of the asymmetric problems (J&O Sects. 4-5 translation, 7 rotation)."""
    size = m + 2
    P = np.zeros((size, m + 1, m + 1))
    V = np.zeros((size, m + 1, m + 1))
    Q = np.zeros((size, m + 1, m + 1))
    C = _binomials(2 * size + 2)
    if rotation:
        Q[1, 0, 0] = 1.0
    else:
        P[1, 0, 0] = 1.0
        V[1, 0, 0] = 1.0
    for tot in range(1, m + 1):
        for n in range(1, m + 2 - tot + 1):
            if n >= size:
                continue
            for q in range(0, tot + 1):
                p = tot - q
                accp = 0.0
                accq = 0.0
                for s in range(1, q + 1):
                    b = C[n + s, n + 1]
                    accp += b * ((2 * n + 1) / (2.0 * (n + 1))
                                 * (3.0 * (n + s) - (n * s + 1.0) * (2 * n * s - s - n + 2))
                                 / (s * (n + s) * (2 * s - 1.0)) * _get(P, s, q - s, p - n + 1)
                                 + n * (2 * n - 1) / (2.0 * (n + 1)) * _get(P, s, q - s, p - n - 1)
                                 + n * (4 * n * n - 1) / (2.0 * (n + 1) * (2 * s + 1))
                                 * _get(V, s, q - s - 2, p - n + 1)
                                 - 2.0 * (4 * n * n - 1) / (3.0 * (n + 1))
                                 * _get(Q, s, q - s - 1, p - n + 1))
                    accq += b * (s / (n + 1.0) * _get(Q, s, q - s - 1, p - n)
                                 - 3.0 / (2.0 * n * s * (n + 1)) * _get(P, s, q - s, p - n))
                P[n, p, q] = accp
                Q[n, p, q] = accq
            for q in range(0, tot + 1):
                p = tot - q
                acc = 0.0
                for s in range(1, q + 1):
                    acc += C[n + s, n + 1] * _get(P, s, q - s, p - n - 1)
                V[n, p, q] = P[n, p, q] + 2.0 * n / ((n + 1) * (2 * n + 3)) * acc
    return P, Q


@functools.cache
def _tables(m: int = ORDER):
    """The lam-independent coefficients P(1, k-q, q) (and Q) per family, as (k, q) arrays."""
    pxa = _recur_xa(m)
    pya, qya = _recur_y(m, False)
    _, qyc = _recur_y(m, True)
    out = {}
    for name, arr in (("xa", pxa), ("ya", pya), ("yb", qya), ("yc", qyc)):
        t = np.zeros((m + 1, m + 1))
        for k in range(m + 1):
            for q in range(k + 1):
                t[k, q] = arr[1, k - q, q]
        out[name] = t
    return out


def far_coefficients(family: str, lam: float, m: int = ORDER) -> np.ndarray:
    """``c_k(lam)``, k = 0..m: the series ``sum_k c_k t^k`` of the family's functions.

    Even k belong to X^A_11, Y^A_11, Y^B_12, Y^C_11; odd k to X^A_12, Y^A_12, Y^B_11,
    Y^C_12 (signs and scaling in :func:`function`)."""
    t = _tables(m)[family]
    x = lam / (1 + lam)
    y = 1 / (1 + lam)
    k = np.arange(m + 1)[:, None]
    q = np.arange(m + 1)[None, :]
    with np.errstate(invalid="ignore"):
        w = np.where(q <= k, x ** q * y ** np.maximum(k - q, 0), 0.0)
    c = (t * w).sum(axis=1)
    if family == "yb":
        c = 2 * c
    if family == "yc":
        c = c * np.where(np.arange(m + 1) % 2 == 1, lam, 1.0)
    return c


def g_coefficients(name: str, lam: float) -> tuple[float, float, float]:
    """(G1, G2, G3) of ``G1/xi + G2 ln(1/xi) + A + G3 xi ln(1/xi)`` for a "11" function
    (the "12" function of the family has the same G up to its sign, and for Y^C its own)."""
    l1 = 1 + lam
    if name == "xa":
        return (2 * lam**2 / l1**3, lam * (1 + 7 * lam + lam**2) / (5 * l1**3),
                (1 + 18 * lam - 29 * lam**2 + 18 * lam**3 + lam**4) / (42 * l1**3))
    if name == "ya":
        return (0.0, 4 * lam * (2 + lam + 2 * lam**2) / (15 * l1**3),
                2 * (16 - 45 * lam + 58 * lam**2 - 45 * lam**3 + 16 * lam**4) / (375 * l1**3))
    if name == "yb":
        return (0.0, -lam * (4 + lam) / (5 * l1**2),
                -(32 - 33 * lam + 83 * lam**2 + 43 * lam**3) / (250 * l1**2))
    if name == "yc11":
        return (0.0, 2 * lam / (5 * l1), (8 + 6 * lam + 33 * lam**2) / (125 * l1))
    if name == "yc12":
        return (0.0, lam**2 / (10 * l1), lam * (43 - 24 * lam + 43 * lam**2) / (500 * l1))
    raise KeyError(name)


# name -> (family, parity of the series, g-name, sign of the function relative to the series)
FUNCTIONS = {
    "XA11": ("xa", 0, "xa", 1.0), "XA12": ("xa", 1, "xa", -1.0),
    "YA11": ("ya", 0, "ya", 1.0), "YA12": ("ya", 1, "ya", -1.0),
    "YB11": ("yb", 1, "yb", 1.0), "YB12": ("yb", 0, "yb", -1.0),
    "YC11": ("yc", 0, "yc11", 1.0), "YC12": ("yc", 1, "yc12", 1.0),
}


def _basis_coefficients(parity: int, m: int):
    """Series coefficients in t of the three singular basis functions."""
    k = np.arange(m + 1, dtype=float)
    on = (np.arange(m + 1) % 2) == parity
    e1 = on.astype(float)
    with np.errstate(divide="ignore"):
        e2 = np.where(on & (k > 0), 2.0 / np.maximum(k, 1), 0.0)
    e2_prev = np.zeros(m + 1)
    e2_prev[2:] = e2[:-2]
    e3 = np.where(on, e2 - e2_prev, 0.0)
    return e1, e2, e3


def _remainder(name: str, lam: float, m: int):
    fam, parity, gname, sign = FUNCTIONS[name]
    c = far_coefficients(fam, lam, m)
    c = np.where((np.arange(m + 1) % 2) == parity, c, 0.0)
    g1, g2, g3 = g_coefficients(gname, lam)
    e1, e2, e3 = _basis_coefficients(parity, m)
    return sign, parity, (g1, g2, g3), c - g1 * e1 - g2 * e2 - g3 * e3


def constant(name: str, lam: float, m: int = ORDER) -> float:
    """The O(1) term A(lam) of ``name`` (sign included: the function itself is
    ``sign (G1/xi + G2 L + G3 xi L) + constant``)."""
    if name == "XC11":
        return lam**3 / (1 + lam) ** 3 * hurwitz_zeta3(lam / (1 + lam))
    if name == "XC12":
        return -lam**3 / (1 + lam) ** 3 * 1.2020569031595942
    sign, parity, (g1, g2, g3), rem = _remainder(name, lam, m)
    base = 0.75 * g1 if parity == 0 else 0.25 * g1 + g2 * math.log(4.0)
    return sign * (base + rem.sum())


def exact(name: str, xi, lam: float, m: int = ORDER) -> np.ndarray:
    """The uniformly valid value of ``name`` at scaled gaps ``xi`` (> 0)."""
    xi = np.asarray(xi, float)
    sign, parity, (g1, g2, g3), rem = _remainder(name, lam, m)
    t = 2.0 / (2.0 + xi)
    one = xi * (4 + xi) / (2 + xi) ** 2  # 1 - t^2, without cancellation
    if parity == 0:
        s1 = 1 / one
        s2 = -np.log(one)
    else:
        s1 = t / one
        s2 = np.log((4 + xi) / xi)
    s3 = one * s2
    powers = t[..., None] ** np.arange(len(rem))
    return sign * (g1 * s1 + g2 * s2 + g3 * s3 + powers @ rem)


def near_field(name: str, xi, lam: float, m: int = ORDER) -> np.ndarray:
    """The near-contact form ``sign (G1/xi + G2 L + G3 xi L) + A`` of ``name``."""
    xi = np.asarray(xi, float)
    lg = np.log(1 / xi)
    if name in ("XC11", "XC12"):
        s = -1.0 if name == "XC11" else 1.0
        return constant(name, lam) + s * lam**2 / (4 * (1 + lam)) * xi * lg
    fam, parity, gname, sign = FUNCTIONS[name]
    g1, g2, g3 = g_coefficients(gname, lam)
    return sign * (g1 / xi + g2 * lg + g3 * xi * lg) + constant(name, lam, m)


def constants_table(lams, m: int = ORDER) -> dict[str, np.ndarray]:
    """:func:`constant` of every function at an array of size ratios (vectorised)."""
    lams = np.asarray(lams, float)
    tabs = _tables(m)
    k = np.arange(m + 1)
    x = (lams / (1 + lams))[:, None, None]
    y = (1 / (1 + lams))[:, None, None]
    kk, qq = k[:, None], k[None, :]
    w = np.where(qq <= kk, x ** qq * y ** np.maximum(kk - qq, 0), 0.0)  # (nl, k, q)
    out = {}
    for name, (fam, parity, gname, sign) in FUNCTIONS.items():
        c = np.einsum("kq,lkq->lk", tabs[fam], w)
        if fam == "yb":
            c = 2 * c
        if fam == "yc":
            c = c * np.where(k % 2 == 1, lams[:, None], 1.0)
        c = np.where((k % 2) == parity, c, 0.0)
        g1, g2, g3 = (np.broadcast_to(np.asarray(v, float), lams.shape)[:, None]
                      for v in g_coefficients(gname, lams))
        e1, e2, e3 = _basis_coefficients(parity, m)
        rem = (c - g1 * e1 - g2 * e2 - g3 * e3).sum(axis=1)
        g1, g2 = g1[:, 0], g2[:, 0]
        base = 0.75 * g1 if parity == 0 else 0.25 * g1 + g2 * math.log(4.0)
        out[name] = sign * (base + rem)
    out["XC11"] = np.array([constant("XC11", v) for v in lams])
    out["XC12"] = constant("XC12", 1.0) * lams**3 / (1 + lams) ** 3 * 8.0
    return out


def hurwitz_zeta3(x: float, terms: int = 20000) -> float:
    """zeta(3, x) = sum_k 1/(k + x)^3 with an Euler-Maclaurin tail."""
    k = np.arange(terms, dtype=float)
    n = terms + x
    return float(np.sum(1.0 / (k + x) ** 3) + 1 / (2 * n**2) + 1 / (2 * n**3) + 1 / (4 * n**4))

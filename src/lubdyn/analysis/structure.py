"""Microstructure of a configuration: the radial distribution function and the
Steinhardt bond-orientational order parameter Q6.

Both work on one snapshot ``(positions, box)``. Distances use the minimum image
in x and y, and in z too when ``box.periodic_z`` (with the Lees-Edwards offset of
the image above, ``le_offset``, for sheared periodic boxes). In a walled box z is
not periodic: :func:`radial_distribution` then takes its reference particles from
a central slab far enough from the walls that every shell it counts lies inside
the box, and :func:`q6_global` can be restricted to bonds in a slab.

Global bond order (Steinhardt, Nelson and Ronchetti, Phys. Rev. B 28, 784, 1983):
with ``Y_lm`` the spherical harmonics of the bond directions ``r_ij / |r_ij|`` and
the average taken over all bonds (pairs closer than the cut-off)::

    Q_l = sqrt( 4 pi / (2 l + 1) sum_m |<Y_lm>|^2 )

``Q_6`` is 0.5745 for a perfect FCC crystal (12 neighbours) and ~ 1/sqrt(N_bonds)
for an isotropic, disordered configuration. Spherical harmonics come from
``scipy.special.sph_harm_y`` (SciPy >= 1.15; ``sph_harm`` is gone in 1.17) or from
the NumPy recursion here (``backend="numpy"``), which needs no SciPy and is used to
check it.

All lengths are in the box's reduced units.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["bond_vectors", "q6_global", "radial_distribution", "spherical_harmonics",
           "steinhardt_global"]


def _lengths(box) -> np.ndarray:
    return np.asarray(box.lengths, dtype=np.float64)


def _min_image(d: np.ndarray, lengths: np.ndarray, periodic_z: bool, le_offset: float):
    """Minimum image of separations ``d = r_i - r_j`` (last axis xyz), in place."""
    if periodic_z:
        kz = np.floor(d[..., 2] / lengths[2] + 0.5)
        d[..., 2] -= kz * lengths[2]
        d[..., 0] -= kz * le_offset
    d[..., 0] -= lengths[0] * np.floor(d[..., 0] / lengths[0] + 0.5)
    d[..., 1] -= lengths[1] * np.floor(d[..., 1] / lengths[1] + 0.5)
    return d


def bond_vectors(positions, box, r_max: float, *, radii=None, le_offset: float = 0.0,
                 chunk: int = 512):
    """All pairs ``i < j`` closer than ``r_max`` (minimum image).

    With ``radii`` given, ``r_max`` is in units of ``(a_i + a_j) / 2`` (a pair is kept
    when ``r < r_max (a_i + a_j)/2``). Exhaustive O(N^2) search in row chunks (fine
    for N up to ~10^4).

    Parameters
    ----------
    positions : (N, 3) array [length]
    box : :class:`lubdyn.Box`
    r_max : cut-off distance [length]; with ``radii``, dimensionless (a multiple
        of the mean radius of the pair)
    radii : (N,) array [length], optional
    le_offset : Lees-Edwards offset of the image above [length] (periodic z)
    chunk : rows per block of the search (memory only)

    Returns
    -------
    (i, j, d) : int arrays and the (n, 3) separations ``d = r_i - r_j`` [length]

    Raises
    ------
    ValueError
        For positions not of shape (N, 3), or an ``r_max`` that is not positive or
        reaches half a periodic box length.

    Examples
    --------
    In a periodic cube of side 8 the particle at ``x = 7.5`` is 1.5 from the one
    at ``x = 1`` through the boundary:

    >>> import numpy as np
    >>> from lubdyn import Box
    >>> from lubdyn.analysis.structure import bond_vectors
    >>> pos = np.array([[1.0, 1.0, 1.0], [3.0, 1.0, 1.0], [7.5, 1.0, 1.0]])
    >>> i, j, d = bond_vectors(pos, Box((8.0, 8.0, 8.0), periodic_z=True), r_max=2.5)
    >>> i.tolist(), j.tolist(), d[:, 0].tolist()
    ([0, 0], [1, 2], [-2.0, 1.5])
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"expected (N, 3) positions, got shape {pos.shape}")
    n = pos.shape[0]
    lengths = _lengths(box)
    a = None if radii is None else np.broadcast_to(np.asarray(radii, float), (n,))
    reach = float(r_max) * (float(a.max()) if a is not None else 1.0)
    lim = 0.5 * min(lengths[0], lengths[1], lengths[2] if box.periodic_z else np.inf)
    if not 0.0 < reach < lim:
        raise ValueError(f"r_max = {r_max:g} must be positive and (times the largest "
                         f"radius, with radii) below half the periodic box length {lim:g}")
    out_i, out_j, out_d = [], [], []
    for i0 in range(0, max(n - 1, 0), chunk):
        i1 = min(i0 + chunk, n - 1)
        d = pos[i0:i1, None, :] - pos[None, i0 + 1:, :]
        _min_image(d, lengths, bool(box.periodic_z), float(le_offset))
        r2 = np.einsum("ijk,ijk->ij", d, d)
        rows = np.arange(i1 - i0)[:, None]
        cols = np.arange(n - i0 - 1)[None, :]
        cut2 = (float(r_max) ** 2 if a is None else
                (0.5 * float(r_max) * (a[i0:i1, None] + a[None, i0 + 1:])) ** 2)
        ok = (cols >= rows) & (r2 < cut2)
        ii, jj = np.nonzero(ok)
        out_i.append(ii + i0)
        out_j.append(jj + i0 + 1)
        out_d.append(d[ii, jj])
    if not out_i:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3))
    return (np.concatenate(out_i).astype(np.int64), np.concatenate(out_j).astype(np.int64),
            np.concatenate(out_d))


# ---------------------------------------------------------------------------- g(r)


def radial_distribution(positions, box, r_max: float, bins: int = 100, *, slab=None,
                        le_offset: float = 0.0):
    """Radial distribution function g(r) of one configuration.

    Parameters
    ----------
    positions : (N, 3) array [length]
    box : :class:`lubdyn.Box`; x and y periodic, z periodic if ``box.periodic_z``
    r_max : largest distance [length], below half of every periodic length
    bins : number of equal-width bins on ``[0, r_max]``
    slab : (z_lo, z_hi), walled boxes only: reference particles are those with
        ``z_lo <= z <= z_hi`` and the density is their number per slab volume.
        Default ``(r_max, Lz - r_max)``: every shell around a reference particle
        then lies inside the box, so no wall correction is needed. Their neighbours
        may lie anywhere (also in the layered zones next to the walls, which is
        why the default slab keeps one ``r_max`` away from them).
    le_offset : Lees-Edwards offset of the image above [length] (periodic z)

    Returns
    -------
    (r, g) : bin centres [length] and g(r) (dimensionless; 1 for an ideal gas)

    ``g(r)`` is the number of neighbours in the shell ``[r, r + dr)`` of a
    reference particle, divided by what a uniform fluid of the same number
    density would put there, ``rho 4 pi r^2 dr`` (exact shell volumes are used).

    Raises
    ------
    ValueError
        For ``bins < 1``, a ``slab`` in a periodic box, an empty reference slab or
        an ``r_max`` too large for the box.

    Examples
    --------
    A simple cubic lattice of spacing 2 (spheres of radius 1 in contact) has no
    pair closer than 2; its 6 nearest neighbours sit at 2 and its 12 next-nearest
    at ``2 sqrt(2) = 2.83``:

    >>> import numpy as np
    >>> from lubdyn import Box
    >>> from lubdyn.analysis import radial_distribution
    >>> grid = np.arange(4) * 2.0 + 1.0
    >>> pos = np.array(np.meshgrid(grid, grid, grid)).reshape(3, -1).T
    >>> r, g = radial_distribution(pos, Box((8.0, 8.0, 8.0), periodic_z=True),
    ...                            r_max=3.0, bins=6)
    >>> r.tolist()
    [0.25, 0.75, 1.25, 1.75, 2.25, 2.75]
    >>> g.round(2).tolist()
    [0.0, 0.0, 0.0, 0.0, 1.5, 2.01]
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    n = pos.shape[0]
    lengths = _lengths(box)
    bins = int(bins)
    if bins < 1:
        raise ValueError("bins must be >= 1")
    if box.periodic_z:
        if slab is not None:
            raise ValueError("slab is for walled boxes (periodic_z = False)")
        ref = np.ones(n, bool)
        volume = float(np.prod(lengths))
    else:
        lo, hi = (float(r_max), lengths[2] - float(r_max)) if slab is None else map(float, slab)
        if not hi > lo:
            raise ValueError(f"empty reference slab [{lo:g}, {hi:g}]: use a smaller r_max "
                             "or give slab")
        ref = (pos[:, 2] >= lo) & (pos[:, 2] <= hi)
        volume = float(lengths[0] * lengths[1] * (hi - lo))
    n_ref = int(ref.sum())
    edges = np.linspace(0.0, float(r_max), bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    if n_ref == 0 or n < 2:
        return centres, np.full(bins, np.nan)
    i, j, d = bond_vectors(pos, box, r_max, le_offset=le_offset)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    # each pair counts once for each of its members that is a reference particle
    w = ref[i].astype(float) + ref[j].astype(float)
    hist, _ = np.histogram(r, bins=edges, weights=w)
    rho = n_ref / volume
    shell = 4.0 / 3.0 * math.pi * (edges[1:] ** 3 - edges[:-1] ** 3)
    return centres, hist / (n_ref * rho * shell)


# ---------------------------------------------------------------------------- Q6


def _legendre_normalised(l: int, x: np.ndarray) -> np.ndarray:
    """``N_lm P_l^m(x)`` for m = 0..l (Condon-Shortley phase included), where
    ``N_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!)``; shape (l+1, len(x))."""
    x = np.asarray(x, float)
    s = np.sqrt(np.clip(1.0 - x * x, 0.0, None))
    out = np.empty((l + 1,) + x.shape)
    for m in range(l + 1):
        # P_m^m = (-1)^m (2m-1)!! s^m, then upward in degree
        pmm = (-1.0) ** m * float(np.prod(np.arange(1, 2 * m, 2))) * s ** m
        if m == l:
            p = pmm
        else:
            p_prev, p = pmm, x * (2 * m + 1) * pmm
            for deg in range(m + 2, l + 1):
                p_prev, p = p, ((2 * deg - 1) * x * p - (deg + m - 1) * p_prev) / (deg - m)
        norm = math.sqrt((2 * l + 1) / (4 * math.pi) * math.factorial(l - m)
                         / math.factorial(l + m))
        out[m] = norm * p
    return out


def spherical_harmonics(l: int, vectors, backend: str = "scipy") -> np.ndarray:
    """``Y_lm`` of the directions of ``vectors`` (n, 3) for m = 0..l, shape (l+1, n).

    SciPy's convention (polar angle from +z, Condon-Shortley phase); the negative
    orders follow from ``Y_l,-m = (-1)^m conj(Y_lm)``. ``backend`` is ``"scipy"``
    (``scipy.special.sph_harm_y``) or ``"numpy"`` (the recursion of this module).

    Only the directions matter: ``vectors`` may be in any length unit (or
    dimensionless), and the harmonics are dimensionless, normalised to 1 over the
    unit sphere.

    Raises
    ------
    ValueError
        For a zero-length vector or an unknown backend.

    Examples
    --------
    ``Y_10 = sqrt(3 / (4 pi)) cos(theta)`` and
    ``Y_11 = -sqrt(3 / (8 pi)) sin(theta) exp(i phi)``, along z and along x:

    >>> import numpy as np
    >>> from lubdyn.analysis.structure import spherical_harmonics
    >>> y = spherical_harmonics(1, [[0.0, 0.0, 2.0], [1.0, 0.0, 0.0]], backend="numpy")
    >>> y.shape
    (2, 2)
    >>> (y.real.round(4) + 0.0).tolist()          # + 0.0: no negative zeros
    [[0.4886, 0.0], [0.0, -0.3455]]
    >>> bool(np.allclose(y, spherical_harmonics(1, [[0, 0, 2.0], [1.0, 0, 0]])))
    True
    """
    v = np.asarray(vectors, float).reshape(-1, 3)
    r = np.sqrt(np.einsum("ij,ij->i", v, v))
    if np.any(r == 0):
        raise ValueError("zero-length bond vector")
    cos_t = np.clip(v[:, 2] / r, -1.0, 1.0)
    phi = np.mod(np.arctan2(v[:, 1], v[:, 0]), 2 * np.pi)
    m = np.arange(l + 1)
    if backend == "scipy":
        from scipy.special import sph_harm_y

        return sph_harm_y(l, m[:, None], np.arccos(cos_t)[None, :], phi[None, :])
    if backend == "numpy":
        return _legendre_normalised(l, cos_t) * np.exp(1j * m[:, None] * phi[None, :])
    raise ValueError(f"unknown backend {backend!r}; use 'scipy' or 'numpy'")


def steinhardt_global(positions, box, r_cut: float, l: int = 6, *, radii=None, slab=None,
                      le_offset: float = 0.0, backend: str = "scipy") -> float:
    """Global Steinhardt order ``Q_l`` averaged over all bonds shorter than ``r_cut``.

    Parameters
    ----------
    positions : (N, 3) array [length]
    box : :class:`lubdyn.Box`
    r_cut : bond length cut-off [length] (use the first minimum of g(r), about 1.2
        to 1.4 contact distances); with ``radii`` in units of ``(a_i + a_j)/2``, so
        that a bidisperse suspension uses one cut-off for all pair types
    l : degree of the harmonics (6 for :func:`q6_global`)
    radii : (N,) array [length], optional
    slab : (z_lo, z_hi) [length]: only bonds whose midpoint lies in the slab (to
        leave out the wall layers of a walled box)
    le_offset : Lees-Edwards offset of the image above [length] (periodic z)
    backend : ``"scipy"`` or ``"numpy"`` (see :func:`spherical_harmonics`)

    Returns
    -------
    float : ``Q_l``, dimensionless (nan if there is no bond)

    References
    ----------
    P. J. Steinhardt, D. R. Nelson and M. Ronchetti, "Bond-orientational order in
    liquids and glasses", Phys. Rev. B 28, 784 (1983).

    Examples
    --------
    A simple cubic lattice (bonds along the axes only) has ``Q_4 = sqrt(7/12)``
    = 0.7638 and ``Q_6 = sqrt(1/8)`` = 0.3536:

    >>> import numpy as np
    >>> from lubdyn import Box
    >>> from lubdyn.analysis import steinhardt_global
    >>> grid = np.arange(4) * 2.0 + 1.0
    >>> pos = np.array(np.meshgrid(grid, grid, grid)).reshape(3, -1).T
    >>> box = Box((8.0, 8.0, 8.0), periodic_z=True)
    >>> round(steinhardt_global(pos, box, r_cut=2.2, l=4), 4)
    0.7638
    >>> round(steinhardt_global(pos, box, r_cut=2.2, l=6), 4)
    0.3536
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    i, j, d = bond_vectors(pos, box, r_cut, radii=radii, le_offset=le_offset)
    if slab is not None:
        lo, hi = map(float, slab)
        # midpoint of the bond as seen from i (minimum image)
        zm = pos[i, 2] - 0.5 * d[:, 2]
        if box.periodic_z:
            zm = np.mod(zm, box.lengths[2])
        keep = (zm >= lo) & (zm <= hi)
        d = d[keep]
    if d.shape[0] == 0:
        return float("nan")
    y = spherical_harmonics(int(l), d, backend=backend)
    q = y.mean(axis=1)
    # sum over m = -l..l: |Q_l0|^2 + 2 sum_{m>0} |Q_lm|^2
    s = float(abs(q[0]) ** 2 + 2.0 * np.sum(np.abs(q[1:]) ** 2))
    return math.sqrt(4.0 * math.pi / (2 * l + 1) * s)


def q6_global(positions, box, r_cut: float, *, radii=None, slab=None, le_offset: float = 0.0,
              backend: str = "scipy") -> float:
    """Global bond-orientational order ``Q_6`` (:func:`steinhardt_global` with l = 6):
    0.5745 for FCC, ~0 for a disordered configuration.

    ``Q_6 = sqrt(4 pi / 13 sum_m |<Y_6m>|^2)``, the average over all bonds shorter
    than ``r_cut`` [length] (Steinhardt, Nelson and Ronchetti, Phys. Rev. B 28, 784
    (1983)); dimensionless. Positions, ``radii`` and ``le_offset`` are in [length];
    with ``radii``, ``r_cut`` is dimensionless (a multiple of the pair's mean
    radius). See :func:`steinhardt_global` for the parameters.

    Examples
    --------
    Touching spheres of radius 1 on an FCC lattice (nearest neighbours at 2,
    lattice constant ``2 sqrt(2)``), 3 x 3 x 3 unit cells:

    >>> import numpy as np
    >>> from lubdyn import Box
    >>> from lubdyn.analysis import q6_global
    >>> c = 2.0 * np.sqrt(2.0)
    >>> basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    >>> cells = np.array(np.meshgrid(*[np.arange(3)] * 3)).reshape(3, -1).T
    >>> pos = c * (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    >>> round(q6_global(pos, Box((3 * c,) * 3, periodic_z=True), r_cut=2.4), 4)
    0.5745
    """
    return steinhardt_global(positions, box, r_cut, 6, radii=radii, slab=slab,
                             le_offset=le_offset, backend=backend)

"""Steady-state averages and their error bars for correlated time series.

Samples of a sheared suspension are strongly correlated in strain, so the
naive ``std / sqrt(n)`` underestimates the uncertainty of a mean. The error is
estimated by the blocking method of Flyvbjerg and Petersen
(J. Chem. Phys. 91, 461 (1989)): repeatedly average neighbouring pairs of
samples; once blocks are longer than the correlation time the block means are
independent and the naive formula applied to them is correct. The level at
which that happens is chosen automatically with a chi-squared test on the
lag-1 autocorrelations of the blocked series (the idea of Jonsson,
Phys. Rev. E 98, 043304 (2018)), restricted to levels with enough blocks to
be trustworthy. (Blocking is implemented in :mod:`lubdyn.analysis.blocking` and
re-exported here.) This module adds the fixed-window averages of table columns and
a straight-line fit.

Units: the statistics of a series are in the same units as the series (a mean
and its standard error of ``eta_r`` are dimensionless, of a stress in reduced
force per area, ...); sample counts, block sizes and correlations are
dimensionless.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .blocking import BlockingResult, block_standard_error, blocking_analysis

__all__ = [
    "BlockingResult",
    "block_standard_error",
    "blocking_analysis",
    "linear_fit_slope",
    "steady_mean",
    "steady_window",
]


def steady_window(x, strain=None, min_strain: float | None = None,
                  fraction: float = 0.5) -> np.ndarray:
    """Boolean mask of the samples that belong to the steady state.

    A fixed, user-chosen window (:func:`lubdyn.analysis.steady_state` finds the
    window from the data instead). The strain is dimensionless (shear rate times
    time).

    Parameters
    ----------
    x : array_like, shape (n,)
        The series (only its length is used).
    strain : array_like, shape (n,), optional
        Accumulated strain of each sample; required with ``min_strain``.
    min_strain : float, optional
        Keep samples with ``strain >= min_strain``.
    fraction : float
        Without ``min_strain``: keep the last ``fraction`` of the samples
        (rounded up), ``0 < fraction <= 1``.

    Returns
    -------
    ndarray of bool, shape (n,)

    Raises
    ------
    ValueError
        For ``min_strain`` without ``strain``, a ``strain`` of the wrong shape or
        a ``fraction`` outside ``(0, 1]``.

    Examples
    --------
    >>> import numpy as np
    >>> from lubdyn.analysis import steady_window
    >>> steady_window(np.zeros(5), fraction=0.4).tolist()
    [False, False, False, True, True]
    >>> strain = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    >>> steady_window(strain, strain, min_strain=1.0).tolist()
    [False, False, True, True, True]
    """
    n = len(x)
    if min_strain is not None:
        if strain is None:
            raise ValueError("min_strain needs the strain of each sample")
        s = np.asarray(strain, dtype=np.float64)
        if s.shape != (n,):
            raise ValueError(f"strain has shape {s.shape}, expected ({n},)")
        return s >= min_strain
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    keep = int(np.ceil(fraction * n))
    mask = np.zeros(n, dtype=bool)
    if keep:
        mask[n - keep:] = True
    return mask


def steady_mean(df: pd.DataFrame, columns: str | Sequence[str], strain_col: str = "strain",
                min_strain: float | None = None, fraction: float = 0.5) -> dict[str, float]:
    """Steady-state means and blocking error bars of table columns.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per sample, in time order.
    columns : str or list of str
        Columns to average.
    strain_col : str
        Strain column, used with ``min_strain``.
    min_strain, fraction
        Steady window, see :func:`steady_window`.

    Returns
    -------
    dict
        ``{col: mean, col + "_err": standard error}`` for each column, over
        the finite values inside the window (``nan`` where there are none,
        error ``nan`` for fewer than 4 values); both in the same units as the
        column. The error is the blocking estimate
        (:func:`block_standard_error`, Flyvbjerg and Petersen 1989).

    Raises
    ------
    KeyError
        For a missing column.

    See Also
    --------
    lubdyn.analysis.steady_state : the window found from the data, with the
        correlation-aware errors that ``summary.json`` reports.

    Examples
    --------
    A relative viscosity that relaxes from 16 to 12 over a strain of about
    0.5, averaged from strain 5 on:

    >>> import numpy as np, pandas as pd
    >>> from lubdyn.analysis import steady_mean
    >>> rng = np.random.default_rng(7)
    >>> strain = 0.005 * np.arange(2000)
    >>> df = pd.DataFrame({"strain": strain,
    ...                    "eta_r": 12 + 4 * np.exp(-strain / 0.5) + rng.normal(0, 1, 2000)})
    >>> out = steady_mean(df, "eta_r", min_strain=5.0)
    >>> round(out["eta_r"], 1), round(out["eta_r_err"], 2)
    (12.0, 0.03)
    """
    cols = [columns] if isinstance(columns, str) else list(columns)
    missing = [c for c in cols if c not in df.columns]
    if min_strain is not None and strain_col not in df.columns:
        missing.append(strain_col)
    if missing:
        raise KeyError(f"columns {missing} not in the table (has {list(df.columns)})")
    strain = df[strain_col].to_numpy(dtype=np.float64) if min_strain is not None else None
    mask = steady_window(np.arange(len(df)), strain, min_strain=min_strain, fraction=fraction)
    out: dict[str, float] = {}
    for c in cols:
        values = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=np.float64)[mask]
        values = values[np.isfinite(values)]
        out[c] = float(values.mean()) if values.size else float("nan")
        out[c + "_err"] = block_standard_error(values)
    return out


def linear_fit_slope(z, v) -> tuple[float, float]:
    """Least-squares straight line ``v = slope * z + intercept``.

    Parameters
    ----------
    z, v : array_like, shape (n,)
        Abscissae (e.g. bin centres) and values (e.g. mean x-velocity).
        Pairs with a non-finite entry are ignored.

    Returns
    -------
    slope, intercept : float
        In units of ``v`` per unit of ``z`` and in units of ``v`` (a velocity
        profile ``v(z)`` [velocity] against ``z`` [length] gives a shear rate
        [1/time]); ``nan`` if fewer than two distinct finite abscissae remain.

    Raises
    ------
    ValueError
        If ``z`` and ``v`` differ in length.

    Examples
    --------
    >>> from lubdyn.analysis import linear_fit_slope
    >>> linear_fit_slope([0.0, 1.0, 2.0, 3.0], [1.0, 3.0, 5.0, 7.0])
    (2.0, 1.0)
    >>> linear_fit_slope([1.0, 1.0], [0.0, 2.0])     # no spread in z
    (nan, nan)
    """
    z = np.asarray(z, dtype=np.float64).ravel()
    v = np.asarray(v, dtype=np.float64).ravel()
    if z.shape != v.shape:
        raise ValueError(f"z and v differ in length ({z.size} vs {v.size})")
    ok = np.isfinite(z) & np.isfinite(v)
    z, v = z[ok], v[ok]
    if z.size < 2:
        return float("nan"), float("nan")
    zm, vm = z.mean(), v.mean()
    dz = z - zm
    szz = float(dz @ dz)
    if szz == 0.0:
        return float("nan"), float("nan")
    slope = float(dz @ (v - vm)) / szz
    return slope, float(vm - slope * zm)

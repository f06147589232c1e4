"""Mean, correlation-aware standard error and drift of one series.

The building block of :func:`lubdyn.analysis.steady.steady_state`: for the samples
of one column inside the steady window, the mean, the statistical inefficiency
``g`` (:func:`~lubdyn.analysis.statistical_inefficiency`; J. D. Chodera,
J. Chem. Theory Comput. 12, 1799 (2016)), the standard error ``sqrt(var g / n)``
cross-checked by blocking (H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461
(1989)), and the z-score of a straight-line drift.

Means and errors are in the same units as the series; ``g``, sample counts and
z-scores are dimensionless. :mod:`lubdyn.analysis.steady` re-exports everything
here.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from .blocking import blocking_analysis
from .equilibration import statistical_inefficiency

__all__ = ["SeriesStats", "drift_z", "series_stats"]


@attrs.frozen
class SeriesStats:
    """Mean and error of one column over the window.

    Attributes
    ----------
    mean : float
        Sample mean, in the same units as the series.
    error : float
        Reported standard error of the mean: the larger of ``error_g`` and
        ``error_blocking`` (when blocking had enough blocks to be used).
    error_g : float
        ``sqrt(var g / n)`` (``var`` with ``n - 1``).
    error_blocking : float
        Flyvbjerg-Petersen blocking estimate (``nan`` below 16 samples).
    g : float
        Statistical inefficiency (1 for a constant series).
    n_effective : float
        ``n / g``.
    drift_z : float
        Least-squares slope over the window in units of its standard error.
    n : int
        Finite samples in the window.

    ``mean`` and the three errors are in the same units as the series; the rest
    is dimensionless.

    Examples
    --------
    >>> from lubdyn.analysis.steady import SeriesStats
    >>> s = SeriesStats(mean=12.0, error=0.05, error_g=0.05, error_blocking=0.04,
    ...                 g=2.5, n_effective=160.0, drift_z=0.3, n=400)
    >>> f"{s.mean} +- {s.error} ({s.n_effective:.0f} independent of {s.n})"
    '12.0 +- 0.05 (160 independent of 400)'
    """

    mean: float
    error: float
    error_g: float
    error_blocking: float
    g: float
    n_effective: float
    drift_z: float
    n: int


def drift_z(x) -> float:
    """Slope of a straight-line fit to ``x`` against sample index, divided by its
    standard error, with the residuals' correlation included (variance of the
    slope ``var_res g_res / sum (t - tbar)^2``). ``nan`` below 4 samples, 0 for a
    series with no scatter about the line and no slope.

    The result is a dimensionless z-score, whatever the units of ``x``: for a
    stationary series it is about normally distributed with unit variance, so
    ``|z| > 3`` (the default of :func:`~lubdyn.analysis.steady.steady_state`)
    marks a drift.

    Examples
    --------
    >>> import numpy as np
    >>> from lubdyn.analysis.steady import drift_z
    >>> noise = np.random.default_rng(3).normal(0.0, 1.0, 400)
    >>> abs(drift_z(noise)) < 3.0                        # stationary
    True
    >>> drift_z(noise + 0.01 * np.arange(400)) > 3.0     # drifts by 4 sigma over the run
    True
    """
    y = np.asarray(x, dtype=np.float64)
    n = y.size
    if n < 4:
        return math.nan
    t = np.arange(n, dtype=np.float64)
    t -= t.mean()
    stt = float(t @ t)
    slope = float(t @ (y - y.mean())) / stt
    res = y - y.mean() - slope * t
    var = float(res @ res) / (n - 2)
    if var == 0.0:
        return 0.0 if slope == 0.0 else math.copysign(math.inf, slope)
    g = statistical_inefficiency(res)
    g = 1.0 if not np.isfinite(g) else g
    return slope / math.sqrt(var * g / stt)


def series_stats(x) -> SeriesStats:
    """:class:`SeriesStats` of the finite values of ``x`` (all ``nan`` if none).

    The standard error of the mean is ``sqrt(var g / n)``, with the statistical
    inefficiency ``g`` of the series (:func:`~lubdyn.analysis.statistical_inefficiency`,
    Chodera 2016), or the Flyvbjerg-Petersen (1989) blocking estimate when that is
    larger (from 16 samples on). Mean and errors are in the same units as ``x``.

    Examples
    --------
    >>> import numpy as np
    >>> from lubdyn.analysis.steady import series_stats
    >>> s = series_stats(np.random.default_rng(4).normal(5.0, 1.0, 400))
    >>> s.n, round(s.mean, 1), round(s.error, 2)     # 1 / sqrt(400) = 0.05
    (400, 5.0, 0.05)
    >>> series_stats([2.0, 2.0, 2.0]).error           # a constant series
    0.0
    """
    y = np.asarray(x, dtype=np.float64)
    y = y[np.isfinite(y)]
    n = int(y.size)
    if n == 0:
        return SeriesStats(*(math.nan,) * 7, n=0)
    mean = float(y.mean())
    if n < 2:
        return SeriesStats(mean, math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, n)
    if np.all(y == y[0]):
        return SeriesStats(mean, 0.0, 0.0, 0.0, 1.0, float(n), 0.0, n)
    g = statistical_inefficiency(y)
    err_g = math.sqrt(float(y.var(ddof=1)) * g / n)
    err_b = blocking_analysis(y).standard_error if n >= 16 else math.nan
    err = max(err_g, err_b) if np.isfinite(err_b) else err_g
    return SeriesStats(mean, err, err_g, err_b, g, n / g, drift_z(y), n)

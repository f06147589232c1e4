"""Statistical inefficiency and the start of the stationary part of a time series.

For equally spaced samples ``x_t`` of a stationary process the variance of the
sample mean over ``n`` samples is ``var(x) g / n`` with the statistical
inefficiency

    g = 1 + 2 sum_{t=1}^{n-1} (1 - t/n) C(t),

``C(t)`` the normalised autocorrelation at lag ``t``; ``n / g`` is the number of
effectively independent samples. The sum is cut where the estimated ``C(t)``
first drops to zero or below (after a few lags), since beyond that point the
estimate is noise (Janke, in "Quantum Simulations of Complex Many-Body Systems",
NIC Series 10 (2002); the same truncation as in pymbar's ``timeseries``).

The start of the stationary part is found as in J. D. Chodera, J. Chem. Theory
Comput. 12, 1799 (2016): discarding the first ``t0`` samples removes the initial
transient (a bias) but also data; the best ``t0`` is the one that maximises the
number of effectively independent samples of what remains,
``(n - t0) / g(t0)``, because a transient left in the series inflates ``g``.

Everything here is plain NumPy on dimensionless sample indices; the caller
converts to strain. Autocorrelations, inefficiencies and sample counts are
dimensionless, whatever the units of the series.
"""

from __future__ import annotations

import attrs
import numpy as np

__all__ = ["Equilibration", "autocorrelation", "detect_equilibration",
           "statistical_inefficiency"]


def autocorrelation(x) -> np.ndarray:
    """Normalised autocorrelation ``C(t)``, ``t = 0 .. n-1``, of a series.

    ``C(t) = sum_{s<n-t} dx_s dx_{s+t} / ((n - t) var)`` with ``dx`` the deviations
    from the sample mean and ``var`` their mean square (so ``C(0) = 1``). Computed
    with an FFT (O(n log n)); all zeros for a constant series. Dimensionless.

    Examples
    --------
    An alternating series is perfectly anti-correlated at odd lags:

    >>> from lubdyn.analysis.equilibration import autocorrelation
    >>> autocorrelation([1.0, -1.0, 1.0, -1.0]).round(6).tolist()
    [1.0, -1.0, 1.0, -1.0]
    """
    y = np.asarray(x, dtype=np.float64).ravel()
    n = y.size
    if n == 0:
        return np.zeros(0)
    d = y - y.mean()
    var = float(d @ d) / n
    if var == 0.0:
        return np.zeros(n)
    size = 1 << int(2 * n - 1).bit_length()
    f = np.fft.rfft(d, size)
    acov = np.fft.irfft(f * np.conj(f), size)[:n]
    return acov / (np.arange(n, 0, -1) * var)


def statistical_inefficiency(x, mintime: int = 3, fast: bool = False) -> float:
    """Statistical inefficiency ``g >= 1`` of a series (see the module docstring).

    Parameters
    ----------
    x : array_like, shape (n,)
        Equally spaced samples.
    mintime : int
        The sum is not cut before this lag, even if ``C(t) <= 0`` there.
    fast : bool
        Sample the lags 1, 2, 4, 7, 11, ... (gaps growing by one), each weighted
        by its gap: cheaper for long correlation times, slightly less accurate.

    Returns
    -------
    float
        ``g``, at least 1 (dimensionless; ``n / g`` samples are effectively
        independent); ``nan`` for fewer than 2 samples or a constant series.

    References
    ----------
    J. D. Chodera, J. Chem. Theory Comput. 12, 1799 (2016), and the references
    of the module docstring.

    Examples
    --------
    For an AR(1) series ``y_t = phi y_{t-1} + e_t`` the exact value is
    ``g = (1 + phi) / (1 - phi)``, 9 for ``phi = 0.8``:

    >>> import numpy as np
    >>> from scipy.signal import lfilter
    >>> from lubdyn.analysis import statistical_inefficiency
    >>> e = np.random.default_rng(2).normal(size=20000)
    >>> round(statistical_inefficiency(lfilter([1.0], [1.0, -0.8], e)))
    9
    >>> round(statistical_inefficiency(e), 1)          # independent samples
    1.0
    """
    y = np.asarray(x, dtype=np.float64).ravel()
    n = y.size
    if n < 2 or np.all(y == y[0]):
        return float("nan")
    c = autocorrelation(y)
    if fast:
        lags, gaps = [], []
        t, gap = 1, 1
        while t < n - 1:
            lags.append(t)
            gaps.append(gap)
            t += gap
            gap += 1
        lags, gaps = np.asarray(lags, dtype=np.int64), np.asarray(gaps, dtype=np.float64)
    else:
        lags = np.arange(1, max(n - 1, 1), dtype=np.int64)
        gaps = np.ones(lags.size)
    if lags.size == 0:
        return 1.0
    ct = c[lags]
    stop = np.nonzero((ct <= 0.0) & (lags > mintime))[0]
    k = int(stop[0]) if stop.size else lags.size
    g = 1.0 + 2.0 * float(np.sum(ct[:k] * (1.0 - lags[:k] / n) * gaps[:k]))
    return max(g, 1.0)


@attrs.frozen
class Equilibration:
    """Outcome of :func:`detect_equilibration`.

    Attributes
    ----------
    start : int
        Index of the first sample of the stationary part.
    g : float
        Statistical inefficiency of ``x[start:]``.
    n_effective : float
        ``(n - start) / g``, the effectively independent samples kept.

    All three are dimensionless (a sample index, a ratio and a count).

    Examples
    --------
    >>> from lubdyn.analysis import Equilibration
    >>> eq = Equilibration(start=100, g=2.0, n_effective=450.0)
    >>> eq.start, eq.n_effective
    (100, 450.0)
    """

    start: int
    g: float
    n_effective: float


def detect_equilibration(x, nskip: int = 1, fast: bool = True, mintime: int = 3,
                         first: int = 0, last: int | None = None) -> Equilibration:
    """Start of the stationary part of a series by maximal effective sample count.

    Every candidate start ``t0`` (``first, first + nskip, ...`` up to ``last``,
    default ``n - 2``) is tried; the one with the largest ``(n - t0) / g(t0)`` is
    returned (the earliest one on ties).

    Parameters
    ----------
    x : array_like, shape (n,)
        Equally spaced samples, finite.
    nskip : int
        Spacing of the candidate starts (1 = all).
    fast, mintime
        Passed to :func:`statistical_inefficiency`.
    first, last : int
        Range of candidate starts (inclusive), e.g. to forbid a window that is too
        short (``last``) or to skip a part known to be a transient (``first``).

    Returns
    -------
    Equilibration
        The start as a sample index (dimensionless; the caller converts it to
        strain).

    Raises
    ------
    ValueError
        For fewer than 3 samples, non-finite values or an empty candidate range.

    References
    ----------
    J. D. Chodera, "A simple method for automated equilibration detection in
    molecular simulations", J. Chem. Theory Comput. 12, 1799 (2016).

    Examples
    --------
    Unit noise on a transient ``5 exp(-t / 50)``: the start falls where the
    transient has decayed into the noise, some 100 samples (two time constants) in:

    >>> import numpy as np
    >>> from lubdyn.analysis import detect_equilibration
    >>> t = np.arange(1000)
    >>> x = 5.0 * np.exp(-t / 50.0) + np.random.default_rng(2).normal(0.0, 1.0, t.size)
    >>> eq = detect_equilibration(x)
    >>> 50 < eq.start < 200, round(eq.g, 1)
    (True, 1.0)
    """
    y = np.asarray(x, dtype=np.float64).ravel()
    n = y.size
    if n < 3:
        raise ValueError(f"equilibration detection needs at least 3 samples, got {n}")
    if not np.all(np.isfinite(y)):
        raise ValueError("equilibration detection needs finite samples")
    last = n - 2 if last is None else min(int(last), n - 2)
    first = max(int(first), 0)
    if first > last:
        raise ValueError(f"no candidate start between {first} and {last} (n = {n})")
    best = None
    for t0 in range(first, last + 1, max(int(nskip), 1)):
        g = statistical_inefficiency(y[t0:], mintime=mintime, fast=fast)
        if not np.isfinite(g):  # a constant tail: as good as independent samples
            g = 1.0
        neff = (n - t0) / g
        if best is None or neff > best.n_effective:
            best = Equilibration(start=t0, g=g, n_effective=neff)
    return best

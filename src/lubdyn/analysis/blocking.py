"""Flyvbjerg-Petersen blocking: the standard error of the mean of a correlated series.

Samples of a sheared suspension are strongly correlated in strain, so the
naive ``std / sqrt(n)`` underestimates the uncertainty of a mean. The blocking
method of Flyvbjerg and Petersen (J. Chem. Phys. 91, 461 (1989)) repeatedly
averages neighbouring pairs of samples; once blocks are longer than the
correlation time the block means are independent and the naive formula applied
to them is correct. The level at which that happens is chosen automatically with
a chi-squared test on the lag-1 autocorrelations of the blocked series (the idea
of Jonsson, Phys. Rev. E 98, 043304 (2018)), restricted to levels with enough
blocks to be trustworthy.

Standard errors are in the same units as the series; block sizes, counts and
correlations are dimensionless. :mod:`lubdyn.analysis.statistics` and
:mod:`lubdyn.analysis` re-export everything here.
"""

from __future__ import annotations

import attrs
import numpy as np
from scipy import stats

__all__ = ["BlockingResult", "block_standard_error", "blocking_analysis"]


@attrs.frozen
class BlockingResult:
    """Outcome of :func:`blocking_analysis`.

    Attributes
    ----------
    block_sizes : ndarray of int
        Samples per block at each level (1, 2, 4, ...).
    n_blocks : ndarray of int
        Number of blocks at each level.
    standard_errors : ndarray
        Standard error of the mean estimated at each level.
    standard_error_errors : ndarray
        Statistical uncertainty of each of those estimates,
        ``SE / sqrt(2 (n_blocks - 1))``.
    lag1_correlations : ndarray
        Lag-1 autocorrelation of the block means at each level (corrected
        for the ``-1/n`` bias of the sample estimate).
    level : int
        Index of the level whose estimate is returned (see ``guard_blocks`` of
        :func:`blocking_analysis`).
    converged : bool
        False if no level passed the independence test; ``standard_error`` is
        then the largest estimate over the reliable levels (a lower bound at
        best: the series is too short for its correlation time).
    standard_error : float
        The chosen estimate.

    The standard errors are in the same units as the series; everything else is
    dimensionless.

    References
    ----------
    H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989).

    Examples
    --------
    Independent samples: the plateau is the raw series (level 0), and the error
    is the naive ``std / sqrt(n)``, here ``2 / sqrt(4096) = 0.031``:

    >>> import numpy as np
    >>> from lubdyn.analysis import blocking_analysis
    >>> x = np.random.default_rng(0).normal(10.0, 2.0, 4096)
    >>> res = blocking_analysis(x)
    >>> res.block_sizes[:4].tolist(), res.n_blocks[:4].tolist()
    ([1, 2, 4, 8], [4096, 2048, 1024, 512])
    >>> bool(res.converged), res.level, round(res.standard_error, 3)
    (True, 0, 0.031)
    """

    block_sizes: np.ndarray
    n_blocks: np.ndarray
    standard_errors: np.ndarray
    standard_error_errors: np.ndarray
    lag1_correlations: np.ndarray
    level: int
    converged: bool
    standard_error: float


def blocking_analysis(x, min_blocks: int = 8, alpha: float = 0.01,
                      guard_blocks: int = 32) -> BlockingResult:
    """Flyvbjerg-Petersen blocking of a time series with automatic plateau.

    Level ``k`` replaces the series by the means of blocks of ``2**k`` samples;
    the standard error of the mean, ``sqrt(var_k / (n_k - 1))`` over the ``n_k``
    block means, grows with ``k`` while the blocks are shorter than the
    correlation time and then stays on a plateau, whose value is the correlated
    series' standard error (Flyvbjerg and Petersen, J. Chem. Phys. 91, 461
    (1989)). The plateau is found by a chi-squared test on the lag-1
    autocorrelations of the block means (see the module docstring).

    Parameters
    ----------
    x : array_like, shape (n,)
        Equally spaced samples. Non-finite values are dropped.
    min_blocks : int
        Levels with fewer blocks are not used (their estimates are too noisy);
        level 0 (the raw series) is always used.
    alpha : float
        Significance of the test for remaining correlation: the chosen level
        is the first one from which on the summed squared, normalised lag-1
        autocorrelations stay below the ``1 - alpha`` quantile of the
        chi-squared distribution.
    guard_blocks : int
        The estimate returned is the larger of those at the accepted level and
        the next one, provided the next level still has at least this many
        blocks (a guard against accepting the plateau a level too early, which
        biases the error low for strongly correlated data).

    Returns
    -------
    BlockingResult
        Standard errors in the same units as the series.

    Raises
    ------
    ValueError
        If fewer than 2 finite samples are given.

    Examples
    --------
    An AR(1) series ``y_t = 0.9 y_{t-1} + e_t`` (unit-variance noise ``e``) has
    the exact standard error of the mean ``1 / ((1 - 0.9) sqrt(n)) = 0.078`` for
    ``n = 2**14``; the naive estimate is four times too small, blocking finds it
    at blocks of 128 samples:

    >>> import numpy as np
    >>> from scipy.signal import lfilter
    >>> from lubdyn.analysis import blocking_analysis
    >>> e = np.random.default_rng(1).normal(size=2**14)
    >>> y = lfilter([1.0], [1.0, -0.9], e)
    >>> round(float(y.std() / np.sqrt(y.size)), 3)
    0.018
    >>> res = blocking_analysis(y)
    >>> bool(res.converged), int(res.block_sizes[res.level]), round(res.standard_error, 3)
    (True, 128, 0.075)
    """
    y = np.asarray(x, dtype=np.float64).ravel()
    y = y[np.isfinite(y)]
    if y.size < 2:
        raise ValueError("blocking needs at least 2 finite samples")
    sizes, counts, se, stat, corr = [], [], [], [], []
    block = 1
    while y.size >= 2 and (not counts or y.size >= min_blocks):
        n = y.size
        d = y - y.mean()
        var = float(d @ d) / n                      # biased variance of the blocks
        lag1 = float(d[:-1] @ d[1:]) / n            # biased lag-1 autocovariance
        sizes.append(block)
        counts.append(n)
        se.append(np.sqrt(var / (n - 1)))
        if var > 0.0:
            # For independent blocks E[lag1] ~ -var/n; remove that bias, then
            # n * r^2 is approximately chi-squared with one degree of freedom.
            r = (lag1 + var / n) / var
        else:
            r = 0.0
        corr.append(r)
        stat.append(n * r * r)
        half = n // 2
        y = 0.5 * (y[0:2 * half:2] + y[1:2 * half:2])
        block *= 2
    se_arr = np.asarray(se)
    counts_arr = np.asarray(counts)
    tail = np.cumsum(np.asarray(stat)[::-1])[::-1]   # sum over levels >= k
    dof = np.arange(len(stat), 0, -1)
    passed = np.nonzero(tail < stats.chi2.ppf(1.0 - alpha, dof))[0]
    if passed.size:
        level, converged = int(passed[0]), True
        # The test tends to accept the first level of the plateau, where the
        # estimate is still slightly low; take the next level instead when it
        # is larger and still has enough blocks to be precise.
        nxt = level + 1
        if nxt < len(se_arr) and counts_arr[nxt] >= guard_blocks and se_arr[nxt] > se_arr[level]:
            level = nxt
    else:
        level, converged = int(np.argmax(se_arr)), False
    return BlockingResult(
        block_sizes=np.asarray(sizes),
        n_blocks=counts_arr,
        standard_errors=se_arr,
        standard_error_errors=se_arr / np.sqrt(2.0 * np.maximum(counts_arr - 1, 1)),
        lag1_correlations=np.asarray(corr),
        level=level,
        converged=converged,
        standard_error=float(se_arr[level]),
    )


def block_standard_error(x, min_blocks: int = 8) -> float:
    """Standard error of the mean of a correlated series by blocking.

    Parameters
    ----------
    x : array_like, shape (n,)
        Equally spaced samples (e.g. one observable per sample strain).
        Non-finite values are dropped.
    min_blocks : int
        Smallest number of blocks for a level to be considered reliable.

    Returns
    -------
    float
        Estimated standard error of ``mean(x)``, in the same units as the
        series; ``nan`` for fewer than 4 finite samples.

    See Also
    --------
    blocking_analysis : the full table of levels and the plateau choice.

    References
    ----------
    H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989).

    Examples
    --------
    >>> import numpy as np
    >>> from lubdyn.analysis import block_standard_error
    >>> x = np.random.default_rng(0).normal(10.0, 2.0, 4096)   # independent samples
    >>> round(block_standard_error(x), 3)                      # 2 / sqrt(4096) = 0.031
    0.031
    >>> block_standard_error([1.0, 2.0, 3.0])                  # too short
    nan
    """
    y = np.asarray(x, dtype=np.float64).ravel()
    y = y[np.isfinite(y)]
    if y.size < 4:
        return float("nan")
    return blocking_analysis(y, min_blocks=min_blocks).standard_error

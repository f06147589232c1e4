"""The steady state of a run, decided from its samples.

A sheared suspension starts from a random packing; its stresses need some strain
to build the sheared microstructure, and an average that includes that transient
is biased. :func:`steady_state` decides from the data where the steady part
begins and whether there is one at all:

1. **Start.** For each key series (``eta_r``, ``N1``, ``N2``, ``shear_rate_eff``)
   the start of its stationary part is detected by maximising the number of
   effectively independent samples that remain (Chodera 2016,
   :func:`~lubdyn.analysis.equilibration.detect_equilibration`). One window is
   used for every reported column, starting at the latest of those starts, so that
   the means belong together (eta_r and the rate it is divided by, say).
2. **Errors.** In that window each column gets its mean, its statistical
   inefficiency ``g``, its effective sample count ``n / g`` and the standard error
   of the mean ``sqrt(var g / n)``, which accounts for the correlation between
   samples. Blocking (Flyvbjerg-Petersen, :mod:`lubdyn.analysis.statistics`)
   is computed as a cross-check and the larger of the two errors is reported.
3. **Verdict.** The window is a steady state only if every key series has at
   least ``min_effective`` effectively independent samples in it and none drifts:
   the least-squares slope over the window, divided by its standard error (the
   residuals' ``g`` included), stays within ``drift_z``. Otherwise the result is
   "no steady state reached", with an estimate of how much more strain is needed:
   the allowed range must hold twice ``min_effective * g * (strain per sample)``
   (the window may start anywhere in its first half), with ``g`` the largest
   inefficiency of the key series over that range; a drifting run needs at least
   one such production length more. It is an estimate from the run so far: a run
   much shorter than its correlation time underestimates ``g``.

The scene's ``output.steady_strain`` (or, without it, ``output.steady_fraction``)
bounds the search: the window never starts earlier than that.

Units: means and standard errors are in the same units as their column; strains
(the window bounds, ``more_strain``) are dimensionless; ``g``, effective sample
counts and drift z-scores are dimensionless.

References: J. D. Chodera, J. Chem. Theory Comput. 12, 1799 (2016) (the start of
the stationary part); H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461
(1989) (blocking).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import attrs
import numpy as np
import pandas as pd

from .equilibration import detect_equilibration
from .series import SeriesStats, drift_z, series_stats

__all__ = ["KEY_COLUMNS", "MIN_EFFECTIVE", "DRIFT_Z", "SeriesStats", "SteadyState",
           "series_stats", "drift_z", "steady_state"]

#: the series whose stationarity decides the window
KEY_COLUMNS = ("eta_r", "N1", "N2", "shear_rate_eff")
#: effectively independent samples every key series needs in the window
MIN_EFFECTIVE = 20
#: largest |slope / its standard error| over the window that is not a drift
#: (two-sided p = 0.003 per series for Gaussian noise)
DRIFT_Z = 3.0
#: most candidate starts tried per series (evenly spaced)
MAX_CANDIDATES = 400


@attrs.frozen
class SteadyState:
    """Outcome of :func:`steady_state`.

    Attributes
    ----------
    detected : bool
        True if the window is a steady state (see the module docstring).
    start : int
        Row of the first sample of the window (``n_rows`` if there is none).
    n_rows : int
        Rows of the table.
    strain_from, strain_to : float
        Strain of the first and the last sample of the window.
    start_set_by : str or None
        The key series whose stationary part starts latest (it sets the window).
    starts : dict
        Key column -> strain at which its own stationary part starts.
    stats : dict
        Column -> :class:`SeriesStats` over the window.
    n_effective : float
        Smallest effective sample count over the key series.
    reasons : tuple of str
        Why the window is not a steady state (empty if it is).
    more_strain : float or None
        Estimated further strain needed (None if detected).
    min_effective, max_drift_z : the criteria used

    Strains are dimensionless; the means and errors in ``stats`` are in the units
    of their columns.

    Examples
    --------
    See :func:`steady_state` for a detected window. 100 samples of a series
    correlated over some ten samples (an AR(1) series, ``g = 9``) hold too few
    effectively independent ones:

    >>> import numpy as np, pandas as pd
    >>> from scipy.signal import lfilter
    >>> from lubdyn.analysis import steady_state
    >>> e = np.random.default_rng(5).normal(0.0, 1.0, 100)
    >>> df = pd.DataFrame({"strain": 0.01 * np.arange(100),
    ...                    "eta_r": 12.0 + lfilter([1.0], [1.0, -0.8], e)})
    >>> st = steady_state(df)
    >>> st.detected, st.more_strain is not None
    (False, True)
    >>> st.message().startswith("no steady state reached: run longer")
    True
    """

    detected: bool
    start: int
    n_rows: int
    strain_from: float
    strain_to: float
    start_set_by: str | None
    starts: dict
    stats: dict
    n_effective: float
    reasons: tuple
    more_strain: float | None
    min_effective: float = MIN_EFFECTIVE
    max_drift_z: float = DRIFT_Z

    @property
    def n_samples(self) -> int:
        """Rows in the window, ``n_rows - start`` (0 if there is none)."""
        return self.n_rows - self.start

    def message(self) -> str:
        """One line for the printout."""
        if self.start_set_by is None and not self.starts and self.reasons and \
                self.reasons[0].startswith("none of the key series"):
            return f"no steady-state analysis: {self.reasons[0]}"
        if self.detected:
            return (f"steady from strain {self.strain_from:.4g} to {self.strain_to:.4g} "
                    f"({self.n_samples} samples, {self.n_effective:.0f} effectively "
                    f"independent; start set by {self.start_set_by})")
        more = (f", about {_round_up(self.more_strain)} more strain"
                if self.more_strain is not None and np.isfinite(self.more_strain) else "")
        return (f"no steady state reached: run longer{more} "
                f"({'; '.join(self.reasons)})")

    def to_summary(self, columns: Sequence[str] | None = None) -> tuple[dict, dict]:
        """``(steady, window)`` for summary.json.

        ``steady`` is flat: ``detected``, ``message``, ``more_strain`` and for every
        column ``col``, ``col_err`` and ``col_neff`` (``None`` when no steady state
        was detected: a transient gives no mean). ``window`` describes the window
        and the method."""
        cols = list(self.stats) if columns is None else list(columns)
        steady: dict = {"detected": bool(self.detected), "message": self.message(),
                        "more_strain": (None if self.more_strain is None
                                        else float(self.more_strain))}
        for c in cols:
            s = self.stats.get(c)
            ok = self.detected and s is not None and np.isfinite(s.mean)
            steady[c] = float(s.mean) if ok else None
            steady[c + "_err"] = (float(s.error) if ok and np.isfinite(s.error) else None)
            steady[c + "_neff"] = (float(s.n_effective) if ok and np.isfinite(s.n_effective)
                                   else None)
        window = {
            "method": "equilibration detection (max effective samples, Chodera 2016) per "
                      "key series; one window from the latest start; errors "
                      "sqrt(var g / n), or blocking if larger",
            "key_columns": [c for c in KEY_COLUMNS if c in self.starts],
            "first_row": int(self.start),
            "samples": int(self.n_samples),
            "strain_from": _finite_or_none(self.strain_from),
            "strain_to": _finite_or_none(self.strain_to),
            "start_set_by": self.start_set_by,
            "starts": {k: _finite_or_none(v) for k, v in self.starts.items()},
            "effective_samples": _finite_or_none(self.n_effective),
            "min_effective": self.min_effective,
            "max_drift_z": self.max_drift_z,
            "drift_z": {k: _finite_or_none(self.stats[k].drift_z) for k in self.starts
                        if k in self.stats},
            "g": {k: _finite_or_none(self.stats[k].g) for k in self.starts if k in self.stats},
            "reasons": list(self.reasons),
        }
        return steady, window


def _finite_or_none(v):
    return float(v) if v is not None and np.isfinite(v) else None


def _round_up(x: float) -> str:
    """Two significant digits, rounded up (an estimate of what is still needed)."""
    if x <= 0:
        return "0"
    e = math.floor(math.log10(x)) - 1
    return f"{math.ceil(x / 10 ** e - 1e-9) * 10 ** e:.{max(0, -e)}f}"


def _values(df: pd.DataFrame, col: str) -> np.ndarray:
    return pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=np.float64)


def steady_state(df: pd.DataFrame, columns: Sequence[str] | None = None,
                 key_columns: Sequence[str] = KEY_COLUMNS, strain_col: str = "strain",
                 min_strain: float | None = None, fraction: float = 1.0,
                 min_effective: float = MIN_EFFECTIVE,
                 max_drift_z: float = DRIFT_Z) -> SteadyState:
    """Detect the steady window of a sample table and average over it.

    Parameters
    ----------
    df : pandas.DataFrame
        One row per sample, equally spaced, in time order.
    columns : list of str, optional
        Columns to average over the window (default: the key columns present).
    key_columns : list of str
        Series whose stationarity decides the window; those missing from the table
        or without finite values are skipped.
    strain_col : str
        Strain of each sample (for the window bounds and the estimate of the
        strain still needed).
    min_strain : float, optional
        The window starts no earlier than this strain.
    fraction : float
        Without ``min_strain``: the window starts no earlier than the first of the
        last ``fraction`` of the samples (1 = anywhere).
    min_effective : float
        Effectively independent samples each key series needs.
    max_drift_z : float
        Largest |slope / standard error| over the window that is not a drift.

    Returns
    -------
    SteadyState
        Means and errors in the units of their columns; strains dimensionless.

    Raises
    ------
    ValueError
        For a ``fraction`` outside ``(0, 1]``.

    References
    ----------
    J. D. Chodera, J. Chem. Theory Comput. 12, 1799 (2016);
    H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989).

    Examples
    --------
    A relative viscosity that relaxes from 16 to 12 over a strain of about 0.5,
    with noise; the window starts once the transient is gone:

    >>> import numpy as np, pandas as pd
    >>> from lubdyn.analysis import steady_state
    >>> rng = np.random.default_rng(7)
    >>> strain = 0.005 * np.arange(2000)
    >>> df = pd.DataFrame({
    ...     "strain": strain,
    ...     "eta_r": 12 + 4 * np.exp(-strain / 0.5) + rng.normal(0.0, 1.0, 2000),
    ...     "shear_rate_eff": rng.normal(0.9, 0.02, 2000)})
    >>> st = steady_state(df)
    >>> st.detected, st.start_set_by, 0.5 < st.strain_from < 2.0
    (True, 'eta_r', True)
    >>> eta = st.stats["eta_r"]
    >>> round(eta.mean, 1), round(eta.error, 2)
    (12.0, 0.03)
    >>> steady, window = st.to_summary()
    >>> round(steady["eta_r"], 1), sorted(window["key_columns"])
    (12.0, ['eta_r', 'shear_rate_eff'])
    """
    n = len(df)
    keys = [c for c in key_columns if c in df.columns and np.isfinite(_values(df, c)).any()]
    cols = list(keys) if columns is None else [c for c in columns if c in df.columns]
    strain = (_values(df, strain_col) if strain_col in df.columns
              else np.arange(n, dtype=np.float64))
    if min_strain is not None:
        first = int(np.searchsorted(strain, min_strain, side="left"))
    else:
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {fraction}")
        first = n - int(math.ceil(fraction * n))
    min_window = int(math.ceil(min_effective))
    # candidate starts: the first half of the allowed range, so that a window always
    # keeps half of it (a short tail of a slow series looks uncorrelated and would
    # win the effective-sample count; a transient longer than that shows as a drift)
    last = min(n - min_window, first + (n - first) // 2)
    reasons: list[str] = []
    no_keys = False
    starts: dict = {}
    start_rows: dict = {}
    if not keys:
        reasons.append("none of the key series " + ", ".join(key_columns) + " was sampled")
        no_keys = True
    elif last < first or n - first < 3:
        reasons.append(f"only {max(n - first, 0)} samples in the allowed window, at least "
                       f"{min_window} needed")
    else:
        ncand = last - first + 1
        nskip = max(1, -(-ncand // MAX_CANDIDATES))
        for c in keys:
            x = _values(df, c)
            ok = np.isfinite(x)
            sub = x[first:]
            okf = ok[first:]
            if not okf.all():  # the detection needs a gap-free series: use its finite tail
                bad = np.nonzero(~okf)[0]
                lo = int(bad[-1]) + 1
            else:
                lo = 0
            if last - first - lo < 0 or len(sub) - lo < 3:
                reasons.append(f"{c} has only {len(sub) - lo} finite samples in the window")
                continue
            eq = detect_equilibration(sub[lo:], nskip=nskip, fast=False,
                                      last=last - first - lo)
            start_rows[c] = first + lo + eq.start
            starts[c] = float(strain[start_rows[c]])
    if start_rows:
        start_set_by = max(start_rows, key=lambda c: (start_rows[c], -keys.index(c)))
        start = start_rows[start_set_by]
    else:
        start_set_by, start = None, n
    window = df.iloc[start:]
    stats = {c: series_stats(_values(window, c)) for c in dict.fromkeys([*keys, *cols])}
    neff = min((stats[c].n_effective for c in start_rows), default=math.nan)
    few = [c for c in start_rows if not stats[c].n_effective >= min_effective]
    if few:
        reasons.append("too few effectively independent samples: " + ", ".join(
            f"{c} {stats[c].n_effective:.0f}" for c in few) + f" ({min_effective:g} needed)")
    drifting = [c for c in start_rows if abs(stats[c].drift_z) > max_drift_z]
    if drifting:
        reasons.append("drift over the window: " + ", ".join(
            f"{c} {stats[c].drift_z:+.1f} sigma" for c in drifting)
            + f" (slope in standard errors, at most {max_drift_z:g})")
    detected = not reasons
    more = None
    if not detected and not no_keys:
        more = _more_strain(df, strain, keys, start_rows, stats, start, first, drifting,
                            min_effective, min_strain, few)
    return SteadyState(
        detected=detected, start=int(start), n_rows=n,
        strain_from=float(strain[start]) if start < n else math.nan,
        strain_to=float(strain[-1]) if start < n else math.nan,
        start_set_by=start_set_by, starts=starts, stats=stats, n_effective=float(neff),
        reasons=tuple(reasons), more_strain=more, min_effective=min_effective,
        max_drift_z=max_drift_z)


def _more_strain(df, strain, keys, start_rows, stats, start, first, drifting,
                 min_effective, min_strain, few=()) -> float | None:
    """Further strain a run needs (an estimate).

    The correlation of each key series is measured over the whole allowed range
    (longer than the window, so less biased low); a steady window needs
    ``min_effective * g`` samples, and since the window may start anywhere in the
    first half of the range, the range needs twice that. A drifting run needs at
    least one such production length beyond its end; a run short of ``min_strain``
    must first reach it. A window with too few effectively independent samples
    (the series in ``few``) needs at least the strain that brings its own count to
    ``min_effective`` at its own correlation: its length times
    ``min_effective / n_effective - 1``. (The range's correlation can be shorter than
    the window's, and the range estimate alone then asked for one more sample.)"""
    n = len(df)
    if n < 2 or not np.isfinite(strain).all():
        return None
    ds = float(np.median(np.diff(strain)))
    if not ds > 0:
        return None
    lo = min(first, max(n - 3, 0))
    gs = [series_stats(_values(df.iloc[lo:], c)).g for c in keys]
    gs = [g for g in gs if np.isfinite(g)]
    g = max(gs) if gs else 1.0
    prod = min_effective * g * ds
    span = float(strain[-1] - strain[lo]) + ds
    pending = max(0.0, float(min_strain) - float(strain[-1])) if min_strain is not None else 0.0
    window = float(strain[-1] - strain[start]) + ds if start < n else 0.0
    short = [window * (min_effective / stats[c].n_effective - 1.0) for c in few
             if stats[c].n_effective > 0]
    return max(2.0 * prod - span, prod if drifting else ds, *short) + pending

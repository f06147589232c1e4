"""Quick-look figures of a run, rendered off-screen.

The figures are built on :class:`matplotlib.figure.Figure` with the Agg
canvas directly, so no GUI backend is touched and the global pyplot state of
the caller is left alone. Files are written atomically.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..analysis.statistics import linear_fit_slope
from .atomic import atomic_write_bytes

__all__ = ["observables_figure", "plot_observables", "plot_velocity_profile"]

OBSERVABLE_PANELS: tuple[tuple[str, str], ...] = (
    ("eta_r", r"relative viscosity $\eta_r$"),
    ("N1", r"first normal stress difference $N_1$"),
    ("N2", r"second normal stress difference $N_2$"),
    ("shear_rate_eff", r"bulk shear rate $\dot\gamma_{eff}$"),
)


def _save(fig: Figure, path: str | os.PathLike, dpi: int) -> Path:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", dpi=dpi)
    atomic_write_bytes(path, buf.getvalue())
    return Path(path)


def _message(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
            color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def observables_figure(df: pd.DataFrame,
                       columns: Sequence[tuple[str, str]] = OBSERVABLE_PANELS,
                       x: str = "strain", title: str | None = None,
                       steady=None) -> Figure:
    """The figure of :func:`plot_observables` (not saved); see there."""
    if x in df.columns:
        xs, xlabel = pd.to_numeric(df[x], errors="coerce").to_numpy(float), x
    elif "step" in df.columns:
        xs, xlabel = df["step"].to_numpy(float), "step"
    else:
        xs, xlabel = np.arange(len(df), dtype=float), "sample"
    ncols = 2
    nrows = max(1, int(np.ceil(len(columns) / ncols)))
    fig = Figure(figsize=(5.0 * ncols, 3.2 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, (col, label) in zip(axes, columns, strict=False):
        ax.set_title(label, fontsize="medium")
        if col not in df.columns:
            _message(ax, f"no column '{col}'")
            continue
        ys = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        ok = np.isfinite(xs) & np.isfinite(ys)
        if not ok.any():
            _message(ax, f"no finite values of '{col}'")
            continue
        ax.plot(xs[ok], ys[ok], lw=0.9)
        if steady is not None:
            _draw_window(ax, xs, col, steady)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(col)
        ax.grid(alpha=0.3)
    for ax in axes[len(columns):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    if steady is not None:
        msg = steady.message()
        fig.supxlabel(msg if len(msg) < 160 else msg[:157] + "...", fontsize="small",
                      color="0.25" if steady.detected else "C3")
    return fig


def _draw_window(ax, xs, col: str, steady) -> None:
    """Shade the steady window; draw its mean with the error band (if steady)."""
    if not 0 <= steady.start < len(xs) or not np.isfinite(xs[steady.start]):
        return
    x0, x1 = float(xs[steady.start]), float(np.nanmax(xs))
    colour = "C2" if steady.detected else "C3"
    ax.axvspan(x0, x1, color=colour, alpha=0.08, lw=0,
               label="steady window" if steady.detected else "not steady")
    st = steady.stats.get(col)
    if steady.detected and st is not None and np.isfinite(st.mean):
        err = st.error if np.isfinite(st.error) else 0.0
        ax.fill_between([x0, x1], st.mean - err, st.mean + err, color=colour, alpha=0.3,
                        lw=0)
        ax.hlines(st.mean, x0, x1, colors=colour, lw=1.2,
                  label=f"mean {st.mean:.4g} +- {err:.2g}")
    ax.legend(fontsize="x-small", loc="best")


def plot_observables(df: pd.DataFrame, path: str | os.PathLike,
                     columns: Sequence[tuple[str, str]] = OBSERVABLE_PANELS,
                     x: str = "strain", title: str | None = None, dpi: int = 120,
                     steady=None) -> Path:
    """Four panels of the rheological observables against strain.

    Parameters
    ----------
    df : pandas.DataFrame
        Sample table (e.g. from :func:`lubdyn.io.read_table`).
    path : path-like
        Output image (PNG unless the suffix says otherwise).
    columns : sequence of (column, label)
        Panels to draw, in order; a missing or all-NaN column gives an
        empty panel with a note instead of an error.
    x : str
        Abscissa column. If absent, ``step`` or else the row number is used.
    title : str, optional
        Figure title.
    dpi : int
        Resolution.
    steady : lubdyn.analysis.steady.SteadyState, optional
        The steady window of ``df`` (same rows): shaded, with each panel's mean and
        its error band when a steady state was detected (red, without means, when
        not); its verdict is written under the panels.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> import pandas as pd
    >>> from lubdyn.io import plot_observables
    >>> df = pd.DataFrame({"step": [1, 2, 3], "strain": [0.1, 0.2, 0.3],
    ...                    "eta_r": [2.0, 2.2, 2.1]})
    >>> plot_observables(df, d / "obs.png").name
    'obs.png'
    """
    return _save(observables_figure(df, columns, x, title, steady), path, dpi)


def plot_velocity_profile(z_bins, vx_mean, shear_rate_input: float, box_lz: float,
                          path: str | os.PathLike, wall_velocity=None,
                          vx_err=None, title: str | None = None, dpi: int = 120) -> Path:
    """Mean streamwise velocity against height, with the imposed profile.

    Parameters
    ----------
    z_bins : array_like, shape (nb,)
        Bin centres in z [length].
    vx_mean : array_like, shape (nb,)
        Mean x-velocity per bin [length/time]; NaN for empty bins.
    shear_rate_input : float
        Imposed shear rate [1/time]. The imposed profile is drawn as
        ``shear_rate_input * (z - box_lz / 2)`` (zero velocity in the
        mid-plane) unless ``wall_velocity`` is given.
    box_lz : float
        Box height [length].
    path : path-like
        Output image.
    wall_velocity : float or (float, float), optional
        Wall speeds: a pair ``(v_bottom, v_top)``, or a scalar ``U`` meaning
        ``(-U, +U)``. The imposed profile then joins the two walls.
    vx_err : array_like, shape (nb,), optional
        Error bars of ``vx_mean``.
    title : str, optional
        Figure title.
    dpi : int
        Resolution.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> import numpy as np
    >>> from lubdyn.io import plot_velocity_profile
    >>> z = np.linspace(1.0, 9.0, 5)
    >>> plot_velocity_profile(z, 0.1 * (z - 5.0), 0.1, 10.0, d / "v.png").name
    'v.png'
    """
    z = np.asarray(z_bins, dtype=float).ravel()
    v = np.asarray(vx_mean, dtype=float).ravel()
    if z.shape != v.shape:
        raise ValueError(f"z_bins and vx_mean differ in length ({z.size} vs {v.size})")
    fig = Figure(figsize=(5.0, 4.0), layout="constrained")
    ax = fig.subplots()
    ok = np.isfinite(z) & np.isfinite(v)
    if vx_err is not None:
        err = np.asarray(vx_err, dtype=float).ravel()
        ax.errorbar(z[ok], v[ok], yerr=err[ok], fmt="o", ms=4, capsize=2, label="simulation")
    else:
        ax.plot(z[ok], v[ok], "o", ms=4, label="simulation")
    zz = np.array([0.0, float(box_lz)])
    if wall_velocity is None:
        vv = shear_rate_input * (zz - 0.5 * box_lz)
        ax.plot(zz, vv, "k--", lw=1, label=rf"imposed, $\dot\gamma$ = {shear_rate_input:.4g}")
    else:
        walls = np.atleast_1d(np.asarray(wall_velocity, dtype=float))
        vb, vt = (-walls[0], walls[0]) if walls.size == 1 else (walls[0], walls[1])
        ax.plot(zz, [vb, vt], "k--", lw=1,
                label=rf"imposed by walls, $\dot\gamma$ = {(vt - vb) / box_lz:.4g}")
        ax.plot(zz, [vb, vt], "ks", ms=6, clip_on=False)
    slope, intercept = linear_fit_slope(z, v)
    if np.isfinite(slope):
        ax.plot(zz, slope * zz + intercept, "-", color="C3", lw=1,
                label=f"fit, slope = {slope:.4g}")
    ax.set_xlim(0.0, float(box_lz))
    ax.set_xlabel("z")
    ax.set_ylabel(r"$\langle v_x \rangle$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    if title:
        ax.set_title(title)
    return _save(fig, path, dpi)

"""Which viscosity is which: the stresses, the rates they are divided by, and slip.

A run between walls measures two shear stresses and two shear rates:

* the **bulk stress** ``sigma_xz`` (Irving-Kirkwood over the central slab) and the
  **wall stress** (the mean traction on the two walls);
* the **input rate** ``gdot_in`` (the wall speeds over the gap) and the
  **effective rate** ``gdot_eff`` (the slope of the particle velocity profile in
  the central slab). Particles slip at the walls, so ``gdot_eff < gdot_in``;
  ``slip = 1 - gdot_eff / gdot_in``.

Every combination is a relative viscosity ``stress / (eta gdot)``:

============== ============ =========== ============================================
column         stress       rate        note
============== ============ =========== ============================================
eta_r          bulk         gdot_eff    the suspension's viscosity (the paper's)
eta_r_wall_eff wall         gdot_eff    the same rate: comparable with eta_r
eta_r_in       bulk         gdot_in     includes the slip layer
eta_r_wall     wall         gdot_in     what a rheometer would report
============== ============ =========== ============================================

In steady state the stress is the same across the gap, so the bulk and the wall
values over the same rate agree (within their errors); the two rates differ by the
slip, which is why ``eta_r`` and ``eta_r_wall`` differ by tens of percent.
``N1`` and ``N2`` follow the same rule (no suffix: ``gdot_eff``; ``_in``: ``gdot_in``).

All of these are dimensionless (a stress [force/length^2] over a viscosity times a
rate [viscosity * 1/time]); the rates are in [1/time].
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["DEFINITIONS", "with_rate_columns"]

#: what each summary column is: stress / (eta * rate)
DEFINITIONS = {
    "eta_r": "bulk sigma_xz / (eta * shear_rate_eff)",
    "eta_r_wall_eff": "wall shear stress / (eta * shear_rate_eff)",
    "eta_r_in": "bulk sigma_xz / (eta * shear_rate_in)",
    "eta_r_wall": "wall shear stress / (eta * shear_rate_in)",
    "N1": "bulk (sigma_xx - sigma_zz) / (eta * shear_rate_eff)",
    "N2": "bulk (sigma_zz - sigma_yy) / (eta * shear_rate_eff)",
    "N1_in": "bulk (sigma_xx - sigma_zz) / (eta * shear_rate_in)",
    "N2_in": "bulk (sigma_zz - sigma_yy) / (eta * shear_rate_in)",
    "shear_rate_eff": "slope of the particle velocity profile in the central slab",
    "slip": "1 - shear_rate_eff / shear_rate_in",
}


def with_rate_columns(df: pd.DataFrame, shear_rate_in: float) -> pd.DataFrame:
    """The sample table with ``eta_r_wall_eff`` added (where it can be computed).

    ``eta_r_wall_eff = eta_r_wall * gdot_in / gdot_eff``, sample by sample: the wall
    stress divided by the same rate as the bulk ``eta_r`` of that sample.

    Parameters
    ----------
    df : pandas.DataFrame
        Sample table with ``eta_r_wall`` and ``shear_rate_eff`` (otherwise it is
        returned unchanged).
    shear_rate_in : float
        The input shear rate [1/time], in the units of the table's
        ``shear_rate_eff``; a ``shear_rate_in`` column (stress control: the rate
        varies) takes precedence, sample by sample.

    Returns
    -------
    pandas.DataFrame
        A copy with the dimensionless ``eta_r_wall_eff`` inserted after
        ``eta_r_wall`` (``nan`` where ``shear_rate_eff`` is 0); the input table
        itself if a column is missing or ``eta_r_wall_eff`` is already there.

    Examples
    --------
    With 20 % slip the bulk is sheared at 0.8 of the input rate, so the wall
    viscosity over the effective rate is larger by 1 / 0.8:

    >>> import pandas as pd
    >>> from lubdyn.analysis.viscosity import with_rate_columns
    >>> df = pd.DataFrame({"eta_r_wall": [8.0, 8.4], "shear_rate_eff": [0.8, 0.0]})
    >>> out = with_rate_columns(df, shear_rate_in=1.0)
    >>> list(out.columns)
    ['eta_r_wall', 'eta_r_wall_eff', 'shear_rate_eff']
    >>> out["eta_r_wall_eff"].round(6).tolist()
    [10.0, nan]
    """
    if "eta_r_wall" not in df.columns or "shear_rate_eff" not in df.columns \
            or "eta_r_wall_eff" in df.columns:
        return df
    wall = pd.to_numeric(df["eta_r_wall"], errors="coerce").to_numpy(np.float64)
    rate = pd.to_numeric(df["shear_rate_eff"], errors="coerce").to_numpy(np.float64)
    if "shear_rate_in" in df.columns:
        shear_rate_in = pd.to_numeric(df["shear_rate_in"], errors="coerce").to_numpy(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        val = np.where(rate != 0.0, wall * np.asarray(shear_rate_in, np.float64) / rate,
                       np.nan)
    out = df.copy()
    pos = list(out.columns).index("eta_r_wall") + 1
    out.insert(pos, "eta_r_wall_eff", val)
    return out

"""The row of one stress-controlled flow-curve run (:mod:`lubdyn.studies.stress_flow`).

The window is the last half of the run's samples (in time: with a rate that drops
the last half of the strain would be a shorter window). Over it:

* the mean rate is the strain the controller accumulated over the window divided
  by its duration, ``gdot = (gamma_end - gamma_start) / (t_end - t_start)`` [1/time]
  (the exact time average of the rate of every step, not of the sampled steps),
  and its error the standard error of the same ratio over four consecutive
  blocks of the window;
* ``1 + eta_r = sigma / (eta gdot)`` and ``gdot* = sigma* / (1 + eta_r)``, with the
  same relative error;
* ``eta_r_samples`` is the mean of the sampled ``eta_r`` column (the stress
  observable over the sample's rate) as a check of the above;
* the stress held: ``shear_stress_measured / sigma - 1`` (the controller's
  measured total stress of the sampled steps): its mean, its largest magnitude
  and the fraction of samples within 2 %.

``steady`` and ``more_strain`` are lubdyn's steady test of the run (summary.json).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .friction_jamming import ETA, add_contact_columns

__all__ = ["window_rate", "collect_stress_row"]


def window_rate(time, strain, blocks: int = 4) -> tuple[float, float]:
    """Mean rate ``d strain / d t`` over the samples given and the standard error
    of the same over ``blocks`` consecutive blocks (nan with fewer than 2 samples a
    block).

    >>> window_rate([0, 1, 2, 3, 4, 5, 6, 7, 8], [0, 2, 4, 6, 8, 10, 12, 14, 16])
    (2.0, 0.0)
    """
    t, g = np.asarray(time, float), np.asarray(strain, float)
    if t.size < 2 or t[-1] <= t[0]:
        return math.nan, math.nan
    mean = float((g[-1] - g[0]) / (t[-1] - t[0]))
    edges = np.linspace(0, t.size - 1, blocks + 1).round().astype(int)
    if np.any(np.diff(edges) < 1):
        return mean, math.nan
    rates = (g[edges[1:]] - g[edges[:-1]]) / (t[edges[1:]] - t[edges[:-1]])
    return mean, float(rates.std(ddof=1) / math.sqrt(blocks))


def collect_stress_row(case, out, error: str = "") -> dict:
    """The row (``STRESS_FIELDS``) of ``case`` from its run folder ``out``."""
    import pandas as pd

    from .stress_flow import STRESS_FIELDS

    out = Path(out)
    scene = case.scene()
    row = dict.fromkeys(STRESS_FIELDS, "")
    row.update(case=case.name, phi=case.phi, branch=case.branch,
               after=case.after.name if case.after else "", sigma_star=case.sigma_star,
               sigma=case.sigma, f_cl=case.f_cl, box=case.box, seed=case.seed,
               dt=scene["integrator"]["dt"], steps=scene["run"]["steps"], key=case.key(),
               error=error)
    summ_path = out / "summary.json"
    if summ_path.exists():
        summ = json.loads(summ_path.read_text())
        row["status"] = summ.get("status", "")
        row["N"] = summ.get("N", "")
        row["cpu_s"] = summ.get("cpu_time_s", "")
        st = summ.get("steady") or {}
        row["steady"] = bool(st.get("detected", False))
        more = st.get("more_strain")
        row["more_strain"] = "" if more is None else float(more)
    obs = out / "observables.csv"
    if obs.exists():
        df = pd.read_csv(obs)
        if len(df) >= 2:
            row["strain"] = float(df["strain"].iloc[-1] - df["strain"].iloc[0])
            w = df.iloc[len(df) // 2:]
            g, ge = window_rate(w["time"], w["strain"])
            row["gdot"], row["gdot_err"] = g, ge
            if g > 0:
                e = case.sigma / (ETA * g)
                row["one_plus_eta_r"], row["one_plus_eta_r_err"] = e, e * ge / g
                row["gdot_star"] = case.sigma_star / e
                row["gdot_star_err"] = row["gdot_star"] * ge / g
            row["eta_r_samples"] = float(w["eta_r"].mean())
            dev = w["shear_stress_measured"] / case.sigma - 1.0
            row["stress_dev_mean"] = float(dev.mean())
            row["stress_dev_max"] = float(dev.abs().max())
            row["stress_within_2pct"] = float((dev.abs() <= 0.02).mean())
            add_contact_columns(row, w, df, ("z_contact", "z_friction", "z_sliding"))
    if row["status"] == "":
        row["status"] = "failed"
    return row

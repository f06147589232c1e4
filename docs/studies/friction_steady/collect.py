"""Steady frictional means against phi, and the jamming fit through them
(docs/friction.md, "Steady frictional means").

usage: python docs/studies/friction_steady/collect.py [FOLDER]

Reads the per-run tables that ``analyse.py`` wrote under FOLDER (default: this
folder): ``summary.csv`` of phi 0.50 seed 3 in FOLDER itself, seed 1 in ``s1/``, and
one subfolder per continued run (``phi0.520_mu1_L10.7_s4/`` ...). Writes

* ``points.csv``: one row per run: phi, seed, strain reached, CPU, lubdyn's steady
  verdict, the window, ``1 + eta_r`` with its error ``sqrt(var g / n)`` and effective
  samples (steady runs), or the strain the test still asks for (the others); next to
  it the same packing's short-run transient mean (last half of its strain-1 to -6
  run, four-block error) from ``docs/studies/friction_replicas/cases.csv``;
* ``means.csv``: per phi, the steady mean over the steady packings (two: the mean,
  and half their difference as a rough replica error, with their difference in units
  of their combined per-run errors; one: that run's own error), the replica table's
  transient mean of the same point (``sd/sqrt(n)`` over its packings) and its ratio
  to the steady mean (the transient bias);
* ``fit.csv``: ``1 + eta_r = A (1 - phi/phi_J)^-2`` fitted through the steady means
  only, and for comparison through the transient replica means at the same phi and
  at every phi 0.45-0.56 (the replica study's fit). With two points the line through
  ``(1 + eta_r)^-1/2`` is exact: its error comes from the two points' errors alone
  (no chi2 to check it against).

All viscosities are ``1 + eta_r`` (dimensionless, eta_r the bulk particle shear
stress over ``eta * shear_rate_eff``); strains are dimensionless.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from lubdyn.studies.friction_report import fit_phi_j

HERE = Path(__file__).resolve().parent
REPLICAS = HERE.parent / "friction_replicas" / "cases.csv"


def _write(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _case(name: str) -> tuple[float, int]:
    """phi and seed from a case name ``phi0.520_mu1_L10.7_s4``."""
    parts = name.split("_")
    return float(parts[0][3:]), int(parts[-1][1:])


def summaries(folder: Path) -> list[Path]:
    return sorted(p for p in [folder / "summary.csv", *folder.glob("*/summary.csv")]
                  if p.is_file())


def point_rows(folder: Path) -> list[dict]:
    rep = pd.read_csv(REPLICAS)
    rep = rep[(rep["mu"] == 1.0) & np.isclose(rep["box"], 10.7)]
    rows = []
    for p in summaries(folder):
        s = pd.read_csv(p).iloc[0]
        phi, seed = _case(s["case"])
        t = rep[np.isclose(rep["phi"], phi) & (rep["seed"] == seed)]
        steady = bool(s["steady"])
        rows.append({
            "case": s["case"], "phi": phi, "seed": seed, "strain": float(s["strain"]),
            "cpu_s": float(s["cpu_s"]), "steady": steady,
            "more_strain": float(s["more_strain"]),
            "window_from": float(s["window_from"]) if steady else math.nan,
            "window_to": float(s["window_to"]) if steady else math.nan,
            "effective_samples": float(s["effective_samples"]) if steady else math.nan,
            "one_plus_eta_r": float(s["one_plus_eta_r"]),
            "one_plus_eta_r_err": float(s["one_plus_eta_r_err"]),
            "transient_strain": float(t["strain"].iloc[0]) if len(t) else math.nan,
            "transient_mean": 1.0 + float(t["eta_r_last_half"].iloc[0]) if len(t) else math.nan,
            "transient_err": float(t["eta_r_last_half_err"].iloc[0]) if len(t) else math.nan,
        })
    return rows


def mean_rows(points: list[dict]) -> list[dict]:
    rep = pd.read_csv(REPLICAS)
    rep = rep[(rep["mu"] == 1.0) & np.isclose(rep["box"], 10.7)]
    out = []
    for phi in sorted({r["phi"] for r in points}):
        st = [r for r in points if r["phi"] == phi and r["steady"]]
        t = 1.0 + rep[np.isclose(rep["phi"], phi)]["eta_r_last_half"].to_numpy(float)
        tm, te = float(t.mean()), float(t.std(ddof=1) / math.sqrt(t.size))
        row = {"phi": phi, "steady_packings": len(st),
               "seeds": " ".join(str(r["seed"]) for r in st)}
        if len(st) == 0:
            m = e = z = math.nan
        elif len(st) == 1:
            m, e, z = st[0]["one_plus_eta_r"], st[0]["one_plus_eta_r_err"], math.nan
        else:
            v = np.array([r["one_plus_eta_r"] for r in st])
            ev = np.array([r["one_plus_eta_r_err"] for r in st])
            m = float(v.mean())
            e = float(v.std(ddof=1) / math.sqrt(v.size))  # two: half the difference
            z = float(abs(v[0] - v[1]) / math.hypot(*ev[:2])) if v.size == 2 else math.nan
        row.update({"steady_mean": m, "steady_err": e, "packings_differ_by_errors": z,
                    "transient_packings": int(t.size), "transient_mean": tm,
                    "transient_err": te,
                    "transient_over_steady": tm / m if np.isfinite(m) else math.nan,
                    "transient_over_steady_err": (tm / m) * math.hypot(te / tm, e / m)
                    if np.isfinite(m) else math.nan})
        out.append(row)
    return out


def fit_two_or_more(phi, one_plus, err) -> dict:
    """The exponent-2 fit of ``lubdyn.studies.friction_report.fit_phi_j``; with two
    points its error from the two points' errors (fit_phi_j gives nan there: a
    line through two points has no chi2)."""
    phi, one_plus, err = (np.asarray(x, float) for x in (phi, one_plus, err))
    f = fit_phi_j(phi, one_plus - 1.0, err)
    if phi.size == 2:
        y = one_plus ** -0.5
        sy = 0.5 * one_plus ** -1.5 * err
        c1 = (y[1] - y[0]) / (phi[1] - phi[0])
        c0 = y[0] - c1 * phi[0]
        # phi_J = -c0/c1 = phi0 - y0 (phi1 - phi0) / (y1 - y0)
        d = phi[1] - phi[0]
        dy = y[1] - y[0]
        g0 = -d / dy - y[0] * d / dy ** 2          # d phi_J / d y0
        g1 = y[0] * d / dy ** 2                    # d phi_J / d y1
        f["phi_J_err"] = float(math.hypot(g0 * sy[0], g1 * sy[1]))
        assert math.isclose(-c0 / c1, f["phi_J"], rel_tol=1e-10)
    return f


def fit_rows(means: list[dict]) -> list[dict]:
    rep = pd.read_csv(REPLICAS)
    rep = rep[(rep["mu"] == 1.0) & np.isclose(rep["box"], 10.7)]
    ok = [m for m in means if np.isfinite(m["steady_mean"])]
    rows = []

    def add(what, pts, vals, errs):
        if len(pts) < 2:
            return
        f = fit_two_or_more(pts, vals, errs)
        rows.append({"what": what, "n": len(pts), "phis": " ".join(f"{p:.2f}" for p in pts),
                     "phi_J": f["phi_J"], "phi_J_err": f["phi_J_err"],
                     "chi2_dof": f["chi2_dof"], "A": f["A"]})

    add("steady means (packing mean or one packing; errors as in means.csv)",
        [m["phi"] for m in ok], [m["steady_mean"] for m in ok], [m["steady_err"] for m in ok])
    two = [m for m in ok if m["steady_packings"] >= 2]
    if len(two) < len(ok):
        add("steady means of two or more packings only (errors: half their difference)",
            [m["phi"] for m in two], [m["steady_mean"] for m in two],
            [m["steady_err"] for m in two])
    add("transient replica means at the same phi (sd/sqrt(n))",
        [m["phi"] for m in ok], [m["transient_mean"] for m in ok],
        [m["transient_err"] for m in ok])
    allphi = sorted(set(rep["phi"].round(3)))
    tm, te = [], []
    for p in allphi:
        t = 1.0 + rep[np.isclose(rep["phi"], p)]["eta_r_last_half"].to_numpy(float)
        tm.append(float(t.mean()))
        te.append(float(t.std(ddof=1) / math.sqrt(t.size)))
    add("transient replica means, every phi (the replica study's fit)", allphi, tm, te)
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder = Path(argv[0]) if argv else HERE
    pts = point_rows(folder)
    means = mean_rows(pts)
    fits = fit_rows(means)
    _write(folder / "points.csv", pts)
    _write(folder / "means.csv", means)
    if fits:
        _write(folder / "fit.csv", fits)
    for name, rows in (("points", pts), ("means", means), ("fit", fits)):
        print(f"== {name}")
        for r in rows:
            print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in r.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

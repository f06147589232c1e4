"""Rate control at phi 0.57-0.58 against the stress-controlled curves (docs/friction.md).

Reads the rate-controlled cases (``phi057_cases.csv``, rows of
:mod:`lubdyn.studies.flow_curve`) and the stress-controlled return-map cases
(``docs/studies/stress_flow_returnmap/cases.csv``, branch ``fresh`` only) and writes,
next to this file:

(and the longer runs of ``phi057_cases_strain2.csv`` if it exists, column ``run``)
* ``phi057.csv``: the rate-controlled points (gdot*, sigma* = (1 + eta_r) gdot*,
  1 + eta_r, frictional fraction, strain, steady, cpu_s), value = mean over the last
  half of the strain, error = standard error of four block means (one run);
* ``phi057_compare.csv``: per point, the stress-controlled curve of the same packing
  and phi read at the point's sigma* (``gdot*`` and ``1 + eta_r`` interpolated
  linearly in ln sigma* between the two neighbouring stresses, errors likewise), and
  every sigma* at which that piecewise log-log curve passes the imposed gdot*
  (its branches at that rate);
* ``phi057.md``: the two tables.

    python docs/studies/flow_curves_returnmap/phi057.py

Examples
--------
>>> crossings([(1.0, 0.01), (2.0, 0.02), (4.0, 0.005)], 0.01)  # half way in ln g
[1.0, 2.828427124746]
>>> round(interp([(1.0, 10.0), (4.0, 40.0)], 2.0), 6)           # half way in ln s
25.0
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
STRESS = HERE.parent / "stress_flow_returnmap" / "cases.csv"


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def interp(pts, s: float) -> float:
    """``y`` at ``s`` from points ``(s_i, y_i)`` sorted in ``s``, linear in ``ln s``
    (NaN outside their range)."""
    for (s1, y1), (s2, y2) in zip(pts, pts[1:]):
        if s1 <= s <= s2:
            w = math.log(s / s1) / math.log(s2 / s1)
            return y1 + w * (y2 - y1)
    return math.nan


def crossings(pts, g: float) -> list:
    """Every ``sigma*`` at which the curve ``gdot*(sigma*)`` (points ``(s_i, g_i)``
    sorted in ``s``, piecewise linear in ``ln s`` and ``ln g``) equals ``g``."""
    out = []
    lg = math.log(g)
    for (s1, g1), (s2, g2) in zip(pts, pts[1:]):
        a, b = math.log(g1), math.log(g2)
        if a == b:
            continue
        w = (lg - a) / (b - a)
        if 0.0 <= w < 1.0 or (w == 1.0 and (s2, g2) == pts[-1]):
            out.append(round(math.exp(math.log(s1) + w * math.log(s2 / s1)), 12))
    return out


def stress_curves():
    """{(phi, seed): [(sigma*, gdot*, gdot*_err, 1+eta_r, err)]} of the fresh branch."""
    cv = {}
    with open(STRESS) as fh:
        for r in csv.DictReader(fh):
            if r["branch"] != "fresh" or r["status"] != "completed":
                continue
            cv.setdefault((round(_f(r["phi"]), 3), int(r["seed"])), []).append(
                (_f(r["sigma_star"]), _f(r["gdot_star"]), _f(r["gdot_star_err"]),
                 _f(r["one_plus_eta_r"]), _f(r["one_plus_eta_r_err"])))
    return {k: sorted(v) for k, v in cv.items()}


def rate_points(path, run: str = "0.5"):
    pts = []
    if not Path(path).exists():
        return pts
    with open(path) as fh:
        for r in csv.DictReader(fh):
            if r["status"] != "completed":
                continue
            g = _f(r["gdot_star"])
            e, ee = 1.0 + _f(r["eta_r_last_half"]), _f(r["eta_r_last_half_err"])
            zc, zf = _f(r["z_contact"]), _f(r["z_friction"])
            pts.append(dict(phi=round(_f(r["phi"]), 3), seed=int(r["seed"]), run=run,
                            gdot_star=g,
                            sigma_star=e * g, sigma_star_err=ee * g, one_plus_eta_r=e,
                            one_plus_eta_r_err=ee, frictional=zf / zc if zc > 0 else 0.0,
                            contact_load_max=_f(r["contact_load_max"]),
                            strain=_f(r["strain"]), steady=r["steady"],
                            more_strain=_f(r["more_strain"]), cpu_s=_f(r["cpu_s"])))
    return sorted(pts, key=lambda p: (p["phi"], p["seed"], p["run"], p["gdot_star"]))


def compare(p, curve) -> dict:
    s = p["sigma_star"]
    g = interp([(c[0], math.log(c[1])) for c in curve], s)
    ge = interp([(c[0], c[2] / c[1]) for c in curve], s)          # relative error
    e = interp([(c[0], math.log(c[3])) for c in curve], s)
    ee = interp([(c[0], c[4] / c[3]) for c in curve], s)
    row = dict(phi=p["phi"], seed=p["seed"], run=p["run"], gdot_star=p["gdot_star"], sigma_star=s,
               sigma_star_err=p["sigma_star_err"], one_plus_eta_r=p["one_plus_eta_r"],
               one_plus_eta_r_err=p["one_plus_eta_r_err"],
               stress_gdot_star=math.exp(g) if g == g else math.nan,
               stress_gdot_star_err=math.exp(g) * ge if g == g else math.nan,
               stress_one_plus_eta_r=math.exp(e) if e == e else math.nan,
               stress_one_plus_eta_r_err=math.exp(e) * ee if e == e else math.nan,
               stress_sigma_at_gdot=" ".join(f"{x:.3g}" for x in
                                             crossings([(c[0], c[1]) for c in curve],
                                                       p["gdot_star"])),
               stress_range=f"{curve[0][0]:g}-{curve[-1][0]:g}")
    if e == e:
        d = p["one_plus_eta_r"] - row["stress_one_plus_eta_r"]
        err = math.hypot(p["one_plus_eta_r_err"], row["stress_one_plus_eta_r_err"])
        row["ratio"] = p["one_plus_eta_r"] / row["stress_one_plus_eta_r"]
        row["diff_over_err"] = d / err
    else:
        row["ratio"] = row["diff_over_err"] = math.nan
    return row


def add_slopes(pts) -> None:
    """``slope``: ``d ln sigma* / d ln gdot*`` to the next rate of the same phi,
    packing and run length, with the error from the two points' relative errors
    (empty at the last rate). Above 1 the viscosity grows with the rate; a value
    below 0 would be a stress that falls while the rate grows."""
    for p in pts:
        p["slope"] = p["slope_err"] = math.nan
    for p, q in zip(pts, pts[1:]):
        if (p["phi"], p["seed"], p["run"]) != (q["phi"], q["seed"], q["run"]):
            continue
        d = math.log(q["gdot_star"] / p["gdot_star"])
        p["slope"] = math.log(q["sigma_star"] / p["sigma_star"]) / d
        p["slope_err"] = math.hypot(p["sigma_star_err"] / p["sigma_star"],
                                    q["sigma_star_err"] / q["sigma_star"]) / d


def _w(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _g(x, n=3) -> str:
    return "" if x != x else f"{x:.{n}g}"


def main() -> int:
    pts = rate_points(HERE / "phi057_cases.csv") + rate_points(
        HERE / "phi057_cases_strain2.csv", "2")
    add_slopes(pts)
    cv = stress_curves()
    cmp_rows = [compare(p, cv[(p["phi"], p["seed"])]) for p in pts
                if (p["phi"], p["seed"]) in cv]
    _w(HERE / "phi057.csv", pts)
    _w(HERE / "phi057_compare.csv", cmp_rows)
    md = ["| phi | packing | run strain | gdot* | sigma* | 1 + eta_r | frictional | largest load | strain "
          "| steady | CPU-s | d ln sigma* / d ln gdot* (to next) |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for p in pts:
        md.append(f"| {p['phi']} | {p['seed']} | {p['run']} | {p['gdot_star']:g} | "
                  f"{_g(p['sigma_star'])} ± {_g(p['sigma_star_err'], 2)} | "
                  f"{_g(p['one_plus_eta_r'])} ± {_g(p['one_plus_eta_r_err'], 2)} | "
                  f"{p['frictional']:.2f} | {p['contact_load_max']:.3f} | "
                  f"{p['strain']:.2f} | {'yes' if p['steady'] == 'True' else 'no'} | "
                  f"{p['cpu_s']:.0f} | "
                  + (f"{p['slope']:+.2f} ± {p['slope_err']:.2f} |" if p["slope"] == p["slope"]
                     else " |"))
    md += ["", "| phi | packing | run strain | gdot* (rate control) | sigma* (rate control) | "
           "stress control at that sigma*: gdot* | its 1 + eta_r | rate / stress 1 + eta_r "
           "| (rate - stress) / error | stress-controlled sigma* where gdot* is the imposed "
           "one |", "|---|---|---|---|---|---|---|---|---|---|"]
    for c in cmp_rows:
        md.append(f"| {c['phi']} | {c['seed']} | {c['run']} | {c['gdot_star']:g} | "
                  f"{_g(c['sigma_star'])} ± {_g(c['sigma_star_err'], 2)} | "
                  f"{_g(c['stress_gdot_star'])} ± {_g(c['stress_gdot_star_err'], 2)} | "
                  f"{_g(c['stress_one_plus_eta_r'])} ± {_g(c['stress_one_plus_eta_r_err'], 2)} | "
                  f"{_g(c['ratio'])} | {_g(c['diff_over_err'], 2)} | "
                  f"{c['stress_sigma_at_gdot'] or 'none in ' + c['stress_range']} |")
    (HERE / "phi057.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

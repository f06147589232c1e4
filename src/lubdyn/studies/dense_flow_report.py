"""Critical-load flow curves above phi = 0.56: looking for discontinuous thickening.

The runs are those of :mod:`lubdyn.studies.flow_curve` (rate control) and
:mod:`lubdyn.studies.stress_flow` (stress control) at phi = 0.60 and 0.62, which
the packing generator reaches by compression (:mod:`lubdyn.packing.compress`),
with the law parameters of the curves at phi = 0.50-0.598 (so they overlay). This
module reads their tables from one folder,

* ``DIR/cases.csv``: rows of :mod:`lubdyn.studies.flow_curve`;
* ``DIR/stress_cases.csv``: rows of :mod:`lubdyn.studies.stress_flow` (optional),

and writes ``DIR/curves.csv`` (every point of both controls, with the local slope
to the next point of its curve), ``DIR/tables.md`` and ``DIR/dense_flow.png`` (the
new curves over the earlier ones, read from ``docs/studies/flow_curves/curves.csv``
and ``docs/studies/stress_flow/curves.csv``).

The S-shape test. At imposed rate, between neighbouring rates ``g1 < g2`` of one
curve,

    d ln sigma / d ln gdot = 1 + ln(E2 / E1) / ln(g2 / g1),   E = 1 + eta_r,

with the error ``hypot(dE1/E1, dE2/E2) / ln(g2/g1)`` from the points' errors (each
the standard error of four block means of its window); a negative slope beyond
its error (``slope + err < 0``) is the stress falling while the rate grows, the
middle branch of an S-shaped curve. At imposed stress the test is a rate that
falls beyond the error bars (:func:`lubdyn.studies.stress_flow_report.slope`).

::

    python -m lubdyn.studies.dense_flow_report docs/studies/dense_flow

Examples
--------
>>> v, e, falls = rate_slope(0.01, 100.0, 5.0, 0.02, 300.0, 10.0)
>>> round(v, 3), round(e, 3), falls     # E triples while the rate doubles
(2.585, 0.087, False)
>>> rate_slope(0.01, 300.0, 5.0, 0.02, 100.0, 5.0)[2]
True
"""

from __future__ import annotations

import csv
import math
import sys
from itertools import pairwise
from pathlib import Path

from . import flow_curve_report as fcr
from . import stress_flow_report as sfr
from .friction_jamming import read_rows

__all__ = ["rate_slope", "rate_points", "classify", "write_report", "markdown_tables",
           "main"]

FIELDS = ("control", "phi", "curve", "gdot_star", "gdot_star_err", "sigma_star",
          "sigma_star_err", "one_plus_eta_r", "err", "frictional_fraction", "steady",
          "slope_to_next", "slope_err", "falls_beyond_errors", "contact_load_max",
          "min_gap", "case")


def rate_slope(g1, e1, de1, g2, e2, de2) -> tuple[float, float, bool]:
    """``(d ln sigma / d ln gdot, its error, falls)`` between two rate-controlled
    points ``(gdot*, 1 + eta_r ± err)``, ``g1 < g2``; ``falls``: the slope is
    negative by more than its error."""
    d = math.log(g2 / g1)
    val = 1.0 + math.log(e2 / e1) / d
    err = math.hypot(de1 / e1, de2 / e2) / d
    return val, err, bool(val + err < 0.0)


def rate_points(rows) -> dict:
    """``{(phi, seed): [point, ...]}`` of :func:`lubdyn.studies.flow_curve_report.curves`,
    each finite-rate point but the last with ``slope``, ``slope_err``, ``falls``."""
    cv = fcr.curves(rows)
    for pts in cv.values():
        fin = [p for p in pts if 0.0 < p["g"] < math.inf and math.isfinite(p["E"])]
        for a, b in pairwise(fin):
            a["slope"], a["slope_err"], a["falls"] = rate_slope(a["g"], a["E"], a["err"],
                                                                b["g"], b["E"], b["err"])
    return cv


def classify(pts: list) -> str:
    """The flow curve of one phi and seed, with its error bars: ``"S-shaped"`` when
    the stress falls beyond the errors between neighbouring rates; ``"stress falls
    within the errors"`` when it falls but not beyond them; else the label of
    :func:`lubdyn.studies.flow_curve_report.summarise` (which has no errors)."""
    if any(p.get("falls") for p in pts):
        return "S-shaped (beyond the errors)"
    kind = fcr.summarise(pts)["kind"]
    if fcr.summarise(pts)["stress_falls"]:
        return "stress falls within the errors"
    return kind


def _num(x, fmt=".4g") -> str:
    return "" if not (isinstance(x, float) and math.isfinite(x)) else format(x, fmt)


def _rows(cv: dict, spts: dict) -> list:
    out = []
    for (phi, seed), pts in cv.items():
        for p in pts:
            r = p["row"]
            out.append({"control": "rate", "phi": phi, "curve": f"seed {seed}",
                        "gdot_star": p["g"], "gdot_star_err": "",
                        "sigma_star": _num(p["sigma"]),
                        "sigma_star_err": _num(p["err"] * p["g"]) if math.isfinite(p["g"])
                        else "", "one_plus_eta_r": _num(p["E"]), "err": _num(p["err"], ".2g"),
                        "frictional_fraction": _num(p["f"], ".3f"), "steady": p["steady"],
                        "slope_to_next": _num(p.get("slope", math.nan), ".3f"),
                        "slope_err": _num(p.get("slope_err", math.nan), ".3f"),
                        "falls_beyond_errors": p.get("falls", ""),
                        "contact_load_max": r.get("contact_load_max", ""),
                        "min_gap": r.get("min_gap", ""), "case": p["case"]})
    for (phi, br), pts in sorted(spts.items()):
        for p in pts:
            out.append({"control": "stress", "phi": phi, "curve": br,
                        "gdot_star": _num(p["g"]), "gdot_star_err": _num(p["ge"], ".2g"),
                        "sigma_star": p["s"], "sigma_star_err": "",
                        "one_plus_eta_r": _num(p["E"]), "err": _num(p["Ee"], ".2g"),
                        "frictional_fraction": _num(p["f"], ".3f"), "steady": p["steady"],
                        "slope_to_next": _num(p.get("slope", math.nan), ".3f"),
                        "slope_err": _num(p.get("slope_err", math.nan), ".3f"),
                        "falls_beyond_errors": p.get("beyond", ""),
                        "contact_load_max": p.get("load", ""), "min_gap": p.get("gap", ""),
                        "case": p["case"]})
    return out


def _stress_points(folder: Path) -> dict:
    table = folder / "stress_cases.csv"
    if not table.exists():
        return {}
    rows = read_rows(table)
    pts = sfr.points(rows)
    extra = {r["case"]: r for r in rows}
    for ps in pts.values():
        for p in ps:
            r = extra.get(p["case"], {})
            p["load"], p["gap"] = r.get("contact_load_max", ""), r.get("min_gap", "")
    return pts


def markdown_tables(cv: dict, spts: dict) -> str:
    """The rate-controlled table (with the slope column) and the stress-controlled
    one."""
    lines = ["| phi | seed | gdot* | 1 + eta_r | sigma* | frictional | d ln sigma / d ln gdot "
             "(to next) | max F_n/(k_n delta_c a_e) | min gap [a] | strain | steady | "
             "more strain | CPU s |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (phi, seed), pts in cv.items():
        for p in pts:
            r = p["row"]
            sl = ("" if "slope" not in p else f"{p['slope']:+.2f} ± {p['slope_err']:.2f}"
                  + (" (falls beyond the errors)" if p["falls"] else ""))
            state = fcr.steady_cell(p)
            lines.append(
                f"| {phi:.2f} | {seed} | {p['g']:g} | {p['E']:.3g} ± {p['err']:.2g} | "
                f"{p['sigma']:.3g} | {p['f']:.2f} | {sl} | "
                f"{fcr._f(r['contact_load_max']):.2g} | {fcr._f(r['min_gap']):.1e} | "
                f"{fcr._f(r['strain']):.2g} | {state} | {fcr._f(r.get('more_strain')):.2g} | "
                f"{fcr._f(r['cpu_s']):.0f} |")
    lines += ["", "| phi | seed | 1 + eta_r frictionless | constant friction | "
              "steepest d ln eta / d ln sigma | stress falls with rate | beyond the errors | "
              "flow curve |", "|---|---|---|---|---|---|---|---|"]
    for (phi, seed), pts in cv.items():
        s = fcr.summarise(pts)
        lines.append(f"| {phi:.2f} | {seed} | {s['E_frictionless']:.3g} | "
                     f"{s['E_friction']:.3g} | {s['slope_max']:.2f} | "
                     f"{'yes' if s['stress_falls'] else 'no'} | "
                     f"{'yes' if any(p.get('falls') for p in pts) else 'no'} | "
                     f"{classify(pts)} |")
    if spts:
        lines += ["", sfr.markdown_tables(spts, []).rstrip("\n")]
    return "\n".join(lines) + "\n"


def _figure(cv: dict, spts: dict, old_rate: Path, old_stress: Path, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.2))
    grey = {0.5: "0.8", 0.54: "0.7", 0.56: "0.6", 0.58: "0.5", 0.598: "0.4"}
    if old_rate.exists():
        for r in read_rows(old_rate):
            g, s, e = fcr._f(r["gdot_star"]), fcr._f(r["sigma_star"]), fcr._f(r["one_plus_eta_r"])
            if 0 < g < math.inf and r["seed"] == "1":
                c = grey.get(round(fcr._f(r["phi"]), 3), "0.5")
                axes[0].plot(s, e, "o", color=c, ms=3)
                axes[1].plot(s, g, "o", color=c, ms=3)
    if old_stress.exists():
        for r in read_rows(old_stress):
            if r["branch"] == "fresh":
                c = grey.get(round(fcr._f(r["phi"]), 3), "0.5")
                axes[0].plot(fcr._f(r["sigma_star"]), fcr._f(r["one_plus_eta_r"]), "^",
                             color=c, ms=3)
                axes[1].plot(fcr._f(r["sigma_star"]), fcr._f(r["gdot_star"]), "^",
                             color=c, ms=3)
    colours = {0.6: "tab:blue", 0.62: "tab:red"}
    for (phi, seed), pts in cv.items():
        c = colours.get(round(phi, 3), "tab:green")
        fin = [p for p in pts if 0.0 < p["g"] < math.inf and math.isfinite(p["E"])]
        ls = "-" if seed == 1 else "--"
        axes[0].errorbar([p["sigma"] for p in fin], [p["E"] for p in fin],
                         yerr=[p["err"] for p in fin], color=c, marker="o", ls=ls,
                         label=f"phi = {phi:.2f}, rate control, seed {seed}")
        axes[1].plot([p["sigma"] for p in fin], [p["g"] for p in fin], color=c, marker="o",
                     ls=ls)
        s = fcr.summarise(pts)
        for val, lst in ((s["E_frictionless"], ":"), (s["E_friction"], "--")):
            if math.isfinite(val):
                axes[0].axhline(val, color=c, ls=lst, lw=0.8)
    for (phi, br), pts in sorted(spts.items()):
        c = colours.get(round(phi, 3), "tab:green")
        ok = [p for p in pts if math.isfinite(p["g"]) and p["g"] > 0]
        axes[0].errorbar([p["s"] for p in ok], [p["E"] for p in ok],
                         yerr=[p["Ee"] for p in ok], color=c, marker="^", mfc="none", ls="-.",
                         label=f"phi = {phi:.2f}, stress control, {br}")
        axes[1].errorbar([p["s"] for p in ok], [p["g"] for p in ok],
                         yerr=[p["ge"] for p in ok], color=c, marker="^", mfc="none", ls="-.")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("sigma* = sigma / (F_CL / 6 pi a^2)")
    axes[0].set_ylabel("1 + eta_r")
    axes[0].set_title("grey: phi 0.50-0.598 (earlier studies); dotted/dashed: limits",
                      fontsize=8)
    axes[1].set_ylabel("gdot* = F_v / F_CL")
    axes[1].set_title("S-shape: the rate falls while the stress grows", fontsize=8)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle("critical load model, mu = 1, bidisperse 1:1.4, Lees-Edwards, N ~ 120",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(folder, old="docs/studies", plot: bool = True) -> tuple[dict, dict]:
    """Write ``curves.csv``, ``tables.md`` and ``dense_flow.png`` in ``folder``;
    returns the rate- and stress-controlled points."""
    folder, old = Path(folder), Path(old)
    cv = rate_points(read_rows(folder / "cases.csv"))
    spts = _stress_points(folder)
    with open(folder / "curves.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(_rows(cv, spts))
    (folder / "tables.md").write_text(markdown_tables(cv, spts))
    if plot:
        _figure(cv, spts, old / "flow_curves" / "curves.csv", old / "stress_flow" / "curves.csv",
                folder / "dense_flow.png")
    return cv, spts


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (1, 2):
        print("usage: python -m lubdyn.studies.dense_flow_report DIR [OLD_STUDIES_DIR]",
              file=sys.stderr)
        return 2
    cv, spts = write_report(*argv)
    print((Path(argv[0]) / "tables.md").read_text())
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""Tables and the figure of the stress-controlled flow curves (docs/friction.md).

From a ``cases.csv`` of :mod:`lubdyn.studies.stress_flow`, per volume fraction and
branch (``fresh``: each stress from a fresh packing; ``up`` / ``down``: the sweep,
each stress from the previous one's final state; ``cont``: each fresh run continued
at its stress, a later window):

* the points ``(sigma*, gdot*, 1 + eta_r)`` with their errors (the block errors of
  the window rate, :mod:`lubdyn.studies.stress_flow_rows`), the frictional
  fraction ``f = z_friction / z_contact``, whether lubdyn's steady test found the
  run steady, and how well the stress was held;
* between neighbouring stresses of a branch, the slope ``d ln gdot* / d ln sigma*``
  with its error (the two points' relative errors in quadrature over ``d ln
  sigma*``; at a fixed ``phi`` ``d ln gdot* = d ln gdot`` up to ``d ln sigma*``,
  i.e. ``d ln gdot / d ln sigma = slope`` at fixed ``F_CL``). A negative slope is
  the middle branch of an S-shaped curve; it counts as **beyond the error bars**
  when the upper end of the higher stress's error bar is below the lower end of
  the lower stress's (``g2 + e2 < g1 - e1``);
* hysteresis: at every stress run both up and down, the difference of ``gdot*``
  (down minus up) in units of the combined error.

The rate-controlled points of :mod:`lubdyn.studies.flow_curve` (their
``curves.csv``) are drawn on the same axes, and compared point by point
(:func:`compare`): at each stress-controlled ``sigma*`` inside the range of the
rate-controlled frictional points of the same ``phi``, their ``1 + eta_r``
interpolated linearly in ``ln sigma*`` (error likewise), the ratio and the
difference in combined errors; below that range, a point with under 2 % frictional
contacts is compared with the frictionless rate-controlled run (``gdot* = 0``). Where
the flow is unique the two controls of the same model give the same curve.

::

    python -m lubdyn.studies.stress_flow_report DIR [RATE_DIR]

writes ``DIR/curves.csv`` (the points with the slope to the next stress),
``DIR/hysteresis.csv``, ``DIR/compare.csv``, ``DIR/tables.md`` and
``DIR/stress_flow.png``
(``RATE_DIR`` default ``docs/studies/flow_curves``).

Examples
--------
>>> s, e, beyond = slope(1.0, 2.0, 0.1, 2.0, 1.0, 0.1)
>>> round(s, 6), beyond
(-1.0, True)
"""

from __future__ import annotations

import csv
import math
import sys
from itertools import pairwise
from pathlib import Path

from .friction_jamming import read_rows

__all__ = ["slope", "points", "hysteresis", "compare", "write_report", "markdown_tables",
           "main"]


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def slope(s1, g1, e1, s2, g2, e2) -> tuple[float, float, bool]:
    """``(d ln g / d ln s, its error, beyond)`` between ``(s1, g1 ± e1)`` and
    ``(s2, g2 ± e2)``, ``s1 < s2``; ``beyond``: the rate falls by more than the
    error bars (``g2 + e2 < g1 - e1``)."""
    d = math.log(s2 / s1)
    val = math.log(g2 / g1) / d
    err = math.hypot(e1 / g1, e2 / g2) / d
    return val, err, bool(g2 + e2 < g1 - e1)


def points(rows) -> dict:
    """``{(phi, branch): [point, ...]}`` sorted by stress (packings other than seed 1
    are branches of their own, e.g. ``"fresh (seed 2)"``); a point is a dict with
    ``s`` (sigma*), ``g`` (gdot*), ``ge``, ``E`` (1 + eta_r), ``Ee``, ``f``, ``steady``,
    ``hold`` (fraction of samples within 2 % of sigma), ``dev`` (mean measured
stress over sigma, minus 1), ``status`` and ``case``; each
    point but the last has ``slope``, ``slope_err`` and ``beyond`` to the next."""
    out: dict = {}
    for r in rows:
        zc, zf = _f(r.get("z_contact")), _f(r.get("z_friction"))
        seed = str(r.get("seed", "1") or "1")
        br = r["branch"] if seed == "1" else f"{r['branch']} (seed {seed})"
        out.setdefault((round(_f(r["phi"]), 4), br), []).append({
            "s": _f(r["sigma_star"]), "g": _f(r["gdot_star"]), "ge": _f(r["gdot_star_err"]),
            "E": _f(r["one_plus_eta_r"]), "Ee": _f(r["one_plus_eta_r_err"]),
            "f": zf / zc if zc > 0 else 0.0, "steady": str(r.get("steady")) == "True",
            "hold": _f(r.get("stress_within_2pct")), "dev": _f(r.get("stress_dev_mean")),
            "status": r.get("status", ""),
            "case": r["case"], "strain": _f(r.get("strain"))})
    for pts in out.values():
        pts.sort(key=lambda p: p["s"])
        for a, b in pairwise(pts):
            if all(math.isfinite(x) and x > 0 for x in (a["g"], b["g"], a["s"], b["s"])):
                a["slope"], a["slope_err"], a["beyond"] = slope(a["s"], a["g"], a["ge"],
                                                                 b["s"], b["g"], b["ge"])
    return out


def hysteresis(pts: dict) -> list:
    """Rows ``(phi, sigma*, gdot* up, err, gdot* down, err, (down - up)/err)`` at the
    stresses of a sweep run both ways (the lowest stress's "up" is the fresh run
    the sweep starts from)."""
    out = []
    for (phi, br), down in sorted(pts.items()):
        if br != "down":
            continue
        up = {p["s"]: p for p in pts.get((phi, "up"), []) + pts.get((phi, "fresh"), [])[:1]}
        for p in down:
            u = up.get(p["s"])
            if u is None:
                continue
            err = math.hypot(u["ge"], p["ge"])
            out.append({"phi": phi, "sigma_star": p["s"], "gdot_star_up": u["g"],
                        "err_up": u["ge"], "gdot_star_down": p["g"], "err_down": p["ge"],
                        "z": (p["g"] - u["g"]) / err if err > 0 else math.nan})
    return out


def compare(pts: dict, rate_rows) -> list:
    """Each stress-controlled point against the rate-controlled curve of the same
    phi (``rate_rows``: the rows of its ``curves.csv``): rows ``(phi, branch,
    sigma*, E, Ee, E_rate, E_rate_err, how, ratio, z)`` with ``E = 1 + eta_r``,
    ``ratio = E / E_rate`` and ``z = (E - E_rate) / combined error``; ``how`` is
    ``interpolated`` (between the two rate points around sigma*), ``frictionless``
    (below the frictional range, and the point has under 2 % frictional contacts)
    or ``outside`` (no rate value: nan).

    >>> rr = [{"phi": 0.5, "gdot_star": 0.1, "sigma_star": 1, "one_plus_eta_r": 10,
    ...        "err": 1}, {"phi": 0.5, "gdot_star": 0.1, "sigma_star": 4,
    ...        "one_plus_eta_r": 40, "err": 4}]
    >>> pt = {"s": 2.0, "E": 30.0, "Ee": 0.0, "f": 0.5}
    >>> c = compare({(0.5, "fresh"): [pt]}, rr)[0]
    >>> round(c["E_rate"], 9), round(c["E_rate_err"], 9), c["how"], round(c["z"], 9)
    (20.0, 2.0, 'interpolated', 5.0)
    """
    fr, free = {}, {}
    for r in rate_rows:
        phi, g, s = round(_f(r["phi"]), 4), _f(r["gdot_star"]), _f(r["sigma_star"])
        e, ee = _f(r["one_plus_eta_r"]), _f(r["err"])
        if g == 0:
            free.setdefault(phi, (e, ee))
        elif 0 < g < math.inf and s > 0:
            fr.setdefault(phi, []).append((s, e, ee))
    out = []
    for (phi, br), ps in sorted(pts.items()):
        curve = sorted(fr.get(phi, []))
        for p in ps:
            er = eer = math.nan
            how = "outside"
            for (s1, e1, ee1), (s2, e2, ee2) in pairwise(curve):
                if s1 <= p["s"] <= s2:
                    w = math.log(p["s"] / s1) / math.log(s2 / s1)
                    er = math.exp((1 - w) * math.log(e1) + w * math.log(e2))
                    eer = er * ((1 - w) * ee1 / e1 + w * ee2 / e2)
                    how = "interpolated"
                    break
            if how == "outside" and curve and p["s"] < curve[0][0] and p["f"] < 0.02 \
                    and phi in free:
                er, eer = free[phi]
                how = "frictionless"
            comb = math.hypot(p["Ee"], eer)
            out.append({"phi": phi, "branch": br, "sigma_star": p["s"], "E": p["E"],
                        "E_err": p["Ee"], "E_rate": er, "E_rate_err": eer, "how": how,
                        "ratio": p["E"] / er if er > 0 else math.nan,
                        "z": (p["E"] - er) / comb if comb > 0 else math.nan})
    return out


def _g(x, d=3) -> str:
    return "–" if not math.isfinite(x) else f"{x:.{d}g}"


def markdown_tables(pts: dict, hyst: list, comp: list = ()) -> str:
    lines = ["| phi | branch | sigma* | gdot* | 1 + eta_r | frictional | measured stress: "
             "mean / sigma - 1, within 2 % | strain | steady | d ln gdot / d ln sigma (to next) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (phi, br), ps in sorted(pts.items(), key=lambda kv: (kv[0][0], kv[0][1] != "fresh",
                                                             kv[0][1] != "up")):
        for p in (ps if br != "down" else ps[::-1]):
            sl = ("" if "slope" not in p else f"{p['slope']:+.2f} ± {p['slope_err']:.2f}"
                  + (" (falls beyond the errors)" if p["beyond"] else ""))
            lines.append(f"| {phi:g} | {br} | {p['s']:g} | {_g(p['g'])} ± {_g(p['ge'], 2)} | "
                         f"{_g(p['E'])} ± {_g(p['Ee'], 2)} | {p['f']:.2f} | "
                         f"{p['dev']:+.3f}, {_g(p['hold'], 2)} | {_g(p['strain'], 2)} | "
                         f"{'yes' if p['steady'] else 'no'} | {sl} |")
    if hyst:
        lines += ["", "| phi | sigma* | gdot* up | gdot* down | (down - up) / error |",
                  "|---|---|---|---|---|"]
        lines += [f"| {h['phi']:g} | {h['sigma_star']:g} | {_g(h['gdot_star_up'])} ± "
                  f"{_g(h['err_up'], 2)} | {_g(h['gdot_star_down'])} ± {_g(h['err_down'], 2)}"
                  f" | {h['z']:+.1f} |" for h in hyst]
    comp = [c for c in comp if c["how"] != "outside"]
    if comp:
        lines += ["", "| phi | branch | sigma* | 1 + eta_r, stress control | rate control "
                  "at that sigma* | ratio | (stress - rate) / error |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {c['phi']:g} | {c['branch']} | {c['sigma_star']:g} | {_g(c['E'])} ± "
                  f"{_g(c['E_err'], 2)} | {_g(c['E_rate'])} ± {_g(c['E_rate_err'], 2)} "
                  f"({c['how']}) | {c['ratio']:.2f} | {c['z']:+.1f} |" for c in comp]
    return "\n".join(lines) + "\n"


def _figure(pts: dict, rate_pts: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    mine = {k[0] for k in pts}
    if mine & {p["phi"] for p in rate_pts}:  # only the rate curves of these phis
        rate_pts = [p for p in rate_pts if p["phi"] in mine]
    phis = sorted(mine | {p["phi"] for p in rate_pts})
    cmap = plt.get_cmap("viridis")
    col = {phi: cmap(i / max(len(phis) - 1, 1)) for i, phi in enumerate(phis)}
    style = {"fresh": ("o", "-"), "up": ("^", "--"), "down": ("v", ":"), "cont": ("D", "-.")}
    for (phi, br), ps in sorted(pts.items()):
        ps = [p for p in ps if math.isfinite(p["g"])]
        m, ls = style.get(br, ("s", "-"))
        kw = dict(color=col[phi], marker=m, ls=ls, ms=5, capsize=2,
                  label=f"phi {phi:g} {br} (stress control)")
        ax1.errorbar([p["s"] for p in ps], [p["E"] for p in ps], [p["Ee"] for p in ps], **kw)
        kw.pop("label")
        ax2.errorbar([p["s"] for p in ps], [p["g"] for p in ps], [p["ge"] for p in ps], **kw)
    for phi in sorted({p["phi"] for p in rate_pts}):
        rp = sorted((p for p in rate_pts if p["phi"] == phi), key=lambda p: p["s"])
        kw = dict(color=col[phi], marker="s", mfc="none", ls="none", ms=6)
        ax1.plot([p["s"] for p in rp], [p["E"] for p in rp],
                 label=f"phi {phi:g} rate control", **kw)
        ax2.plot([p["s"] for p in rp], [p["g"] for p in rp], **kw)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("sigma* = sigma / sigma_CL,  sigma_CL = F_CL / (6 pi a^2)")
    ax1.set_ylabel("1 + eta_r")
    ax2.set_ylabel("gdot* = 6 pi eta a^2 gdot / F_CL")
    ax1.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def rate_points(rate_dir) -> list:
    """The finite-rate points of the rate-controlled study's ``curves.csv``."""
    out = []
    for r in read_rows(Path(rate_dir) / "curves.csv"):
        g, s = _f(r["gdot_star"]), _f(r["sigma_star"])
        if 0 < g < math.inf and s > 0:
            out.append({"phi": round(_f(r["phi"]), 4), "s": s, "g": g,
                        "E": _f(r["one_plus_eta_r"]), "seed": r["seed"]})
    return out


def write_report(d, rate_dir="docs/studies/flow_curves") -> dict:
    """Write curves.csv, hysteresis.csv, tables.md and stress_flow.png in ``d`` from
    ``d/cases.csv``; returns the points."""
    d = Path(d)
    pts = points(read_rows(d / "cases.csv"))
    hyst = hysteresis(pts)
    rate_csv = Path(rate_dir) / "curves.csv"
    comp = compare(pts, read_rows(rate_csv) if rate_csv.exists() else [])
    fields = ["phi", "branch", "sigma_star", "gdot_star", "gdot_star_err", "one_plus_eta_r",
              "err", "frictional_fraction", "stress_dev_mean", "stress_within_2pct", "steady",
              "slope_to_next",
              "slope_err", "falls_beyond_errors", "case"]
    with open(d / "curves.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for (phi, br), ps in sorted(pts.items()):
            for p in ps:
                w.writerow([phi, br, p["s"], f"{p['g']:.4g}", f"{p['ge']:.2g}",
                            f"{p['E']:.4g}", f"{p['Ee']:.2g}", f"{p['f']:.3f}",
                            f"{p['dev']:.4f}", f"{p['hold']:.3f}", p["steady"],
                            f"{p.get('slope', math.nan):.3f}",
                            f"{p.get('slope_err', math.nan):.3f}", p.get("beyond", ""),
                            p["case"]])
    with open(d / "hysteresis.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["phi", "sigma_star", "gdot_star_up", "err_up",
                                           "gdot_star_down", "err_down", "z"])
        w.writeheader()
        w.writerows(hyst)
    with open(d / "compare.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["phi", "branch", "sigma_star", "E", "E_err",
                                           "E_rate", "E_rate_err", "how", "ratio", "z"])
        w.writeheader()
        w.writerows(comp)
    (d / "tables.md").write_text(markdown_tables(pts, hyst, comp))
    _figure(pts, rate_points(rate_dir), d / "stress_flow.png")
    return pts


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("usage: python -m lubdyn.studies.stress_flow_report DIR [RATE_DIR]",
              file=sys.stderr)
        return 2
    pts = write_report(*argv[:2])
    print(f"{sum(len(p) for p in pts.values())} points written to {argv[0]}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

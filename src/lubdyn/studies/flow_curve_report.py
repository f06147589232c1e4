"""Tables and the figure of the critical-load flow curves (docs/friction.md).

From a ``cases.csv`` of :mod:`lubdyn.studies.flow_curve`, per volume fraction and
packing (seed):

* the points ``(sigma*, 1 + eta_r)`` with ``sigma* = (1 + eta_r) gdot*`` and the
  fraction of frictional contacts ``f = z_friction / z_contact``; the value of a
  point is the steady-state mean when lubdyn's steady test finds one, else the
  mean over the last half of the strain;
* the two limits: ``1 + eta_r`` of the frictionless (``gdot* = 0``) and the
  constant-friction (``gdot* = inf``) case, and their ratio, the most the model
  can thicken at that phi;
* the stress of the thickening: ``sigma*_half``, where ``ln(1 + eta_r)`` is half
  way between the limits (log-linear interpolation between neighbouring points);
* the steepest local slope between neighbouring rates, ``s = d ln(1 + eta_r) /
  d ln sigma*``. At imposed rate ``d ln sigma / d ln gdot = 1/(1 - s)``: ``s < 1``
  while the stress grows with the rate (thickening is continuous at the
  resolution of the rates: a jump between two rates shows as ``s`` close to 1,
  not above it), ``s >= 1`` (or a stress that falls while the rate grows) is the
  middle branch of an S-shaped, discontinuous flow curve (a curve whose lowest
  finite rate is already past half way is "not resolved");
* the Wyart-Cates reading of each point (:func:`wyart_cates`): the viscosity that
  the measured frictional fraction ``f`` gives when the jamming point moves from
  the frictionless to the frictional one as ``1/phi_J(f) = (1 - f)/phi_J^0 +
  f/phi_J^mu`` with one prefactor, i.e. ``(1 + eta_r)^(-1/2)`` linear in ``f``
  between the two limits of the same phi (no parameter beyond the limits).

::

    python -m lubdyn.studies.flow_curve_report DIR     # DIR holds cases.csv

writes ``DIR/curves.csv`` (the points), ``DIR/summary.csv`` (per phi and seed),
``DIR/tables.md`` and ``DIR/flow_curves.png``.

Examples
--------
>>> round(local_slope(0.1, 20.0, 0.3, 40.0), 6)   # E doubles while gdot* triples
0.386853
"""

from __future__ import annotations

import csv
import math
import sys
from itertools import pairwise
from pathlib import Path

__all__ = ["local_slope", "wyart_cates", "curves", "summarise", "steady_cell", "write_report",
           "markdown_tables", "main"]


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def local_slope(g1: float, e1: float, g2: float, e2: float) -> float:
    """``d ln E / d ln sigma*`` between two rates ``g1 < g2`` with relative
    viscosities ``E = 1 + eta_r`` (``sigma* = E gdot*``)."""
    lead = math.log(e2 / e1)
    return lead / (math.log(g2 / g1) + lead)


def wyart_cates(e0: float, einf: float, f: float) -> float:
    """``1 + eta_r`` at frictional fraction ``f`` from the frictionless (``e0``)
    and constant-friction (``einf``) values of the same phi: ``E^(-1/2) = (1 - f)
    e0^(-1/2) + f einf^(-1/2)`` (the divergence ``A (1 - phi/phi_J)^(-2)`` with one
    ``A`` and ``1/phi_J`` interpolated linearly in ``f``).

    >>> wyart_cates(16.0, 64.0, 0.5) == (0.5 / 4 + 0.5 / 8) ** -2
    True
    """
    return ((1.0 - f) * e0 ** -0.5 + f * einf ** -0.5) ** -2.0


def curves(rows) -> dict:
    """``{(phi, seed): [point, ...]}`` sorted by rate; a point is a dict with ``g``
    (gdot*), ``E`` (1 + eta_r), ``err``, ``sigma``, ``f`` (frictional fraction),
    ``steady``, ``case``, ``status``. Runs that did not complete are kept with
    ``E = nan`` (so that the table shows them)."""
    out: dict = {}
    for r in rows:
        steady = str(r.get("steady")) == "True" and math.isfinite(_f(r.get("eta_r")))
        eta = _f(r["eta_r"]) if steady else _f(r.get("eta_r_last_half"))
        err = _f(r["eta_r_err"]) if steady else _f(r.get("eta_r_last_half_err"))
        if r.get("status") != "completed":
            eta = err = math.nan
        g = _f(r["gdot_star"])
        zc, zf = _f(r.get("z_contact")), _f(r.get("z_friction"))
        seed = int(_f(r.get("seed"))) if math.isfinite(_f(r.get("seed"))) else 1
        out.setdefault((_f(r["phi"]), seed), []).append({
            "g": g, "E": 1.0 + eta, "err": err, "sigma": (1.0 + eta) * g if math.isfinite(g)
            else math.inf, "f": zf / zc if zc > 0 else math.nan, "steady": steady,
            "case": r["case"], "status": r.get("status", ""), "row": r})
    return {k: sorted(p, key=lambda q: q["g"]) for k, p in sorted(out.items())}


def summarise(points: list) -> dict:
    """The summary of one phi's points (see the module docstring)."""
    lim0 = [p["E"] for p in points if p["g"] == 0.0 and math.isfinite(p["E"])]
    liminf = [p["E"] for p in points if math.isinf(p["g"]) and math.isfinite(p["E"])]
    fin = [p for p in points if 0.0 < p["g"] < math.inf and math.isfinite(p["E"])]
    e0 = lim0[0] if lim0 else math.nan
    einf = liminf[0] if liminf else math.nan
    slopes = [local_slope(a["g"], a["E"], b["g"], b["E"]) for a, b in pairwise(fin)]
    falls = any(b["sigma"] < a["sigma"] for a, b in pairwise(fin))
    half = math.nan
    if math.isfinite(e0) and math.isfinite(einf) and einf > e0:
        mid = 0.5 * (math.log(e0) + math.log(einf))
        for a, b in pairwise(fin):
            la, lb = math.log(a["E"]), math.log(b["E"])
            if (la - mid) * (lb - mid) <= 0 and la != lb:
                t = (mid - la) / (lb - la)
                half = math.exp(math.log(a["sigma"]) + t * (math.log(b["sigma"])
                                                            - math.log(a["sigma"])))
                break
    smax = max(slopes) if slopes else math.nan
    below = (math.isnan(half) and bool(fin) and math.isfinite(e0) and math.isfinite(einf)
             and einf > e0 and math.log(fin[0]["E"]) > 0.5 * (math.log(e0) + math.log(einf)))
    if not slopes:
        kind = "not determined"
    elif falls or smax >= 1.0:
        kind = "discontinuous (S-shaped)"
    elif below:
        kind = "not resolved (thickened below the lowest rate)"
    elif smax > 0.05:
        kind = "continuous"
    else:
        kind = "no thickening"
    return {"E_frictionless": e0, "E_friction": einf, "ratio": einf / e0,
            "sigma_half": half, "slope_max": smax, "stress_falls": falls, "kind": kind,
            "n_rates": len(fin), "all_steady": all(p["steady"] for p in points),
            "all_completed": all(p["status"] == "completed" for p in points)}


def write_report(folder, plot: bool = True) -> dict:
    """Write curves.csv, summary.csv and the figure; returns ``{(phi, seed):
    summary}``."""
    from .friction_jamming import read_rows

    folder = Path(folder)
    cv = curves(read_rows(folder / "cases.csv"))
    summ = {k: summarise(p) for k, p in cv.items()}
    with open(folder / "curves.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["phi", "seed", "gdot_star", "sigma_star", "one_plus_eta_r", "err",
                    "frictional_fraction", "steady", "case"])
        for (phi, seed), pts in cv.items():
            for p in pts:
                w.writerow([phi, seed, p["g"], f"{p['sigma']:.4g}", f"{p['E']:.4g}",
                            f"{p['err']:.2g}", f"{p['f']:.3f}", p["steady"], p["case"]])
    with open(folder / "summary.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        keys = list(next(iter(summ.values())).keys()) if summ else []
        w.writerow(["phi", "seed"] + keys)
        for (phi, seed), s in summ.items():
            w.writerow([phi, seed] + [f"{v:.4g}" if isinstance(v, float) else v
                                for v in s.values()])
    if plot and cv:
        _plot(folder, cv, summ)
    return summ


def _plot(folder: Path, cv: dict, summ: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.9))
    colours = ["tab:blue", "tab:green", "tab:orange", "tab:red", "tab:purple"]
    phis = sorted({k[0] for k in cv})
    for (phi, seed), pts in cv.items():
        c = colours[phis.index(phi) % len(colours)]
        lw = 1.0 if seed == 1 else 0.6
        fin = [p for p in pts if 0.0 < p["g"] < math.inf and math.isfinite(p["E"])]
        s = summ[(phi, seed)]
        for k, (x, y) in enumerate((("sigma", "E"), ("sigma", "g"), ("sigma", "f"))):
            ax = axes[k]
            ax.plot([p[x] for p in fin], [p[y] for p in fin], color=c, lw=lw,
                    ls="-" if seed == 1 else "--",
                    label=f"phi = {phi:.2f}, seed {seed}" if k == 2 else None)
            for p in fin:
                ax.plot(p[x], p[y], color=c, marker="o" if p["steady"] else "s",
                        mfc=c if p["steady"] else "none", ls="none")
        axes[0].errorbar([p["sigma"] for p in fin], [p["E"] for p in fin],
                         yerr=[p["err"] for p in fin], color=c, ls="none")
        for val, ls in ((s["E_frictionless"], ":"), (s["E_friction"], "--")):
            if math.isfinite(val):
                axes[0].axhline(val, color=c, ls=ls, lw=lw)
    axes[0].set_ylabel("1 + eta_r")
    axes[0].set_title("dotted: frictionless, dashed: constant friction", fontsize=8)
    axes[1].set_ylabel("gdot* = F_v / F_CL")
    axes[1].set_title("rate at the stress (S-shape: falls)", fontsize=8)
    axes[2].set_ylabel("frictional contacts / contacts")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("sigma* = sigma / (F_CL / 6 pi a^2)")
    axes[0].set_yscale("log")
    axes[1].set_yscale("log")
    axes[2].legend(fontsize=8, title="open: not steady", title_fontsize=7, loc="lower right")
    fig.suptitle("critical load model, mu = 1, bidisperse 1:1.4, Lees-Edwards", fontsize=9)
    fig.tight_layout()
    fig.savefig(folder / "flow_curves.png", dpi=110)
    plt.close(fig)



def steady_cell(p: dict) -> str:
    """The "steady" cell of a point's table row: yes / no, or the run's status and
    error when it did not complete."""
    if p["status"] != "completed":
        return f"{p['status']}: {p['row'].get('error', '')}"
    return "yes" if p["steady"] else "no"

def markdown_tables(folder) -> str:
    """The tables of docs/friction.md from the folder's cases.csv."""
    from .friction_jamming import read_rows

    folder = Path(folder)
    cv = curves(read_rows(folder / "cases.csv"))
    lines = ["| phi | seed | gdot* | F_CL/F_v | N | strain | steady | 1 + eta_r | sigma* | "
             "eta_r_contact | z_contact | frictional | z_sliding | Wyart-Cates | "
             "max F_n/(k_n delta_c a_e) | min gap [a] | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (phi, seed), pts in cv.items():
        s = summarise(pts)
        for p in pts:
            wc = wyart_cates(s["E_frictionless"], s["E_friction"], p["f"])
            r = p["row"]
            state = steady_cell(p)
            fcl = _f(r.get("f_cl_over_fv"))
            lines.append(
                f"| {phi:.2f} | {seed} | {p['g']:g} | {fcl:.3g} | {r['N']} | {_f(r['strain']):.2g} "
                f"| {state} | {p['E']:.3g} ± {p['err']:.2g} | {p['sigma']:.3g} | "
                f"{_f(r['eta_r_contact']):.3g} | {_f(r['z_contact']):.2f} | {p['f']:.2f} | "
                f"{_f(r.get('z_sliding')):.2f} | {wc:.3g} | {_f(r['contact_load_max']):.2g} | "
                f"{_f(r['min_gap']):.1e} | {_f(r['cpu_s']):.0f} |")
    lines += ["", "| phi | seed | 1 + eta_r frictionless | constant friction | ratio | sigma*_half "
              "| steepest d ln eta / d ln sigma | stress falls with rate | flow curve | "
              "all steady |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (phi, seed), pts in cv.items():
        s = summarise(pts)
        lines.append(f"| {phi:.2f} | {seed} | {s['E_frictionless']:.3g} | {s['E_friction']:.3g} | "
                     f"{s['ratio']:.2f} | {s['sigma_half']:.3g} | {s['slope_max']:.2f} | "
                     f"{'yes' if s['stress_falls'] else 'no'} | {s['kind']} | "
                     f"{'yes' if s['all_steady'] else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m lubdyn.studies.flow_curve_report DIR", file=sys.stderr)
        return 2
    write_report(argv[0])
    text = markdown_tables(argv[0])
    (Path(argv[0]) / "tables.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

"""The S-shape at phi 0.57 with a ten times stiffer spring, and phi 0.60 (docs/friction.md,
"Stiffer springs and phi 0.60").

Reads the stress-controlled return-map cases next to this file (rows of
:mod:`lubdyn.studies.stress_flow`): ``cases.csv`` (``kn = 1e6 F_v/a``),
``cases_kn1e7.csv`` and ``cases_kn1e7_p1.csv`` (packing 1) and ``cases_kn1e7_p23.csv``
(packings 2, 3) at ``kn = 1e7 F_v/a``, ``cases_kn1e7_dt.csv`` (cases of packing 2 at
half the time step) and ``cases_phi060.csv``, and writes, next to this file:

* ``stiff.csv``: the phi 0.57 points at ``sigma* <= 10`` per stiffness, branch
  (``fresh``, ``cont``: the fresh run continued at its stress, a later window) and
  packing: ``gdot*``, ``1 + eta_r`` (value = mean over the last half of the run in
  time, error = standard error of four block means: one run, a transient window),
  the frictional fraction, the spring load (largest ``F_n`` over what the spring
  holds within the roughness layer) and the smallest gap [a], the strain reached, the
  stress held, and the slope ``d ln gdot* / d ln sigma*`` to the next stress of the
  same stiffness, branch and packing, with its error and whether the rate falls beyond the
  error bars (:func:`lubdyn.studies.stress_flow_report.slope`);
* ``stiff_dt.csv``: the time-step check, the cases of ``cases_kn1e7_dt.csv`` (half the
  step) and the same packing and stresses at the step of the study (same columns);
* ``phi060.csv``: the phi 0.60 points (same columns);
* ``stiff.png``: ``gdot*`` against ``sigma*`` at phi 0.57 per packing, both
  stiffnesses, and phi 0.60.

    python docs/studies/stress_flow_returnmap/stiff.py

Examples
--------
>>> pts = series([dict(sigma_star="2", gdot_star="0.02", gdot_star_err="0.001"),
...               dict(sigma_star="1", gdot_star="0.01", gdot_star_err="0.001")])
>>> [p["sigma_star"] for p in pts], round(pts[0]["slope"], 6), pts[1]["slope"]
([1.0, 2.0], 1.0, '')
"""

from __future__ import annotations

import csv
import math
from itertools import pairwise
from pathlib import Path

from lubdyn.studies.stress_flow_report import slope

HERE = Path(__file__).resolve().parent
SMAX = 10.0  # the stresses of the check: the fall and the points above it
BRANCHES = ("fresh", "cont")  # a fresh packing; the same run continued (a later window)
COLS = ("phi", "kn", "seed", "branch", "dt", "sigma_star", "gdot_star", "gdot_star_err",
        "one_plus_eta_r", "one_plus_eta_r_err", "frictional", "contact_load_max", "min_gap",
        "strain", "steady", "stress_dev_mean", "stress_within_2pct", "status", "cpu_s",
        "slope", "slope_err", "falls_beyond_errors")


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def read(path) -> list:
    """The rows of a cases table (empty if it does not exist)."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def unique(rows: list) -> list:
    """The rows with the first of each case key (a run collected into two tables).

    >>> [r["n"] for r in unique([dict(key="a", n=1), dict(key="b", n=2), dict(key="a", n=3)])]
    [1, 2]
    """
    seen: set = set()
    return [r for r in rows if not (r["key"] in seen or seen.add(r["key"]))]


def point(r: dict, kn: float) -> dict:
    """One row of the output from a cases row (``kn`` in F_v/a: not a column there)."""
    zc, zf = _f(r.get("z_contact")), _f(r.get("z_friction"))
    p = {c: r.get(c, "") for c in COLS}
    p.update(kn=kn, phi=_f(r.get("phi")), seed=int(_f(r.get("seed", 1)) or 1),
             dt=_f(r.get("dt")), sigma_star=_f(r["sigma_star"]),
             gdot_star=_f(r["gdot_star"]), gdot_star_err=_f(r["gdot_star_err"]),
             frictional=zf / zc if zc > 0 else "", slope="", slope_err="",
             falls_beyond_errors="")
    return p


def series(rows: list, kn: float = math.nan) -> list:
    """The points of one stiffness and packing sorted by ``sigma*``, each but the last
    with the slope to the next (and its error, and whether it falls beyond the
    errors)."""
    pts = sorted((point(r, kn) for r in rows), key=lambda p: p["sigma_star"])
    for a, b in pairwise(pts):
        vals = (a["sigma_star"], a["gdot_star"], b["sigma_star"], b["gdot_star"])
        if all(math.isfinite(x) and x > 0 for x in vals):
            s, e, beyond = slope(a["sigma_star"], a["gdot_star"], a["gdot_star_err"],
                                 b["sigma_star"], b["gdot_star"], b["gdot_star_err"])
            a.update(slope=s, slope_err=e, falls_beyond_errors=beyond)
    return pts


def phi057_points() -> list:
    """The phi 0.57 points at ``sigma* <= SMAX``, kn 1e6 then 1e7, fresh then
    continued (``cont``), by packing."""
    soft = [r for r in read(HERE / "cases.csv")
            if r["branch"] in BRANCHES and abs(_f(r["phi"]) - 0.57) < 1e-9]
    stiff = unique(read(HERE / "cases_kn1e7.csv") + read(HERE / "cases_kn1e7_p1.csv")
                   + read(HERE / "cases_kn1e7_p23.csv"))
    out = []
    for kn, rows in ((1e6, soft), (1e7, stiff)):
        for br in BRANCHES:
            for seed in sorted({int(_f(r["seed"])) for r in rows}):
                sel = [r for r in rows if int(_f(r["seed"])) == seed and r["branch"] == br
                       and _f(r["sigma_star"]) <= SMAX and r["status"] == "completed"]
                out += series(sel, kn)
    return out


def write(path, pts) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLS, lineterminator="\n")
        w.writeheader()
        for p in pts:
            w.writerow({c: p.get(c, "") for c in COLS})


def _ticks(ax, xs) -> None:
    from matplotlib.ticker import NullFormatter

    ax.set_xticks(list(xs), [f"{x:g}" for x in xs])
    ax.xaxis.set_minor_formatter(NullFormatter())


def figure(pts057, pts060, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seeds = sorted({p["seed"] for p in pts057})
    fig, axes = plt.subplots(1, len(seeds) + 1, figsize=(3.3 * (len(seeds) + 1), 3.3),
                             sharey=False)
    for ax, seed in zip(axes[:-1], seeds, strict=True):
        for kn, mk, lab in ((1e6, "o", "kn 1e6 F_v/a"), (1e7, "s", "kn 1e7 F_v/a")):
            sel = [p for p in pts057 if p["seed"] == seed and p["kn"] == kn
                   and p["branch"] == "fresh" and p["sigma_star"] >= 1.0]
            if sel:
                ax.errorbar([p["sigma_star"] for p in sel], [p["gdot_star"] for p in sel],
                            [p["gdot_star_err"] for p in sel], marker=mk, capsize=2,
                            mfc="none" if kn == 1e6 else None, label=lab)
        ax.set(xscale="log", yscale="log", xlabel="sigma*", title=f"phi 0.57, packing {seed}",
               ylim=(4e-3, 3e-2))
        _ticks(ax, (1, 1.5, 2, 3, 5, 10))
        ax.legend(fontsize=7)
    axes[0].set_ylabel("gdot*")
    ax = axes[-1]
    for br, mk in (("fresh", "s"), ("cont", "^")):
        sel = [p for p in pts060 if p["branch"] == br]
        if sel:
            ax.errorbar([p["sigma_star"] for p in sel], [p["gdot_star"] for p in sel],
                        [p["gdot_star_err"] for p in sel], marker=mk, capsize=2,
                        ls="-" if br == "fresh" else "none",
                        label="fresh" if br == "fresh" else "continued (later window)")
    ax.legend(fontsize=7)
    ax.set(xscale="log", yscale="log", xlabel="sigma*", title="phi 0.60, packing 1, kn 1e7")
    _ticks(ax, sorted({p["sigma_star"] for p in pts060}))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    pts057 = phi057_points()
    write(HERE / "stiff.csv", pts057)
    half = read(HERE / "cases_kn1e7_dt.csv")
    at = {(r["seed"], _f(r["sigma_star"])) for r in half}
    full = [r for r in read(HERE / "cases_kn1e7_p23.csv")
            if r["branch"] == "fresh" and (r["seed"], _f(r["sigma_star"])) in at]
    write(HERE / "stiff_dt.csv", series(half, 1e7) + series(full, 1e7))
    rows060 = read(HERE / "cases_phi060.csv")
    pts060 = [p for br in BRANCHES
              for p in series([r for r in rows060 if r["branch"] == br], 1e7)]
    write(HERE / "phi060.csv", pts060)
    figure(pts057, pts060, HERE / "stiff.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

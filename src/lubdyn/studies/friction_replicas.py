"""Replicas and box sizes of the frictional jamming study (docs/friction.md).

The runs of :mod:`lubdyn.studies.friction_jamming` near jamming are short and not
steady, and the error bar of one run (four block means of its last half) cannot
see the packing-to-packing scatter. With several packings (seeds) per point this
module compares the two and fits the jamming fraction from the replicas:

* per point (mu, box, phi): the replica mean of ``eta_r``, the replica standard
  error ``sd / sqrt(n)``, the root-mean-square per-run error and
  ``chi2 = sum_i (x_i - xbar)^2 / s_i^2`` with ``n - 1`` degrees of freedom and
  its two-sided 99 % band (:func:`lubdyn.sweep.replicas.chi2_consistency`); above
  the band the block errors are too small for the scatter;
* per (mu, box) the pooled ``chi2 / dof`` of all points, and three fits of
  ``1 + eta_r = A (1 - phi/phi_J)^-2`` (:func:`~lubdyn.studies.friction_report.fit_phi_j`):
  ``replicas`` (the replica means with the replica standard errors, points with
  two packings or more), ``runs`` (every run with its block error, as the earlier
  report did) and ``seed s`` (the runs of one seed alone, where that seed covers
  every phi of the replica fit): the scatter of the per-seed phi_J is a second,
  independent error bar of the replica fit.

::

    python -m lubdyn.studies.friction_replicas DIR    # DIR holds cases.csv

writes ``DIR/replicas.csv``, ``DIR/fits.csv``, ``DIR/tables.md`` and ``DIR/eta_phi.png``.

Examples
--------
>>> rows = [{"case": f"c{s}", "phi": 0.5, "mu": 1.0, "box": 10.7, "seed": s,
...          "status": "completed", "steady": "False", "eta_r_last_half": v,
...          "eta_r_last_half_err": 1.0} for s, v in ((1, 40.0), (2, 44.0))]
>>> g = replica_points(rows)[(1.0, 10.7)][0.5]
>>> round(g["mean"], 3), round(g["replica_se"], 3), round(g["chi2_per_dof"], 3)
(42.0, 2.0, 8.0)
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

from ..sweep.replicas import chi2_consistency
from .friction_report import _f, fit_phi_j, usable_rows

__all__ = ["replica_points", "pooled_chi2", "fit_sets", "box_ratios", "write_replica_report",
           "replica_tables", "recollect_table", "strain_windows", "main"]


def replica_points(rows) -> dict:
    """``{(mu, box): {phi: group}}`` of the completed rows; a group is
    :func:`~lubdyn.sweep.replicas.chi2_consistency` of the runs' ``eta_r``
    (:func:`~lubdyn.studies.friction_report.usable_rows`) plus ``runs``: the
    ``(seed, eta_r, err, steady, case)`` of each run."""
    runs: dict = {}
    for r, eta, err, steady in usable_rows(rows):
        key = (_f(r["mu"]), _f(r["box"]))
        runs.setdefault(key, {}).setdefault(_f(r["phi"]), []).append(
            (int(_f(r["seed"])), eta, err, steady, r["case"]))
    out = {}
    for key in sorted(runs):
        out[key] = {}
        for phi in sorted(runs[key]):
            rs = sorted(runs[key][phi])
            g = chi2_consistency([q[1] for q in rs], [q[2] for q in rs])
            g["runs"] = rs
            g["n_runs"] = len(rs)
            g["n_steady"] = sum(bool(q[3]) for q in rs)
            if not math.isfinite(g["mean"]):
                g["mean"] = float(np.mean([q[1] for q in rs]))
            out[key][phi] = g
    return out


def pooled_chi2(groups: dict) -> dict:
    """The chi-square of every point with two runs or more of one (mu, box),
    summed: ``chi2``, ``dof``, ``chi2_per_dof`` and its 99 % band."""
    from scipy import stats

    chi2 = sum(g["chi2"] for g in groups.values() if g["dof"] >= 1 and g["n"] >= 2)
    dof = sum(g["dof"] for g in groups.values() if g["n"] >= 2)
    if dof == 0:
        return {"chi2": math.nan, "dof": 0, "chi2_per_dof": math.nan,
                "band": [math.nan, math.nan]}
    return {"chi2": float(chi2), "dof": int(dof), "chi2_per_dof": float(chi2 / dof),
            "band": [float(stats.chi2.ppf(0.005, dof) / dof),
                     float(stats.chi2.ppf(0.995, dof) / dof)]}


def _value(g) -> tuple[float, float]:
    """``1 + eta_r`` of a point and its error: the replica mean and standard error
    with two runs or more, the one run and its block error otherwise."""
    if g["n"] >= 2:
        return 1.0 + g["mean"], g["replica_se"]
    q = g["runs"][0]
    return 1.0 + q[1], q[2]


def box_ratios(groups: dict) -> list:
    """For every mu and phi run in two boxes: ``1 + eta_r`` in each
    (:func:`_value`) and the ratio larger box / smaller box with its error
    (relative errors added in quadrature)."""
    out = []
    for (mu, box), g in groups.items():
        for other in sorted(b for m, b in groups if m == mu and b > box):
            for phi in sorted(set(g) & set(groups[(mu, other)])):
                (a, ea), (b, eb) = _value(g[phi]), _value(groups[(mu, other)][phi])
                r = b / a
                out.append({"mu": mu, "phi": phi, "box": box, "other": other, "small": a,
                            "small_err": ea, "large": b, "large_err": eb, "ratio": r,
                            "ratio_err": r * math.hypot(ea / a, eb / b)})
    return out


def _fit(phi, eta, err, method: str) -> dict | None:
    if len(set(phi)) < 2:
        return None
    f = fit_phi_j(np.asarray(phi), np.asarray(eta), np.asarray(err))
    f["method"] = method
    f["phis"] = sorted(set(phi))
    return f


def fit_sets(groups: dict) -> list:
    """The fits of one (mu, box): ``replicas``, ``runs``, one per complete seed,
    and ``seed scatter`` (mean and standard error of the per-seed phi_J, when two
    seeds or more cover every replicated phi)."""
    fits = []
    rep = {phi: g for phi, g in groups.items() if g["n"] >= 2}
    if len(rep) >= 2:
        phis = sorted(rep)
        fits.append(_fit(phis, [rep[p]["mean"] for p in phis],
                         [rep[p]["replica_se"] for p in phis], "replicas"))
    allruns = [(phi, q) for phi, g in groups.items() for q in g["runs"]]
    f = _fit([a for a, _ in allruns], [q[1] for _, q in allruns],
             [q[2] for _, q in allruns], "runs")
    if f is not None:
        fits.append(f)
    if len(rep) >= 2:
        seeds = set.intersection(*({q[0] for q in rep[p]["runs"]} for p in rep))
        per_seed = []
        for s in sorted(seeds):
            qs = [(p, next(q for q in rep[p]["runs"] if q[0] == s)) for p in sorted(rep)]
            f = _fit([p for p, _ in qs], [q[1] for _, q in qs], [q[2] for _, q in qs],
                     f"seed {s}")
            fits.append(f)
            per_seed.append(f["phi_J"])
        if len(per_seed) >= 2:
            v = np.asarray(per_seed)
            fits.append({"method": "seed scatter", "phi_J": float(v.mean()),
                         "phi_J_err": float(v.std(ddof=1) / math.sqrt(v.size)),
                         "chi2_dof": math.nan, "A": math.nan, "n": int(v.size),
                         "phis": sorted(rep)})
    return [f for f in fits if f is not None]


def write_replica_report(folder, plot: bool = True) -> tuple[dict, dict]:
    """Write ``replicas.csv`` and ``fits.csv`` (and the figure) from
    ``folder/cases.csv``; returns ``(groups, {(mu, box): fits})``."""
    from .friction_jamming import read_rows

    folder = Path(folder)
    groups = replica_points(read_rows(folder / "cases.csv"))
    fits = {key: fit_sets(g) for key, g in groups.items()}
    for (mu, box), g in groups.items():
        for other in sorted(b for m, b in groups if m == mu and b > box):
            # the phi the larger box's replica fit uses (those with two runs or
            # more), or all of its phi when it has fewer than two such
            big = groups[(mu, other)]
            use = [phi for phi, v in big.items() if v["n"] >= 2]
            use = use if len(use) >= 2 else list(big)
            same = {phi: v for phi, v in g.items() if phi in use}
            for f in fit_sets(same):
                if f["method"] == "replicas":
                    fits[(mu, box)].append({**f, "method": f"replicas at the phi of box {other:g}"})
    with open(folder / "replicas.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["mu", "box", "phi", "n_runs", "n_steady", "one_plus_eta_r_mean",
                    "replica_se", "replica_sd", "rms_run_error", "chi2_dof", "band_lo",
                    "band_hi", "consistent", "seeds"])
        for (mu, box), gs in groups.items():
            for phi, g in gs.items():
                w.writerow([mu, box, phi, g["n_runs"], g["n_steady"], f"{1 + g['mean']:.4g}",
                            f"{g['replica_se']:.3g}", f"{g['replica_sd']:.3g}",
                            f"{g['rms_run_error']:.3g}", f"{g['chi2_per_dof']:.3g}",
                            f"{g['band'][0]:.3g}", f"{g['band'][1]:.3g}", g["consistent"],
                            " ".join(str(q[0]) for q in g["runs"])])
    with open(folder / "fits.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["mu", "box", "method", "n", "phis", "phi_J", "phi_J_err", "chi2_dof", "A"])
        for (mu, box), fs in fits.items():
            for f in fs:
                w.writerow([mu, box, f["method"], f["n"], " ".join(f"{p:g}" for p in f["phis"]),
                            f"{f['phi_J']:.4f}", f"{f['phi_J_err']:.2g}",
                            f"{f['chi2_dof']:.3g}", f"{f['A']:.3g}"])
    if plot:
        _plot(folder, groups, fits)
    return groups, fits


def _plot(folder: Path, groups: dict, fits: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    colours = {0.0: "tab:blue", 0.5: "tab:orange", 1.0: "tab:red"}
    boxes = sorted({b for _, b in groups})
    for (mu, box), gs in groups.items():
        c = colours.get(mu, "k")
        big = box != boxes[0]
        dx = 0.002 if big else 0.0
        for phi, g in gs.items():
            for q in g["runs"]:
                ax.plot(phi + dx, 1 + q[1], marker="^" if big else ".", color=c,
                        alpha=0.9 if big else 0.4, ls="none",
                        mfc="none" if big else c)
            if g["n"] >= 2:
                ax.errorbar(phi + dx, 1 + g["mean"], yerr=g["replica_se"], color=c,
                            marker="s" if big else "o", ms=5, capsize=2, ls="none")
        rep = next((f for f in fits[(mu, box)] if f["method"] == "replicas"),
                   next((f for f in fits[(mu, box)] if f["method"] == "runs"), None))
        if rep is not None:
            x = np.linspace(min(gs) - 0.01, rep["phi_J"] - 0.003, 100)
            ax.plot(x, rep["A"] * (1 - x / rep["phi_J"]) ** -2, color=c,
                    ls="--" if big else "-", lw=1,
                    label=f"mu = {mu:g}, box {box:g}: phi_J = {rep['phi_J']:.3f}"
                          f" ({rep['method']})")
    ax.set_yscale("log")
    ax.set_xlabel("phi")
    ax.set_ylabel("1 + eta_r")
    ax.set_ylim(5, 1e4)
    ax.set_title(f"high-stress limit; runs: dots (box {boxes[0]:g}), triangles (box "
                 f"{boxes[-1]:g}); replica mean +- se: circles, squares", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "eta_phi.png", dpi=110)
    plt.close(fig)


def replica_tables(groups: dict, fits: dict) -> str:
    """The markdown tables of docs/friction.md: the points and the fits."""
    lines = ["| mu | box | phi | runs (seeds) | steady | 1 + eta_r: replica mean ± se | "
             "rms block error | chi2/dof [99 % band] | covered |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (mu, box), gs in groups.items():
        for phi, g in gs.items():
            seeds = ", ".join(str(q[0]) for q in g["runs"])
            if g["n"] >= 2:
                val = f"{1 + g['mean']:.3g} ± {g['replica_se']:.2g}"
                chi = (f"{g['chi2_per_dof']:.2g} [{g['band'][0]:.2g}, {g['band'][1]:.2g}]")
                cov = "yes" if g["consistent"] else "**no**"
            else:
                q = g["runs"][0]
                val = f"{1 + q[1]:.3g} (block ± {q[2]:.2g})"
                chi, cov = "–", "–"
            lines.append(f"| {mu:g} | {box:g} | {phi:.2f} | {g['n_runs']} ({seeds}) | "
                         f"{g['n_steady']}/{g['n_runs']} | {val} | {g['rms_run_error']:.2g} | "
                         f"{chi} | {cov} |")
    lines += ["", "| mu | box | fit | points (phi) | phi_J (exponent 2) | chi2/dof |",
              "|---|---|---|---|---|---|"]
    for (mu, box), fs in fits.items():
        for f in fs:
            e = f["phi_J_err"]
            pj = f"{f['phi_J']:.3f}" + (f" ± {e:.3f}" if math.isfinite(e) else "")
            ch = f"{f['chi2_dof']:.2g}" if math.isfinite(f["chi2_dof"]) else "–"
            lines.append(f"| {mu:g} | {box:g} | {f['method']} | {f['n']} "
                         f"({', '.join(f'{p:g}' for p in f['phis'])}) | {pj} | {ch} |")
    lines += ["", "| mu | phi | box | 1 + eta_r | box | 1 + eta_r | ratio (larger / smaller) |",
              "|---|---|---|---|---|---|---|"]
    for row in box_ratios(groups):
        lines.append(f"| {row['mu']:g} | {row['phi']:.2f} | {row['box']:g} | "
                     f"{row['small']:.3g} ± {row['small_err']:.2g} | {row['other']:g} | "
                     f"{row['large']:.3g} ± {row['large_err']:.2g} | "
                     f"{row['ratio']:.2f} ± {row['ratio_err']:.2f} |")
    lines += ["", "| mu | box | pooled chi2/dof of the runs about their replica means "
              "[99 % band] | dof |", "|---|---|---|---|"]
    for key, gs in groups.items():
        p = pooled_chi2(gs)
        if p["dof"]:
            lines.append(f"| {key[0]:g} | {key[1]:g} | {p['chi2_per_dof']:.2g} "
                         f"[{p['band'][0]:.2g}, {p['band'][1]:.2g}] | {p['dof']} |")
    return "\n".join(lines) + "\n"


def recollect_table(table, runs_dirs, out) -> int:
    """Write ``out`` anew with the current columns: each row of ``table`` whose
    run folder is in one of ``runs_dirs`` collected again from it
    (:meth:`~lubdyn.studies.friction_jamming.Case.collect`), the others copied as
    they are. Returns the number of rows collected again."""
    from .friction_jamming import Case, append_row, read_rows

    rows = read_rows(table)
    Path(out).unlink(missing_ok=True)
    n = 0
    for r in rows:
        folder = next((Path(d) / r["case"] for d in runs_dirs
                       if (Path(d) / r["case"] / "summary.json").exists()), None)
        if folder is not None:
            dt = _f(r["dt"])
            case = Case(_f(r["phi"]), _f(r["mu"]), _f(r["box"]), int(_f(r["seed"])),
                        _f(r["strain"]), _f(r["kn_over_fv"]), dt if math.isfinite(dt) else None)
            key = r.get("scene_key", "")
            r = case.collect(folder, r.get("error", ""))
            r["scene_key"] = key or r["scene_key"]
            n += 1
        append_row(Path(out), r)
    return n


def strain_windows(run_dirs, out, width: float = 1.0, start: float = 0.5) -> list:
    """Means of ``eta_r`` over consecutive strain windows of ``width`` (the first
    from ``start`` to 1, then 1-2, 2-3, ...) in each run folder of ``run_dirs``,
    each with the error of its four block means (as a short run's last half has):
    how much a one-unit window of a long run moves, against its own error bar.
    Written to ``out`` (csv); returns the rows."""
    import pandas as pd

    from .friction_jamming import _mean_err

    rows = []
    for d in run_dirs:
        df = pd.read_csv(Path(d) / "observables.csv")
        # the last window ends at the run's end even when the last sample falls short of it
        edges = [start] + list(np.arange(1.0, df["strain"].max() + 0.05 * width, width))
        for a, b in zip(edges[:-1], edges[1:], strict=False):
            w = df["eta_r"][(df["strain"] >= a) & (df["strain"] <= b)]
            m, e = _mean_err(w)
            rows.append({"case": Path(d).name, "from": float(a), "to": float(b),
                         "one_plus_eta_r": 1.0 + m, "block_err": e})
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["case", "from", "to", "one_plus_eta_r", "block_err"])
        w.writeheader()
        for r in rows:
            w.writerow({**r, "one_plus_eta_r": f"{r['one_plus_eta_r']:.4g}",
                        "block_err": f"{r['block_err']:.3g}"})
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m lubdyn.studies.friction_replicas DIR", file=sys.stderr)
        return 2
    groups, fits = write_replica_report(argv[0])
    text = replica_tables(groups, fits)
    (Path(argv[0]) / "tables.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

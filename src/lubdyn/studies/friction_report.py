"""Fits, tables and the figure of the frictional jamming study (docs/friction.md).

The viscosity of a frictional suspension diverges at a jamming fraction phi_J(mu),

    1 + eta_r = A (1 - phi/phi_J)^(-2)                                   (1)

(the exponent of Mari et al. 2014 and Singh et al. 2018). With the exponent fixed,
``(1 + eta_r)^(-1/2) = A^(-1/2) (1 - phi/phi_J)`` is linear in phi: a weighted
straight line through the points of one mu gives ``phi_J = -intercept/slope``
(error bars propagated from the points' errors; none from two points, which fix
the line exactly). With four points or more the exponent is also fitted.

::

    python -m lubdyn.studies.friction_report DIR     # DIR holds cases.csv

writes ``DIR/fits.csv``, ``DIR/eta_phi.csv`` (the points used), ``DIR/tables.md``
(the tables of docs/friction.md) and ``DIR/eta_phi.png``; published jamming fractions are drawn from
``DIR/literature.csv`` where it gives a number.

Examples
--------
>>> phis = (0.50, 0.52, 0.54)
>>> fit = fit_phi_j(phis, [10 * (1 - p / 0.6) ** -2 - 1 for p in phis])
>>> round(fit["phi_J"], 6), round(fit["A"], 6)
(0.6, 10.0)
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["fit_phi_j", "fit_free_exponent", "row_value", "points", "write_report",
           "markdown_tables", "main"]


def fit_phi_j(phi, eta_r, err=None) -> dict:
    """Fit (1) with exponent 2 to ``eta_r(phi)`` (``eta_r`` the particle part,
    so the relative viscosity is ``1 + eta_r``); ``err`` the errors of ``eta_r``.

    Returns ``phi_J``, ``phi_J_err`` (nan without errors or with two points; from
    the points' errors, multiplied by ``sqrt(chi2/dof)`` when that exceeds 1, i.e.
    when the points scatter more than their error bars say), ``chi2_dof``, ``A``
    and ``n`` (points used)."""
    phi = np.asarray(phi, float)
    y = (1.0 + np.asarray(eta_r, float)) ** -0.5
    if phi.size < 2:
        raise ValueError("a jamming fraction needs at least two volume fractions")
    if err is None or not np.all(np.isfinite(err)) or np.any(np.asarray(err, float) <= 0):
        w = np.ones_like(phi)
        weighted = False
    else:
        sy = 0.5 * (1.0 + np.asarray(eta_r, float)) ** -1.5 * np.asarray(err, float)
        w = 1.0 / sy ** 2
        weighted = True
    X = np.column_stack([np.ones_like(phi), phi])
    cov = np.linalg.inv(X.T @ (w[:, None] * X))
    c0, c1 = cov @ (X.T @ (w * y))
    phi_j = -c0 / c1
    out = {"phi_J": float(phi_j), "A": float(c0 ** -2.0), "n": int(phi.size),
           "phi_J_err": math.nan, "chi2_dof": math.nan}
    if weighted and phi.size > 2:
        g = np.array([-1.0 / c1, c0 / c1 ** 2])  # d phi_J / d (c0, c1)
        chi2 = float(np.sum(w * (y - c0 - c1 * phi) ** 2) / (phi.size - 2))
        out["chi2_dof"] = chi2
        out["phi_J_err"] = float(np.sqrt(g @ cov @ g) * max(1.0, math.sqrt(chi2)))
    return out


def fit_free_exponent(phi, eta_r) -> dict | None:
    """Fit ``1 + eta_r = A (1 - phi/phi_J)^(-beta)`` (needs four points or more;
    None if fewer, if the fit fails, or if the data do not fix it: phi_J beyond 1
    or an exponent outside (0, 10), which happens when the points are far from
    jamming and phi_J and the exponent trade off against each other)."""
    from scipy.optimize import curve_fit

    phi = np.asarray(phi, float)
    ln = np.log(1.0 + np.asarray(eta_r, float))
    if phi.size < 4:
        return None
    start = fit_phi_j(phi, eta_r)

    def model(p, lna, pj, beta):
        return lna - beta * np.log(np.clip(1.0 - p / pj, 1e-12, None))

    try:
        (lna, pj, beta), cov = curve_fit(model, phi, ln, p0=(math.log(start["A"]),
                                         max(start["phi_J"], phi.max() + 0.005), 2.0))
    except (RuntimeError, ValueError):
        return None
    e = np.sqrt(np.diag(cov))
    if not (phi.max() < pj < 1.0 and 0.0 < beta < 10.0):
        return None
    return {"phi_J": float(pj), "phi_J_err": float(e[1]), "beta": float(beta),
            "beta_err": float(e[2]), "A": float(math.exp(lna))}


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def row_value(r) -> tuple[float, float, bool]:
    """``(eta_r, err, steady)`` of one row of cases.csv: the detected steady mean
    and its error when there is one, otherwise the mean of the last half of the
    strain and its four-block error (``steady`` False)."""
    steady = str(r.get("steady")) == "True" and math.isfinite(_f(r.get("eta_r")))
    if steady:
        return _f(r["eta_r"]), _f(r.get("eta_r_err")), True
    return _f(r.get("eta_r_last_half")), _f(r.get("eta_r_last_half_err")), False


def usable_rows(rows):
    """The rows of runs that completed with a finite value, each as ``(row, eta_r,
    err, steady)`` (:func:`row_value`)."""
    for r in rows:
        if r.get("status") != "completed":
            continue
        eta, err, steady = row_value(r)
        if math.isfinite(eta):
            yield r, eta, err, steady


def points(rows) -> dict:
    """``{mu: [(phi, eta_r, err, steady, case), ...]}`` of the usable rows: runs
    that completed; ``eta_r`` the detected steady mean, otherwise the mean of the
    last half of the strain (``steady`` False)."""
    out: dict = {}
    for r, eta, err, steady in usable_rows(rows):
        out.setdefault(_f(r["mu"]), []).append((_f(r["phi"]), eta, err, steady, r["case"]))
    return {mu: sorted(v) for mu, v in sorted(out.items())}


def _published(lit_path: Path) -> dict:
    """``{mu: phi_J}`` of the literature rows that give a number."""
    out = {}
    if not lit_path.exists():
        return out
    with open(lit_path, newline="") as fh:
        for r in csv.DictReader(fh):
            if r.get("quantity") == "phi_J" and math.isfinite(_f(r.get("value"))):
                out.setdefault(_f(r["mu"]), []).append((_f(r["value"]), r["source"]))
    return out


def write_report(folder, plot: bool = True) -> dict:
    """Fit every mu of ``folder/cases.csv``; write fits.csv, eta_phi.csv and the
    figure. Returns ``{mu: fit}``."""
    from .friction_jamming import read_rows

    folder = Path(folder)
    pts = points(read_rows(folder / "cases.csv"))
    fits = {}
    for mu, p in pts.items():
        if len({q[0] for q in p}) < 2:
            continue
        phi, eta, err = (np.array([q[i] for q in p]) for i in range(3))
        fit = fit_phi_j(phi, eta, err)
        fit["free"] = fit_free_exponent(phi, eta)
        fit["all_steady"] = all(q[3] for q in p)
        fits[mu] = fit
    with open(folder / "eta_phi.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["mu", "phi", "eta_r", "eta_r_err", "one_plus_eta_r", "steady", "case"])
        for mu, p in pts.items():
            for phi, eta, err, st, case in p:
                w.writerow([mu, phi, f"{eta:.4g}", f"{err:.2g}", f"{1 + eta:.4g}", st, case])
    with open(folder / "fits.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["mu", "n_phi", "phi_J", "phi_J_err", "chi2_dof", "A", "all_steady",
                    "phi_J_free", "beta_free"])
        for mu, f in fits.items():
            fr = f["free"] or {}
            w.writerow([mu, f["n"], f"{f['phi_J']:.4f}", f"{f['phi_J_err']:.2g}",
                        f"{f['chi2_dof']:.3g}", f"{f['A']:.3g}", f["all_steady"],
                        f"{fr.get('phi_J', math.nan):.4f}", f"{fr.get('beta', math.nan):.3g}"])
    if plot:
        _plot(folder, pts, fits, _published(folder / "literature.csv"))
    return fits


def _plot(folder: Path, pts: dict, fits: dict, published: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    colours = {0.0: "tab:blue", 0.5: "tab:orange", 1.0: "tab:red"}
    for mu, p in pts.items():
        c = colours.get(mu, "k")
        for phi, eta, err, st, _ in p:
            ax.errorbar(phi, 1 + eta, yerr=err if math.isfinite(err) else None, color=c,
                        marker="o" if st else "s", mfc=c if st else "none", ls="none")
        ax.plot([], [], color=c, marker="o", ls="-", label=f"mu = {mu:g}")
        if mu in fits:
            f = fits[mu]
            x = np.linspace(min(q[0] for q in p) - 0.02, f["phi_J"] - 0.003, 100)
            ax.plot(x, f["A"] * (1 - x / f["phi_J"]) ** -2, color=c, lw=1)
            ax.axvline(f["phi_J"], color=c, ls=":", lw=1)
        for val, _src in published.get(mu, []):
            ax.axvline(val, color=c, ls="--", lw=1.5, alpha=0.6)
    ax.set_yscale("log")
    ax.set_ylim(5, 1000)
    ax.set_xlabel("phi")
    ax.set_ylabel("1 + eta_r")
    ax.set_title("high-stress limit, bidisperse 1:1.4 (filled: steady; open: not)",
                 fontsize=9)
    ax.legend(fontsize=8, title="fit (1 - phi/phi_J)^-2; dotted: fitted phi_J",
              title_fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "eta_phi.png", dpi=110)
    plt.close(fig)


def markdown_tables(folder) -> str:
    """The two tables of docs/friction.md's validation section, from the folder's
    cases.csv and fits.csv (run :func:`write_report` first)."""
    from .friction_jamming import read_rows

    folder = Path(folder)
    lines = ["| phi | mu | N | dt | strain | steady | 1 + eta_r | eta_r_contact | "
             "z_contact | z_friction | max F_n/(k_n delta_c a_e) | min gap [a] | CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = sorted(read_rows(folder / "cases.csv"), key=lambda r: (_f(r["phi"]), _f(r["mu"])))
    for r in rows:
        steady = str(r.get("steady")) == "True" and math.isfinite(_f(r.get("eta_r")))
        eta = _f(r["eta_r"]) if steady else _f(r["eta_r_last_half"])
        err = _f(r["eta_r_err"]) if steady else _f(r["eta_r_last_half_err"])
        state = "yes" if steady else "no"
        if r.get("status") != "completed":
            state = f"{r.get('status')}: {r.get('error', '')}"
        lines.append(
            f"| {_f(r['phi']):.2f} | {_f(r['mu']):g} | {r['N']} | {_f(r['dt']):g} | "
            f"{_f(r['strain']):.2g} | {state} | {1 + eta:.3g} ± {err:.2g} | "
            f"{_f(r['eta_r_contact']):.3g} | {_f(r['z_contact']):.2f} | "
            f"{_f(r['z_friction']):.2f} | {_f(r['contact_load_max']):.2g} | "
            f"{_f(r['min_gap']):.1e} | {_f(r['cpu_s']):.0f} |")
    lines += ["", "| mu | runs | phi_J (exponent 2) | chi2/dof | A | free exponent: phi_J, "
              "beta | all steady |", "|---|---|---|---|---|---|---|"]
    for r in read_rows(folder / "fits.csv"):
        e = _f(r["phi_J_err"])
        pj = f"{_f(r['phi_J']):.3f}" + (f" ± {e:.3f}" if math.isfinite(e) else "")
        free = (f"{_f(r['phi_J_free']):.3f}, {_f(r['beta_free']):.2f}"
                if math.isfinite(_f(r["phi_J_free"])) else "not determined")
        lines.append(f"| {_f(r['mu']):g} | {r['n_phi']} | {pj} | {_f(r['chi2_dof']):.2g} | "
                     f"{_f(r['A']):.3g} | {free} | "
                     f"{'yes' if r['all_steady'] == 'True' else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m lubdyn.studies.friction_report DIR", file=sys.stderr)
        return 2
    for mu, f in write_report(argv[0]).items():
        print(f"mu = {mu:g}: phi_J = {f['phi_J']:.4f} +- {f['phi_J_err']:.2g} "
              f"({f['n']} phi, all steady: {f['all_steady']})")
    text = markdown_tables(argv[0])
    (Path(argv[0]) / "tables.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

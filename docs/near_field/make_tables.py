"""Regenerate docs/near_field/errors.csv and errors.png.

Relative error (law - exact)/exact of the pair laws' squeeze, shear, pump and twist
for equal spheres, and of the wall laws, at gaps 1e-5 ... 1 a. "Exact" is the
force-free projection of the uniformly valid Jeffrey-Onishi functions (100 multipole
orders) for the pair; Jeffery's series for the twist; Brenner's series for the wall
normal. The off-diagonal shear-pump coupling the pair form drops is listed for size
ratios 1/2 and 1/4. Run: python docs/near_field/make_tables.py

``rheology_markdown`` and ``pump_markdown`` render the rheology tables of
docs/near_field.md from rheology.csv and phi045_pump.csv (written by
rheology_analysis.py):
python docs/near_field/make_tables.py --rheology
"""

import csv
import math
import sys
from pathlib import Path

import numpy as np

from lubdyn.interactions import two_sphere as ts
from lubdyn.interactions.lubrication import BallMelroseLubrication
from lubdyn.interactions.near_field import NearFieldLubrication, projected
from lubdyn.interactions.near_field_wall import NearFieldWallLubrication
from lubdyn.interactions.wall import WallLubrication

HERE = Path(__file__).parent
GAPS = np.array([1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 0.6, 1.0])


def jeffery_twist(alpha):
    k = np.arange(0, min(4000, int(600 / alpha)), dtype=float)
    return float(np.sum((np.sinh(alpha) / np.sinh((k + 1) * alpha)) ** 3))


def brenner_wall(alpha):
    n = np.arange(1, int(300 / alpha) + 2, dtype=float)
    n = n[(2 * n + 1) * alpha < 600]
    br = (2 * np.sinh((2 * n + 1) * alpha) + (2 * n + 1) * np.sinh(2 * alpha)) / (
        4 * np.sinh((n + 0.5) * alpha) ** 2 - (2 * n + 1) ** 2 * np.sinh(alpha) ** 2) - 1
    return 4 / 3 * np.sinh(alpha) * np.sum(n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * br)


#: columns of rheology.csv that the page quotes
RHEOLOGY_COLUMNS = ("phi", "strain", "bm_steady", "nf_steady", "bm_window_from",
                    "nf_window_from", "diff_window_from",
                    *(f"{k}_{c}{e}" for k in ("bm", "nf", "diff") for c in ("eta_r", "N1", "N2")
                      for e in ("", "_err")),
                    "ratio_1_eta_r", "ratio_1_eta_r_err")


def pm(value: float, error: float) -> str:
    """``value ± error`` with the error to two significant figures (minus sign: U+2212)."""
    if not (math.isfinite(value) and math.isfinite(error)) or error <= 0:
        return f"{value:.4g}".replace("-", "\u2212")
    digits = max(0, 1 - math.floor(math.log10(error)))
    return f"{value:.{digits}f} ± {error:.{digits}f}".replace("-", "\u2212")


def rheology_markdown(path) -> str:
    """The markdown table of docs/near_field.md ("Rheology with both laws") from a
    rheology.csv (one row per phi; columns :data:`RHEOLOGY_COLUMNS`)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    missing = [c for c in RHEOLOGY_COLUMNS if rows and c not in rows[0]]
    if missing:
        raise KeyError(f"{path}: missing columns {missing}")
    head = ("| phi | strain | window from (BM / NF) | steady (BM / NF) | eta_r BM | eta_r NF "
            "| NF − BM | N1 BM | N1 NF | NF − BM | N2 BM | N2 NF | NF − BM "
            "| (1 + eta_r) NF / BM |")
    out = [head, "|" + " --- |" * (head.count("|") - 1)]
    yes = {"True": "yes", "False": "no"}
    for r in rows:
        f = {k: float(v) for k, v in r.items() if k not in ("bm_steady", "nf_steady")}
        cells = [f"{f['phi']:.2f}", f"{f['strain']:.2f}",
                 f"{f['bm_window_from']:.2f} / {f['nf_window_from']:.2f}",
                 f"{yes[r['bm_steady']]} / {yes[r['nf_steady']]}"]
        for c in ("eta_r", "N1", "N2"):
            cells += [pm(f[f"{k}_{c}"], f[f"{k}_{c}_err"]) for k in ("bm", "nf", "diff")]
        cells.append(pm(f["ratio_1_eta_r"], f["ratio_1_eta_r_err"]))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


#: columns of phi045_pump.csv that the page quotes
PUMP_COLUMNS = ("law", "strain", "window_from", "steady", "eta_r", "eta_r_err",
                "ratio_1_eta_r_vs_paper_pump", "ratio_1_eta_r_vs_paper_pump_err")
PUMP_NAMES = {"lubrication_paper_pump": "Ball–Melrose, printed pump (`pump_form = \"paper\"`)",
              "lubrication": "Ball–Melrose, corrected pump (`lubrication`)",
              "lubrication_near_field": "near field (`lubrication_near_field`)"}


def pump_markdown(path) -> str:
    """The phi = 0.45 table of docs/near_field.md from phi045_pump.csv: each law's
    1 + eta_r and its paired ratio to the printed-pump run."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    missing = [c for c in PUMP_COLUMNS if rows and c not in rows[0]]
    if missing:
        raise KeyError(f"{path}: missing columns {missing}")
    out = ["| pair law | 1 + eta_r (box 16, transient) | (1 + eta_r) / printed pump, paired |",
           "| --- | --- | --- |"]
    for r in rows:
        one = pm(1.0 + float(r["eta_r"]), float(r["eta_r_err"]))
        if r["law"] == "lubrication_paper_pump":
            ratio = "1 (reference)"
        else:
            ratio = pm(float(r["ratio_1_eta_r_vs_paper_pump"]),
                       float(r["ratio_1_eta_r_vs_paper_pump_err"]))
        out.append(f"| {PUMP_NAMES.get(r['law'], r['law'])} | {one} | {ratio} |")
    return "\n".join(out)


def main():
    if "--rheology" in sys.argv[1:]:
        print(rheology_markdown(HERE / "rheology.csv"))
        print()
        print(pump_markdown(HERE / "phi045_pump.csv"))
        return
    laws = {"ball_melrose_paper": BallMelroseLubrication(1.0, regularisation=1e-7,
                                                         pump_form="paper"),
            "ball_melrose": BallMelroseLubrication(1.0, regularisation=1e-7),
            "near_field": NearFieldLubrication(1.0, regularisation=1e-7)}
    rows = []
    for g in GAPS:
        ex = projected(lambda n, lam: ts.exact(n, g, lam) if not n.startswith("XC")
                       else ts.near_field(n, g, lam), g, 1.0, 1.0)
        ex = list(ex[:4])
        ex[3] = 4 * math.pi * jeffery_twist(math.acosh(1 + g / 2))
        row = {"gap": g, **{f"exact_{k}": v / math.pi for k, v in
                            zip(("squeeze", "shear", "pump", "twist"), ex)}}
        for name, law in laws.items():
            c = [float(np.atleast_1d(x)[0]) for x in law.coefficients(min(g, 0.999))]
            for k, v, e in zip(("squeeze", "shear", "pump", "twist"), c, ex):
                row[f"{name}_{k}"] = (v - e) / e
        wexact = 6 * math.pi * brenner_wall(math.acosh(1 + g))
        for name, law in (("wall_paper", WallLubrication(1.0, regularisation=1e-7)),
                          ("wall_near_field", NearFieldWallLubrication(1.0,
                                                                       regularisation=1e-7))):
            kn = float(np.atleast_1d(law_normal(law, min(g, 0.999)))[0])
            row[f"{name}_normal"] = (kn - wexact) / wexact
        for beta in (0.5, 0.25):
            c = projected(lambda n, lam: ts.exact(n, g, lam) if not n.startswith("XC")
                          else ts.near_field(n, g, lam), g, 1.0, beta)
            row[f"coupling_ratio_beta{beta}"] = abs(c[4]) / math.sqrt(c[1] * c[2])
        rows.append(row)
    with open(HERE / "errors.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: f"{v:.6g}" for k, v in r.items()})
    plot(rows)


def law_normal(law, h):
    if isinstance(law, NearFieldWallLubrication):
        return law.coefficients(h)[0]
    from lubdyn.interactions.wall import wall_lubrication_reference
    return wall_lubrication_reference(h, 1.0, 1.0, law.gap_cutoff, law.regularisation)[0]


def plot(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    g = np.array([r["gap"] for r in rows])
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6), sharey=True)
    for ax, k in zip(axes, ("squeeze", "shear", "pump", "twist")):
        for name, style in (("ball_melrose_paper", "k:"), ("ball_melrose", "b--"),
                            ("near_field", "r-")):
            ax.semilogx(g, [100 * r[f"{name}_{k}"] for r in rows], style, label=name)
        ax.axhline(0, color="0.7", lw=0.5)
        ax.set_title(k)
        ax.set_xlabel("gap s / a")
    axes[0].set_ylabel("relative error vs exact [%]")
    axes[0].set_ylim(-100, 30)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "errors.png", dpi=110)


if __name__ == "__main__":
    main()

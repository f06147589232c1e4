"""Paired comparison of the two pair lubrication laws: runs/near_field -> rheology.csv/png.

For each phi the two runs of ``rheology_runs.py`` (same packing, same everything but
the pair law) are cut to their common strain and analysed with lubdyn's own steady
test (:func:`lubdyn.analysis.steady.steady_state`, window no earlier than the last
half, as the scenes' ``steady_fraction = 0.5``). Each law gets its window means and
errors and the verdict of the test; the paired difference near-field minus
Ball-Melrose is the sample-by-sample difference of the two series over the later of
the two windows, with its own correlation-aware error (the two runs start from the
same state, so their fluctuations are correlated early on and the difference is
sharper than the two errors combined). At phi 0.45 a third run with the paper's
printed pump gives each law's (1 + eta_r) relative to it (phi045_pump.csv), for the
comparison with experiment. Transient windows are reported all the same
(column ``*_steady`` says which) because the runs are short.

    python docs/near_field/rheology_analysis.py   # rheology.csv, rheology.png, phi045_pump.csv

and prints the markdown table of docs/near_field.md (``make_tables.rheology_markdown``).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from lubdyn.analysis.steady import series_stats, steady_state

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import make_tables  # noqa: E402
import rheology_runs as rr  # noqa: E402

LAWS = {"bm": "lubrication", "nf": "lubrication_near_field"}
COLS = ("eta_r", "N1", "N2", "eta_r_in", "slip")


def _load(phi: float, law: str) -> pd.DataFrame | None:
    """The samples of one run (None if it has not written any yet)."""
    path = rr.RUNS / rr.run_name(phi, law) / "observables.csv"
    if not path.exists():
        return None
    df = pd.read_csv(path)
    return df if len(df) >= 8 else None


def paired_row(phi: float, bm: pd.DataFrame, nf: pd.DataFrame) -> dict:
    """One row of rheology.csv from the two runs' sample tables."""
    last = min(int(bm["step"].iloc[-1]), int(nf["step"].iloc[-1]))
    bm = bm[bm["step"] <= last].reset_index(drop=True)
    nf = nf[nf["step"] <= last].reset_index(drop=True)
    row: dict = {"phi": phi, "strain": float(bm["strain"].iloc[-1])}
    starts = []
    for key, df in (("bm", bm), ("nf", nf)):
        st = steady_state(df, columns=list(COLS), fraction=0.5)
        row[f"{key}_steady"] = bool(st.detected)
        row[f"{key}_window_from"] = float(st.strain_from)
        row[f"{key}_n_effective"] = float(st.n_effective)
        for c in COLS:
            row[f"{key}_{c}"] = st.stats[c].mean
            row[f"{key}_{c}_err"] = st.stats[c].error
        starts.append(st.start)
    both = bm.merge(nf, on="step", suffixes=("_bm", "_nf")).iloc[max(starts):]
    row["diff_window_from"] = float(both["strain_bm"].iloc[0])
    for c in COLS:
        d = series_stats(both[f"{c}_nf"].to_numpy() - both[f"{c}_bm"].to_numpy())
        row[f"diff_{c}"] = d.mean
        row[f"diff_{c}_err"] = d.error
    # (1 + eta_r) ratio near-field / Ball-Melrose, from the paired difference
    base = 1.0 + both["eta_r_bm"].mean()
    row["ratio_1_eta_r"] = 1.0 + row["diff_eta_r"] / base
    row["ratio_1_eta_r_err"] = row["diff_eta_r_err"] / base
    return row


def pump_rows(phi: float = 0.45) -> pd.DataFrame:
    """phi 0.45: each law against the paper's printed pump, paired over the common
    strain (the validation page's box-32 value is with the printed pump)."""
    ref = _load(phi, rr.PAPER_PUMP)
    if ref is None:
        return pd.DataFrame()
    rows = []
    for law in (rr.PAPER_PUMP, LAWS["bm"], LAWS["nf"]):
        other = _load(phi, law)
        if other is None:
            continue
        last = min(int(ref["step"].iloc[-1]), int(other["step"].iloc[-1]))
        a = ref[ref["step"] <= last].reset_index(drop=True)
        b = other[other["step"] <= last].reset_index(drop=True)
        sa = steady_state(a, columns=["eta_r"], fraction=0.5)
        sb = steady_state(b, columns=["eta_r"], fraction=0.5)
        both = a.merge(b, on="step", suffixes=("_ref", "_law")).iloc[max(sa.start, sb.start):]
        d = series_stats(both["eta_r_law"].to_numpy() - both["eta_r_ref"].to_numpy())
        base = 1.0 + both["eta_r_ref"].mean()
        rows.append({"phi": phi, "law": law, "strain": float(b["strain"].iloc[-1]),
                     "steady": bool(sb.detected), "window_from": float(sb.strain_from),
                     "eta_r": sb.stats["eta_r"].mean, "eta_r_err": sb.stats["eta_r"].error,
                     "diff_vs_paper_pump": d.mean, "diff_vs_paper_pump_err": d.error,
                     "ratio_1_eta_r_vs_paper_pump": 1.0 + d.mean / base,
                     "ratio_1_eta_r_vs_paper_pump_err": d.error / base})
    return pd.DataFrame(rows)


def collect() -> pd.DataFrame:
    rows = []
    for phi in rr.PHIS:
        bm, nf = _load(phi, LAWS["bm"]), _load(phi, LAWS["nf"])
        if bm is None or nf is None:
            continue
        rows.append(paired_row(phi, bm, nf))
    return pd.DataFrame(rows)


def plot(df: pd.DataFrame, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
    for ax, c, label in zip(axes[:3], ("eta_r", "N1", "N2"), ("eta_r", "N1", "N2"),
                            strict=True):
        for key, style, name in (("bm", "bo--", "Ball-Melrose (corrected pump)"),
                                 ("nf", "rs-", "near field")):
            ax.errorbar(df["phi"], df[f"{key}_{c}"], yerr=df[f"{key}_{c}_err"], fmt=style,
                        ms=4, capsize=2, label=name)
        ax.set_xlabel("phi")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    ax = axes[3]
    ax.errorbar(df["phi"], 100 * (df["ratio_1_eta_r"] - 1), yerr=100 * df["ratio_1_eta_r_err"],
                fmt="ko-", ms=4, capsize=2)
    ax.axhline(0, color="0.7", lw=0.5)
    ax.set_xlabel("phi")
    ax.set_ylabel("(1 + eta_r): near field / BM - 1 [%]")
    lo, hi = df["strain"].min(), df["strain"].max()
    span = f"{lo:.2g}" if abs(hi - lo) < 0.05 else f"{lo:.2g}-{hi:.2g}"
    steady = int(df["bm_steady"].sum() + df["nf_steady"].sum())
    fig.suptitle(f"box 16 a, one packing per phi, paired runs to strain {span}; means over "
                 f"the window in the last half ({steady} of {2 * len(df)} runs steady by "
                 "lubdyn's test)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> int:
    df = collect()
    if df.empty:
        print("no paired runs in", rr.RUNS)
        return 1
    df.to_csv(HERE / "rheology.csv", index=False, float_format="%.6g")
    plot(df, HERE / "rheology.png")
    pump = pump_rows()
    if not pump.empty:
        pump.to_csv(HERE / "phi045_pump.csv", index=False, float_format="%.6g")
        print()
        print(make_tables.pump_markdown(HERE / "phi045_pump.csv"))
    print(make_tables.rheology_markdown(HERE / "rheology.csv"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

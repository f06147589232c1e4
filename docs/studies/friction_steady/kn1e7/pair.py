"""The kn = 1e7 run against the kn = 1e6 run of the same packing (run3.sh).

usage: python docs/studies/friction_steady/kn1e7/pair.py STIFF_RUN SOFT_RUN [OUT_DIR]

Both folders hold one ``lubdyn run`` of phi 0.52, mu 1, box 10.7, seed 3 (the soft
one is run2.sh's kn = 1e6 run, strain 20). OUT_DIR (default: this folder's phi0.520_mu1_L10.7_s3/) receives

* ``pair.csv``: ``1 + eta_r`` of both runs over the same strain window (the stiff
  run's steady window when it is steady, otherwise strain 0.6 to the strain it
  reached), each with the steady test's error sqrt(var g / n) or blocking
  (:func:`lubdyn.analysis.steady.series_stats`), their ratio, and the paired
  difference of their unit-strain means over that window (mean and standard error
  over the unit strains; unit strains are longer than the 0.26 strain of one
  independent sample, so they are taken as independent); the soft run's own
  steady mean over its whole window for reference;
* ``health.csv``: per run the largest contact load (a fraction of what the spring
  holds within the roughness layer, kn * delta_c), the smallest gap [a], the mean
  passes per step, the projections left uncertified and CPU-s per strain unit (the
  last three over the whole run), and for the soft run also the load and gap up to
  the strain the stiff run reached.

All viscosities are ``1 + eta_r`` (dimensionless), strains dimensionless.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from lubdyn.analysis.steady import series_stats

HERE = Path(__file__).resolve().parent


def _write(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _load(run: Path):
    return json.loads((run / "summary.json").read_text()), pd.read_csv(run / "observables.csv")


def window(summary: dict, df: pd.DataFrame) -> tuple[float, float, bool]:
    """The stiff run's window: its steady window, else strain 0.6 (the scenes'
    ``steady_strain``) to the last sample."""
    st, win = summary["steady"], summary["steady_window"]
    if st["detected"]:
        return float(win["strain_from"]), float(win["strain_to"]), True
    lo = float(summary["scene"]["output"].get("steady_strain") or 0.0)
    return lo, float(df["strain"].max()), False


def unit_means(df: pd.DataFrame, lo: float, hi: float) -> dict:
    """Means of eta_r over the whole unit strains [k, k+1] inside [lo, hi]."""
    out = {}
    for k in range(math.ceil(lo - 1e-9), math.floor(hi + 1e-9)):
        sel = df["eta_r"][(df["strain"] >= k) & (df["strain"] < k + 1)]
        if sel.size:
            out[k] = float(sel.mean())
    return out


def pair_rows(stiff: Path, soft: Path) -> list[dict]:
    s1, d1 = _load(stiff)
    s0, d0 = _load(soft)
    lo, hi, steady = window(s1, d1)
    rows = []
    for name, s, d in (("kn 1e7", s1, d1), ("kn 1e6", s0, d0)):
        sel = d["eta_r"][(d["strain"] >= lo - 1e-9) & (d["strain"] <= hi + 1e-9)]
        t = series_stats(sel)
        rows.append({"what": f"{name}, strain {lo:.3g}-{hi:.3g} (steady test error)",
                     "stiff_run_steady": steady, "samples": int(sel.size),
                     "one_plus_eta_r": 1.0 + t.mean, "err": t.error})
    st0 = s0["steady"]
    rows.append({"what": "kn 1e6, its own steady window (steady test error)",
                 "stiff_run_steady": steady,
                 "samples": int(s0["steady_window"]["samples"]),
                 "one_plus_eta_r": 1.0 + float(st0["eta_r"]), "err": float(st0["eta_r_err"])})
    a, b = rows[0], rows[1]
    r = a["one_plus_eta_r"] / b["one_plus_eta_r"]
    rows.append({"what": "ratio kn 1e7 / kn 1e6, same window", "stiff_run_steady": steady,
                 "samples": a["samples"], "one_plus_eta_r": r,
                 "err": r * math.hypot(a["err"] / a["one_plus_eta_r"],
                                       b["err"] / b["one_plus_eta_r"])})
    u1, u0 = unit_means(d1, lo, hi), unit_means(d0, lo, hi)
    ks = sorted(set(u1) & set(u0))
    diff = np.array([u1[k] - u0[k] for k in ks])
    rows.append({"what": f"paired unit-strain difference kn 1e7 - kn 1e6 ({len(ks)} units)",
                 "stiff_run_steady": steady, "samples": len(ks),
                 "one_plus_eta_r": float(diff.mean()) if diff.size else math.nan,
                 "err": float(diff.std(ddof=1) / math.sqrt(diff.size)) if diff.size > 1
                 else math.nan})
    return rows


def health_rows(stiff: Path, soft: Path) -> list[dict]:
    rows = []
    top = float(_load(stiff)[0]["strain"])
    for name, run, to in (("kn 1e7", stiff, math.inf), ("kn 1e6", soft, math.inf),
                          ("kn 1e6 to the kn 1e7 run's strain", soft, top)):
        s, d = _load(run)
        d = d[d["strain"] <= to + 1e-9]
        rows.append({"run": name, "strain": min(float(s["strain"]), to), "samples": len(d),
                     "contact_load_max": float(d["contact_load_max"].max()),
                     "contact_load_mean": float(d["contact_load_max"].mean()),
                     "min_gap": float(d["min_gap"].min()),
                     "passes_per_step": float(s["passes_per_step"]),
                     "uncertified_projections": s.get("uncertified_projections"),
                     "cpu_s_per_strain": float(s["cpu_time_s"]) / float(s["strain"])})
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    stiff, soft = Path(argv[0]), Path(argv[1])
    out = Path(argv[2]) if len(argv) == 3 else HERE / "phi0.520_mu1_L10.7_s3"
    for fname, rows in (("pair.csv", pair_rows(stiff, soft)),
                        ("health.csv", health_rows(stiff, soft))):
        _write(out / fname, rows)
        for r in rows:
            print(r)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

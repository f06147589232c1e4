"""Tables of the long frictional run (docs/friction.md, "Steady frictional means").

usage: python docs/studies/friction_steady/analyse.py RUN_DIR [OUT_DIR]

RUN_DIR is the folder of one ``lubdyn run`` (summary.json, observables.csv); OUT_DIR
(default: this folder) receives

* ``summary.csv``: the run's numbers and lubdyn's steady test (window, effective
  samples, statistical inefficiencies g, drift in standard errors, steady means
  with their errors), ``1 + eta_r`` as in the jamming tables;
* ``windows.csv``: means of ``1 + eta_r`` over unit strains, each with the error of
  its four block means (``lubdyn.studies.friction_replicas.strain_windows``);
* ``prefix.csv``: the steady test applied to the first 2, 4, 6, ... strain units
  of the same samples, as the run's own summary would have reported at that length;
* ``floor.csv``: the steady test on the whole run with its window held past strain
  2, 4 and 6 (a mean that does not depend on the early strain units its window
  may hold stays within its error);
* ``compare.csv`` (only when steady): the steady mean against the short-run
  transient means (last half of a strain-1, 2, 4 or 6 run) of the same point (mu = 1,
  the run's phi and box): the packings of the replica table
  (``docs/studies/friction_replicas/cases.csv``), their mean, and this run's own strain
  1-2 (and, when the replica table holds this packing at another strain S, strain
  S/2-S: for a continued run the same samples as that row).

All viscosities are ``1 + eta_r`` (eta_r: bulk particle shear stress over
``eta * shear_rate_eff``, dimensionless); strains are dimensionless.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from lubdyn.analysis.steady import steady_state
from lubdyn.analysis.viscosity import with_rate_columns
from lubdyn.io.summary import SUMMARY_COLUMNS
from lubdyn.studies.friction_jamming import _mean_err
from lubdyn.studies.friction_replicas import strain_windows

HERE = Path(__file__).resolve().parent
REPLICAS = HERE.parent / "friction_replicas" / "cases.csv"
KEYS = ("eta_r", "N1", "N2", "shear_rate_eff")


def _write(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _opt(x):
    return math.nan if x is None else float(x)


def summary_row(run: Path) -> dict:
    s = json.loads((run / "summary.json").read_text())
    st, win = s["steady"], s["steady_window"]
    row = {"case": run.name, "status": s["status"], "N": s["N"], "steps": s["steps"],
           "strain": float(s["strain"]), "dt": float(s["dt"]),
           "acceleration": s["scene"]["integrator"].get("acceleration", "automatic"),
           "cpu_s": float(s["cpu_time_s"]),
           "cpu_s_per_strain": float(s["cpu_time_s"]) / float(s["strain"]),
           "steady": bool(st["detected"]), "more_strain": _opt(st.get("more_strain")),
           "window_from": _opt(win.get("strain_from")), "window_to": _opt(win.get("strain_to")),
           "window_samples": win.get("samples"), "start_set_by": win.get("start_set_by"),
           "effective_samples": _opt(win.get("effective_samples"))}
    for k in KEYS:
        row[f"g_{k}"] = _opt(win.get("g", {}).get(k))
        row[f"drift_z_{k}"] = _opt(win.get("drift_z", {}).get(k))
    for k in ("eta_r", "eta_r_in"):
        m = st.get(k)
        row[f"one_plus_{k}"] = math.nan if m is None else 1.0 + m
        row[f"one_plus_{k}_err"] = _opt(st.get(k + "_err"))
        row[f"{k}_neff"] = _opt(st.get(k + "_neff"))
    for k in ("N1", "N2", "shear_rate_eff", "slip"):
        row[k] = _opt(st.get(k))
        row[k + "_err"] = _opt(st.get(k + "_err"))
    row["message"] = st["message"]
    return row


def prefix_rows(run: Path, step: float = 2.0) -> list[dict]:
    s = json.loads((run / "summary.json").read_text())
    o = s["scene"]["output"]
    df = with_rate_columns(pd.read_csv(run / "observables.csv"), s["scene"]["flow"]["shear_rate"])
    cols = [c for c in (*SUMMARY_COLUMNS, "eta_r_wall_eff") if c in df.columns]
    rows = []
    top = float(df["strain"].max())
    ends = list(np.arange(step, top - 0.5 * step, step)) + [top]
    for end in ends:
        sub = df[df["strain"] <= end + 1e-9].reset_index(drop=True)
        t = steady_state(sub, cols, min_strain=o.get("steady_strain"),
                         fraction=o.get("steady_fraction", 0.5))
        e = t.stats.get("eta_r")
        rows.append({"strain_to": float(end), "steady": bool(t.detected),
                     "more_strain": _opt(t.more_strain),
                     "window_from": float(t.strain_from), "effective_samples": float(t.n_effective),
                     "one_plus_eta_r": (1.0 + e.mean) if t.detected else math.nan,
                     "one_plus_eta_r_err": e.error if t.detected else math.nan,
                     "reasons": "; ".join(t.reasons)})
    return rows


def floor_rows(run: Path, floors=(2.0, 4.0, 6.0)) -> list[dict]:
    """The steady test on the whole run with the window not allowed to start before
    each strain of ``floors`` (besides the scene's own ``steady_strain``): whether a
    steady mean depends on the early strain units its window may hold."""
    s = json.loads((run / "summary.json").read_text())
    o = s["scene"]["output"]
    df = with_rate_columns(pd.read_csv(run / "observables.csv"), s["scene"]["flow"]["shear_rate"])
    cols = [c for c in (*SUMMARY_COLUMNS, "eta_r_wall_eff") if c in df.columns]
    rows = []
    for floor in floors:
        lo = max(floor, float(o.get("steady_strain") or 0.0))
        t = steady_state(df, cols, min_strain=lo, fraction=o.get("steady_fraction", 0.5))
        e = t.stats.get("eta_r")
        rows.append({"floor": lo, "steady": bool(t.detected), "more_strain": _opt(t.more_strain),
                     "window_from": float(t.strain_from),
                     "effective_samples": float(t.n_effective),
                     "one_plus_eta_r": (1.0 + e.mean) if t.detected else math.nan,
                     "one_plus_eta_r_err": e.error if t.detected else math.nan,
                     "reasons": "; ".join(t.reasons)})
    return rows


def compare_rows(run: Path, steady: dict) -> list[dict]:
    summ = json.loads((run / "summary.json").read_text())
    sc = summ["scene"]
    phi, box = float(sc["particles"]["phi"]), float(sc["box"]["lengths"][0])
    seed = int(sc["particles"]["seed"])
    rep = pd.read_csv(REPLICAS)
    pt = rep[(rep["mu"] == 1.0) & np.isclose(rep["phi"], phi) & np.isclose(rep["box"], box)]
    m0, e0 = steady["one_plus_eta_r"], steady["one_plus_eta_r_err"]

    def row(what, m, e, n):
        r = m / m0
        re = r * math.hypot(e / m, e0 / m0) if np.isfinite(e) else math.nan
        return {"what": what, "packings": n, "one_plus_eta_r": m, "err": e,
                "over_steady": r, "over_steady_err": re,
                "z_vs_steady": (m - m0) / math.hypot(e, e0) if np.isfinite(e) else math.nan}

    def label(strain):
        return f"strain-{round(float(strain)):g}"

    rows = [{"what": "steady mean (this run, lubdyn's window)", "packings": 1,
             "one_plus_eta_r": m0, "err": e0, "over_steady": 1.0, "over_steady_err": math.nan,
             "z_vs_steady": math.nan}]
    vals, strains = [], set()
    own = None
    for _, c in pt.sort_values("seed").iterrows():
        v = 1.0 + c["eta_r_last_half"]
        vals.append(v)
        strains.add(label(c["strain"]))
        if int(c["seed"]) == seed:
            own = float(c["strain"])
        rows.append(row(f"{label(c['strain'])} last half, seed {int(c['seed'])} "
                        "(replica table, block error)", v, c["eta_r_last_half_err"], 1))
    v = np.array(vals)
    rows.append(row(f"{'/'.join(sorted(strains))} last half, replica mean (se over packings)",
                    float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)))
    df = pd.read_csv(run / "observables.csv")
    m, e = _mean_err(df["eta_r"][(df["strain"] >= 1.0) & (df["strain"] <= 2.0)])
    rows.append(row("this run, strain 1-2 (block error)", 1.0 + m, e, 1))
    if own is not None and round(own) != 2:
        # the same samples as this packing's replica-table row (a continued run)
        a, b = 0.5 * round(own), float(round(own))
        m, e = _mean_err(df["eta_r"][(df["strain"] >= a) & (df["strain"] <= b)])
        rows.append(row(f"this run, strain {a:g}-{b:g} (block error)", 1.0 + m, e, 1))
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (1, 2):
        print(__doc__, file=sys.stderr)
        return 2
    run = Path(argv[0])
    out = Path(argv[1]) if len(argv) == 2 else HERE
    s = summary_row(run)
    _write(out / "summary.csv", [s])
    strain_windows([run], out / "windows.csv")
    prefix = prefix_rows(run)
    # the last prefix is the whole run: it must give the summary's verdict and mean
    last = prefix[-1]
    if last["steady"] != s["steady"] or (s["steady"] and not math.isclose(
            last["one_plus_eta_r"], s["one_plus_eta_r"], rel_tol=1e-12)):
        raise SystemExit(f"prefix test disagrees with summary.json: {last} vs {s}")
    _write(out / "prefix.csv", prefix)
    _write(out / "floor.csv", floor_rows(run))
    if s["steady"]:
        _write(out / "compare.csv", compare_rows(run, s))
    for k, v in s.items():
        print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The replica test's analysis of the cold and the warm start, per seed set and pooled.

Reads the ``<tag>_<start>_<seed>.csv`` tables and ``cost.csv`` of measure.py and
applies the analysis of docs/studies/replica_scene/analyse.py (steady window from
the data, ``steady_fraction = 1``; chi2/dof of the steady runs' per-run errors with
lubdyn.sweep.replicas.chi2_consistency) to the seed sets 0-11, 12-23, 24-35 and to
all 36 seeds together. The cold start's runs of seeds 12-35 are those of
docs/studies/replica_scene/runs.csv (the same scene; seeds 0-11 are repeated here
and must match it). Writes ``runs.csv``, ``sets.csv`` and ``cost.csv`` (per start
and set: mean Gauss-Seidel iterations per step and CPU-s per run) beside this file
and prints the decision of the README's rule::

    python docs/studies/warm_start_replicas/analyse.py runs/wsr

The README's second rule: ``--second`` reads the committed ``runs.csv`` (part A,
post hoc over the 36 packings) and ``docs/studies/table3_fast/time_to_solution.csv``
(part B, the new full runs), writes ``second_rule_a.csv`` and
``second_rule_b.csv`` beside this file and prints the decision::

    python docs/studies/warm_start_replicas/analyse.py --second
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from scipy import stats

from lubdyn.sweep.replicas import chi2_consistency

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location(
    "replica_scene_analyse", HERE.parent / "replica_scene" / "analyse.py")
_ra = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_ra)

SCENE = "L10_phi0.35_s40_e8"
SETS = ((0, 12), (12, 24), (24, 36), (0, 36))
CHECKED = ("eta_r_in", "N1_in", "N2_in")


def all_runs(folder: Path) -> pd.DataFrame:
    """Every run of both starts: this study's, and the cold runs of replica_scene."""
    runs = _ra.run_rows(folder)
    runs["start"] = runs["scene"].str.rsplit("_", n=1).str[1]
    old = pd.read_csv(HERE.parent / "replica_scene" / "runs.csv")
    old = old[old["scene"] == SCENE].assign(start="cold")
    here_cold = runs[runs["start"] == "cold"]
    if len(here_cold):  # the repeated cold runs must reproduce the recorded ones
        ref = old.set_index("seed").loc[here_cold["seed"]]
        for c in CHECKED:
            diff = np.abs(here_cold[c].to_numpy() - ref[c].to_numpy())
            assert (diff <= 1e-5 * np.abs(ref[c].to_numpy())).all(), (c, diff.max())
    old = old[~old["seed"].isin(here_cold["seed"])]
    runs = pd.concat([runs, old], ignore_index=True)
    runs["scene"] = SCENE
    return runs.sort_values(["start", "seed"])


def set_rows(runs: pd.DataFrame) -> pd.DataFrame:
    out = []
    for start, t in runs.groupby("start"):
        for lo, hi in SETS:
            s = t[(t["seed"] >= lo) & (t["seed"] < hi)]
            if len(s) < hi - lo:
                continue
            ok = s[s["steady"]]
            row = {"start": start, "seeds": f"{lo}-{hi - 1}", "runs": len(s),
                   "steady": len(ok)}
            for c in CHECKED + ("shear_rate_eff",):
                r = chi2_consistency(ok[c], ok[c + "_err"])
                row[c] = r["chi2_per_dof"]
                row[c + "_in"] = r["consistent"]
            row["band_lo"], row["band_hi"] = r["band"]
            row["passes_ci_checks"] = bool(len(ok) >= 8 and all(row[c + "_in"] for c in CHECKED))
            out.append(row)
    return pd.DataFrame(out)


def cost_rows(folder: Path) -> pd.DataFrame:
    cost = pd.read_csv(folder / "cost.csv")
    out = []
    for start, t in cost.groupby("start"):
        for lo, hi in SETS:
            s = t[(t["seed"] >= lo) & (t["seed"] < hi)]
            if len(s) < hi - lo:
                continue
            out.append({"start": start, "seeds": f"{lo}-{hi - 1}", "runs": len(s),
                        "iterations_per_step": s["iterations_per_step"].mean(),
                        "cpu_s_per_run": s["cpu_s"].mean()})
    return pd.DataFrame(out)


def _outside(x: float, lo: float, hi: float) -> float:
    """How far chi2/dof lies outside its band (a ratio; 0 inside)."""
    return max(np.log(lo / x), np.log(x / hi), 0.0)


def decide(sets: pd.DataFrame) -> tuple[bool, list[str]]:
    """The README's decision rule."""
    why = []
    w = sets[sets["start"] == "warm"].set_index("seeds")
    c = sets[sets["start"] == "cold"].set_index("seeds")
    ok = True
    for seeds in ("0-11", "12-23", "24-35"):
        if not w.loc[seeds, "passes_ci_checks"]:
            ok = False
            why.append(f"warm fails the CI checks on seeds {seeds}")
    if w.loc["0-35", "steady"] < c.loc["0-35", "steady"]:
        ok = False
        why.append("warm has fewer steady runs than cold over 0-35")
    for col in CHECKED:
        wo = _outside(w.loc["0-35", col], w.loc["0-35", "band_lo"], w.loc["0-35", "band_hi"])
        co = _outside(c.loc["0-35", col], c.loc["0-35", "band_lo"], c.loc["0-35", "band_hi"])
        if wo > 0 and wo > co:
            ok = False
            why.append(f"pooled {col} chi2/dof outside its band, further than cold's")
    return ok, why


# ------------------------------------------------------------ the second rule

#: two-sided 99 % normal quantile (the rule's "2.58 combined standard errors")
Z99 = 2.58
EQUIVALENT = ("eta_r_in", "N1_in", "N2_in", "shear_rate_eff")
G_RATIO = (0.67, 1.5)
FISHER_P = 0.01
TTS = HERE.parent / "table3_fast" / "time_to_solution.csv"
#: part B: the warm runs at dt 2e-2 that the rule names (run name -> case, seed)
PART_B_RUNS = {"table3_dt2e-2_warm_seed1": ("table3", 1),
               "phi45_dt2e-2_warm": ("phi45", 0),
               "phi45_dt2e-2_warm_seed1": ("phi45", 1),
               "phi45_dt2e-2_warm_seed2": ("phi45", 2)}
NEW_RUNS = ("table3_dt2e-2_warm_seed1", "phi45_dt2e-2_warm_seed1", "phi45_dt2e-2_warm_seed2")
#: the cold phi 0.45 replicas' eta_r (docs/studies/phi45_replicas/replicas.csv)
PHI45_COLD = (10.620, 0.055)


def _mean_se(x) -> tuple[float, float]:
    x = np.asarray(x, dtype=float)
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(len(x)))


def equivalence_rows(runs: pd.DataFrame) -> pd.DataFrame:
    """Part A: warm against cold over the 36 packings, one value per run.

    Replica means of the window means (all completed runs, steady or not) with the
    standard error sd / sqrt(n) of their scatter, the difference warm - cold over
    sqrt(se_w^2 + se_c^2); Fisher's exact test (two-sided) on steady / not steady;
    the median over the seeds of g_warm / g_cold, g the statistical inefficiency of
    shear_rate_eff (samples per effectively independent sample, 2 tau + 1 in
    units of the sampling interval)."""
    w = runs[runs["start"] == "warm"].set_index("seed").sort_index()
    c = runs[runs["start"] == "cold"].set_index("seed").sort_index()
    if list(w.index) != list(c.index):
        raise ValueError("warm and cold runs are not over the same seeds")
    out = []
    for col in EQUIVALENT:
        (wm, ws), (cm, cs) = _mean_se(w[col]), _mean_se(c[col])
        z = (wm - cm) / np.hypot(ws, cs)
        out.append({"check": f"{col} warm - cold", "warm": wm, "warm_se": ws, "cold": cm,
                    "cold_se": cs, "statistic": z, "limit": f"|z| <= {Z99}",
                    "holds": bool(abs(z) <= Z99)})
    ws_, cs_ = int(w["steady"].sum()), int(c["steady"].sum())
    table = [[ws_, len(w) - ws_], [cs_, len(c) - cs_]]
    p = float(stats.fisher_exact(table, alternative="two-sided").pvalue)
    out.append({"check": "steady runs, Fisher exact p", "warm": ws_, "cold": cs_,
                "statistic": p, "limit": f"p >= {FISHER_P}", "holds": bool(p >= FISHER_P)})
    ratio = w["shear_rate_eff_g"] / c["shear_rate_eff_g"]
    med = float(ratio.median())
    lo, hi = G_RATIO
    out.append({"check": "median g_warm / g_cold of shear_rate_eff (paired by seed)",
                "warm": float(w["shear_rate_eff_g"].median()),
                "cold": float(c["shear_rate_eff_g"].median()),
                "statistic": med, "limit": f"{lo} <= ratio <= {hi}",
                "holds": bool(lo <= med <= hi)})
    return pd.DataFrame(out)


def part_b_rows(tts: pd.DataFrame) -> pd.DataFrame:
    """Part B: each named warm run within 2.58 combined errors of the cold replica
    mean in eta_r, N1, N2 (the ``_z`` columns of against_replicas.py), and the mean
    eta_r of the warm phi 0.45 runs (se from their scatter) against the cold
    replicas' PHI45_COLD. A named run missing from the table fails."""
    t = tts.set_index("run")
    out = []
    for run, (case, seed) in PART_B_RUNS.items():
        new = run in NEW_RUNS
        if run not in t.index:
            out.append({"check": run, "case": case, "seed": seed, "new": new,
                        "status": "missing", "holds": False})
            continue
        r = t.loc[run]
        zs = {f"{c}_z": float(r[c + "_z"]) for c in ("eta_r", "N1", "N2")}
        ok = bool(r["warm_start"]) and float(r["dt"]) == 2e-2 and r["status"] == "completed"
        out.append({"check": run, "case": case, "seed": seed, "new": new,
                    "status": r["status"], "cpu_s": float(r["cpu_s"]), **zs,
                    "holds": bool(ok and all(abs(z) <= Z99 for z in zs.values())) if new
                    else None})
    phi = [run for run, (case, _) in PART_B_RUNS.items() if case == "phi45" and run in t.index]
    row = {"check": f"mean eta_r of the warm phi 0.45 runs ({len(phi)} of 3)",
           "case": "phi45", "new": True, "holds": False, "status": "missing"}
    if len(phi) == 3:
        m, se = _mean_se(t.loc[phi, "eta_r"])
        z = (m - PHI45_COLD[0]) / np.hypot(se, PHI45_COLD[1])
        row.update({"status": "completed", "mean_eta_r": m, "mean_eta_r_se": se,
                    "eta_r_z": z, "holds": bool(abs(z) <= Z99)})
    out.append(row)
    return pd.DataFrame(out)


def decide_second(part_a: pd.DataFrame, part_b: pd.DataFrame) -> tuple[bool, list[str]]:
    """The README's second rule: A and B must both hold."""
    why = [f"A fails: {r.check} ({r.statistic:.4g}; {r.limit})"
           for r in part_a.itertuples() if not r.holds]
    why += [f"B fails: {r.check} ({r.status})"
            for r in part_b.itertuples() if r.new and not r.holds]
    return not why, why


def main_second() -> None:
    part_a = equivalence_rows(pd.read_csv(HERE / "runs.csv"))
    part_b = part_b_rows(pd.read_csv(TTS))
    part_a.to_csv(HERE / "second_rule_a.csv", index=False, float_format="%.6g")
    part_b.to_csv(HERE / "second_rule_b.csv", index=False, float_format="%.6g")
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(part_a.to_string(index=False))
        print(part_b.to_string(index=False))
    ok, why = decide_second(part_a, part_b)
    print("second rule:", "warm start becomes the default" if ok else "the default stays cold",
          *why, sep="\n  ")


def main(folder: str) -> None:
    folder = Path(folder)
    runs = all_runs(folder)
    sets = set_rows(runs)
    cost = cost_rows(folder)
    runs.to_csv(HERE / "runs.csv", index=False, float_format="%.6g")
    sets.to_csv(HERE / "sets.csv", index=False, float_format="%.4g")
    cost.to_csv(HERE / "cost.csv", index=False, float_format="%.4g")
    pd.set_option("display.width", 250)
    print(sets.to_string(index=False))
    print(cost.to_string(index=False))
    ok, why = decide(sets)
    print("decision:", "warm start becomes the default" if ok else "the default stays cold",
          *why, sep="\n  ")


if __name__ == "__main__":
    if sys.argv[1:] == ["--second"]:
        main_second()
    else:
        main(sys.argv[1] if len(sys.argv) > 1 else "runs/wsr")

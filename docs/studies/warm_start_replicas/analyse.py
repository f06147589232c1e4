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
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pandas as pd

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
    main(sys.argv[1] if len(sys.argv) > 1 else "runs/wsr")

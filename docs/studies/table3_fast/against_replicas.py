"""One full run's window means against a replica table, and its cost.

For each ``RUN_DIR REPLICAS_CSV`` pair: the run's window means of eta_r, N1, N2
(docs/studies/table3_replicas/analyse.py: steady window from the data, no earlier
than strain 2, averaged whether or not the detection calls it steady, which it
says), the replica mean and replica standard error from ``REPLICAS_CSV``, the
difference over the combined error ``(run - replicas) / sqrt(err_run^2 + se^2)``,
and the run's CPU-s, wall-s, steps and Gauss-Seidel iterations per step from its
``summary.json``. Writes one row per run to ``--out`` (CSV)::

    python docs/studies/table3_fast/against_replicas.py \
        --out docs/studies/table3_fast/time_to_solution.csv \
        runs/table3_dt2e-2_warm docs/studies/table3_replicas/replicas.csv \
        runs/phi45_dt2e-2_warm docs/studies/phi45_replicas/replicas.csv ...

(docs/performance.md, "Time to solution", has the full command with the five runs.)
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
from pathlib import Path

import pandas as pd

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location(
    "table3_replicas_analyse", HERE.parent / "table3_replicas" / "analyse.py")
_ta = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_ta)

OBSERVABLES = ("eta_r", "N1", "N2")


def row(run_dir: Path, replicas_csv: Path) -> dict:
    runs, _ = _ta.analyse([run_dir], all_runs=True)
    r = runs.iloc[0]
    reps = pd.read_csv(replicas_csv).set_index("column")
    summ = json.loads((run_dir / "summary.json").read_text())
    integ = summ["scene"]["integrator"]
    out = {"run": run_dir.name, "seed": summ["scene"]["particles"]["seed"],
           "N": summ["N"], "dt": summ["dt"],
           "warm_start": integ.get("warm_start", False), "status": summ["status"],
           "strain": summ["strain"], "steps": summ["steps"],
           "gs_iterations_per_step": summ["gs_iterations_per_step"],
           "cpu_s": summ["cpu_time_s"], "wall_s": summ["wall_time_s"],
           "steady": bool(r["steady"]), "window_from": r["strain_from"],
           "effective_samples": r["effective_samples"]}
    for c in OBSERVABLES:
        m, e = float(r[c]), float(r[c + "_err"])
        rm, rse = float(reps.loc[c, "mean"]), float(reps.loc[c, "replica_se"])
        out.update({c: m, c + "_err": e, c + "_replicas": rm, c + "_replicas_se": rse,
                    c + "_z": (m - rm) / math.hypot(e, rse)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pairs", nargs="+", type=Path, help="RUN_DIR REPLICAS_CSV ...")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if len(a.pairs) % 2:
        ap.error("give RUN_DIR REPLICAS_CSV pairs")
    rows = [row(a.pairs[k], a.pairs[k + 1]) for k in range(0, len(a.pairs), 2)]
    df = pd.DataFrame(rows)
    df.to_csv(a.out, index=False, float_format="%.6g")
    with pd.option_context("display.width", 250, "display.max_columns", 60):
        print(df.T.to_string(header=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

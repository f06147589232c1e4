"""Rate control: a rate lowered from a thickened state (phi 0.57, docs/friction.md).

At fixed shear rate the critical-load model varies ``gdot* = F_v / F_CL`` through
``F_CL``. Here the final state of a rate-controlled run at a high ``gdot*`` (positions,
Lees-Edwards offset, contact springs and their sliding state, warm start, neighbour
list) is continued at a lower ``gdot*`` (a larger ``F_CL``) for the steps of strain
``STRAIN``: if the flow curve is S-shaped, a thickened state may stay on the upper
branch at a rate where a start from rest gives the lower branch. The samples restart
at zero; the value is the mean of ``eta_r`` over the last half of the continued run's
samples with the standard error of four block means.

    python docs/studies/flow_curves_returnmap/downjump057.py RUNS FROM_RATE TO_RATE [SEED]
    python docs/studies/flow_curves_returnmap/downjump057.py --collect RUNS FROM TO [SEED]

(``--collect``: only write the row from an existing run folder, e.g. of a run stopped
before its end; the strain column is then the strain it reached.)

RUNS holds the run folders of ``run057.sh`` (``phi0.570_g{FROM}_L10.7_s{SEED}``); the
continued run goes to ``RUNS/down_g{FROM}_to_g{TO}_s{SEED}``, and its row is appended
to ``phi057_downjump.csv`` next to this file.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
STRAIN = 0.5


def collect(out, g_from: float, g_to: float, seed: int, cpu_s: float) -> dict:
    """The row of a continued run from its folder ``out`` (appended to the table)."""
    import pandas as pd

    df = pd.read_csv(Path(out) / "observables.csv")
    half = df.iloc[len(df) // 2:]
    blocks = [b.mean() for b in np.array_split(half["eta_r"].to_numpy(), 4)]
    e = 1.0 + float(half["eta_r"].mean())
    err = float(np.std(blocks, ddof=1) / math.sqrt(4))
    zc, zf = float(half["z_contact"].mean()), float(half["z_friction"].mean())
    row = dict(phi=0.57, seed=seed, from_gdot_star=g_from, gdot_star=g_to,
               strain=float(df["strain"].iloc[-1] - df["strain"].iloc[0]
                            + (df["strain"].iloc[1] - df["strain"].iloc[0])),
               one_plus_eta_r=e, one_plus_eta_r_err=err, sigma_star=e * g_to,
               sigma_star_err=err * g_to, frictional=zf / zc if zc else math.nan,
               contact_load_max=float(half["contact_load_max"].max()),
               eta_r_series=" ".join(f"{x:.0f}" for x in df["eta_r"]), cpu_s=cpu_s)
    table = HERE / "phi057_downjump.csv"
    new = not table.exists()
    with open(table, "a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)
    print(row)
    return row


def main(argv) -> int:
    if argv and argv[0] == "--collect":
        import json

        runs, g_from, g_to = Path(argv[1]), float(argv[2]), float(argv[3])
        seed = int(argv[4]) if len(argv) > 4 else 1
        out = runs / f"down_g{g_from:g}_to_g{g_to:g}_s{seed}"
        summ = json.loads((out / "summary.json").read_text())
        collect(out, g_from, g_to, seed, float(summ.get("cpu_time_s", math.nan)))
        return 0
    from lubdyn.batch import scene_key
    from lubdyn.io import load_checkpoint, save_checkpoint
    from lubdyn.runner import run_scene
    from lubdyn.scene import load_scene
    from lubdyn.studies.flow_curve import FlowCase

    runs, g_from, g_to = Path(argv[0]), float(argv[1]), float(argv[2])
    seed = int(argv[3]) if len(argv) > 3 else 1
    prev = runs / FlowCase(0.57, g_from, seed=seed).name
    case = FlowCase(0.57, g_to, seed=seed, strain=STRAIN, dt=1.25e-3)
    sc = case.scene()
    out = runs / f"down_g{g_from:g}_to_g{g_to:g}_s{seed}"
    out.mkdir(parents=True, exist_ok=True)
    arrays, meta = load_checkpoint(prev / "checkpoint.npz")
    arrays = dict(arrays)
    arrays["samples"] = np.zeros((len(meta["sample_columns"]), 0))
    steps = int(round(STRAIN / (sc["flow"]["shear_rate"] * sc["integrator"]["dt"])))
    meta = dict(meta, samples_flushed=0, wall_time_s=0.0, cpu_time_s=0.0, steps_run=0,
                target_step=int(meta["step"]) + steps,
                scene_key=scene_key(load_scene(sc).resolved))
    save_checkpoint(out / "checkpoint.npz", arrays, meta)
    summ = run_scene(sc, out, progress=False, resume=True)
    collect(out, g_from, g_to, seed, float((summ or {}).get("cpu_time_s", math.nan)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

"""Step test: window means of one short strain window from a developed state, per setting.

From a state (``final_state.npz`` of a full run: positions, velocities, angular
velocities; the Table 3 geometry, box 32 a between walls, the paper's pump form,
``benchmarks/time_to_solution.py``'s scene), each setting integrates the same
strain window; the window means of eta_r, N1, N2 (one sample per strain 0.00106,
the strain of one dt 2e-2 step), the Gauss-Seidel iterations per step, the
smallest pair and wall gaps and the CPU-s are written per setting to ``--out``
(CSV). The first setting is the reference (dt 1e-3, cold start, iteration
tolerance 1e-6): the others' relative differences from it are the step error
over the window (the trajectories agree to the step error over so short a
window; over longer ones they part, the dynamics being chaotic)::

    python docs/studies/table3_fast/step_test.py runs/phi45_dt2e-2_warm/final_state.npz \
        --strain 0.03 --out docs/studies/table3_fast/step_test_phi45.csv
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[3]
_spec = importlib.util.spec_from_file_location(
    "time_to_solution", ROOT / "benchmarks" / "time_to_solution.py")
_tts = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_tts)

#: (name, integrator block): the reference first
SETTINGS = (
    ("reference dt 1e-3 tol 1e-6", {"type": "semi_implicit", "dt": 1e-3,
                                     "iteration_tolerance": 1e-6, "iterations": 200,
                                     "warm_start": False}),
    ("default (cold) dt 5e-3", {"type": "semi_implicit", "dt": 5e-3, "warm_start": False}),
    ("warm dt 1e-2", {"type": "semi_implicit", "dt": 1e-2, "warm_start": True}),
    ("warm dt 2e-2", {"type": "semi_implicit", "dt": 2e-2, "warm_start": True}),
)
SAMPLE_STRAIN = 0.052875 * 2e-2


def run(state: Path, integrator: dict, strain: float) -> dict:
    from lubdyn.scene import build_simulation, load_scene

    raw = _tts._scene(integrator, "paper", state)
    gdot = float(raw["flow"]["shear_rate"])
    raw["output"] = {"sample_every": max(1, round(SAMPLE_STRAIN / (gdot * integrator["dt"]))),
                     "plots": False}
    sim = build_simulation(load_scene(raw, base_dir=ROOT / "examples"))
    steps = max(1, round(strain / (gdot * integrator["dt"])))
    t = time.process_time()
    sim.run(steps=steps)
    cpu = time.process_time() - t
    df = sim.samples
    return {"steps": steps, "strain": steps * gdot * integrator["dt"],
            "gs_iterations_per_step": sim.integrator.iterations_done / steps,
            "eta_r": df["eta_r"].mean(), "N1": df["N1"].mean(), "N2": df["N2"].mean(),
            "min_gap": df["min_gap"].min(), "min_wall_gap": df["min_wall_gap"].min(),
            "cpu_s": cpu}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("state", type=Path)
    ap.add_argument("--strain", type=float, default=0.03)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    rows = []
    for name, integ in SETTINGS:
        r = {"setting": name, **run(a.state, integ, a.strain)}
        rows.append(r)
        print(r, flush=True)
    df = pd.DataFrame(rows)
    for c in ("eta_r", "N1", "N2"):
        df[c + "_rel_diff"] = df[c] / df[c].iloc[0] - 1.0
    df.to_csv(a.out, index=False, float_format="%.6g")
    print(df.to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

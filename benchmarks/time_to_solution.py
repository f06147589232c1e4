"""Time to solution of the paper's Table 3 case, with the integrator defaults.

The Table 3 case (``examples/table3_fast.toml``: phi 0.40, N = 3129, box 32 a
between walls, rc 3 a, the paper's pump form) is built with an integrator block
holding only ``type = "semi_implicit"`` and ``dt``, and run from its fresh packing
(or from a given state, ``--state``: a ``final_state.npz`` or checkpoint of a
developed run) for a short strain in interleaved segments, one core, side by side
with the previous default (the same block plus ``warm_start = false``, at its
validated dt 5e-3). Each leg's CPU seconds per unit strain (median over the
segments) is extrapolated to the full strain 10.56. The iterations per step in
the first strains after the fresh packing differ from those of the developed flow
(fewer for the previous default, a few more for the warm-started one), so the
extrapolation is an estimate; the measured full runs are in docs/performance.md.

    python benchmarks/time_to_solution.py benchmarks/results_time_to_solution.json \
        --dt 2e-2 --segments 5 --strain 0.05

The JSON holds every segment (CPU and wall seconds, steps, Gauss-Seidel
iterations), the medians, the ratio of the medians and the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_STRAIN = 10.56


def _scene(integrator: dict, pump: str, state: Path | None = None) -> dict:
    from lubdyn.scene.load import read_toml

    raw = read_toml(ROOT / "examples" / "table3_fast.toml")
    raw["interactions"][0]["pump_form"] = pump
    if state is not None:
        p = raw["particles"]
        for k in ("phi", "min_gap", "seed", "initial_velocity"):
            p.pop(k, None)
        for k in ("positions", "velocities", "omegas"):
            p[k] = str(state.resolve())
    raw["integrator"] = integrator
    raw["run"] = {"strain": TARGET_STRAIN}
    gdot = float(raw["flow"]["shear_rate"])
    # the same strain between samples (0.0053) at every dt
    every = max(1, round(0.0052875 / (gdot * float(integrator["dt"]))))
    raw["output"] = {"sample_every": every, "plots": False}
    return raw


def _leg(name: str, integrator: dict, pump: str, state: Path | None):
    from lubdyn.scene import build_simulation, load_scene

    sim = build_simulation(load_scene(_scene(integrator, pump, state),
                                      base_dir=ROOT / "examples"))
    return {"name": name, "integrator": integrator, "sim": sim, "segments": []}


def _segment(leg: dict, strain: float) -> None:
    sim = leg["sim"]
    gdot = sim.shear_rate
    steps = max(1, round(strain / (gdot * sim.integrator.dt)))
    it0 = sim.integrator.iterations_done
    c0, w0 = time.process_time(), time.perf_counter()
    sim.run(steps=steps)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    leg["segments"].append({
        "steps": steps, "strain": steps * gdot * sim.integrator.dt, "cpu_s": cpu,
        "wall_s": wall, "cpu_ms_per_step": 1e3 * cpu / steps,
        "gs_iterations_per_step": (sim.integrator.iterations_done - it0) / steps,
        "cpu_s_per_strain": cpu / (steps * gdot * sim.integrator.dt),
        "end_strain": sim.strain})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path, help="JSON file to write")
    ap.add_argument("--dt", type=float, default=2e-2, help="dt of the defaults leg")
    ap.add_argument("--previous-dt", type=float, default=5e-3,
                    help="dt of the previous-default leg (0: leave it out)")
    ap.add_argument("--strain", type=float, default=0.05, help="strain per segment")
    ap.add_argument("--segments", type=int, default=5, help="timed segments per leg")
    ap.add_argument("--warmup", type=float, default=0.01, help="untimed strain first")
    ap.add_argument("--pump", default="paper", help="pump form of the lubrication law")
    ap.add_argument("--state", type=Path, default=None,
                    help="start from this state (.npz with positions, velocities, omegas)")
    args = ap.parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

    legs = [_leg("defaults", {"type": "semi_implicit", "dt": args.dt}, args.pump, args.state)]
    if args.previous_dt > 0:
        legs.append(_leg("previous_default", {"type": "semi_implicit", "dt": args.previous_dt,
                                               "warm_start": False}, args.pump,
                         args.state))
    load0 = os.getloadavg()
    for leg in legs:  # compile and leave the packing's first steps
        _segment(leg, args.warmup)
        leg["warmup"] = leg["segments"].pop()
    for _ in range(args.segments):
        for leg in legs:  # interleaved
            _segment(leg, args.strain)
    start = f"from {args.state}" if args.state else "from the fresh packing"
    out = {"case": f"table3 (phi 0.40, N 3129, box 32, walls), {start}",
           "pump_form": args.pump, "target_strain": TARGET_STRAIN,
           "note": "CPU s to strain 10.56 extrapolated from short segments (an estimate; "
                   "the measured full runs are in docs/performance.md)",
           "machine": {"platform": platform.platform(), "python": sys.version.split()[0],
                       "cpus": os.cpu_count(), "loadavg_start": load0,
                       "loadavg_end": os.getloadavg()},
           "legs": []}
    for leg in legs:
        seg = leg["segments"]
        per_strain = statistics.median(s["cpu_s_per_strain"] for s in seg)
        out["legs"].append({
            "name": leg["name"], "integrator": leg["integrator"],
            "described": leg["sim"].integrator.describe(), "warmup": leg["warmup"],
            "segments": seg,
            "cpu_ms_per_step_median": statistics.median(s["cpu_ms_per_step"] for s in seg),
            "gs_iterations_per_step_median":
                statistics.median(s["gs_iterations_per_step"] for s in seg),
            "cpu_s_per_strain_median": per_strain,
            "cpu_s_to_target_extrapolated": per_strain * TARGET_STRAIN})
    if len(legs) == 2:
        a, b = out["legs"]
        out["speedup_cpu_per_strain"] = b["cpu_s_per_strain_median"] / a["cpu_s_per_strain_median"]
        out["pair_ratios"] = [sb["cpu_s_per_strain"] / sa["cpu_s_per_strain"]
                              for sa, sb in zip(a["segments"], b["segments"], strict=True)]
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    for leg in out["legs"]:
        print(f"{leg['name']:>16}: dt {leg['integrator']['dt']:g}, "
              f"{leg['cpu_ms_per_step_median']:.2f} CPU ms/step, "
              f"{leg['gs_iterations_per_step_median']:.1f} iterations/step, "
              f"{leg['cpu_s_per_strain_median']:.1f} CPU s/strain, "
              f"{leg['cpu_s_to_target_extrapolated']:.0f} CPU s to strain 10.56 (extrapolated)")
    if "speedup_cpu_per_strain" in out:
        print(f"speed-up per unit strain: {out['speedup_cpu_per_strain']:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

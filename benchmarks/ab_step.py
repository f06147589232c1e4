"""Interleaved A/B of the bare stepping loop of two checkouts on the paper scene.

Each leg is a fresh subprocess that imports lubdyn from the given checkout's
``src`` (its own numba cache), builds the paper scene of
``benchmarks/run_path.py`` (N = 3129, box 32 a, walls, rc 3 a, the paper's
sampling every 1000 steps), runs ``--warmup`` untimed steps and then
``--segments`` timed segments of ``--steps`` steps; it reports the CPU ms per
step of each segment (``time.process_time``: less sensitive to other jobs on
the cores than wall time) and the median. Legs alternate A, B, A, B, ... for
``--rounds`` rounds and each integrator; the JSON has every figure, the ratios
B/A per round and the load average.

    python benchmarks/ab_step.py --a /work/main --b . --out benchmarks/results_ab_step.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

LEG = r"""
import json, os, sys, time
sys.path.insert(0, {src!r})
import lubdyn
assert lubdyn.__file__.startswith({src!r}), lubdyn.__file__
sys.path.insert(0, {bench!r})
import run_path
from lubdyn.scene import build_simulation, load_scene
sim = build_simulation(load_scene(run_path.scene_dict({name!r}, {pos!r})))
sim.run(steps={warmup})
seg = []
for _ in range({segments}):
    c = time.process_time()
    sim.run(steps={steps})
    seg.append(1e3 * (time.process_time() - c) / {steps})
import hashlib
digest = hashlib.sha256(sim.state.positions.tobytes()).hexdigest()[:16]
print(json.dumps({{"segments": seg, "digest": digest}}))
"""


def leg(src: str, name: str, pos: str, warmup: int, steps: int, segments: int,
        cache: str) -> dict:
    code = LEG.format(src=src, bench=str(HERE), name=name, pos=pos, warmup=warmup,
                      steps=steps, segments=segments)
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    r["median"] = float(np.median(r["segments"]))
    return r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", required=True, help="checkout A (e.g. the main branch)")
    ap.add_argument("--b", required=True, help="checkout B (e.g. this branch)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--segments", type=int, default=3)
    ap.add_argument("--warmup", type=int, default=200)
    ap.add_argument("--integrators", nargs="+",
                    default=["velocity_verlet", "semi_implicit_1pass"])
    ap.add_argument("--cache-dir", default=str(Path(tempfile.gettempdir()) /
                                               "lubdyn-bench-packings"))
    ap.add_argument("--out", default=str(HERE / "results_ab_step.json"))
    args = ap.parse_args(argv)

    from lubdyn.bench import PAPER, packing_file

    pos = str(packing_file(Path(args.cache_dir), [PAPER["size"]] * 3, 3129, "walls"))
    srcs = {k: str((Path(v) / "src").resolve()) for k, v in (("A", args.a), ("B", args.b))}
    caches = {k: os.environ.get("NUMBA_CACHE_DIR", tempfile.gettempdir()) + f"-ab{k}"
              for k in srcs}
    load0 = os.getloadavg()
    res = {name: {"A": [], "B": []} for name in args.integrators}
    for rnd in range(args.rounds):
        for name in args.integrators:
            for k in ("A", "B") if rnd % 2 == 0 else ("B", "A"):
                res[name][k].append(leg(srcs[k], name, pos, args.warmup, args.steps,
                                        args.segments, caches[k]))
            a, b = res[name]["A"][-1]["median"], res[name]["B"][-1]["median"]
            print(f"round {rnd + 1} {name}: A {a:.3f}  B {b:.3f} cpu-ms/step  B/A {b / a:.3f}"
                  f"  load {os.getloadavg()[0]:.1f}", flush=True)
    out = {"what": "CPU ms per step of the bare loop (Simulation.run), paper scene, one "
                   "thread, legs alternating between two checkouts in fresh processes",
           "a": args.a, "b": args.b, "rounds": args.rounds, "steps": args.steps,
           "segments": args.segments, "warmup": args.warmup,
           "loadavg_start": list(load0), "loadavg_end": list(os.getloadavg()), "results": {}}
    for name, d in res.items():
        a = [x["median"] for x in d["A"]]
        b = [x["median"] for x in d["B"]]
        same = all(x["digest"] == y["digest"] for x, y in zip(d["A"], d["B"], strict=True))
        # the fastest segment of each leg: other jobs on the cores only add time, so
        # the minimum is the least disturbed figure
        amin = [min(x["segments"]) for x in d["A"]]
        bmin = [min(x["segments"]) for x in d["B"]]
        out["results"][name] = {
            "A_ms": a, "B_ms": b, "A_median": float(np.median(a)),
            "B_median": float(np.median(b)),
            "ratio_B_over_A_of_medians": float(np.median(b) / np.median(a)),
            "ratio_B_over_A_per_round": [y / x for x, y in zip(a, b, strict=True)],
            "A_segments": [x["segments"] for x in d["A"]],
            "B_segments": [x["segments"] for x in d["B"]],
            "A_min_per_round": amin, "B_min_per_round": bmin,
            "ratio_B_over_A_of_minima": float(min(bmin) / min(amin)),
            "ratio_B_over_A_of_round_minima_per_round": [y / x for x, y in
                                                         zip(amin, bmin, strict=True)],
            "same_final_positions": same}
        r = out["results"][name]
        print(f"{name}: A {r['A_median']:.3f}, B {r['B_median']:.3f} cpu-ms/step, "
              f"B/A {r['ratio_B_over_A_of_medians']:.3f} (of the fastest segments "
              f"{r['ratio_B_over_A_of_minima']:.3f}), same result {same}")
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

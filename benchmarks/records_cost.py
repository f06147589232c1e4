"""What the kernels' typed records cost: compile time of a first step, A/B.

The records (``lubdyn.kernels.records``) change how the kernels are called, not
what they compute; this measures the one place where that could show besides
the stepping loop (``benchmarks/ab_step.py``): numba compiling the kernels of a
first step. Each leg is a fresh subprocess with an *empty* numba cache that
imports lubdyn from the given checkout's ``src``, builds a tiny scene
(``lubdyn.testing.example_scene``, walls, 40 spheres, rotation) and times its
first step (CPU and wall seconds; it compiles every kernel the step calls) and a
second one (compiled), for the integrator blocks of ``ab_step.py``. Legs
alternate A, B / B, A over ``--rounds`` rounds per integrator; the JSON has every
figure and the ratios B/A of the medians. With
``--ab`` the JSON of ``ab_step.py`` is merged in under ``"step"``.

    python benchmarks/records_cost.py --a /work/main --b . --ab ab.json \\
        --out benchmarks/results_records.json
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
sys.path.insert(0, str(HERE))
from run_path import INTEGRATORS  # noqa: E402 (the integrator blocks of ab_step.py)

LEG = r"""
import json, sys, time
sys.path.insert(0, {src!r})
t0 = time.perf_counter(); c0 = time.process_time()
import lubdyn
assert lubdyn.__file__.startswith({src!r}), lubdyn.__file__
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene
sim = build_simulation(load_scene(example_scene("walls", n=40, integrator={integ!r})))
t1 = time.perf_counter(); c1 = time.process_time()
sim.run(steps=1)
t2 = time.perf_counter(); c2 = time.process_time()
sim.run(steps=1)
t3 = time.perf_counter(); c3 = time.process_time()
print(json.dumps({{"build_wall_s": t1 - t0, "first_step_wall_s": t2 - t1,
                  "first_step_cpu_s": c2 - c1, "second_step_wall_s": t3 - t2,
                  "digest": float(abs(sim.state.positions).sum())}}))
"""


def leg(src: str, integ: dict) -> dict:
    with tempfile.TemporaryDirectory(prefix="lubdyn-cold-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS="1")
        out = subprocess.run([sys.executable, "-c", LEG.format(src=src, integ=integ)],
                             env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", required=True, help="checkout A (e.g. the main branch)")
    ap.add_argument("--b", required=True, help="checkout B (e.g. this branch)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--ab", help="JSON of benchmarks/ab_step.py to merge in")
    ap.add_argument("--out", default=str(HERE / "results_records.json"))
    args = ap.parse_args(argv)
    srcs = {k: str((Path(v) / "src").resolve()) for k, v in (("A", args.a), ("B", args.b))}
    load0 = os.getloadavg()
    res = {name: {"A": [], "B": []} for name in INTEGRATORS}
    for rnd in range(args.rounds):
        for name, integ in INTEGRATORS.items():
            for k in ("A", "B") if rnd % 2 == 0 else ("B", "A"):
                res[name][k].append(leg(srcs[k], integ))
            a, b = (res[name][k][-1]["first_step_cpu_s"] for k in ("A", "B"))
            print(f"round {rnd + 1} {name}: first step A {a:.1f}  B {b:.1f} cpu-s  "
                  f"B/A {b / a:.3f}  load {os.getloadavg()[0]:.1f}", flush=True)
    out = {"what": "cost of the kernels' typed records: first-step (cold numba cache) "
                   "compile time of a tiny scene, A/B interleaved in fresh processes",
           "a": args.a, "b": args.b, "rounds": args.rounds,
           "scene": "example_scene('walls', n=40), one thread",
           "loadavg_start": list(load0), "loadavg_end": list(os.getloadavg()),
           "first_step": {}}
    for name, d in res.items():
        r = {"same_result": all(x["digest"] == y["digest"]
                                for x, y in zip(d["A"], d["B"], strict=True))}
        for key in ("first_step_cpu_s", "first_step_wall_s", "build_wall_s",
                    "second_step_wall_s"):
            a = [x[key] for x in d["A"]]
            b = [x[key] for x in d["B"]]
            r[key] = {"A": a, "B": b, "A_median": float(np.median(a)),
                      "B_median": float(np.median(b)),
                      "ratio_B_over_A_of_medians": float(np.median(b) / np.median(a))}
        out["first_step"][name] = r
        f = r["first_step_cpu_s"]
        print(f"{name}: first step A {f['A_median']:.1f}, B {f['B_median']:.1f} cpu-s, "
              f"B/A {f['ratio_B_over_A_of_medians']:.3f}, same result {r['same_result']}")
    if args.ab:
        out["step"] = json.loads(Path(args.ab).read_text())
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""One thread against two for the default step of the Table 3 case (N = 3129).

The scene is ``examples/table3_fast.toml`` (box 32 a between walls, phi 0.40,
the iterated semi-implicit step at dt = 2e-2). At the default slab width the
32 a box is cut into two slabs, so the Gauss-Seidel passes, the warm start and
the geometry run on two threads. After ``--warmup`` steps from the packing, both
thread counts continue from that same state for ``--steps`` steps, interleaved
(1, 2, 1, 2, ...) over ``--repeats`` rounds; every round checks that the two
final states are equal bit for bit.

Recorded per thread count: wall and process CPU time per step [ms] of every
round, their medians, the wall ratio t1/t2 (the speed-up) and the CPU ratio
(t2 CPU / t1 CPU: the extra work of the second thread, spinning included).

A control measures what the machine delivers at that moment: a loop bound by
floating-point throughput (eight independent multiply-add chains, no memory
traffic) on 2 threads against the same work on one. On a machine whose second
core is busy, or whose two (virtual) CPUs are the two hardware threads of one
physical core, the control falls well below 2 and the step's ratio with it,
whatever the code does: read the step's speed-up against the control of the
same round.

    python benchmarks/threads_step.py [OUT.json] [--steps 200] [--repeats 5]
    OMP_WAIT_POLICY=ACTIVE python benchmarks/threads_step.py ...   # spinning workers

lubdyn sets ``OMP_WAIT_POLICY=PASSIVE`` unless it is set (workers sleep between
parallel regions: the safe choice on a busy machine); the JSON records the policy.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numba as nb
import numpy as np

from lubdyn.kernels.schedule import configure_threads
from lubdyn.scene import build_simulation, load_scene

SCENE = Path(__file__).resolve().parents[1] / "examples" / "table3_fast.toml"


@nb.njit(cache=True, inline="always")
def _chain(n, t):
    # eight independent multiply-add chains: bound by floating-point throughput
    # (two threads on the two hardware threads of one core share these units)
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 1.0 + 1e-9 * t
    c = 1.0 - 1e-12
    for _ in range(n):
        a0 = a0 * c + 1e-9
        a1 = a1 * c + 2e-9
        a2 = a2 * c + 3e-9
        a3 = a3 * c + 4e-9
        a4 = a4 * c + 5e-9
        a5 = a5 * c + 6e-9
        a6 = a6 * c + 7e-9
        a7 = a7 * c + 8e-9
    return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7


@nb.njit(parallel=True, cache=True)
def _control_parallel(n):
    out = np.zeros(2)
    for t in nb.prange(2):
        out[t] = _chain(n, t)
    return out


@nb.njit(cache=True)
def _control_serial(n):
    out = np.zeros(2)
    for t in range(2):
        out[t] = _chain(n, t)
    return out


def control_ratio(n: int = 20_000_000) -> float:
    """Serial over two-thread time of a loop bound by floating-point throughput: 2
    on two free cores, near 1 when the two threads share one core's units."""
    _control_parallel(10)
    _control_serial(10)
    t0 = time.perf_counter()
    _control_serial(n)
    t1 = time.perf_counter()
    _control_parallel(n)
    t2 = time.perf_counter()
    return (t1 - t0) / (t2 - t1)


def _state_after(warmup: int):
    scene = load_scene(SCENE)
    sim = build_simulation(scene)
    sim.run(steps=warmup)
    return scene, sim


def _time(scene, start, threads: int, steps: int):
    sim = build_simulation(scene, state=start.copy(), threads=threads)
    sim.run(steps=5)  # compile, warm the impulses, before the timed steps
    w0, c0 = time.perf_counter(), time.process_time()
    sim.run(steps=steps)
    wall = (time.perf_counter() - w0) / steps * 1e3
    cpu = (time.process_time() - c0) / steps * 1e3
    return wall, cpu, sim.state.positions.copy()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="benchmarks/results_threads_step.json")
    ap.add_argument("--warmup", type=int, default=40)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args(argv)
    configure_threads(2)
    scene, sim0 = _state_after(a.warmup)
    start = sim0.state
    slabs = sim0.model.neighbours.n_domains
    rounds = []
    load0 = os.getloadavg()
    for r in range(a.repeats):
        ctl = control_ratio()
        w1, c1, p1 = _time(scene, start, 1, a.steps)
        w2, c2, p2 = _time(scene, start, 2, a.steps)
        same = bool(np.array_equal(p1, p2))
        rounds.append({"wall_ms": [w1, w2], "cpu_ms": [c1, c2], "control": ctl,
                       "identical": same})
        print(f"round {r}: 1 thread {w1:.2f} ms, 2 threads {w2:.2f} ms "
              f"(x{w1 / w2:.2f}; control x{ctl:.2f}); identical {same}", flush=True)
    med = {k: [statistics.median(x[k][i] for x in rounds) for i in (0, 1)]
           for k in ("wall_ms", "cpu_ms")}
    res = {
        "benchmark": "threads_step", "scene": "examples/table3_fast.toml",
        "N": int(start.n), "slabs": int(slabs), "steps": a.steps, "warmup": a.warmup,
        "repeats": a.repeats, "rounds": rounds,
        "median_wall_ms": med["wall_ms"], "median_cpu_ms": med["cpu_ms"],
        "speedup_median": med["wall_ms"][0] / med["wall_ms"][1],
        "speedup_per_round": [x["wall_ms"][0] / x["wall_ms"][1] for x in rounds],
        "control_median": statistics.median(x["control"] for x in rounds),
        "cpu_ratio_median": med["cpu_ms"][1] / med["cpu_ms"][0],
        "all_identical": all(x["identical"] for x in rounds),
        "loadavg_start": load0, "loadavg_end": os.getloadavg(),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "numba": nb.__version__, "threading_layer": nb.threading_layer(),
                    "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY")},
    }
    Path(a.out).write_text(json.dumps(res, indent=1))
    print(f"median: 1 thread {med['wall_ms'][0]:.2f} ms/step, 2 threads "
          f"{med['wall_ms'][1]:.2f} (x{res['speedup_median']:.2f}; control "
          f"x{res['control_median']:.2f}); bit-identical {res['all_identical']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The CI replica scene with the cold and the warm start: every packing of a seed range.

The scene is the one of docs/studies/replica_scene/measure.py (the replica test's:
84 spheres at phi 0.35 in a 10 a Lees-Edwards cube, gdot 0.5, dt 0.01, fixed control,
30 iterations, tolerance 1e-3, strain 40, a sample every 8 steps), with
``warm_start`` named ``false`` (cold) or ``true`` (warm). Per run the samples go to
``L10_phi0.35_s40_e8_<start>_<seed>.csv`` in ``--out`` and one line (seed, start,
steps, Gauss-Seidel iterations per step, CPU-s of the stepping) to ``cost.csv``.
With ``--starts cold warm`` the two starts of a seed run one after the other in the
same process (interleaved: their CPU times compare). One core::

    python docs/studies/warm_start_replicas/measure.py --seeds 0 36 --starts warm --out runs/wsr
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

from lubdyn.scene import build_simulation, load_scene

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location(
    "replica_scene_measure", HERE.parent / "replica_scene" / "measure.py")
_rs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_rs)

BOX, PHI, STRAIN, EVERY = 10.0, 0.35, 40.0, 8


def scene(seed: int, warm: bool) -> dict:
    """The replica test's scene (replica_scene/measure.py) with ``warm_start`` named."""
    s = _rs.scene(seed, BOX, PHI, STRAIN, EVERY)
    s["integrator"] = {**s["integrator"], "warm_start": bool(warm)}
    return s


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", nargs=2, type=int, default=[0, 36], metavar=("FROM", "TO"))
    ap.add_argument("--starts", nargs="+", choices=("cold", "warm"), default=["warm"])
    ap.add_argument("--out", type=Path, default=Path("runs/wsr"))
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    cost = a.out / "cost.csv"
    if not cost.is_file():
        cost.write_text("seed,start,steps,iterations_per_step,cpu_s\n")
    tag = f"L{BOX:g}_phi{PHI:g}_s{STRAIN:g}_e{EVERY}"
    for seed in range(*a.seeds):
        for start in a.starts:
            sim = build_simulation(load_scene(scene(seed, start == "warm")))
            t = time.process_time()
            sim.run(strain=STRAIN)
            cpu = time.process_time() - t
            steps = sim.state.step
            its = sim.integrator.iterations_done / max(steps, 1)
            sim.samples.to_csv(a.out / f"{tag}_{start}_{seed}.csv")
            with cost.open("a") as f:
                f.write(f"{seed},{start},{steps},{its:.4f},{cpu:.3f}\n")
            print(f"{start} {seed} steps {steps} it/step {its:.2f} cpu {cpu:.1f}", flush=True)


if __name__ == "__main__":
    main()

"""What another pair order would buy: the two per-pair kernels of a step, timed on
the paper scene's pair list in three orders, interleaved in one process.

The orders (the same pairs, coefficients and velocities; only the visiting order
changes, so the floating-point sums and every golden hash would change too):

* ``list``: the neighbour finder's order (lexicographic within a slab: runs of
  pairs share particle i, so each pair's update of i waits for the previous one);
* ``streams8``: the list cut into 8 equal parts, visited round robin (pair 0 of
  each part, then pair 1, ...): neighbouring pairs rarely share a particle, and
  memory is still walked in 8 sequential streams;
* ``random``: a random permutation (no locality).

Kernels: the explicit pair forces of Velocity-Verlet
(:func:`lubdyn.kernels.forces.explicit_pair_forces`) and one Gauss-Seidel pass of
the semi-implicit step (:func:`lubdyn.kernels.pair_pass.pass_pairs_rot`). CPU ms
per call, median over ``--rounds`` rounds of ``--calls`` calls each.

    python benchmarks/pair_order.py [--out benchmarks/results_pair_order.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent


def orders(n: int, seed: int = 0) -> dict:
    m = n - n % 8
    streams = np.arange(m).reshape(8, -1).T.ravel()
    return {"list": np.arange(n),
            "streams8": np.concatenate([streams, np.arange(m, n)]),
            "random": np.random.default_rng(seed).permutation(n)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--out", default=str(HERE / "results_pair_order.json"))
    ap.add_argument("--cache-dir", default=str(Path(tempfile.gettempdir()) /
                                               "lubdyn-bench-packings"))
    args = ap.parse_args(argv)

    sys.path.insert(0, str(HERE))
    import run_path

    from lubdyn.bench import PAPER, packing_file
    from lubdyn.kernels.forces import explicit_pair_forces
    from lubdyn.kernels.pair_pass import pass_pairs_rot
    from lubdyn.scene import build_simulation, load_scene

    pos = str(packing_file(Path(args.cache_dir), [PAPER["size"]] * 3, 3129, "walls"))
    sim = build_simulation(load_scene(run_path.scene_dict("velocity_verlet", pos)))
    sim.run(steps=20)
    m, st, g = sim.model, sim.state, sim.model.geometry
    n = g.n
    base = {"i": g.i, "j": g.j, "e": g.e, "r": g.r, "ai": g.ai, "aj": g.aj, "shift": g.shift,
            "s": g.s, "sq": m.res.squeeze, "sh": m.res.shear, "pu": m.res.pump,
            "tw": m.res.twist, "f": m.forces.force, "k": m.forces.stiffness}

    def timed(fn) -> float:
        c = time.process_time()
        for _ in range(args.calls):
            fn()
        return 1e3 * (time.process_time() - c) / args.calls

    legs = {}
    for name, o in orders(n).items():
        a = {k: np.ascontiguousarray(v[o]) for k, v in base.items()}
        force, torque, pf = np.zeros((st.n, 3)), np.zeros((st.n, 3)), np.zeros((1, 3))
        vel, omg = st.velocities.copy(), st.omegas.copy()
        pairs = (a["i"], a["j"], a["e"], a["r"], a["ai"], a["aj"], a["shift"], a["s"])
        coef = (a["sq"], a["sh"], a["pu"], a["tw"], a["f"], a["k"])
        bodies = (vel, omg, st.inv_m, st.inv_i)
        imp, store = np.zeros((1, 3)), np.zeros((1, 9))

        def forces(pairs=pairs, coef=coef, force=force, torque=torque, pf=pf):
            explicit_pair_forces(n, pairs, coef, (st.velocities, st.omegas, st.inv_m, st.inv_i),
                                 True, False, (force, torque, pf))

        def one_pass(pairs=pairs, coef=coef, bodies=bodies, imp=imp, store=store):
            pass_pairs_rot(n, pairs, coef, bodies, (1e-4, 1e-4, 0.0, 0.0, False), imp, store)

        legs[name] = (forces, one_pass)
    load0 = os.getloadavg()
    res = {name: {"forces": [], "pass": []} for name in legs}
    for rnd in range(args.rounds):
        for name, (forces, one_pass) in legs.items():
            res[name]["forces"].append(timed(forces))
            res[name]["pass"].append(timed(one_pass))
        print(f"round {rnd + 1}: " + " | ".join(
            f"{k}: forces {v['forces'][-1]:.3f} pass {v['pass'][-1]:.3f}"
            for k, v in res.items()), flush=True)
    out = {"what": "CPU ms per call of the explicit pair forces and of one Gauss-Seidel pass "
                   "on the paper scene's active pairs in three visiting orders, one process, "
                   "interleaved", "n_pairs": int(n), "N": int(st.n), "rounds": args.rounds,
           "calls": args.calls, "loadavg_start": list(load0),
           "loadavg_end": list(os.getloadavg()), "results": {}}
    for name, v in res.items():
        out["results"][name] = {k: {"median": float(np.median(x)), "values": x}
                                for k, x in v.items()}
    for kern in ("forces", "pass"):
        ref = out["results"]["list"][kern]["median"]
        for name in res:
            out["results"][name][kern]["relative_to_list"] = (
                out["results"][name][kern]["median"] / ref)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    for name, v in out["results"].items():
        print(f"{name}: forces {v['forces']['median']:.3f} ms "
              f"({v['forces']['relative_to_list']:.2f}x), pass {v['pass']['median']:.3f} ms "
              f"({v['pass']['relative_to_list']:.2f}x)")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

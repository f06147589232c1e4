"""Per-lever kernel timings, old against new, interleaved in one process.

The step-level A/B (``benchmarks/ab_step.py``) compares two checkouts in fresh
processes; on this shared machine one process can run 10-20 % slower than
another on the same work, so it cannot resolve a change of a few per cent of a
step. This script times the kernels themselves: it builds the paper scene (as
``benchmarks/run_path.py``), runs ``--warmup`` Velocity-Verlet steps, and on that
step's pair arrays calls each kernel of checkout A (its source read from A's
files and compiled here) and of this checkout in turn, ``--reps`` calls per
sample, ``--rounds`` rounds, the legs alternating within every round. It
records the CPU ms per call of every sample and the per-round ratios B/A.

Levers (``B`` is this checkout unless said otherwise):

* ``dlvo``: the DLVO kernel (one exponential and one reciprocal per pair);
* ``dlvo_stiffness``: this checkout's DLVO kernel against itself without the
  stiffness line (what skipping the stiffness for Velocity-Verlet would save);
* ``explicit_forces``, ``pass``, ``geometry``: the loops compiled per case of
  their flags;
* ``pass_reciprocals``: this checkout's pass against itself with the normal and
  twist updates multiplied by reciprocals computed off the velocity chain (lost);
* ``bm_one_division``: the Ball-Melrose kernel against a variant with one
  division per pair for ``a_e`` and ``1/a_e`` (lost);
* ``geometry_split``, ``geometry_split_alloc``: this checkout's active-pair
  kernel against the same in three loops (gathers, a vectorised distance loop,
  compaction) with the caller's scratch arrays, or allocating them per call
  (``benchmarks/vector_levers.py``; lost);
* ``forces_split``: this checkout's explicit pair forces against
  ``vector_levers.split_pair_forces`` (gathers, a branch-free per-pair loop,
  scatter-add; lost).

Where both legs write an output (``geometry*``, ``forces_split``) the script
checks, before timing, that they write the same bits (``same_output``).

    python benchmarks/kernel_levers.py --a /work/main --out benchmarks/results_levers_kernels.json
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import ast  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def load_functions(path: Path, names, subs=(), extra=None) -> dict:
    """Compile the top-level functions ``names`` of the file ``path`` (with their
    decorators, ``cache=True`` dropped) after the text substitutions ``subs``
    (``(old, new)`` pairs, each of which must match); returns the namespace."""
    text = Path(path).read_text()
    tree = ast.parse(text)
    parts = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in names:
            start = min(d.lineno for d in node.decorator_list) if node.decorator_list \
                else node.lineno
            parts.append("\n".join(text.splitlines()[start - 1:node.end_lineno]))
    missing = set(names) - {p.split("def ", 1)[1].split("(", 1)[0] for p in parts}
    if missing:
        raise ValueError(f"{path}: no function {sorted(missing)}")
    src = "\n\n\n".join(parts).replace("cache=True, ", "").replace("(cache=True)", "()")
    for old, new in subs:
        if old not in src:
            raise ValueError(f"{path}: substitution target not found: {old!r}")
        src = src.replace(old, new)
    ns = {"nb": nb, "np": np, **(extra or {})}
    exec(compile(src, str(path), "exec"), ns)  # noqa: S102 - our own checkouts' source
    return ns


@nb.njit(nogil=True)
def bm_one_division(s, ai, aj, n, eta, reach, r_delta, sq, sh, pu, tw, pump_scale=1.0):
    """Ball-Melrose with ``a_e`` and ``1/a_e`` from one division per pair (lost)."""
    pi_eta = np.pi * eta
    for k in range(n):
        a_i = ai[k]
        a_j = aj[k]
        asum = a_i + a_j
        p2 = 2.0 * a_i * a_j
        sk = s[k]
        if sk + asum >= 0.5 * reach * asum or sk * asum > p2:
            continue
        d = 1.0 / (p2 * asum)
        ae = p2 * p2 * d
        x = sk * (asum * asum * d)
        if x < r_delta:
            x = r_delta
        lg = -np.log(x)
        sq[k] += 3.0 * pi_eta * ae * (0.5 / x + 0.45 * lg + (3.0 / 56.0) * x * lg)
        sh[k] += pi_eta * ae * lg
        a3 = ae * ae * ae
        pu[k] += pump_scale * pi_eta * a3 * (0.15 * lg + 0.126 * x * lg)
        tw[k] += pi_eta * a3 * x * lg


def scene_arrays(warmup: int):
    """The paper scene after ``warmup`` Velocity-Verlet steps, and its arrays."""
    import run_path

    from lubdyn.bench import PAPER, packing_file
    from lubdyn.geometry import box_record
    from lubdyn.scene import build_simulation, load_scene

    pos = str(packing_file(Path(tempfile.gettempdir()) / "lubdyn-bench-packings",
                           [PAPER["size"]] * 3, 3129, "walls"))
    sim = build_simulation(load_scene(run_path.scene_dict("velocity_verlet", pos)))
    sim.run(steps=warmup)
    m, st = sim.model, sim.state
    g = m.geometry
    n = g.n
    return {"sim": sim, "n": n, "pairs": g.record(),
            "coef": tuple(np.array(c) for c in m.pair_coefficients()),
            "cand": (m.neighbours.pairs_i, m.neighbours.pairs_j), "n_cand": m.neighbours.n_pairs,
            "box": box_record(st, 0.0), "work": tuple(np.array(a) for a in g._work()),
            "v0": st.velocities.copy(), "w0": st.omegas.copy(), "state": st}


def cases(a_root: Path, d) -> dict:
    """lever -> (A callable, B callable)."""
    import vector_levers as vec

    import lubdyn.interactions.lubrication as lub
    import lubdyn.interactions.repulsion as rep
    from lubdyn.kernels import forces, geometry, pair_pass

    a_src = Path(a_root) / "src" / "lubdyn"
    here = Path(rep.__file__).resolve().parents[1]
    a_rep = load_functions(a_src / "interactions" / "repulsion.py", ["dlvo_kernel"])
    b_rep_nok = load_functions(here / "interactions" / "repulsion.py", ["dlvo_kernel"],
                               subs=[("        stiffness[k] += fk * t_ae * (1.0 + rem)",
                                      "        pass")],
                               extra={"TAU_H_CUT": rep.TAU_H_CUT})
    a_frc = load_functions(a_src / "kernels" / "forces.py", ["explicit_pair_forces"])
    a_pass = load_functions(a_src / "kernels" / "pair_pass.py", ["pass_pairs_rot"])
    b_pass_rec = load_functions(
        here / "kernels" / "pair_pass.py", ["pass_pairs_rot", "_pass_rot"],
        subs=[("vnp = (vn + h * cm * fk) / (1.0 + h * cm * kn)", "vnp = (vn + h * cm * fk) * rn"),
              ("        fk = f[k]\n", "        fk = f[k]\n        rn = 1.0 / (1.0 + h * cm * kn)\n"
               "        rt = 1.0 / (1.0 + h * tw[k] * c0)\n"),
              ("dnp = dn / (1.0 + h * tw[k] * c0)", "dnp = dn * rt")])
    a_geo = load_functions(a_src / "kernels" / "geometry.py",
                           ["minimum_image", "_active_pairs", "_active_loop",
                            "active_pairs_kernel"])

    n, pairs, coef = d["n"], d["pairs"], d["coef"]
    s, ai, aj = (np.array(pairs[q][:n]) for q in (7, 4, 5))
    st = d["state"]
    f, k = np.zeros(n), np.zeros(n)
    res = [np.zeros(n) for _ in range(4)]

    def dlvo(kern):
        return lambda: kern(s, ai, aj, n, 8.4318e-3, 1000.0, 3.0, f, k)

    def bm(kern):
        return lambda: kern(s, ai, aj, n, 8.46, 3.0, 1e-3, *res, 4.0)

    bodies = (d["v0"].copy(), d["w0"].copy(), st.inv_m, st.inv_i)
    fout = (np.zeros((st.n, 3)), np.zeros((st.n, 3)), np.zeros((1, 3)))

    def explicit(kern):
        return lambda: kern(n, pairs, coef, bodies, True, False, fout)

    pbod = (d["v0"].copy(), d["w0"].copy(), st.inv_m, st.inv_i)
    imp, store = np.zeros((1, 3)), np.zeros((1, 9))
    prm = (1e-4, 1e-4, 5000.0, 0.0, False)  # one pass, dt 1e-4, the gap limiter on

    def one_pass(kern):
        def run():
            pbod[0][:] = d["v0"]
            pbod[1][:] = d["w0"]
            kern(n, pairs, coef, pbod, prm, imp, store)
        return run

    def geo(kern):
        out = tuple(np.zeros_like(a) for a in d["work"])  # each leg its own output
        run = lambda: kern(d["n_cand"], d["cand"], st.positions, st.radii, d["box"], 3.0, 1.0,  # noqa: E731
                           out)
        run.result = lambda: tuple(a[:run()] for a in out)
        return run

    scr = vec.geometry_scratch(d["n_cand"])

    def geo_split():
        out = tuple(np.zeros_like(a) for a in d["work"])
        run = lambda: vec.split_active_pairs(d["n_cand"], d["cand"], st.positions, st.radii,  # noqa: E731
                                             d["box"], 3.0, 1.0, out, scr)
        run.result = lambda: tuple(a[:run()] for a in out)
        return run

    def forces_out(kern):
        fo = (np.zeros((st.n, 3)), np.zeros((st.n, 3)), np.zeros((1, 3)))

        def run():
            kern(n, pairs, coef, bodies, True, False, fo)

        def result():
            fo[0][:] = 0.0
            fo[1][:] = 0.0
            run()
            return fo[:2]
        run.result = result
        return run

    return {
        "dlvo": (dlvo(a_rep["dlvo_kernel"]), dlvo(rep.dlvo_kernel)),
        "dlvo_stiffness": (dlvo(rep.dlvo_kernel), dlvo(b_rep_nok["dlvo_kernel"])),
        "explicit_forces": (explicit(a_frc["explicit_pair_forces"]),
                            explicit(forces.explicit_pair_forces)),
        "pass": (one_pass(a_pass["pass_pairs_rot"]), one_pass(pair_pass.pass_pairs_rot)),
        "pass_reciprocals": (one_pass(pair_pass.pass_pairs_rot),
                             one_pass(b_pass_rec["pass_pairs_rot"])),
        "geometry": (geo(a_geo["active_pairs_kernel"]), geo(geometry.active_pairs_kernel)),
        "geometry_split": (geo(geometry.active_pairs_kernel), geo_split()),
        "geometry_split_alloc": (geo(geometry.active_pairs_kernel),
                                 geo(vec.split_active_pairs_alloc)),
        "forces_split": (forces_out(forces.explicit_pair_forces),
                         forces_out(vec.split_pair_forces)),
        "bm_one_division": (bm(lub.ball_melrose_kernel), bm(bm_one_division)),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", required=True, help="checkout A (e.g. the main branch)")
    ap.add_argument("--rounds", type=int, default=25)
    ap.add_argument("--reps", type=int, default=40)
    ap.add_argument("--warmup", type=int, default=300)
    ap.add_argument("--only", nargs="*", help="levers to time (default: all)")
    ap.add_argument("--out", default=str(HERE / "results_levers_kernels.json"))
    args = ap.parse_args(argv)
    d = scene_arrays(args.warmup)
    legs = cases(Path(args.a), d)
    if args.only:
        legs = {k: v for k, v in legs.items() if k in args.only}
    same = {}
    for name, (fa, fb) in legs.items():  # compile (and check the outputs where known)
        fa()
        fb()
        if hasattr(fa, "result"):
            ra, rb = fa.result(), fb.result()
            same[name] = all(np.array_equal(x, y) for x, y in zip(ra, rb, strict=True))
            print(f"{name}: same output bit for bit: {same[name]}", flush=True)
    load0 = os.getloadavg()
    times = {name: {"A": [], "B": []} for name in legs}
    for rnd in range(args.rounds):
        for name, (fa, fb) in legs.items():
            for key, fn in (("A", fa), ("B", fb)) if rnd % 2 == 0 else (("B", fb), ("A", fa)):
                c = time.process_time()
                for _ in range(args.reps):
                    fn()
                times[name][key].append(1e3 * (time.process_time() - c) / args.reps)
    out = {"what": "CPU ms per kernel call on the paper scene's pair arrays (N = 3129, "
                   f"{d['n']} active pairs, {d['n_cand']} candidates), old (A) against new "
                   "(B) kernels interleaved in one process",
           "a": args.a, "rounds": args.rounds, "reps": args.reps,
           "loadavg_start": list(load0), "loadavg_end": list(os.getloadavg()), "levers": {}}
    for name, t in times.items():
        a, b = np.array(t["A"]), np.array(t["B"])
        r = b / a
        out["levers"][name] = {
            "A_ms": a.tolist(), "B_ms": b.tolist(), "A_median": float(np.median(a)),
            "B_median": float(np.median(b)), "A_min": float(a.min()), "B_min": float(b.min()),
            "ratio_B_over_A_per_round": r.tolist(),
            "ratio_median": float(np.median(r)),
            "ratio_quartiles": [float(np.quantile(r, 0.25)), float(np.quantile(r, 0.75))]}
        if name in same:
            out["levers"][name]["same_output"] = same[name]
        x = out["levers"][name]
        print(f"{name:18s} A {x['A_median']:.4f}  B {x['B_median']:.4f} ms  B/A median "
              f"{x['ratio_median']:.3f} (quartiles {x['ratio_quartiles'][0]:.3f}-"
              f"{x['ratio_quartiles'][1]:.3f})")
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

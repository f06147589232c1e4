"""Interleaved A/B of the iterated semi-implicit step: plain over-relaxed Gauss-Seidel
against Anderson-accelerated (and momentum-weighted) passes, in one process.

Cases: the frictional Lees-Edwards boxes of the slow stability test
(``friction_phi0.52_L8`` at dt 5e-3, ``friction_phi0.56_L8`` at dt 2e-3, as the
stability rung builds them: cold start, the frictional cap of 120 iterations; the
phi 0.52 box at box 12 as ``f052L12``; ``c052mu0``/``c056mu0`` the same boxes with
``mu = 0``, cap 30) and the developed Table 3 state at dt 2e-2 (``examples/table3_fast.toml`` from
``--state``, warm start, cap 30). Each case runs ``--warmup`` plain steps; from that
state every variant runs ``--steps`` steps, variants interleaved for ``--rounds``
rounds (each leg from a copy of the same state), and reports the CPU ms per step
(``time.process_time``), the Gauss-Seidel passes per step (every pass of every
stick-slip round), the smallest pair gap the health check saw, and the medians over
the rounds. Then, at ``--probes`` states along one plain leg, each variant takes one
step, and so does the plain iteration at a tight tolerance (``1e-9``, no cap to
speak of): the largest velocity error against that reference, in units of
``gdot a``.

    python benchmarks/anderson_ab.py --out benchmarks/results_anderson.json \\
        --state /work/runs/table3_seed0/final_state.npz

``--jammed RUN_DIR ...`` instead continues runs from their ``checkpoint.npz`` (the
contact springs and warm-start impulses restored) for ``--steps`` steps per
variant, each leg from the same restored state (stopping at an instability), and
reports per stick-slip round: the Gauss-Seidel passes, the rounds that ended at
the cap (``iterations``, doubled by the gap-aware extension), the extensions,
uncertified projections, Anderson restarts and mixed iterates; and, for the first
step, the largest velocity change of every pass over ``tolerance * gdot a`` and how
many passes ran after the change test had passed (the limiter still acting).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def frictional_sim(name: str, dt: float, quick: bool = True, mu: float | None = None):
    from lubdyn.scene import build_simulation, load_scene
    from lubdyn.studies import stability as S
    from lubdyn.studies.stability_rungs import initial_state, rung_scene

    case = S.case_by_name(name, quick=quick)
    d = rung_scene(case, "si_iterated", dt)
    if mu is not None:  # the same contact law with another friction coefficient
        for law in d["interactions"]:
            if law["type"] == "contact":
                law["mu"] = mu
    sim = build_simulation(load_scene(d), state=initial_state(case).copy())
    return sim


def table3_sim(state: Path, dt: float):
    from lubdyn.scene import build_simulation, load_scene
    from lubdyn.scene.load import read_toml

    raw = read_toml(ROOT / "examples" / "table3_fast.toml")
    p = raw["particles"]
    for k in ("phi", "min_gap", "seed", "initial_velocity"):
        p.pop(k, None)
    for k in ("positions", "velocities", "omegas"):
        p[k] = str(state.resolve())
    raw["integrator"] = {"type": "semi_implicit", "dt": dt}
    raw["run"] = {"steps": 10**6}
    raw["output"] = {"sample_every": 10**6, "plots": False}
    return build_simulation(load_scene(raw, base_dir=ROOT / "examples"))


def set_variant(sim, variant: dict) -> None:
    from lubdyn.integrators.anderson import Anderson

    si = sim.integrator
    kind = variant["kind"]
    si._anderson = Anderson(variant["memory"]) if kind == "anderson" else None
    si.acceleration = "anderson" if kind == "anderson" else "none"
    if "tolerance" in variant:
        si.iteration_tolerance = variant["tolerance"]
    if "iterations" in variant:
        si.iterations = variant["iterations"]


class Gaps:
    def __init__(self):
        self.pair = math.inf

    def __call__(self, sim):
        (g, _), _ = sim.model.min_gaps()
        self.pair = min(self.pair, g)


def leg(sim0, variant: dict, steps: int) -> dict:
    from lubdyn.errors import LubdynError

    sim = copy.deepcopy(sim0)
    set_variant(sim, variant)
    si = sim.integrator
    gaps = Gaps()
    it0, s0 = si.iterations_done, sim.steps_run
    c0 = time.process_time()
    failure = ""
    try:
        sim.run(steps=steps, callbacks=[gaps])
    except LubdynError as exc:  # an instability: report it
        failure = str(exc)[:200]
    cpu = time.process_time() - c0
    n = max(sim.steps_run - s0, 1)
    acc = si._anderson
    return {"cpu_ms_per_step": 1e3 * cpu / n, "passes_per_step": (si.iterations_done - it0) / n,
            "min_gap": gaps.pair, "steps": sim.steps_run - s0, "failure": failure,
            "restarts": 0 if acc is None else acc.restarts,
            "mixed": 0 if acc is None else acc.mixed}


def step_error(sim0, variants: dict, vscale: float) -> dict:
    ref = copy.deepcopy(sim0)
    set_variant(ref, {"kind": "plain", "tolerance": 1e-9, "iterations": 200000})
    ref.run(steps=1)
    out = {}
    for name, var in variants.items():
        s = copy.deepcopy(sim0)
        set_variant(s, var)
        p0 = s.integrator.iterations_done
        s.run(steps=1)
        err = float(np.max(np.abs(s.state.velocities - ref.state.velocities))) / vscale
        out[name] = {"error": err, "passes": s.integrator.iterations_done - p0}
    return out


def run_case(label: str, sim, variants: dict, warmup: int, steps: int, rounds: int,
             probes: int) -> dict:
    print(f"[{label}] warm-up {warmup} steps", flush=True)
    sim.run(steps=warmup)
    vscale = abs(sim.shear_rate) * float(sim.state.radii.mean())
    legs: dict = {k: [] for k in variants}
    for var in variants.values():  # compile and warm every code path, untimed
        leg(sim, var, 3)
    for r in range(rounds):
        for name, var in (variants.items() if r % 2 == 0 else reversed(variants.items())):
            res = leg(sim, var, steps)
            legs[name].append(res)
            print(f"[{label}] round {r} {name}: {res}", flush=True)
    errors = []
    if probes:
        s = copy.deepcopy(sim)
        every = max(1, steps // probes)
        for _ in range(probes):
            errors.append(step_error(s, variants, vscale))
            print(f"[{label}] probe: {errors[-1]}", flush=True)
            s.run(steps=every)
    summary = {}
    for name, rs in legs.items():
        summary[name] = {
            "cpu_ms_per_step": float(np.median([x["cpu_ms_per_step"] for x in rs])),
            "passes_per_step": float(np.median([x["passes_per_step"] for x in rs])),
            "min_gap": float(min(x["min_gap"] for x in rs)),
            "failures": sum(bool(x["failure"]) for x in rs),
            "max_step_error": (float(max(e[name]["error"] for e in errors)) if errors
                               else None),
            "median_step_error": (float(np.median([e[name]["error"] for e in errors]))
                                  if errors else None),
            "median_probe_passes": (float(np.median([e[name]["passes"] for e in errors]))
                                    if errors else None)}
    return {"N": int(sim.state.n), "dt": float(sim.integrator.dt), "warmup": warmup,
            "steps": steps, "rounds": rounds, "legs": legs, "probes": errors,
            "summary": summary}


class RoundLog:
    """Counters of every velocity solve (one per stick-slip round) and, when
    ``trace`` is set, the change of every pass over the tolerance."""

    def __init__(self):
        import lubdyn.integrators.semi_implicit as si_mod
        import lubdyn.integrators.velocity_solve as vs

        self.rounds, self.changes, self.trace = [], [], False
        orig, conv = vs.solve_passes, vs.converged

        def solve(si, *a, **k):
            acc = si._anderson
            c0 = (si.iterations_done, si.gap_extensions, si.uncertified,
                  acc.restarts if acc else 0, acc.mixed if acc else 0)
            self.changes.append([])
            out = orig(si, *a, **k)
            c1 = (si.iterations_done, si.gap_extensions, si.uncertified,
                  acc.restarts if acc else 0, acc.mixed if acc else 0)
            keys = ("passes", "extended", "uncertified", "restarts", "mixed")
            self.rounds.append({k: b - a_ for k, a_, b in zip(keys, c0, c1, strict=True)})
            r = self.rounds[-1]
            r["cap"] = r["passes"] >= si.iterations * (2 if r["extended"] else 1)
            return out

        def converged(si, v, v_prev, w, w_prev, nt=1):
            if self.trace and si._iter_vscale > 0:
                r = vs.largest_change(nt, v, v_prev) / si._iter_vscale
                if w is not None:
                    r = max(r, vs.largest_change(nt, w, w_prev) / si._iter_wscale)
                self.changes[-1].append(r / si.iteration_tolerance)
            return conv(si, v, v_prev, w, w_prev, nt)

        self._undo = (si_mod, vs, orig, conv)
        si_mod.solve_passes = vs.solve_passes = solve
        vs.converged = converged

    def close(self) -> None:
        """Put the solver's functions back."""
        si_mod, vs, orig, conv = self._undo
        si_mod.solve_passes = vs.solve_passes = orig
        vs.converged = conv


def restored(run: Path):
    from lubdyn.io import load_checkpoint, restore_simulation, state_from_arrays
    from lubdyn.scene import build_simulation, load_scene
    from lubdyn.scene.load import read_toml

    arrays, meta = load_checkpoint(run / "checkpoint.npz")
    sim = build_simulation(load_scene(read_toml(run / "scene.toml"), base_dir=run),
                           state=state_from_arrays(arrays))
    restore_simulation(sim, arrays, meta)
    return sim


def jammed_case(label: str, sim0, variants: dict, steps: int, log: RoundLog) -> dict:
    """Each variant ``steps`` steps from a copy of ``sim0``, counted per round."""
    from lubdyn.errors import LubdynError

    out = {"step": int(sim0.state.step), "N": int(sim0.state.n), "variants": {}}
    for name, var in variants.items():
        sim = copy.deepcopy(sim0)
        set_variant(sim, var)
        per_step, failure, traces, failed_rounds = [], "", [], []
        c0 = time.process_time()
        for k in range(steps):
            log.rounds, log.changes, log.trace = [], [], k == 0
            try:
                sim.run(steps=1)
            except LubdynError as exc:
                failure = f"step {k}: {str(exc)[:120]}"
                failed_rounds = [r["passes"] for r in log.rounds]
                break
            per_step.append(log.rounds)
            if k == 0:
                traces = [[float(c) for c in ch] for ch in log.changes]
        cpu = time.process_time() - c0
        rounds = [r for x in per_step for r in x]
        n = max(len(per_step), 1)
        passed = [next((i for i, c in enumerate(ch) if c < 1.0), None) for ch in traces]
        out["variants"][name] = {
            "steps_held": len(per_step), "failure": failure,
            "failed_step_round_passes": failed_rounds,
            "cpu_ms_per_step": 1e3 * cpu / max(len(per_step) + bool(failure), 1),
            "rounds_per_step": len(rounds) / n,
            "passes_per_step": sum(r["passes"] for r in rounds) / n,
            "rounds_at_cap": sum(r["cap"] for r in rounds), "rounds": len(rounds),
            **{k: sum(r[k] for r in rounds) for k in ("extended", "uncertified",
                                                       "restarts", "mixed")},
            "first_step": {"final_change_over_tol": [ch[-1] for ch in traces],
                           "first_pass_passing": passed,
                           "passes_after_passing": [len(ch) - p if p is not None else 0
                                                    for ch, p in zip(traces, passed,
                                                                     strict=True)],
                           "passes": [len(ch) for ch in traces]}}
        print(f"[{label}] {name}: {json.dumps(out['variants'][name])}", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results_anderson.json"))
    ap.add_argument("--state", type=Path, default=None, help="developed Table 3 state")
    ap.add_argument("--cases", nargs="+", default=["f052", "f056", "f052L12", "t3"])
    ap.add_argument("--memory", nargs="+", type=int, default=[3, 5])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=400)
    ap.add_argument("--probes", type=int, default=4)
    ap.add_argument("--jammed", nargs="+", type=Path, default=None,
                    help="run folders to continue from their checkpoint.npz")
    args = ap.parse_args(argv)

    variants = {"plain": {"kind": "plain"}}
    for m in args.memory:
        variants[f"anderson_m{m}"] = {"kind": "anderson", "memory": m}
    result = {"variants": variants, "load_before": os.getloadavg(), "cases": {}}
    if args.jammed:
        log = RoundLog()
        for run in args.jammed:
            result["cases"][run.name] = jammed_case(run.name, restored(run), variants,
                                                    args.steps, log)
            Path(args.out).write_text(json.dumps(result, indent=1))
        log.close()
        result["load_after"] = os.getloadavg()
        Path(args.out).write_text(json.dumps(result, indent=1))
        return 0
    for c in args.cases:
        if c == "f052":
            sim = frictional_sim("friction_phi0.52_L8", 5e-3)
        elif c == "f056":
            sim = frictional_sim("friction_phi0.56_L8", 2e-3)
        elif c == "c052mu0":  # the phi 0.52 box's contacts without friction
            sim = frictional_sim("friction_phi0.52_L8", 5e-3, mu=0.0)
        elif c == "c056mu0":
            sim = frictional_sim("friction_phi0.56_L8", 2e-3, mu=0.0)
        elif c == "f052L12":
            sim = frictional_sim("friction_phi0.52_L12", 5e-3, quick=False)
        elif c == "t3":
            if args.state is None:
                continue
            sim = table3_sim(args.state, 2e-2)
        else:
            raise SystemExit(f"unknown case {c!r}")
        wu = args.warmup if c != "t3" else min(args.warmup, 20)
        result["cases"][c] = run_case(c, sim, variants, wu, args.steps, args.rounds,
                                      args.probes)
        Path(args.out).write_text(json.dumps(result, indent=1))
    result["load_after"] = os.getloadavg()
    Path(args.out).write_text(json.dumps(result, indent=1))
    for c, r in result["cases"].items():
        for name, s in r["summary"].items():
            print(c, name, s)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

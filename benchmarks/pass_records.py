"""Per-step cost of the typed kernel records.

The semi-implicit step with its passes called as built (three records per pass,
``lubdyn.integrators.passes.one_pass``) against the same step calling the old
positional signatures (26 arrays one by one: the ``sweep_*`` wrappers of
``lubdyn.integrators.pair_algebra``; the compiled pass is the same). Default
integrator, walls scene, phi 0.40, one thread; the two are interleaved over 5
rounds from the same state, each timed in process CPU time (robust to the load of
a shared machine); the trajectories are checked to be equal.

    python benchmarks/pass_records.py [OUT.json]
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import lubdyn.integrators.semi_implicit as semi_implicit
from lubdyn.integrators import passes
from lubdyn.integrators.pair_algebra import sweep_pairs_rot, sweep_pairs_trans, sweep_walls
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene


def positional_pass(model, state, gn, wn, coff, v, w, h, lookahead, accumulate, imp, wimp,
                    lim, relax, store, wstore):
    """``one_pass`` (serial) through the old 26-argument calls."""
    g = model.geometry
    res, frc = model.res, model.forces
    inv_m = state.inv_m
    if gn and w is not None:
        sweep_pairs_rot(gn, g.i, g.j, g.e, g.r, g.ai, g.aj, g.shift, res.squeeze, res.shear,
                        res.pump, res.twist, frc.force, frc.stiffness, lookahead, h, v, w,
                        inv_m, state.inv_i, accumulate, imp, g.s, lim, relax, store)
    elif gn:
        sweep_pairs_trans(gn, g.i, g.j, g.e, g.shift, res.squeeze, res.shear, frc.force,
                          frc.stiffness, lookahead, h, v, inv_m, accumulate, imp, g.s, lim,
                          relax, store)
    if wn:
        wl = model.walls
        sweep_walls(wn, wl.p, wl.wall, wl.nz, model.wres.normal, model.wres.tangential,
                    model.wforces.force, model.wforces.stiffness, lookahead, h, v, inv_m,
                    model.vwall, accumulate, wimp, wl.h, lim, relax, wstore)


PASSES = {"records": passes.one_pass, "positional": positional_pass}


def timed(sim, start, kind, steps):
    """CPU ms per step of ``steps`` steps from ``start`` with the pass ``kind``."""
    semi_implicit.one_pass = PASSES[kind]
    st = sim.state
    st.positions[:] = start.positions
    st.velocities[:] = start.velocities
    st.omegas[:] = start.omegas
    st.time, st.step = start.time, start.step
    t0 = time.process_time()
    for _ in range(steps):
        sim.integrator.step(st, sim.model)
    return 1e3 * (time.process_time() - t0) / steps, st.positions.copy()


def main() -> int:
    out = {}
    for n, steps in ((300, 20), (3000, 5)):
        d = example_scene("walls", n=n, phi=0.40, observables=[],
                          integrator={"type": "semi_implicit", "dt": 1e-3})
        sim = build_simulation(load_scene(d), threads=1)
        sim.setup()
        start = sim.state.copy()
        for kind in PASSES:  # compile
            timed(sim, start, kind, 2)
        samples = {kind: [] for kind in PASSES}
        for _ in range(5):
            ends = []
            for kind in PASSES:
                t, pos = timed(sim, start, kind, steps)
                samples[kind].append(t)
                ends.append(pos)
            assert np.array_equal(ends[0], ends[1])
        m = {k: statistics.median(v) for k, v in samples.items()}
        out[str(n)] = {"N": sim.state.n, "pairs": int(sim.model.geometry.n),
                       "cpu_ms_per_step": m, "samples": samples,
                       "ratio_records_over_positional": m["records"] / m["positional"]}
        print(n, m, "ratio %.3f" % (m["records"] / m["positional"]))
    semi_implicit.one_pass = passes.one_pass
    dest = Path(sys.argv[1]) if len(sys.argv) > 1 else (Path(__file__).parent
                                                        / "results_pass_records.json")
    dest.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

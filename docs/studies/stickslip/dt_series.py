"""The dt series of the frictional viscosity from one developed state (paired).

The jamming study's Lees-Edwards scene (lubdyn.studies.friction_jamming: bidisperse
1:1.4, box 10.7 a, mu = 1, kn = 1e6 F_v/a, the high-stress repulsion) at PHI
(environment, default 0.56). Usage (docs/studies/stickslip/README.md):

    PHI=0.50 python dt_series.py develop STATE.pkl [STRAIN]     # at dt 2e-3, from a packing
    PHI=0.50 python dt_series.py run STATE.pkl LABEL OUT.csv STRAIN dt [dt ...]

``run`` starts every dt from the same state and contact history and appends one
row per dt to OUT.csv: 1 + eta_r over the strain with the standard error of four
block means, the contact numbers, Gauss-Seidel passes per step, CPU seconds.
"""
import math
import os
import pickle
import sys
import time

import numpy as np

import lubdyn
from lubdyn.scene import build_simulation
from lubdyn.studies.friction_jamming import GDOT, case_scene

PHI, MU, BOX, KN = float(os.environ.get("PHI", "0.56")), 1.0, 10.7, 1e6

def scene(dt, strain, every):
    sc = case_scene(PHI, MU, box=BOX, seed=1, kn=KN, strain=strain, dt=dt)
    sc["output"]["sample_every"] = every
    return sc

mode = sys.argv[1]
if mode == "develop":
    dt = 2e-3
    sim = build_simulation(scene(dt, 0.5, 100))
    c0 = time.process_time()
    sim.run(strain=float(sys.argv[3]) if len(sys.argv) > 3 else 0.5)
    print("N", sim.state.n, "cpu", time.process_time() - c0, lubdyn.__file__)
    pickle.dump((sim.state.copy(), sim.model.state_dict()), open(sys.argv[2], "wb"))
else:
    path, label, out, strain = sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5])
    rows = []
    for dts in sys.argv[6:]:
        dt = float(dts)
        st0, hist = pickle.load(open(path, "rb"))
        every = max(1, round(0.005 / (GDOT * dt)))
        sim = build_simulation(scene(dt, strain, every), state=st0.copy())
        sim.setup()
        sim.model.load_state_dict(hist)
        c0 = time.process_time()
        err = ""
        try:
            df = sim.run(strain=strain)
        except lubdyn.errors.LubdynError as exc:
            err = type(exc).__name__
            df = sim.samples
        cpu = time.process_time() - c0
        steps = sim.state.step - st0.step
        e = df["eta_r"].to_numpy()
        nb = 4
        blocks = np.array_split(e, nb)
        bm = np.array([b.mean() for b in blocks])
        row = dict(scheme=label, phi=PHI, N=sim.state.n, dt=dt,
                   kt_dt_over_6pi_eta_a=0.5 * KN * GDOT * dt,
                   strain=steps * GDOT * dt, samples=len(e),
                   one_plus_eta_r=1 + e.mean(), err=bm.std(ddof=1) / math.sqrt(nb),
                   eta_r_contact=df["eta_r_contact"].mean(),
                   z_contact=df["z_contact"].mean(), z_friction=df["z_friction"].mean(),
                   z_sliding=df["z_sliding"].mean(),
                   passes_per_step=sim.integrator.iterations_done / max(steps, 1),
                   cpu_s=cpu, error=err)
        print(row, flush=True)
        rows.append(row)
    import pandas as pd
    pd.DataFrame(rows).to_csv(out, mode="a", header=not os.path.exists(out), index=False)

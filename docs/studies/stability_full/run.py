"""Full-size hard case: shear at dt = 1e-3 (iterated semi-implicit) to a given strain.

Usage: ``python docs/studies/stability_full/run.py PHI STRAIN BOX [RELAXATION]``; prints
one JSON line of progress every 5000 steps (min gaps, limiter use, Gauss-Seidel
iterations per step, CPU seconds) and a final line with the status.
"""

import json
import sys
import time

from lubdyn.scene import build_simulation, load_scene
from lubdyn.studies.common import scene_variant

phi, strain, box = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
relax = float(sys.argv[4]) if len(sys.argv) > 4 else 1.0
sc = load_scene("examples/shear_phi040.toml")
d = scene_variant(sc.resolved, {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-3,
                                "control": "fixed", "iterations": 30,
                                "relaxation": relax}, 1000)
d["particles"]["phi"] = phi
d["particles"].pop("n", None)
d["box"]["lengths"] = [box, box, box]
sim = build_simulation(d)
t = time.process_time()
out = {"phi": phi, "box": box, "dt": 1e-3, "relaxation": relax, "N": sim.state.n}
try:
    while sim.strain < strain - 1e-9:
        sim.run(steps=5000)
        (gap, _), (wall_gap, _) = sim.model.gaps_now(sim.state)
        out.update(strain=sim.strain, min_gap=min(out.get("min_gap", 1), gap),
                   min_wall_gap=min(out.get("min_wall_gap", 1), wall_gap),
                   limited=sim.integrator.limited,
                   gs_it_per_step=sim.integrator.iterations_done / sim.steps_run,
                   cpu_s=time.process_time() - t, status="running")
        print(json.dumps(out), flush=True)
    out["status"] = "stable"
except Exception as e:  # the failure is the result
    out["status"] = f"unstable: {e}"
print(json.dumps(out), flush=True)

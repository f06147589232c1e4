"""Run (or continue) the accuracy-cost study for one of the paper's Table 3 scenes.

Usage, from the repository root (one core per invocation)::

    python docs/studies/accuracy_cost/run_table3.py 0.30      # -> phi030/
    python docs/studies/accuracy_cost/run_table3.py 0.45      # -> phi045/
    python docs/studies/accuracy_cost/run_table3.py 0.40 --extra   # new rungs in phi040/

The scene is ``examples/shear_phi040.toml`` (box 32 a between walls, rc 3 a, the
paper's parameters) with phi replaced. Two windows of strain 0.1 each, from states
pre-sheared to strain 1.0 and 1.5. The reference is Velocity-Verlet at dt = 1e-5 (at
phi = 0.40 the sub-stepped semi-implicit rung at 2.5e-5 was found not converged while
Velocity-Verlet at 1e-5 and 2e-5 agreed to 0.01 %); a tightly converged iterated
semi-implicit rung (dt 2.5e-4, iteration tolerance 1e-4) is an independent check.
Finished rungs are skipped, so the script can be stopped and restarted.
"""

import sys
from pathlib import Path

from lubdyn.scene import load_scene
from lubdyn.studies.accuracy_cost import FULL_LADDER, accuracy_cost_study

# plain Gauss-Seidel (omega = 1, as these rungs first ran; the default is now 1.4)
IT = {"type": "semi_implicit", "control": "fixed", "iterations": 30, "relaxation": 1.0}
ITERATED = [
    {**IT, "dt": 1e-2, "tolerance": 1e-2},
    {**IT, "dt": 5e-3, "tolerance": 1e-2},
    {**IT, "dt": 5e-3, "tolerance": 1e-3},
    {**IT, "dt": 2e-3, "tolerance": 1e-2},
    {**IT, "dt": 2e-3, "tolerance": 1e-3},
    {**IT, "dt": 1e-3, "tolerance": 1e-3},
    {**IT, "dt": 1e-3, "tolerance": 1e-3, "implicit_repulsion": False},
    {**IT, "dt": 5e-4, "tolerance": 1e-3},
    {**IT, "dt": 2.5e-4, "tolerance": 1e-4, "iterations": 50},
]
# over-relaxed Gauss-Seidel (omega 1.4): the same converged step, fewer iterations
RX = {**IT, "relaxation": 1.4}
RELAXED = [
    {**RX, "dt": 1e-2, "tolerance": 1e-2},
    {**RX, "dt": 1e-2, "tolerance": 1e-3},
    {**RX, "dt": 5e-3, "tolerance": 1e-2},
    {**RX, "dt": 5e-3, "tolerance": 1e-3},
    {**RX, "dt": 2e-3, "tolerance": 1e-2},
    {**RX, "dt": 2e-3, "tolerance": 1e-3},
]
# the published (sub-stepped) rungs of the library's full ladder
PUBLISHED = [r for r in FULL_LADDER if r["type"] == "semi_implicit"
             and r.get("iterations", 1) == 1 and r["dt"] >= 1e-4]
EXPLICIT_FAST_FAIL = [
    {"type": "velocity_verlet", "dt": 1e-3},
    {"type": "velocity_verlet", "dt": 1e-4},
    {"type": "velocity_verlet", "dt": 5e-5},
    {"type": "euler", "dt": 1e-4},
]
EXPLICIT_SLOW = [
    {"type": "velocity_verlet", "dt": 2e-5},
]
EULER_SLOW = [{"type": "euler", "dt": 2e-5}]  # run at phi = 0.30 only (CPU budget)
REFERENCE = {"type": "velocity_verlet", "dt": 1e-5}
# cheap and most informative first: a session may stop the study part-way
LADDER = ITERATED + RELAXED + EXPLICIT_FAST_FAIL + EXPLICIT_SLOW + PUBLISHED
EXTRA_040 = ITERATED[:4] + [ITERATED[-1]] + RELAXED


def main(argv):
    phi = float(argv[0])
    root = Path("docs/studies/accuracy_cost")
    resolved = load_scene("examples/shear_phi040.toml").resolved
    resolved["particles"]["phi"] = phi
    resolved["particles"].pop("n", None)
    resolved["title"] = f"shear_phi{round(phi * 100):03d}"
    if "--extra" in argv:
        # extra rungs for the finished phi = 0.40 study (its own reference stays)
        out = root / "phi040"
        accuracy_cost_study(resolved, out, workers=1, windows=2, window_strain=0.1,
                            ladder=EXTRA_040,
                            reference={"type": "semi_implicit", "dt": 2.5e-5,
                                       "tolerance": 1e-4})
        return
    out = root / f"phi{round(phi * 100):03d}"
    if "--paper-dt" in argv:
        # only the published scheme at the paper's dt (CPU budget at phi = 0.45)
        accuracy_cost_study(resolved, out, workers=1, windows=2, window_strain=0.1,
                            ladder=PUBLISHED[5:], reference=REFERENCE)
        return
    ladder = LADDER + (EULER_SLOW if round(phi, 2) == 0.30 else [])
    accuracy_cost_study(resolved, out, workers=1, windows=2, window_strain=0.1,
                        ladder=ladder, reference=REFERENCE)


if __name__ == "__main__":
    main(sys.argv[1:])

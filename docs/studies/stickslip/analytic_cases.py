"""The analytic stick-slip cases against the step, versus k_t dt.

Two spheres (one immovable, the other light: overdamped) pressed with F_n = 1, pulled
tangentially with 0.8 > mu F_n = 0.5 for 50 steps (sliding), then held with a load
below the bound (dropped to 0.3, reversed to -0.3, turned to 0.3 across) or above
it (reversed to -0.8) for 40 steps. Exact in the stiff-spring limit: below the
bound the contact sticks, the friction force balances the load and the sphere moves
only by the spring's elastic change; above it, it slides at mu F_n.
Usage: python analytic_cases.py LABEL OUT.csv (appends one row per case)."""
import sys, os, attrs, numpy as np, pandas as pd
from lubdyn import Box, State
from lubdyn.integrators import SemiImplicit
from lubdyn.interactions import BODY_FORCE, BallMelroseLubrication, Interaction
from lubdyn.interactions.contact import FrictionalContact
from lubdyn.model import ForceModel
from lubdyn.neighbours import BruteForce

@attrs.define
class Push(Interaction):
    roles = frozenset({BODY_FORCE})
    f: float = 1.0
    fy: float = 0.0
    fz: float = 0.0
    def add_body_force(self, state, out):
        out[0, 0] -= self.f
        out[0, 1] += self.fy
        out[0, 2] += self.fz

MU, FN, DT, MASS = 0.5, 1.0, 0.01, 1e-3
L = MU * FN
def run(kt_dt, hold, n1=50, n2=40):
    law = FrictionalContact(kn=1e4, kt=kt_dt / DT, mu=MU, delta_c=1e-2)
    push = Push(FN, 0.8, 0.0)
    s = State.from_arrays([[12.005, 10, 10], [10, 10, 10]], radii=1.0,
                          box=Box((30.0,) * 3, periodic_z=True), rotation=False)
    s.masses[1] = 1e14; s.masses[0] = MASS; s.__attrs_post_init__()
    model = ForceModel([BallMelroseLubrication(viscosity=1.0), law, push], BruteForce(skin=0.5))
    model.setup(s); integ = SemiImplicit(DT); integ.setup(model, s)
    for _ in range(n1):
        integ.step(s, model)
    assert law.contact_record["slide"][0]
    push.fy, push.fz = hold
    y0 = s.positions[0, 1:].copy(); slid = 0; ft = []; p0 = integ.iterations_done
    for _ in range(n2):
        integ.step(s, model)
        rec = law.contact_record
        slid += bool(rec["slide"][0]); ft.append(rec["ft"][0, 1:].copy())
    ft = np.array(ft)
    drive = np.array(hold)
    D = np.linalg.norm(drive)
    k_t = kt_dt / DT
    # exact (overdamped, quasi-static spring): stick below L, the force balances the drive
    # and the sphere moves only by the spring's elastic change, |F_t - F_t0| / k_t
    f_exact = -drive if D <= L else -L * drive / D
    recoil = np.linalg.norm(np.array([-L, 0.0]) - f_exact) / k_t if D <= L else np.nan
    disp = np.linalg.norm(s.positions[0, 1:] - y0)
    return dict(kt_dt=kt_dt, hold_y=hold[0], hold_z=hold[1], steps=n2, sliding_steps=slid,
                exact_sliding_steps=0 if D <= L else n2,
                force_error_last10=np.abs(ft[-10:] - f_exact).max() / L,
                force_error_mean=np.linalg.norm(ft - f_exact, axis=1).mean() / L,
                displacement=disp, exact_displacement=recoil,
                passes_per_step=(integ.iterations_done - p0) / n2)

label, out = sys.argv[1], sys.argv[2]
rows = []
for hold in [(0.3, 0.0), (-0.3, 0.0), (0.0, 0.3), (-0.8, 0.0)]:
    for kt_dt in [0.5, 5, 50, 500, 5000]:
        r = dict(scheme=label, **run(kt_dt, hold)); rows.append(r); print(r, flush=True)
pd.DataFrame(rows).to_csv(out, mode="a", header=not os.path.exists(out), index=False)

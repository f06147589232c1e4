"""The stress split with contacts: kinetic + lubrication + repulsion + contact is the
total, and each part is its law's force (checked against the law evaluated alone)."""

from __future__ import annotations

import numpy as np

from lubdyn.integrators import SemiImplicit
from lubdyn.interactions import BallMelroseLubrication, PairResistances
from lubdyn.interactions.contact import FrictionalContact
from lubdyn.interactions.repulsion import DLVORepulsion
from lubdyn.kernels.forces import explicit_pair_forces
from lubdyn.model import ForceModel
from lubdyn.neighbours import BruteForce
from lubdyn.observables.base import SampleContext
from lubdyn.observables.contacts import ContactStress
from lubdyn.observables.stress import IrvingKirkwoodStress, irving_kirkwood
from lubdyn.testing import contact_cluster

DELTA = 1e-2


def touching_cluster(seed=4, n=12):
    """Unequal spheres in a chain of contacts inside the roughness layer, with
    random velocities and spins, in a box periodic in every direction."""
    return contact_cluster(seed, n, centre=10.0, box=20.0, delta=DELTA)


def stepped(iterations=400):
    s = touching_cluster()
    lub = BallMelroseLubrication(viscosity=1.0)
    rep = DLVORepulsion(f0=0.05, tau=100.0, cutoff=3.0)
    con = FrictionalContact(kn=1e4, mu=0.5, delta_c=DELTA, gamma_n=0.3, gamma_t=0.1)
    model = ForceModel([lub, rep, con], BruteForce(skin=0.5))
    model.setup(s)
    integ = SemiImplicit(2e-3, control="fixed", iterations=iterations, tolerance=1e-14,
                         iteration_tolerance=1e-14)
    integ.setup(model, s)
    for _ in range(3):
        info = integ.step(s, model, want_pair_forces=True)
    ctx = SampleContext(state=s, model=model, integrator=integ, info=info, viscosity=1.0,
                        shear_rate=0.7, pair_force=info.pair_force)
    return s, model, ctx, lub


def test_parts_sum_to_the_total_to_round_off():
    s, model, ctx, _ = stepped(iterations=30)
    row = {"shear_rate_eff": 0.7}
    row.update(IrvingKirkwoodStress(every=1).sample(ctx, row))
    row.update(ContactStress(every=1).sample(ctx, row))
    parts = [row[f"eta_r_{p}"] for p in ("kinetic", "lubrication", "repulsion", "contact")]
    assert all(abs(p) > 0 for p in parts)  # every law contributes here
    scale = max(abs(p) for p in parts)
    assert abs(sum(parts) - row["eta_r"]) <= 1e-12 * scale


def test_each_part_is_its_laws_force():
    """The repulsion part is the DLVO law alone (linearised over the step as the
    semi-implicit step applies it), the lubrication part the Ball-Melrose law alone at
    the solved velocities, to the solver tolerance of a converged step."""
    s, model, ctx, lub = stepped()
    g = model.geometry
    n = g.n
    lx, ly, lz = s.box.lengths
    zv, zm = np.zeros_like(s.positions), np.zeros(s.n)

    def eta_of(pf):
        sig = irving_kirkwood(s.positions, zv, zm, g.i[:n], g.j[:n], g.r[:n], g.e[:n], pf,
                              0.0, lz, lx * ly, 0.0, 0.5 * lz, True)
        return sig[0, 2] / 0.7

    res = PairResistances.zeros(n)
    lub.add_pair_resistance(g, s, res)
    pf = np.zeros((n, 3))
    f, t = np.zeros((s.n, 3)), np.zeros((s.n, 3))
    explicit_pair_forces(n, g.record(), (res.squeeze, res.shear, res.pump, res.twist,
                                         np.zeros(n), np.zeros(n)),
                         (s.velocities, s.omegas, s.inv_m, s.inv_i), True, True, (f, t, pf))
    row = {"shear_rate_eff": 0.7}
    row.update(ContactStress(every=1).sample(ctx, row))
    lub_alone = eta_of(pf)
    assert abs(lub_alone) > 1e-6
    assert abs(row["eta_r_lubrication"] - lub_alone) <= 1e-7 * abs(lub_alone)
    # the repulsion alone: f(r) - k dt v_n along e, from the law on its own
    out = DLVORepulsion(f0=0.05, tau=100.0, cutoff=3.0)
    from lubdyn.interactions.base import PairForces
    fr = PairForces.zeros(n)
    out.add_pair_force(g, s, fr)
    v = s.velocities[g.i[:n]] - s.velocities[g.j[:n]]
    vn = np.einsum("ka,ka->k", v, g.e[:n])
    rep_alone = eta_of((fr.force - fr.stiffness * 2e-3 * vn)[:, None] * g.e[:n])
    assert abs(rep_alone) > 0
    assert row["eta_r_repulsion"] == rep_alone or \
        abs(row["eta_r_repulsion"] - rep_alone) <= 1e-13 * abs(rep_alone)


def test_scene_without_contacts_has_no_split_columns():
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parents[1] / "system"))
    from lubdyn.scene import build_simulation, load_scene
    from test_friction_scene import frictional_scene
    without = build_simulation(load_scene(frictional_scene(contact=False)))
    with_law = build_simulation(load_scene(frictional_scene()))
    for c in ("eta_r_kinetic", "eta_r_lubrication", "eta_r_repulsion"):
        assert c not in without.buffer.columns
        assert c in with_law.buffer.columns

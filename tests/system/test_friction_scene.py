"""Frictional contacts in scenes: columns, history through neighbour rebuilds and
Lees-Edwards wraps, bit-identical resume, threads."""

from __future__ import annotations

import attrs
import numpy as np
import pytest

from lubdyn import Box, Simulation, State
from lubdyn.boundaries import LeesEdwards
from lubdyn.integrators import SemiImplicit
from lubdyn.interactions import BODY_FORCE, BallMelroseLubrication, Interaction
from lubdyn.interactions.contact import FrictionalContact
from lubdyn.interactions.contact_kernels import cap_to_cone, project_tangential
from lubdyn.io import load_state, read_table
from lubdyn.neighbours import CellList
from lubdyn.runner import run_scene
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene, write_scene


def frictional_scene(steps=60, mu=1.0, contact=True) -> dict:
    """Dense (phi 0.5) Lees-Edwards cube of 8 a with frictional contacts (``mu``)."""
    return example_scene(
        "lees_edwards", size=8, phi=0.5, seed=2, rotation=None, shear_rate=1.0,
        viscosity=1.0, particles={"min_gap": 0.005, "initial_velocity": "linear"},
        lubrication={"regularisation": 1e-3}, repulsion={"f0": 0.01, "cutoff": 3.0},
        contact={"kn": 1e5, "mu": mu, "delta_c": 1e-2} if contact else None,
        integrator={"type": "semi_implicit", "dt": 2e-3}, steps=steps, observables=None,
        title="friction", output={"checkpoint_every": 20, "trajectory_every": 0,
                                  "plots": False})


def test_contact_columns_only_with_the_law():
    with_law = build_simulation(load_scene(frictional_scene()))
    without = build_simulation(load_scene(frictional_scene(contact=False)))
    for c in ("sigma_c_xz", "eta_r_contact", "z_contact", "z_friction", "z_sliding",
              "contact_load_max"):
        assert c in with_law.buffer.columns
        assert c not in without.buffer.columns
    assert with_law.model.kick_laws and not without.model.kick_laws


def test_resume_with_contacts_is_bit_identical(tmp_path):
    path = write_scene(tmp_path / "friction.toml", frictional_scene())
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    assert run_scene(path, ref, progress=False)["status"] == "completed"
    run_scene(path, cut, progress=False, until_step=30)
    assert run_scene(path, cut, progress=False, resume=True)["status"] == "completed"
    a, b = read_table(ref / "observables.csv"), read_table(cut / "observables.csv")
    assert (a["z_friction"] > 0).all()  # frictional contacts all along
    assert a.equals(b)
    sa, sb = load_state(ref / "final_state.npz")[0], load_state(cut / "final_state.npz")[0]
    np.testing.assert_array_equal(sa.positions, sb.positions)
    np.testing.assert_array_equal(sa.omegas, sb.omegas)


def test_threads_give_the_one_thread_result():
    runs = []
    for threads in (1, 2):
        sim = build_simulation(load_scene(frictional_scene()), threads=threads)
        sim.run(steps=30)
        law = sim.model.kick_laws[0]
        runs.append((sim.state.positions.copy(), sim.state.omegas.copy(),
                     law.history.keys.copy(), law.history.xi.copy()))
    assert len(runs[0][2]) > 0
    for x, y in zip(*runs, strict=True):
        np.testing.assert_array_equal(x, y)


@attrs.frozen
class PressZ(Interaction):
    """Presses particle 0 (below the top boundary) up and particle 1 (above the
    bottom) down: across the Lees-Edwards boundary they push into each other."""

    roles = frozenset({BODY_FORCE})
    f: float = 1.0

    def add_body_force(self, state, out):
        # along the minimum image in z (x, y: the pair stays within the box)
        d = state.positions[1] - state.positions[0]
        lz = state.box.lengths[2]
        d[2] -= lz * np.round(d[2] / lz)
        d /= np.linalg.norm(d)
        out[0] += self.f * d
        out[1] -= self.f * d


def test_history_survives_rebuilds_and_lees_edwards_wraps():
    """A sticking contact across the sheared boundary, drifting up through it: its
    stretch is carried step to step (xi' = cap(project(xi) + dt u)) through every
    neighbour rebuild and through the step where a sphere wraps in z."""
    lz = 10.0
    pos = [[5.0, 5.0, lz - 0.3], [5.0, 5.0, 1.7095]]  # at the pressed overlap F/k_n
    # moving with the sheared images (gdot Lz = 1 apart in x) but for a small slip
    # that loads the spring; both drift up through the boundary
    st = State.from_arrays(pos, radii=1.0, box=Box((10.0, 10.0, lz), periodic_z=True),
                           velocities=[[0.55, 0, 0.5], [-0.5, 0, 0.5]])
    law = FrictionalContact(kn=1e4, mu=2.0, delta_c=1e-2)
    nb = CellList()
    dt = 0.01
    sim = Simulation(st, [BallMelroseLubrication(viscosity=1.0), law, PressZ(5.0)],
                     SemiImplicit(dt), boundary=LeesEdwards(0.1), neighbours=nb)
    sim.run(steps=1)
    checked, wraps, rebuilds, loaded = 0, 0, 0, 0.0
    for _ in range(120):
        keys, xi_old = law.history.keys.copy(), law.history.xi.copy()
        builds, z0 = nb.n_builds, st.positions[:, 2].copy()
        sim.run(steps=1)
        rec = law.contact_record
        assert len(rec["i"]) == 1 and rec["fric"][0] and not rec["slide"][0]
        assert len(keys) == 1 and keys[0] == law.history.keys[0]
        sign = 1.0 if rec["i"][0] < rec["j"][0] else -1.0
        expect = cap_to_cone(project_tangential(sign * xi_old, rec["e"]) + dt * rec["ut"],
                             law.mu * rec["fn"] / law.k_t)
        np.testing.assert_allclose(sign * law.history.xi, expect, rtol=1e-12, atol=1e-15)
        checked += 1
        loaded = max(loaded, float(np.linalg.norm(law.history.xi)))
        wraps += int(np.any(np.abs(st.positions[:, 2] - z0) > lz / 2))
        rebuilds += int(nb.n_builds > builds)
    assert wraps >= 1 and rebuilds >= 1 and checked == 120
    assert loaded > 1e-5  # the slip loaded the spring


# ---------------------------------------------------------------------- stability


class _Contacts:
    def __init__(self):
        self.z = []

    def __call__(self, sim):
        rec = sim.model.kick_laws[0].contact_record if sim.model.kick_laws else None
        self.z.append(0.0 if rec is None else 2.0 * rec["fric"].sum() / sim.state.n)


def _stable_at_frictionless_dt(names, steps, dt=5e-3, z_min=0.5):
    from lubdyn.studies import stability as S

    for name in names:
        watch = _Contacts()
        row = S.run_rung(S.case_by_name(name, quick=True), "si_iterated", dt, steps=steps,
                         monitor=watch)
        assert row["stable"], f"{name}: {row['failure']}"
        assert row["steps_run"] == steps and row["final_min_gap"] > 0
        if name.startswith("friction_"):
            assert max(watch.z) > z_min, f"{name}: hardly any frictional contacts"


def test_frictional_scene_is_stable_at_the_frictionless_dt_smoke():
    """The frictional phi = 0.52 box runs at the top rung of the ladder (dt = 5e-3),
    where its frictionless twin runs (the slow test), with contacts forming."""
    _stable_at_frictionless_dt(["friction_phi0.52_L8"], 250, z_min=0.1)


@pytest.mark.slow
def test_frictional_scenes_are_stable_at_the_frictionless_dt():
    """phi = 0.52 to strain 1 at dt = 5e-3, phi = 0.56 to strain 0.5 at dt = 2e-3 (where
    the frictionless twin needs it), with and without contacts (docs/friction.md). With
    the Coulomb return map the frictional boxes need the frictional default of 120
    Gauss-Seidel iterations (with 30 the phi 0.52 box overlaps at t ~ 8.9)."""
    _stable_at_frictionless_dt(["frictionless_phi0.52_L8", "friction_phi0.52_L8"], 3783)
    _stable_at_frictionless_dt(["frictionless_phi0.56_L8", "friction_phi0.56_L8"], 4729,
                               dt=2e-3)

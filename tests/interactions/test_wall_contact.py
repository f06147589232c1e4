"""Frictional sphere-wall contacts: stick and slip against a wall (analytic), the
momentum and angular momentum of particles plus walls, the history through a
checkpointed resume, and the stress-controlled wall balance."""

from __future__ import annotations

import attrs
import numpy as np
import pytest

from lubdyn import Box, State
from lubdyn.boundaries import Walls
from lubdyn.integrators import SemiImplicit
from lubdyn.interactions import BODY_FORCE, Interaction, WallLubrication
from lubdyn.interactions.wall_contact import WallContact
from lubdyn.model import ForceModel
from lubdyn.neighbours import BruteForce
from lubdyn.stress_walls import wall_pass_kernel, wall_pass_reference

KN = 1e4
DELTA = 1e-2


@attrs.frozen
class Load(Interaction):
    """Presses particle 0 onto the bottom wall with ``f`` and pulls it along y with
    ``ft`` [force]."""

    roles = frozenset({BODY_FORCE})
    f: float = 1.0
    ft: float = 0.0

    def add_body_force(self, state, out):
        out[0, 2] -= self.f
        out[0, 1] += self.ft


def on_wall(rotation=False, box=10.0):
    return State.from_arrays([[5.0, 5.0, 1.0 + 0.5 * DELTA]], radii=1.0,
                             box=Box((box, box, box), periodic_z=False), rotation=rotation)


def run(law, load, steps, dt=0.01, rotation=False, boundary=None, lubrication=True):
    s = on_wall(rotation)
    laws = ([WallLubrication(viscosity=1.0)] if lubrication else []) + [law, load]
    model = ForceModel(laws, BruteForce(skin=0.5), boundary=boundary)
    model.setup(s)
    integ = SemiImplicit(dt)
    integ.setup(model, s)
    for _ in range(steps):
        info = integ.step(s, model, want_pair_forces=True)
    return s, model, info


def test_pressed_sphere_sticks_below_the_coulomb_limit():
    law = WallContact(kn=KN, mu=0.5, delta_c=DELTA)
    s, _, info = run(law, Load(f=1.0, ft=0.3), 400)
    rec = law.wall_record
    assert len(rec["p"]) == 1 and rec["fric"][0] and not rec["slide"][0]
    # at rest at the spring overlap, the wall force balances the load
    assert s.positions[0, 2] - 1.0 == pytest.approx(DELTA - 1.0 / KN, abs=1e-8)
    np.testing.assert_allclose(rec["force"][0], [0.0, -0.3, 1.0], atol=1e-6)
    assert np.abs(s.velocities[0]).max() < 1e-9
    # the bottom wall receives the opposite force
    np.testing.assert_allclose(info.wall_force[0], [0.0, 0.3, -1.0], atol=1e-6)
    assert law.k_t * np.linalg.norm(law.history.xi[0]) == pytest.approx(0.3, rel=1e-4)


def test_above_the_limit_it_slides_at_mu_fn():
    law = WallContact(kn=KN, mu=0.5, delta_c=DELTA)
    s, _, _ = run(law, Load(f=1.0, ft=0.8), 200)
    rec = law.wall_record
    assert rec["slide"][0]
    assert np.linalg.norm(rec["ft"][0]) == pytest.approx(0.5 * rec["fn"][0], rel=1e-12)
    assert s.velocities[0, 1] > 1e-3


def test_sticks_to_a_moving_wall():
    """A sphere pressed onto the moving bottom wall (Walls, U_b = -gdot Lz / 2) with
    friction and no tangential load rides with it."""
    law = WallContact(kn=KN, mu=0.5, delta_c=DELTA)
    # 1600 steps: with the default warm start the sphere is still settling onto its
    # spring equilibrium at step 400 (vz 1e-7, below the iteration tolerance); the
    # cold start came to rest there 1e-6 short of the equilibrium overlap
    s, model, _ = run(law, Load(f=1.0, ft=0.0), 1600, boundary=Walls(shear_rate=0.02))
    ub = model.vwall[0]
    assert ub[0] == pytest.approx(-0.1)
    np.testing.assert_allclose(s.velocities[0], ub, atol=1e-9)
    # without lubrication, friction alone drags it along; frictionless, the wall
    # slides under it
    law1 = WallContact(kn=KN, mu=0.5, delta_c=DELTA, gamma_n=50.0, gamma_t=50.0)
    s1, _, _ = run(law1, Load(f=1.0, ft=0.0), 400, boundary=Walls(shear_rate=0.02),
                   lubrication=False)
    assert not law1.wall_record["slide"][0]
    np.testing.assert_allclose(s1.velocities[0, :2], ub[:2], atol=1e-9)
    law0 = WallContact(kn=KN, mu=0.0, delta_c=DELTA)
    s0, _, _ = run(law0, Load(f=1.0, ft=0.0), 200, boundary=Walls(shear_rate=0.02),
                   lubrication=False)
    assert np.abs(s0.velocities[0, :2]).max() < 1e-12


def test_momentum_and_torque_of_particles_and_walls():
    """Spheres on both (moving) walls with random velocities and spins: each step the
    particles' momentum changes by minus the force on the walls (to round-off), and
    every spin by the torque of the tangential wall force at the contact point (so
    the angular momentum of particles plus walls is conserved; to the solver
    tolerance, since the torque of the implicit part is added after the solve)."""
    rng = np.random.default_rng(5)
    n = 6
    lz = 8.0
    z = np.where(np.arange(n) % 2 == 0, 1.0, lz - 1.0) + \
        np.where(np.arange(n) % 2 == 0, 1, -1) * rng.uniform(0.2, 0.8, n) * DELTA
    pos = np.column_stack([2.0 + 3.0 * (np.arange(n) // 2), np.full(n, 4.0), z])
    s = State.from_arrays(pos, 1.0, Box((10.0, 8.0, lz), periodic_z=False),
                          velocities=0.3 * rng.normal(size=(n, 3)),
                          omegas=0.5 * rng.normal(size=(n, 3)))
    law = WallContact(kn=KN, mu=0.4, delta_c=DELTA, gamma_n=0.5, gamma_t=0.3)
    model = ForceModel([law], BruteForce(skin=0.5), boundary=Walls(shear_rate=0.05))
    model.setup(s)
    integ = SemiImplicit(5e-3, control="fixed", iterations=400, tolerance=1e-15,
                         iteration_tolerance=1e-15)
    integ.setup(model, s)
    seen = slid = 0
    for _ in range(8):
        v0, w0 = s.velocities.copy(), s.omegas.copy()
        info = integ.step(s, model, want_pair_forces=True)
        dp = (s.masses[:, None] * (s.velocities - v0)).sum(0)
        np.testing.assert_allclose(dp, -info.wall_force.sum(0) * integ.dt, atol=1e-13)
        rec = law.wall_record
        seen += len(rec["p"])
        slid += int(rec["slide"].sum())
        # each sphere touches one wall: its tangential impulse and its spin change
        f_t = s.masses[:, None] * (s.velocities - v0)
        f_t[:, 2] = 0.0
        nrm = np.zeros((n, 3))
        nrm[rec["p"], 2] = rec["n"][:, 2]
        torque = -np.cross(nrm, f_t)  # a = 1
        np.testing.assert_allclose(s.inertia[:, None] * (s.omegas - w0), torque,
                                   atol=1e-11)
    assert seen > 0 and slid > 0


def test_stress_wall_balance_includes_the_contact_kick():
    """The compiled wall balance with an explicit wall-contact force matches its
    reference, and that force shifts the walls as an added traction would."""
    rng = np.random.default_rng(2)
    wp = np.arange(6, dtype=np.int64)
    ww = np.array([0, 1, 0, 1, 0, 1], np.int64)
    kt = rng.uniform(0.5, 2.0, 6)
    vel = rng.normal(size=(6, 3))
    m = np.ones(6)
    fk = np.array([0.4, -0.7])
    a, b = vel.copy(), vel.copy()
    wa, wb = np.zeros((2, 3)), np.zeros((2, 3))
    assert wall_pass_kernel(6, wp, ww, kt, a, m, np.nan, 0.3, 4.0, 1.1, wa, fk)
    wall_pass_reference(wp, ww, kt, b, m, np.nan, 0.3, 4.0, 1.1, wb, fk)
    np.testing.assert_allclose(wa, wb, rtol=1e-13)
    # the balance: sum kt (v - U) + F_k -/+ c (U_t - U_b) +/- sigma A = 0 on each wall
    ub, ut = wa[0, 0], wa[1, 0]
    top = (kt[ww == 1] * (vel[ww == 1, 0] - ut)).sum() + fk[1] - 1.1 * (ut - ub) + 0.3 * 4
    bot = (kt[ww == 0] * (vel[ww == 0, 0] - ub)).sum() + fk[0] + 1.1 * (ut - ub) - 0.3 * 4
    assert abs(top) < 1e-12 and abs(bot) < 1e-12
    wz = np.zeros((2, 3))
    wall_pass_kernel(6, wp, ww, kt, vel.copy(), m, np.nan, 0.3, 4.0, 1.1, wz, np.zeros(2))
    assert not np.allclose(wz, wa)


def test_stress_controlled_walls_with_a_sphere_stuck_to_the_bottom():
    """Stress-controlled walls, one sphere pressed onto the bottom wall and held there
    by friction: it rides with the bottom wall, and the top wall's balance gives the
    analytic rate ``(U_t - U_b) = sigma A / (kt_top + c)`` (kt_top the sphere-top
    wall lubrication, ``c = eta A / Lz``). This needs the contact's explicit spring
    force in the bottom wall's balance."""
    from lubdyn import Simulation
    from lubdyn.interactions.wall import wall_lubrication_reference
    from lubdyn.observables import StressControlled, WallStress

    eta, area, lz = 8.46, 100.0, 2.1099
    st = State.from_arrays([[5.0, 5.0, 1.0 + 0.5 * DELTA]], radii=1.0,
                           box=Box((10.0, 10.0, lz), periodic_z=False), rotation=False)
    laws = [WallLubrication(viscosity=eta), WallContact(kn=KN, mu=1.0, delta_c=DELTA),
            Load(f=1.0, ft=0.0)]
    sigma = 0.0119
    sim = Simulation(st, laws, SemiImplicit(dt=0.01, iteration_tolerance=1e-10),
                     boundary=Walls.stress_controlled(sigma, eta), neighbours=BruteForce(),
                     observables=[WallStress(every=10), StressControlled(every=10)],
                     viscosity=eta)
    sim.run(steps=1200)  # without the contact force in the balance this run blows up
    law = sim.model.kick_laws[0]
    assert law.wall_record["fric"][0] and not law.wall_record["slide"][0]
    ub, ut = sim.boundary.control.u
    h_top = lz - sim.state.positions[0, 2] - 1.0
    kt_top = wall_lubrication_reference(np.array([h_top]), np.array([1.0]), eta, 1.0,
                                        1e-3)[1][0]
    assert ut - ub == pytest.approx(sigma * area / (kt_top + eta * area / lz), rel=1e-6)
    assert sim.state.velocities[0, 0] == pytest.approx(ub, abs=1e-8)

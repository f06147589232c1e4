"""The Coulomb return map of the semi-implicit step (lubdyn.interactions.contact_slip):
the round rules against hand-made cases, and the analytic stick-slip cases (a pair
and a sphere on a wall, pressed and pulled with a constant force, the driving then
dropped below the bound, turned, or reversed) at spring stiffnesses k_t dt from
0.5 to 5000 times the step: a sliding contact whose driving falls below mu F_n
must stick again in the step it does, and the sphere then moves only by the
spring's elastic change; likewise a rolling spring whose torque falls below its
cap."""

from __future__ import annotations

import attrs
import numpy as np
import pytest

from lubdyn import Box, State
from lubdyn.integrators import SemiImplicit
from lubdyn.interactions import BODY_FORCE, BallMelroseLubrication, Interaction, WallLubrication
from lubdyn.interactions.base import PAIR_KICK
from lubdyn.interactions.contact import FrictionalContact
from lubdyn.interactions.contact_slip import advance, switch
from lubdyn.interactions.wall_contact import WallContact
from lubdyn.model import ForceModel
from lubdyn.neighbours import BruteForce

MU, FN, DT, KN, DELTA = 0.5, 1.0, 0.01, 1e4, 1e-2
L = MU * FN


# ---------------------------------------------------------------------- the rounds


def one(trial, slide, force, limit=1.0, restick=True):
    t = np.array([trial], float)
    s = np.array([slide])
    f = np.array([force], float)
    n = switch(t, np.array([True]), s, f, np.array([limit]), restick)
    return n, bool(s[0]), f[0]


def test_sticking_spring_beyond_the_cone_slides_along_its_trial():
    n, slide, f = one([3.0, 4.0, 0.0], False, [0, 0, 0])
    assert (n, slide) == (1, True)
    np.testing.assert_allclose(f, [0.6, 0.8, 0.0], rtol=1e-15)
    assert one([0.6, 0.8, 0.0], False, [0, 0, 0])[:2] == (0, False)  # on the cone: sticks


def test_sliding_spring_sticks_again_when_its_trial_falls_short_along_its_force():
    # the trial still reaches the bound along the force: goes on sliding, untouched
    n, slide, f = one([1.5, 0.2, 0.0], True, [1.0, 0, 0])
    assert (n, slide) == (0, True)
    np.testing.assert_array_equal(f, [1.0, 0, 0])
    # falls short (the driving dropped below the bound): sticks
    assert one([0.7, 0.0, 0.0], True, [1.0, 0, 0])[:2] == (1, False)
    # reversed slip with a large k h: |trial| = 3 is far beyond the cone, but on the
    # wrong side; the magnitude test of the earlier scheme kept this contact sliding
    assert one([-3.0, 0.0, 0.0], True, [1.0, 0, 0])[:2] == (1, False)
    # a sideways slip (the driving turned by 90 degrees): |trial| > 1, along f < 1
    assert one([0.2, -5.0, 0.0], True, [1.0, 0, 0])[:2] == (1, False)
    # after RESTICK_ROUNDS a step only switches one way
    assert one([0.7, 0.0, 0.0], True, [1.0, 0, 0], restick=False)[:2] == (0, True)


def test_sliders_keep_their_direction_and_stick_again_once_per_step():
    trial = np.array([[2.0, 2.0, 0.0], [5.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    slide = np.array([True, False, False])
    force = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    limit = np.ones(3)
    assert switch(trial, np.ones(3, bool), slide, force, limit, True) == 1
    np.testing.assert_array_equal(slide, [True, True, False])
    np.testing.assert_array_equal(force[0], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(force[1], [1.0, 0.0, 0.0])
    # inactive springs (no friction) never change
    slide = np.zeros(3, bool)
    assert switch(trial, np.zeros(3, bool), slide, np.zeros((3, 3)), limit, True) == 0
    # a spring that stuck again in this step does not a second time: it slides on
    restuck = np.zeros(1, bool)
    s, f = np.array([True]), np.array([[1.0, 0.0, 0.0]])
    args = (np.array([True]), s, f, np.ones(1), True, restuck)
    assert switch(np.array([[0.5, 0.0, 0.0]]), *args) == 1 and not s[0] and restuck[0]
    assert switch(np.array([[2.0, 0.0, 0.0]]), *args) == 1 and s[0]
    assert switch(np.array([[0.5, 0.0, 0.0]]), *args) == 0 and s[0]


def test_advance_is_the_return_map_of_the_final_velocities():
    step = np.array([[0.5, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    trial = -2.0 * step
    trial[2] = [0.0, -4.0, 0.0]
    slide = np.array([False, False, True, True])
    force = np.array([[0, 0, 0], [0, 0, 0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]], float)
    active = np.array([True, True, True, False])
    xi, nxt = advance(step, trial, 2.0, active, slide, force, np.ones(4))
    np.testing.assert_allclose(xi, [[0.5, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0]])
    np.testing.assert_array_equal(nxt, [False, False, True, False])


# ---------------------------------------------------------------------- analytic cases


@attrs.define
class Pull(Interaction):
    """Presses particle 0 against its neighbour (along ``axis``, towards it) with
    ``FN`` and pulls it in the tangent plane with ``(fa, fb)``."""

    roles = frozenset({BODY_FORCE})
    axis: int = 0
    fa: float = 0.8
    fb: float = 0.0

    def add_body_force(self, state, out):
        a, b = [c for c in range(3) if c != self.axis]
        out[0, self.axis] -= FN
        out[0, a] += self.fa
        out[0, b] += self.fb


def pair_model(kt_dt):
    law = FrictionalContact(kn=KN, kt=kt_dt / DT, mu=MU, delta_c=DELTA)
    s = State.from_arrays([[12.0 + DELTA - FN / KN, 10, 10], [10, 10, 10]], radii=1.0,
                          box=Box((30.0,) * 3, periodic_z=True), rotation=False)
    s.masses[0], s.masses[1] = 1e-3, 1e14  # overdamped sphere, immovable neighbour
    s.__attrs_post_init__()
    pull = Pull(0)
    return s, law, pull, [BallMelroseLubrication(viscosity=1.0), law, pull], None


def wall_model(kt_dt):
    law = WallContact(kn=KN, kt=kt_dt / DT, mu=MU, delta_c=DELTA)
    s = State.from_arrays([[5.0, 5.0, 1.0 + DELTA - FN / KN]], radii=1.0,
                          box=Box((10.0,) * 3, periodic_z=False), rotation=False)
    s.masses[0] = 1e-3
    s.__attrs_post_init__()
    pull = Pull(2)
    return s, law, pull, [WallLubrication(viscosity=1.0), law, pull], None


def slide_then_hold(build, kt_dt, hold, n1=50, n2=30):
    """Slide at a tangential load 0.8 > mu F_n, then hold the load ``hold`` (a, b).
    Returns the sliding flags and tangential forces of the hold, the displacement
    over it, the sliding force before it, the exact tangential force of the hold
    (minus the tangential part of the load: the normal turned with the slide) and
    the law."""
    s, law, pull, laws, boundary = build(kt_dt)
    model = ForceModel(laws, BruteForce(skin=0.5), boundary=boundary)
    model.setup(s)
    integ = SemiImplicit(DT)
    integ.setup(model, s)
    pair = isinstance(law, FrictionalContact)
    record = (lambda: law.contact_record) if pair else (lambda: law.wall_record)
    for _ in range(n1):
        integ.step(s, model)
    assert record()["slide"][0]
    f0 = record()["ft"][0].copy()
    pull.fa, pull.fb = hold
    x0 = s.positions[0].copy()
    slid, ft = [], []
    for _ in range(n2):
        integ.step(s, model)
        slid.append(bool(record()["slide"][0]))
        ft.append(record()["ft"][0].copy())
    load = np.zeros((1, 3))
    pull.add_body_force(s, load)
    e = record()["e"][0] if pair else np.array([0.0, 0.0, 1.0])
    exact = -(load[0] - np.dot(load[0], e) * e)
    dx = s.positions[0] - x0
    return np.array(slid), np.array(ft), dx - np.dot(dx, e) * e, f0, exact, law


@pytest.mark.parametrize("build", [pair_model, wall_model], ids=["pair", "wall"])
@pytest.mark.parametrize("hold", [(0.3, 0.0), (-0.3, 0.0), (0.0, 0.3)],
                         ids=["dropped", "reversed", "turned"])
@pytest.mark.parametrize("kt_dt", [50.0, 5000.0])
def test_a_sliding_contact_whose_driving_falls_below_the_bound_sticks(build, hold, kt_dt):
    """Exact (overdamped, quasi-static spring): below mu F_n the contact sticks, the
    friction force balances the load and the sphere moves only by the elastic
    change of the spring, |F_hold - F_slide| / k_t. The earlier scheme slid on for
    ever here at k_t dt = 5000 (back and forth at +-mu F_n), and with the turned
    load already at k_t dt = 50."""
    slid, ft, dx, f0, exact, law = slide_then_hold(build, kt_dt, hold)
    assert not slid.any()
    assert np.linalg.norm(f0) == pytest.approx(L, rel=1e-2)
    np.testing.assert_allclose(ft[-1], exact, atol=1e-3 * L)
    assert np.linalg.norm(dx) == pytest.approx(np.linalg.norm(exact - f0) / law.k_t, rel=1e-2)


@pytest.mark.parametrize("build", [pair_model, wall_model], ids=["pair", "wall"])
def test_a_reversed_load_above_the_bound_slides_the_other_way_at_mu_fn(build):
    slid, ft, dx, f0, exact, _ = slide_then_hold(build, 5000.0, (-0.8, 0.0))
    assert slid[1:].all()
    # F_n is 1 to the lubrication's share of the load
    np.testing.assert_allclose(np.linalg.norm(ft, axis=1), L, rtol=1e-2)
    # along the (reversed) load, against the slip
    assert np.dot(ft[-1], exact) > 0.9999 * np.linalg.norm(ft[-1]) * np.linalg.norm(exact)
    assert np.dot(dx, exact) < 0 and np.dot(f0, exact) < 0


def test_the_resume_and_threads_scene_sticks_contacts_again_within_steps():
    """The frictional scene of tests/system/test_friction_scene.py (bit-identical
    resume, two threads equal to one) re-sticks sliding contacts within its steps,
    so those tests hold the return map's rounds to bit identity."""
    from lubdyn.scene import build_simulation, load_scene
    from test_friction_scene import frictional_scene

    sim = build_simulation(load_scene(frictional_scene()))
    law = sim.model.kick_laws[0]
    restuck = []
    sim.run(steps=30, callbacks=[lambda s: restuck.append(int(law._now.restuck.sum()))])
    assert sum(restuck) > 10


@attrs.define
class Twist(Interaction):
    """A torque ``t`` [torque] about z on particle 0 (an explicit per-particle kick;
    no history of its own)."""

    roles = frozenset({PAIR_KICK})
    t: float = 0.0

    def begin_step(self, pairs, state, lookahead):
        pass

    def add_pair_kick(self, pairs, state, out):
        pass

    def add_particle_kicks(self, model, state, force, torque, wall_force):
        if torque is not None:
            torque[0, 2] += self.t

    def update_slip(self, pairs, state, vel, omg):
        return 0

    def advance_history(self, pairs, state, vel, omg, dt):
        pass

    def state_dict(self):
        return {}

    def load_state_dict(self, d):
        pass


@pytest.mark.parametrize("kr_dt", [50.0, 5000.0])
def test_a_rolling_spring_whose_torque_falls_below_the_cap_sticks(kr_dt):
    """A sphere pressed on an immovable one and twisted about a tangential axis
    beyond the rolling cap mu_r F_n a_e rolls at the cap; with the torque then
    below the cap it stops rolling in the step it drops (and comes to rest), the
    rolling torque balancing the applied one."""
    mu_r = 0.1
    law = FrictionalContact(kn=KN, mu=MU, delta_c=DELTA, mu_r=mu_r, kr=kr_dt / DT)
    s = State.from_arrays([[12.0 + DELTA - FN / KN, 10, 10], [10, 10, 10]], radii=1.0,
                          box=Box((30.0,) * 3, periodic_z=True), rotation=True)
    s.masses[0], s.masses[1] = 1e-3, 1e14
    s.inertia[0], s.inertia[1] = 4e-4, 1e14
    s.__attrs_post_init__()
    twist = Twist(2.0 * mu_r * FN)
    model = ForceModel([BallMelroseLubrication(viscosity=1.0), law, Pull(0, 0.0), twist],
                       BruteForce(skin=0.5))
    model.setup(s)
    integ = SemiImplicit(DT)
    integ.setup(model, s)
    for _ in range(30):
        integ.step(s, model)
    assert law.contact_record["rolling"][0]
    twist.t = -0.5 * mu_r * FN  # reversed, half the cap
    rolled = []
    for _ in range(30):
        integ.step(s, model)
        rolled.append(bool(law.contact_record["rolling"][0]))
    assert not any(rolled)
    rec = law.contact_record
    # at rest the contact's torques on sphere 0 balance the applied one: the rolling
    # torque and that of the tangential force at the contact point (the normal
    # turned a little while it rolled, so the press has a tangential part)
    li = 0.5 * rec["r"][0]
    contact_torque = rec["rolling_torque"][0] - li * np.cross(rec["e"][0], rec["ft"][0])
    np.testing.assert_allclose(contact_torque, [0.0, 0.0, -twist.t], atol=1e-4 * mu_r * FN)
    assert np.linalg.norm(rec["rolling_torque"][0]) < 0.99 * rec["rolling_limit"][0]
    assert abs(s.omegas[0, 2]) < 1e-6

"""Frictional contacts: kernels against references, analytic two-sphere checks,
momentum (hypothesis), the Coulomb cone, history through rebuilds, wraps and resumes."""

from __future__ import annotations

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn import Box, State
from lubdyn.integrators import Euler, SemiImplicit
from lubdyn.interactions import BODY_FORCE, BallMelroseLubrication, Interaction
from lubdyn.interactions.contact import FrictionalContact
from lubdyn.interactions.contact_history import ContactHistory
from lubdyn.interactions.contact_kernels import (
    contact_velocities,
    contact_velocities_reference,
    pair_kick_sums,
    pair_kick_sums_reference,
    project_tangential,
)
from lubdyn.model import ForceModel
from lubdyn.neighbours import BruteForce
from lubdyn.testing import contact_cluster

KN = 1e4
DELTA = 1e-2


@attrs.frozen
class Push(Interaction):
    """Normal force ``-f`` (towards particle 1) and tangential ``ft`` along y on
    particle 0."""

    roles = frozenset({BODY_FORCE})
    f: float = 1.0
    ft: float = 0.0

    def add_body_force(self, state, out):
        out[0, 0] -= self.f
        out[0, 1] += self.ft


def anchored_pair(gap=0.005, rotation=False):
    """Sphere 0 next to an (almost) immovable sphere 1, gap ``gap`` along x."""
    s = State.from_arrays([[12.0 + gap, 10, 10], [10, 10, 10]], radii=1.0,
                          box=Box((30.0,) * 3, periodic_z=True), rotation=rotation)
    s.masses[1] = 1e14
    if rotation:
        s.inertia[1] = 1e14
    s.__attrs_post_init__()
    assert s.inv_m[1] < 1e-13
    return s


def run_pair(law, push, steps, dt=0.01, rotation=False):
    s = anchored_pair(rotation=rotation)
    model = ForceModel([BallMelroseLubrication(viscosity=1.0), law, push], BruteForce(skin=0.5))
    model.setup(s)
    integ = SemiImplicit(dt)
    integ.setup(model, s)
    for _ in range(steps):
        integ.step(s, model)
    return s, model


# ---------------------------------------------------------------------- kernels


def test_kernels_match_their_references():
    rng = np.random.default_rng(3)
    n, npart = 40, 12
    pi = rng.integers(0, npart, n)
    pj = (pi + rng.integers(1, npart, n)) % npart
    e = rng.normal(size=(n, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    ai, aj = rng.uniform(0.8, 1.2, n), rng.uniform(0.8, 1.2, n)
    r = ai + aj + rng.uniform(0, 1e-2, n)
    shift = rng.normal(size=n)
    vel, omg = rng.normal(size=(npart, 3)), rng.normal(size=(npart, 3))
    kidx = np.sort(rng.choice(n, 15, replace=False)).astype(np.int64)
    vn, ut = np.zeros(15), np.zeros((15, 3))
    contact_velocities(kidx, pi, pj, e, r, ai, aj, shift, vel, omg, True, vn, ut)
    vn_ref, ut_ref = contact_velocities_reference(kidx, pi, pj, e, r, ai, aj, shift, vel, omg)
    np.testing.assert_allclose(vn, vn_ref, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ut, ut_ref, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(np.einsum("ca,ca->c", ut, e[kidx]), 0, atol=1e-12)
    kick = rng.normal(size=(n, 3))
    f, t = np.zeros((npart, 3)), np.zeros((npart, 3))
    pair_kick_sums(n, pi, pj, e, r, ai, aj, kick, True, f, t)
    f_ref, t_ref = pair_kick_sums_reference(pi, pj, e, r, ai, aj, kick, npart)
    np.testing.assert_allclose(f, f_ref, atol=1e-12)
    np.testing.assert_allclose(t, t_ref, atol=1e-12)


def test_history_keyed_by_pair_and_orientation():
    h = ContactHistory()
    xi = np.array([[0.0, 1.0, 2.0], [3.0, 0.0, 1.0]])
    h.store(np.array([5, 1]), np.array([2, 4]), xi, 10)
    # listed the other way round (as a rebuilt list may): the opposite stretch
    got = h.match(np.array([4, 2, 7]), np.array([1, 5, 8]), 10)[0]
    np.testing.assert_array_equal(got, [-xi[1], -xi[0], [0, 0, 0]])
    h2 = ContactHistory()
    h2.load_state_dict(h.state_dict())
    np.testing.assert_array_equal(h2.match(np.array([5]), np.array([2]), 10)[0], xi[:1])


def test_projection_keeps_length_and_is_tangential():
    rng = np.random.default_rng(0)
    xi, e = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    p = project_tangential(xi, e)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), np.linalg.norm(xi, axis=1))
    np.testing.assert_allclose(np.einsum("ca,ca->c", p, e), 0, atol=1e-12)


# ---------------------------------------------------------------------- analytic


def test_pressed_pair_reaches_the_spring_overlap():
    """A constant force F presses the spheres into the roughness layer by F / k_n."""
    law = FrictionalContact(kn=KN, mu=0.5, delta_c=DELTA)
    s, _ = run_pair(law, Push(f=1.0), 300)
    gap = np.linalg.norm(s.positions[0] - s.positions[1]) - 2.0
    assert gap == pytest.approx(DELTA - 1.0 / KN, abs=1e-8)
    assert law.contact_record["fn"][0] == pytest.approx(1.0, rel=1e-5)
    # the spring carries F at F / (k_n delta_c) of its capacity
    assert law.contact_record["load"][0] == pytest.approx(1.0 / (KN * DELTA), rel=1e-5)


def test_below_the_coulomb_limit_the_pair_sticks():
    law = FrictionalContact(kn=KN, mu=0.5, delta_c=DELTA)
    s, _ = run_pair(law, Push(f=1.0, ft=0.3), 300)
    rec = law.contact_record
    assert not rec["slide"][0]
    # at rest, the contact force balances the load
    np.testing.assert_allclose(rec["force"][0], [1.0, -0.3, 0.0], atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(rec["ft"][0]), 0.3, rtol=1e-3)
    assert np.abs(s.velocities[0]).max() < 1e-9
    # the spring holds the tangential load: k_t |xi| = F_t
    xi = law.history.xi[0]
    assert law.k_t * np.linalg.norm(xi) == pytest.approx(0.3, rel=1e-4)


def test_above_the_coulomb_limit_the_pair_slides_at_mu_fn():
    law = FrictionalContact(kn=KN, mu=0.5, delta_c=DELTA)
    s, _ = run_pair(law, Push(f=1.0, ft=0.8), 100)
    rec = law.contact_record
    assert rec["slide"][0]
    assert np.linalg.norm(rec["ft"][0]) == pytest.approx(0.5 * rec["fn"][0], rel=1e-12)
    assert s.velocities[0, 1] > 1e-3  # it moves along the tangential load
    assert law.k_t * np.linalg.norm(law.history.xi[0]) <= 0.5 * rec["fn"][0] * (1 + 1e-12)


def test_frictionless_and_critical_load_have_no_tangential_force():
    for law in (FrictionalContact(kn=KN, mu=0.0, delta_c=DELTA),
                FrictionalContact(kn=KN, mu=0.5, f_cl=2.0, delta_c=DELTA)):
        s, _ = run_pair(law, Push(f=1.0, ft=0.1), 100)
        rec = law.contact_record
        assert len(rec["fn"]) == 1 and not rec["fric"][0]
        np.testing.assert_array_equal(rec["ft"], 0.0)
        assert s.velocities[0, 1] > 0  # nothing holds the tangential load
    # above the critical load friction acts
    law = FrictionalContact(kn=KN, mu=0.5, f_cl=0.5, delta_c=DELTA)
    run_pair(law, Push(f=1.0, ft=0.1), 300)
    assert law.contact_record["fric"][0]


def test_critical_load_caps_friction_at_mu_times_the_excess_load():
    """Seto et al. 2013 / Mari et al. 2014 (their code): above F_CL the tangential
    force is bounded by mu (F_n - F_CL). A load F = 1 pressed with F_t = 0.35,
    mu = 0.5, F_CL = 0.5: the bound mu (F_n - F_CL) = 0.25 makes it slide at 0.25;
    with the full cap mu F_n = 0.5 it sticks and carries 0.35."""
    law = FrictionalContact(kn=KN, mu=0.5, f_cl=0.5, delta_c=DELTA)
    assert law.cap == "excess"
    s, _ = run_pair(law, Push(f=1.0, ft=0.35), 300)
    rec = law.contact_record
    assert rec["fric"][0] and rec["slide"][0]
    assert np.linalg.norm(rec["ft"][0]) == pytest.approx(0.5 * (rec["fn"][0] - 0.5),
                                                        rel=1e-12)
    assert rec["fn"][0] == pytest.approx(1.0, rel=1e-2)  # sliding: lubrication shares the load
    assert s.velocities[0, 1] > 1e-3
    full = FrictionalContact(kn=KN, mu=0.5, f_cl=0.5, delta_c=DELTA, cap="full")
    s, _ = run_pair(full, Push(f=1.0, ft=0.35), 300)
    rec = full.contact_record
    assert rec["fric"][0] and not rec["slide"][0]
    np.testing.assert_allclose(rec["force"][0], [1.0, -0.35, 0.0], atol=1e-8)
    # the bound itself, and the two caps agree without a critical load
    np.testing.assert_allclose(law.coulomb_limit([0.2, 0.5, 0.9]), [0.0, 0.0, 0.2])
    np.testing.assert_allclose(full.coulomb_limit([0.2, 0.5, 0.9]), [0.0, 0.0, 0.45])
    a = FrictionalContact(kn=KN, mu=0.7, delta_c=DELTA)
    b = FrictionalContact(kn=KN, mu=0.7, delta_c=DELTA, cap="full")
    np.testing.assert_array_equal(a.coulomb_limit([0.0, 0.3, 2.0]),
                                  b.coulomb_limit([0.0, 0.3, 2.0]))


def test_unknown_cap_is_a_scene_error():
    from lubdyn.errors import SceneError
    with pytest.raises(SceneError, match="cap"):
        FrictionalContact(kn=KN, cap="half").check("interactions[2]")


# ---------------------------------------------------------------------- conservation


def dense_cluster(seed, n=10):
    """A random tree of unequal spheres (radii 0.8-1.2), each touching its parent
    inside the roughness layer, with random velocities and spins."""
    return contact_cluster(seed, n, centre=30.0, box=60.0, delta=DELTA)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 10_000), mu=st.sampled_from([0.0, 0.3, 1.0]),
       f_cl=st.sampled_from([0.0, 0.5]), rotation=st.booleans())
def test_momentum_cone_and_tangency(seed, mu, f_cl, rotation):
    """Exact linear and angular momentum with contacts (and lubrication); the
    applied tangential force never leaves the Coulomb cone; stretches stay
    tangential."""
    s = dense_cluster(seed)
    if not rotation:
        s = State.from_arrays(s.positions, s.radii, s.box, velocities=s.velocities,
                              rotation=False)
    law = FrictionalContact(kn=KN, mu=mu, f_cl=f_cl, delta_c=DELTA, gamma_n=0.5,
                            gamma_t=0.2)
    model = ForceModel([BallMelroseLubrication(viscosity=1.0), law], BruteForce(skin=0.5))
    model.setup(s)
    integ = SemiImplicit(5e-3)
    integ.setup(model, s)
    centre = s.positions.mean(0)

    def totals():
        m = s.masses[:, None]
        p = (m * s.velocities).sum(0)
        L = np.cross(s.positions - centre, m * s.velocities).sum(0)
        if rotation:
            L = L + (s.inertia[:, None] * s.omegas).sum(0)
        return p, L

    p0, L0 = totals()
    seen = 0
    for _ in range(6):
        integ.step(s, model)
        rec = law.contact_record
        seen += len(rec["i"])
        ftn = np.linalg.norm(rec["ft"], axis=1)
        assert np.all(ftn <= law.coulomb_limit(rec["fn"]) * (1 + 1e-12) + 1e-300)
        np.testing.assert_allclose(np.einsum("ca,ca->c", rec["ft"], rec["e"]), 0,
                                   atol=1e-12 * (1 + ftn.max(initial=0)))
        if len(law.history):
            kk = law._now.k
            e = model.geometry.e[kk][law._now.fric]
            xi = law.history.match(model.geometry.i[kk], model.geometry.j[kk], s.n)[0]
            xi = xi[law._now.fric]
            assert np.all(np.abs(np.einsum("ca,ca->c", xi, e)) <= 1e-12 + 0.0)
    p1, L1 = totals()
    scale = float(np.abs(s.masses[:, None] * s.velocities).sum()) + 1.0
    np.testing.assert_allclose(p1, p0, atol=1e-11 * scale)
    if rotation:  # without spins the pair torques are not balanced (as for lubrication)
        np.testing.assert_allclose(L1, L0, atol=1e-11 * scale * 100)
    assert seen > 0


def test_explicit_integrator_gets_the_contact_forces():
    """Euler sees the same springs (the pressed pair settles at F/k_n and the
    tangential spring holds the load; a tangential dashpot damps it)."""
    law = FrictionalContact(kn=KN, mu=0.5, delta_c=DELTA, gamma_t=50.0)
    s = anchored_pair()
    model = ForceModel([BallMelroseLubrication(viscosity=1.0), law, Push(f=1.0, ft=0.2)],
                       BruteForce(skin=0.5))
    model.setup(s)
    integ = Euler(2e-3)
    for _ in range(1500):
        integ.step(s, model)
    gap = np.linalg.norm(s.positions[0] - s.positions[1]) - 2.0
    assert gap == pytest.approx(DELTA - 1.0 / KN, abs=1e-7)
    # at rest the contact force (spring normal and tangential) balances the load
    np.testing.assert_allclose(law.contact_record["force"][0], [1.0, -0.2, 0.0], atol=1e-6)
    assert np.abs(s.velocities[0]).max() < 1e-6


def test_explicit_forces_without_any_pair_in_reach():
    """A contact law in a dilute state (no pair in reach): total_forces still works."""
    s = State.from_arrays([[5.0, 5, 5], [15.0, 15, 15]], radii=1.0,
                          box=Box((30.0,) * 3, periodic_z=True))
    model = ForceModel([FrictionalContact(kn=KN)], BruteForce(skin=0.5))
    model.setup(s)
    model.prepare(s)
    f, t, pf, wf = model.total_forces(s, s.velocities, s.omegas, True)
    np.testing.assert_array_equal(f, 0.0)
    np.testing.assert_array_equal(t, 0.0)
    assert pf is None  # no pairs: no pair forces (as without the contact law)

"""Anderson acceleration of the iterated semi-implicit step.

The mixing kernel matches its NumPy reference; on a linear map it finds the fixed
point in about as many iterations as the dimension (type II Anderson with enough
memory is GMRES on the map); in the step it converges to the solution of the plain
iteration (frictionless and frictional, at a tight tolerance), needs fewer passes
on a stiff frictional box, and keeps linear and angular momentum to round-off (each
mixed state is an affine combination of momentum-conserving iterates).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn import Simulation
from lubdyn.integrators.anderson import Anderson, AndersonReference
from lubdyn.integrators.semi_implicit import SemiImplicit
from lubdyn.interactions import BallMelroseLubrication, DLVORepulsion
from lubdyn.neighbours import BruteForce
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import (
    check_checkpoint_round_trip,
    check_momentum,
    check_threads_bit_identical,
    example_scene,
    integrator_factory,
)
from test_integrators import _cluster


def _affine_map(rng, n):
    """x -> A x + b with A symmetric, eigenvalues in (-0.95, 0.95) (a contraction)."""
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    lam = rng.uniform(-0.95, 0.95, n)
    lam[0] = 0.95  # one slow mode, as in the stiff clusters
    return (q * lam) @ q.T, rng.normal(size=n)


@pytest.mark.parametrize("memory", [1, 3, 5])
def test_mixing_kernel_matches_the_numpy_reference(memory):
    rng = np.random.default_rng(memory)
    sizes = (12, 12, 45, 6)  # velocities, angular velocities, pair and wall impulses
    A, b = _affine_map(rng, sum(sizes))
    states = []
    for cls in (Anderson, AndersonReference):
        arrays = [np.zeros(s) for s in sizes]
        acc = cls(memory)
        acc.begin(arrays, 2, (0.5, 2.0))
        seq = []
        for _ in range(25):
            x = np.concatenate(arrays)
            y = A @ x + b  # the "pass"
            lo = 0
            for a in arrays:
                a[:] = y[lo:lo + a.size]
                lo += a.size
            acc.after()
            seq.append(np.concatenate(arrays))
        states.append((np.array(seq), acc.mixed, acc.restarts))
    (sa, ma, ra), (sb, mb, rb) = states
    assert ma == mb > 10 and ra == rb
    assert np.allclose(sa, sb, rtol=0, atol=1e-9 * np.abs(sb).max())


def test_on_a_linear_map_it_finds_the_fixed_point_like_gmres():
    """Dimension 5, memory 6: the residual is gone after about 6 iterations, where
    the plain iteration (slowest mode 0.95) has hardly started."""
    rng = np.random.default_rng(7)
    A, b = _affine_map(rng, 5)
    x_star = np.linalg.solve(np.eye(5) - A, b)
    x = np.zeros(5)
    acc = Anderson(6)
    acc.begin([x], 1, (1.0,))
    plain = np.zeros(5)
    for _ in range(8):
        x[:] = A @ x + b
        acc.after()
        plain = A @ plain + b
    assert np.abs(x - x_star).max() < 1e-8 * np.abs(x_star).max()
    assert np.abs(plain - x_star).max() > 0.1 * np.abs(x_star).max()


def test_the_safeguard_restarts_when_a_mixed_iterate_does_worse():
    """A map that doubles every change after the first mixed iterate: the mixed
    iterate's residual grows, so the history is dropped."""
    x = np.zeros(3)
    acc = Anderson(3)
    acc.begin([x], 1, (1.0,))
    step = np.array([1.0, 0.5, 0.25])
    for k in range(6):
        x[:] = x + step * (0.5 ** k if acc.mixed == 0 else 4.0 ** k)
        acc.after()
    assert acc.mixed >= 1 and acc.restarts >= 1


def _one_step_velocities(scene, acceleration, tol=1e-10):
    scene = dict(scene, integrator=dict(scene["integrator"], acceleration=acceleration,
                                        iteration_tolerance=tol, iterations=20000))
    sim = build_simulation(load_scene(scene))
    sim.run(steps=3)
    return sim.state.velocities.copy(), sim.state.omegas.copy(), sim.integrator


@pytest.mark.parametrize("contact", [None, {"kn": 1e5, "mu": 1.0, "delta_c": 1e-2}],
                         ids=["frictionless", "frictional"])
def test_the_step_converges_to_the_plain_iteration_solution(contact):
    scene = example_scene("lees_edwards", size=8, phi=0.5, seed=2, shear_rate=1.0,
                          contact=contact, observables=None,
                          integrator={"type": "semi_implicit", "dt": 5e-3}, steps=3)
    v0, w0, plain = _one_step_velocities(scene, "none")
    v1, w1, acc = _one_step_velocities(scene, "anderson")
    assert plain.acceleration == "none" and acc.acceleration == "anderson"
    assert acc._anderson.mixed > 0
    assert np.abs(v1 - v0).max() < 1e-7  # gdot a = 1
    assert np.abs(w1 - w0).max() < 1e-7


def test_a_stiff_frictional_box_needs_fewer_passes():
    """phi 0.52 with sticking contacts at dt 5e-3 (the stability suite's box): the
    accelerated iteration reaches the same tolerance in fewer passes."""
    scene = example_scene("lees_edwards", size=8, phi=0.52, seed=2, shear_rate=1.0,
                          contact={"kn": 1e6, "mu": 1.0, "delta_c": 1e-2},
                          observables=None,
                          integrator={"type": "semi_implicit", "dt": 5e-3}, steps=40)
    passes = {}
    for acc in ("none", "anderson"):
        d = dict(scene, integrator=dict(scene["integrator"], acceleration=acc))
        sim = build_simulation(load_scene(d))
        sim.run(steps=40)
        passes[acc] = sim.integrator.iterations_done
    assert passes["anderson"] < 0.8 * passes["none"]


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 16), memory=st.integers(1, 6))
def test_linear_and_angular_momentum_are_exact(seed, n, memory):
    st_ = _cluster(seed, n, spread=3.5, min_distance=2.02)  # packed closer
    p0, L0 = st_.linear_momentum(), st_.angular_momentum()
    integ = SemiImplicit(1e-2, acceleration="anderson", anderson_memory=memory,
                         iteration_tolerance=1e-8)
    sim = Simulation(st_, [BallMelroseLubrication(8.46, 3.0), DLVORepulsion(8.4318e-3, 1000.0)],
                     integ, neighbours=BruteForce(skin=0.3))
    sim.run(steps=10)
    mv = st_.masses[:, None] * st_.velocities
    pscale = np.abs(mv).sum() + 1.0
    lscale = (np.abs(np.cross(st_.positions, mv)).sum()
              + np.abs(st_.inertia[:, None] * st_.omegas).sum() + 1.0)
    assert np.allclose(st_.linear_momentum(), p0, rtol=0, atol=1e-13 * pscale * 10)
    assert np.allclose(st_.angular_momentum(), L0, rtol=0, atol=1e-13 * lscale * 10)


def test_the_integrator_contracts_hold():
    """Momentum on the contracts' free cluster, two threads bit for bit one thread
    (the mixing is serial and the threaded pass is the serial pass), and a resume
    from a checkpoint bit for bit (the mixer starts afresh in every solve)."""
    f = integrator_factory({"type": "semi_implicit", "dt": 1e-2, "acceleration": "anderson"})
    check_momentum(f)
    check_threads_bit_identical(f)
    check_checkpoint_round_trip(f, steps=4, more=4)


def test_options_are_checked_and_reported():
    with pytest.raises(ValueError, match="acceleration"):
        SemiImplicit(1e-3, acceleration="chebyshev")
    with pytest.raises(ValueError, match="anderson_memory"):
        SemiImplicit(1e-3, anderson_memory=0)
    assert SemiImplicit(1e-3).describe()["acceleration"] == "none"
    d = SemiImplicit(1e-3, acceleration="anderson", anderson_memory=4).describe()
    assert (d["acceleration"], d["anderson_memory"]) == ("anderson", 4)
    # not with a single pass per sub-step: nothing to mix
    single = SemiImplicit(1e-3, acceleration="anderson", iterations=1)
    assert single.acceleration == "none" and math.isclose(single.dt, 1e-3)


def test_a_scene_names_it():
    scene = example_scene("lees_edwards", size=8, phi=0.4, seed=1, observables=None,
                          integrator={"type": "semi_implicit", "dt": 5e-3,
                                      "acceleration": "anderson", "anderson_memory": 2})
    sim = build_simulation(load_scene(scene))
    assert sim.integrator.acceleration == "anderson"
    assert sim.integrator._anderson.memory == 2
    default = build_simulation(load_scene(example_scene("lees_edwards", size=8, phi=0.4,
                                                        observables=None)))
    assert default.integrator.acceleration == "none"


def _after_one_step(scene):
    sim = build_simulation(load_scene(scene))
    sim.run(steps=1)  # the automatic choice is made when the run starts (setup)
    return sim.integrator


def test_scenes_with_contacts_default_to_it_and_none_switches_it_off():
    """With a contact law (frictional, or mu = 0: one solver along a critical-load
    flow curve) the default is Anderson; without one, and with "none", plain."""
    fr = example_scene("lees_edwards", size=8, phi=0.5, seed=2, observables=None,
                       contact={"kn": 1e5, "mu": 1.0, "delta_c": 1e-2},
                       integrator={"type": "semi_implicit", "dt": 2e-3}, steps=1)
    integ = _after_one_step(fr)
    assert integ.acceleration == "anderson" and integ._anderson.mixed > 0
    off = dict(fr, integrator=dict(fr["integrator"], acceleration="none"))
    assert _after_one_step(off).acceleration == "none"
    smooth = example_scene("lees_edwards", size=8, phi=0.5, seed=2, observables=None,
                           contact={"kn": 1e5, "mu": 0.0, "delta_c": 1e-2},
                           integrator={"type": "semi_implicit", "dt": 2e-3}, steps=1)
    assert _after_one_step(smooth).acceleration == "anderson"
    bare = example_scene("lees_edwards", size=8, phi=0.5, seed=2, observables=None,
                         integrator={"type": "semi_implicit", "dt": 2e-3}, steps=1)
    assert _after_one_step(bare).acceleration == "none"

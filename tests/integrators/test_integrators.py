"""Integrators: conservation, analytic squeeze laws, convergence in dt."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from lubdyn import Box, Simulation, State, Walls
from lubdyn.integrators import Euler, SemiImplicit, VelocityVerlet
from lubdyn.interactions import (
    BallMelroseLubrication,
    ConstantForce,
    DLVORepulsion,
    WallLubrication,
)
from lubdyn.interactions.lubrication import squeeze_coefficient
from lubdyn.neighbours import BruteForce

ETA = 8.46
M = 4 / 3 * math.pi


def _cluster(seed, n, spread=6.0, L=40.0, min_distance=2.05):
    """``n`` unit spheres at random in a cube of half-width ``spread`` [a] at the
    centre of a periodic box of edge ``L`` [a], centres at least ``min_distance``
    apart, random velocities and spins (standard deviation 0.5). Shared with
    test_anderson.py."""
    rng = np.random.default_rng(seed)
    pos = []
    while len(pos) < n:
        p = L / 2 + rng.uniform(-spread, spread, 3)
        if all(np.linalg.norm(p - q) > min_distance for q in pos):
            pos.append(p)
    box = Box((L, L, L), periodic_z=True)
    st_ = State.from_arrays(np.array(pos), 1.0, box, velocities=rng.normal(0, 0.5, (n, 3)),
                            omegas=rng.normal(0, 0.5, (n, 3)))
    return st_


def _laws():
    return [BallMelroseLubrication(ETA, 3.0), DLVORepulsion(8.4318e-3, 1000.0)]


INTEGRATORS = {
    "semi_implicit": lambda: SemiImplicit(1e-4),   # the default: iterated, one sub-step
    "semi_implicit_monitored": lambda: SemiImplicit(1e-4, control="monitored"),
    "semi_implicit_published": lambda: SemiImplicit(1e-4, control="published"),
    "velocity_verlet": lambda: VelocityVerlet(2e-5),
    "euler": lambda: Euler(2e-5),
}


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
@given(seed=st.integers(0, 2**31), n=st.integers(2, 25))
def test_linear_momentum_conserved(name, seed, n):
    st_ = _cluster(seed, n)
    p0 = st_.linear_momentum()
    sim = Simulation(st_, _laws(), INTEGRATORS[name](), neighbours=BruteForce(skin=0.3))
    sim.run(steps=20)
    scale = np.abs(st_.masses[:, None] * st_.velocities).sum() + 1.0
    assert np.allclose(st_.linear_momentum(), p0, atol=1e-13 * scale * 20)


@pytest.mark.parametrize("control", ["monitored", "published"])
@given(seed=st.integers(0, 2**31), n=st.integers(2, 25))
def test_semi_implicit_conserves_angular_momentum(control, seed, n):
    st_ = _cluster(seed, n)
    L0 = st_.angular_momentum()
    sim = Simulation(st_, _laws(), SemiImplicit(1e-3, control=control),
                     neighbours=BruteForce(skin=0.3))
    sim.run(steps=20)
    scale = (np.abs(np.cross(st_.positions, st_.masses[:, None] * st_.velocities)).sum()
             + np.abs(st_.inertia[:, None] * st_.omegas).sum() + 1.0)
    assert np.allclose(st_.angular_momentum(), L0, atol=1e-13 * scale * 20)


def _two_spheres(gap0, force, integrator, rotation=False, repulsion=False, rdelta=1e-3,
                 eta=ETA):
    L = 40.0
    pos = np.array([[20.0, 20.0, 15.0], [20.0, 20.0, 17.0 + gap0]])
    box = Box((L, L, L), periodic_z=True)
    st_ = State.from_arrays(pos, 1.0, box, rotation=rotation)
    laws = [BallMelroseLubrication(eta, 3.0, rdelta),
            ConstantForce(particles=(0, 1), forces=((0, 0, force), (0, 0, -force)))]
    if repulsion:
        laws.append(DLVORepulsion(8.4318e-3, 1000.0))
    return Simulation(st_, laws, integrator, neighbours=BruteForce(skin=0.2))


def _squeeze_reference(gap0, force, t_end, times, rdelta=1e-3):
    """ds/dt = w, dw/dt = -(2/m)(F + asq(s) w): the pair's relative motion."""

    def rhs(t, y):
        s, w = y
        return [w, -(2.0 / M) * (force + squeeze_coefficient(s, 1.0, ETA, rdelta) * w)]

    sol = solve_ivp(rhs, (0, t_end), [gap0, 0.0], method="Radau", rtol=1e-11, atol=1e-14,
                    t_eval=times, dense_output=True)
    return sol.y[0]


@pytest.mark.parametrize("integ", ["semi_implicit", "velocity_verlet", "euler"])
def test_two_spheres_follow_the_squeeze_law(integ):
    gap0, force, dt, nsteps = 0.2, 20.0, 1e-4, 12000
    # one sweep per step: the exact pair update (the default iterated step at its
    # tolerance 1e-3, relative to |V| without an imposed rate, leaves ~1e-3 of the
    # velocity, 0.5 % in the gap here; at tolerance 1e-6 it matches to 1e-5)
    make = {"semi_implicit": lambda: SemiImplicit(dt, control="fixed", iterations=1),
            "velocity_verlet": lambda: VelocityVerlet(dt), "euler": lambda: Euler(dt)}[integ]
    sim = _two_spheres(gap0, force, make())
    gaps, times = [], []
    for _ in range(6):
        sim.run(steps=nsteps // 6)
        st_ = sim.state
        gaps.append(st_.positions[1, 2] - st_.positions[0, 2] - 2.0)
        times.append(st_.time)
    ref = _squeeze_reference(gap0, force, times[-1], times)
    assert gaps[-1] < 0.8 * gap0  # it really moved
    assert np.allclose(gaps, ref, rtol=2e-3)


def test_sphere_approaching_a_wall_follows_the_wall_law():
    lz, h0, force, dt = 30.0, 0.3, 60.0, 1e-4
    box = Box((20.0, 20.0, lz))
    st_ = State.from_arrays(np.array([[10.0, 10.0, 1.0 + h0]]), 1.0, box, rotation=False)
    sim = Simulation(st_, [WallLubrication(ETA), ConstantForce(force=(0, 0, -force))],
                     SemiImplicit(dt, control="fixed", iterations=1), boundary=Walls(0.0))
    hs, ts = [], []
    for _ in range(5):
        sim.run(steps=1500)
        hs.append(sim.state.positions[0, 2] - 1.0)
        ts.append(sim.state.time)

    def rhs(t, y):
        h, v = y
        kn = 6 * math.pi * ETA * (1 / h + 0.2 * math.log(1 / h) + 0.971264)
        return [v, (-force - kn * v) / M]

    sol = solve_ivp(rhs, (0, ts[-1]), [h0, 0.0], method="Radau", rtol=1e-11, atol=1e-14,
                    t_eval=ts)
    assert hs[-1] < 0.9 * h0
    assert np.allclose(hs, sol.y[0], rtol=2e-3)


def _gap_error(make, dt, t_end=0.05, gap0=0.3, force=1.0):
    sim = _two_spheres(gap0, force, make(dt))
    sim.run(steps=int(round(t_end / dt)))
    gap = sim.state.positions[1, 2] - sim.state.positions[0, 2] - 2.0
    ref = _squeeze_reference(gap0, force, t_end, [t_end])[0]
    return abs(gap - ref)


@pytest.mark.parametrize("name,make,lo,hi", [
    ("euler", lambda dt: Euler(dt), 0.8, 1.3),
    ("semi_implicit", lambda dt: SemiImplicit(dt, control="fixed", iterations=1), 0.8, 1.3),
    ("velocity_verlet", lambda dt: VelocityVerlet(dt), 0.8, 2.3),
])
def test_observed_order_of_convergence(name, make, lo, hi):
    dts = [4e-4, 2e-4, 1e-4]
    errs = [_gap_error(make, dt) for dt in dts]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > lo) and np.all(orders < hi), (name, errs, orders)


def test_explicit_and_semi_implicit_agree_as_dt_shrinks():
    """A small sheared suspension: VV and SI trajectories converge to each other."""
    diffs = []
    for dt in (2e-4, 1e-4, 5e-5):
        finals = []
        for integ in (SemiImplicit(dt, control="fixed", iterations=1), VelocityVerlet(dt)):
            st_ = _cluster(7, 20, spread=4.0)
            sim = Simulation(st_, _laws(), integ, neighbours=BruteForce(skin=0.3))
            sim.run(steps=int(round(0.02 / dt)))
            finals.append(st_.velocities.copy())
        diffs.append(np.abs(finals[0] - finals[1]).max())
    assert diffs[2] < diffs[1] < diffs[0]
    assert diffs[2] < 0.6 * diffs[0]


def test_kinetic_energy_decays_without_driving():
    st_ = _cluster(3, 20, spread=4.0)
    ke0 = 0.5 * np.sum(st_.masses[:, None] * st_.velocities**2)
    sim = Simulation(st_, [BallMelroseLubrication(ETA, 3.0)], SemiImplicit(1e-3),
                     neighbours=BruteForce(skin=0.3))
    kes = []
    for _ in range(5):
        sim.run(steps=20)
        kes.append(0.5 * np.sum(st_.masses[:, None] * st_.velocities**2))
    assert kes[0] < ke0 and np.all(np.diff(kes) <= 1e-12)


def test_pressed_pair_settles_at_repulsion_equilibrium_from_above():
    """Constant force F against the DLVO repulsion: gap -> h* with f(h*) = F."""
    f0, tau, force = 8.4318e-3, 1000.0, 5.0
    # F = f0 tau x/(1-x), x = exp(-tau h) -> x = F/(F + f0 tau)
    h_star = -math.log(force / (force + f0 * tau)) / tau
    # dt = 5e-3 is far beyond the explicit limit of the repulsion (implicit stiffness)
    sim = _two_spheres(0.05, force, SemiImplicit(5e-3), repulsion=True, rdelta=1e-4, eta=1.0)
    gaps = []
    for _ in range(200):
        sim.run(steps=40)
        gaps.append(sim.state.positions[1, 2] - sim.state.positions[0, 2] - 2.0)
    gaps = np.array(gaps)
    assert np.all(gaps > 0)
    assert gaps.min() > 0.98 * h_star  # approaches from above, no overshoot through it
    assert gaps[-1] == pytest.approx(h_star, rel=1e-3)

"""No phantom walls: a box periodic in z has no walls, from Python as from scenes.

``DLVORepulsion`` repels from walls by default (``walls = True``). A scene with
``boundary = "lees_edwards"`` or ``"none"`` switches that off; a
:class:`~lubdyn.Simulation` built in Python must do the same, or it would push
particles away from z = 0 and z = Lz of a periodic box (momentum not conserved)
and report a sphere across z = 0 as "crossed a wall".
"""

from __future__ import annotations

import numpy as np
import pytest

from lubdyn import Box, Simulation, State
from lubdyn.boundaries import LeesEdwards
from lubdyn.integrators import SemiImplicit, VelocityVerlet
from lubdyn.interactions import BallMelroseLubrication, DLVORepulsion, WallLubrication
from lubdyn.neighbours import BruteForce

ETA = 8.46
L = 8.0


def _state(periodic_z: bool, seed: int = 0, near_edge: bool = True) -> State:
    """Eight spheres on a loose lattice, the first centred at z = 0.5 (across z = 0
    when periodic; a wall gap of -0.5 if z = 0 were a wall), random velocities."""
    rng = np.random.default_rng(seed)
    pos = np.array([[x, y, z] for x in (1.5, 5.5) for y in (1.5, 5.5) for z in (2.0, 5.5)])
    pos += rng.uniform(-0.3, 0.3, pos.shape)
    if near_edge:
        pos[0, 2] = 0.5
    vel = rng.normal(0.0, 0.05, pos.shape)
    return State.from_arrays(pos, 1.0, Box((L, L, L), periodic_z=periodic_z),
                             velocities=vel, omegas=rng.normal(0.0, 0.05, pos.shape))


def _laws():
    return [BallMelroseLubrication(ETA, 3.0), DLVORepulsion(8.4318e-3, 1000.0)]


@pytest.mark.parametrize("make", [lambda: SemiImplicit(1e-3), lambda: VelocityVerlet(1e-4)],
                         ids=["semi_implicit", "velocity_verlet"])
def test_periodic_box_without_boundary_has_no_walls(make):
    st = _state(periodic_z=True)
    p0 = st.linear_momentum().copy()
    sim = Simulation(st, _laws(), make(), neighbours=BruteForce(skin=0.3))
    sim.run(steps=200)            # no "particle crossed a wall"
    assert not sim.model.has_walls and not sim.model.has_wall_pairs
    # pair forces only: total momentum is conserved to round-off
    p1 = sim.state.linear_momentum()
    scale = float(np.sum(sim.state.masses)) * 0.05
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-12 * scale)
    (_, _), (wgap, _) = sim.model.min_gaps()
    assert wgap == np.inf


def test_a_sphere_across_z0_interacts_with_its_periodic_neighbour():
    """The pair across the periodic z boundary is found (distance through z = 0)."""
    st = _state(periodic_z=True, near_edge=False)
    st.positions[0] = [3.0, 3.0, 0.2]
    st.positions[1] = [3.0, 3.0, L - 1.9]     # gap 0.1 through z = 0
    sim = Simulation(st, _laws(), SemiImplicit(1e-3), neighbours=BruteForce(skin=0.3))
    sim.run(steps=1)
    g = sim.model.geometry
    pairs = {(int(a), int(b)) for a, b in zip(g.i[:g.n], g.j[:g.n], strict=True)}
    assert (0, 1) in pairs or (1, 0) in pairs


def test_lees_edwards_from_python_has_no_walls():
    st = _state(periodic_z=True)
    sim = Simulation(st, _laws(), SemiImplicit(1e-3), boundary=LeesEdwards(0.05),
                     neighbours=BruteForce(skin=0.3))
    sim.run(steps=20)
    assert not sim.model.has_walls


def test_a_wall_only_law_in_a_periodic_box_is_refused():
    st = _state(periodic_z=True)
    sim = Simulation(st, [*_laws(), WallLubrication(ETA)], SemiImplicit(1e-3),
                     neighbours=BruteForce(skin=0.3))
    with pytest.raises(ValueError, match="periodic in z and has no walls"):
        sim.run(steps=1)


def test_a_bounded_box_keeps_its_walls():
    """Without a boundary object a box bounded in z still has walls at rest, and the
    repulsion acts at them (the quiescent case)."""
    st = _state(periodic_z=False, near_edge=False)
    st.positions[0, 2] = 1.0005               # wall gap 5e-4: inside the wall reach
    st.velocities[0] = [0.0, 0.0, -0.01]
    sim = Simulation(st, _laws(), SemiImplicit(1e-3), neighbours=BruteForce(skin=0.3))
    sim.run(steps=50)
    assert sim.model.has_walls and sim.model.has_wall_pairs
    assert sim.state.positions[0, 2] - 1.0 > 0          # held off the wall
    assert sim.state.linear_momentum()[2] > -0.01 * sim.state.masses[0] + 1e-6

"""The gap floor of the iterated step: plain passes instead of a gap halved to zero.

An over-relaxed Gauss-Seidel iterate that stops at its cap leaves every pair a
velocity error of the order of the last impulse change. At a gap g that error
dwarfs g/dt, the gap limiter clamps the closing velocity to half the gap every
step, and the gap halves until the position rounds onto the wall (the Table 3
crossings at dt 2e-2, docs/stability.md). Below the floor (1e-9 a) the step
finishes with plain (omega = 1) passes that solve each pair exactly.
"""

import numpy as np
import pytest

from lubdyn.errors import InstabilityError
from lubdyn.scene import build_simulation, load_scene


def _pressed_sphere(n: int = 1, force: float = 500.0, gap: float = 1e-8) -> dict:
    """``n`` spheres stacked on the bottom wall, the lowest at ``gap``, pushed down
    hard; an iteration capped at 4 passes and strongly over-relaxed, so that the
    iterate is far from the exact step when the cap stops it."""
    pos = [[4.0, 4.0, 1.0 + gap + 2.0001 * k] for k in range(n)]
    return {"box": {"lengths": [8.0, 8.0, 8.0], "boundary": "walls"},
            "flow": {"shear_rate": 0.0}, "fluid": {"viscosity": 1.0},
            "particles": {"positions": pos, "radius": 1.0, "rotation": False},
            "interactions": [{"type": "lubrication", "viscosity": 1.0},
                             {"type": "repulsion", "f0": 1e-2, "tau": 1000.0, "walls": True},
                             {"type": "wall_lubrication", "viscosity": 1.0},
                             {"type": "constant_force", "force": [0.0, 0.0, -force]}],
            "integrator": {"type": "semi_implicit", "dt": 2e-2, "control": "fixed",
                           "iterations": 2, "relaxation": 1.9, "velocity_scale": 1.0}}


def _sim(scene: dict, floor: bool = True):
    sim = build_simulation(load_scene(scene))
    sim.setup()
    if not floor:
        sim.integrator.gap_floor = 0.0  # the step before the floor existed
    return sim


def test_without_the_floor_the_limiter_halves_the_gap_onto_the_wall():
    sim = _sim(_pressed_sphere(), floor=False)
    with pytest.raises(InstabilityError, match="crossed a wall"):
        sim.run(steps=100)
    assert sim.integrator.gap_resolved == 0


def test_the_floor_keeps_a_pressed_sphere_off_the_wall():
    sim = _sim(_pressed_sphere())
    assert sim.integrator.gap_floor == pytest.approx(1e-9)
    sim.run(steps=100)
    (_, _), (wall_gap, _) = sim.model.gaps_now(sim.state)
    assert wall_gap > 1e-6  # the repulsion has opened the gap again
    assert sim.integrator.gap_resolved >= 1


@pytest.mark.parametrize("n, force", [(1, 500.0), (1, 5000.0), (2, 500.0), (2, 5000.0)])
def test_momentum_is_exact_across_the_plain_passes(n, force):
    """Every pass is a sum of equal-and-opposite pair impulses: the particles'
    momentum changes by the body force and the wall impulses only, also in the
    steps that needed the plain passes."""
    sim = _sim(_pressed_sphere(n, force))
    st, si, model = sim.state, sim.integrator, sim.model
    body = np.array([0.0, 0.0, -force * n])
    resolved_steps = 0
    for _ in range(60):
        before = si.gap_resolved
        p0 = st.linear_momentum()
        info = si.step(st, model, want_pair_forces=True)
        dp = st.linear_momentum() - p0
        expected = si.dt * (body - info.wall_force.sum(axis=0))
        assert np.allclose(dp, expected, rtol=0, atol=1e-12 * max(1.0, np.abs(expected).max()))
        resolved_steps += si.gap_resolved - before
    assert resolved_steps >= 1


def test_ordinary_steps_never_reach_the_floor():
    """A resolved suspension near a wall: the floor never acts, nothing is counted."""
    sim = _sim(_pressed_sphere(2, 5.0, gap=1e-3))
    sim.run(steps=50)
    assert sim.integrator.gap_resolved == 0 and sim.integrator.uncertified == 0


def test_the_summary_counts_the_plain_pass_steps():
    from lubdyn.io import simulation_summary

    sim = _sim(_pressed_sphere())
    sim.run(steps=40)
    s = simulation_summary(sim)
    assert s["gap_resolved_steps"] == sim.integrator.gap_resolved >= 1
    assert s["uncertified_projections"] == sim.integrator.uncertified

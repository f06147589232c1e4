"""Lees-Edwards boundaries: sheared runs of every integrator, the neighbour lists
across the sliding images, the velocity profile, the stress and the momentum."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn import Box, State
from lubdyn.analysis.structure import bond_vectors
from lubdyn.neighbours import BruteForce, CellList
from lubdyn.observables.base import Observable, bulk_slab
from lubdyn.observables.stress import irving_kirkwood
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
GDOT = 0.052875
ETA = 8.46


def le_scene(integrator: dict, *, size=10.0, phi=0.3, gdot=GDOT, seed=4, sd=None,
             observables=None) -> dict:
    return example_scene("lees_edwards", size=size, phi=phi, seed=seed, rotation=True,
                         shear_rate=gdot, viscosity=ETA,
                         particles={"min_gap": 0.01, "size_distribution": sd},
                         integrator=integrator, neighbours={"type": "cell_list", "skin": 0.3},
                         steps=10, observables=observables)


INTEGRATORS = {
    "semi_implicit": ({"type": "semi_implicit", "dt": 1e-3, "control": "fixed",
                       "iterations": 30}, 300),
    "velocity_verlet": ({"type": "velocity_verlet", "dt": 2e-5}, 300),
    "euler": ({"type": "euler", "dt": 2e-5}, 300),
}


def le_min_gap(state) -> float:
    """Smallest surface gap over all pairs, images across z with the LE offset."""
    i, j, d = bond_vectors(state.positions, state.box, 2.0 * state.radii.max() + 0.5,
                           le_offset=state.le_offset)
    if not len(i):
        return np.inf
    return float((np.linalg.norm(d, axis=1) - state.radii[i] - state.radii[j]).min())


def _crossings(z_before, z_after, lz):
    """(+1 particles that left through the top, -1 through the bottom, 0 others)."""
    dz = z_after - z_before
    return np.where(dz < -0.5 * lz, 1, np.where(dz > 0.5 * lz, -1, 0))


# ---------------------------------------------------------------------------- runs


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
def test_integrators_run_a_sheared_le_suspension(name):
    integ, steps = INTEGRATORS[name]
    sim = build_simulation(le_scene(integ), speed_limit=np.inf)
    st_ = sim.state
    assert st_.box.periodic_z and st_.n == 72 and st_.omegas is not None
    # a uniform drift in z (Galilean invariant: no pair force) sends particles
    # through the sheared boundary during the short run
    drift = 2.0 if name == "semi_implicit" else 100.0
    st_.velocities[:, 2] += drift
    lz = st_.box.lengths[2]
    crossed = 0
    for _ in range(steps // 10):
        z0 = st_.positions[:, 2].copy()
        sim.run(steps=10)
        crossed += int(np.abs(_crossings(z0, st_.positions[:, 2], lz)).sum())
    assert st_.step == steps and crossed > 0
    assert np.all(np.isfinite(st_.velocities)) and np.all(np.isfinite(st_.omegas))
    assert np.all((st_.positions >= 0) & (st_.positions < st_.box.array))
    assert le_min_gap(st_) > 0
    assert st_.le_offset == pytest.approx((GDOT * lz * st_.time) % st_.box.lengths[0],
                                          rel=1e-9, abs=1e-12)
    assert sim.model.geometry.n > 0 and np.any(sim.model.geometry.shift != 0)


# ---------------------------------------------------------------------------- neighbours


@pytest.mark.parametrize("offset_cells", [0.0, 0.5, 1.0, 1.5, 2.0, 2.49, 2.51, 3.0])
def test_cell_list_equals_brute_force_at_offsets_on_cell_edges(offset_cells):
    """Offsets at and next to whole and half cell widths, particles on the z faces,
    unequal radii (the list radius follows the largest)."""
    rng = np.random.default_rng(int(offset_cells * 100))
    L = np.array([13.0, 11.0, 12.0])
    box = Box(tuple(L), periodic_z=True)
    n = 400
    pos = rng.uniform(0, 1, (n, 3)) * L
    pos[:40, 2] = rng.choice([0.0, L[2] * (1 - 1e-13), 1e-9, L[2] - 1e-9], 40)
    pos[40:60, 0] = rng.choice([0.0, L[0] * (1 - 1e-13)], 20)
    radii = rng.uniform(0.5, 1.4, n)
    rl = 3.0 * radii.max() + 0.3
    width = L[0] / int(L[0] / rl)
    st_ = State.from_arrays(pos, radii, box)
    st_.le_offset = (offset_cells * width) % L[0]
    a, b = CellList(skin=0.3), BruteForce(skin=0.3)
    a.setup(3.0 * radii.max())
    b.setup(3.0 * radii.max())
    a.build(st_)
    b.build(st_)
    assert a.n_pairs == b.n_pairs > 0
    assert np.array_equal(a.pairs[0], b.pairs[0]) and np.array_equal(a.pairs[1], b.pairs[1])


@given(seed=st.integers(0, 2**31), offset=st.floats(0, 1), n=st.integers(2, 200))
@settings(max_examples=25)
def test_cell_list_equals_brute_force_with_offsets_and_unequal_radii(seed, offset, n):
    rng = np.random.default_rng(seed)
    L = rng.uniform(9, 16, 3)
    box = Box(tuple(L), periodic_z=True)
    radii = rng.uniform(0.5, 1.5, n)
    st_ = State.from_arrays(rng.uniform(0, 1, (n, 3)) * L, radii, box)
    st_.le_offset = offset * L[0]
    a, b = CellList(skin=0.3), BruteForce(skin=0.3)
    reach = 2.5 * radii.max()
    a.setup(reach)
    b.setup(reach)
    a.build(st_)
    b.build(st_)
    assert np.array_equal(a.pairs[0], b.pairs[0]) and np.array_equal(a.pairs[1], b.pairs[1])


def test_no_pair_is_missed_when_the_offset_moves_between_rebuilds():
    """A pair across the sheared boundary changes its distance by the displacements of
    both particles plus the change of the offset; the list must be rebuilt before
    that sum exceeds the skin (each alone below skin/2 is not enough)."""
    L, R, S = 12.0, 3.0, 0.4
    box = Box((L, L, L), periodic_z=True)
    dz = 1.0
    dx0 = np.sqrt((R + 1.2 * S) ** 2 - dz ** 2)  # image distance R + 1.2 S: not listed
    pos = np.array([[6.0, 6.0, L - 0.5], [6.0 - dx0, 6.0, 0.5]])
    st_ = State.from_arrays(pos, 1.0, box)
    for finder in (CellList(skin=S), BruteForce(skin=S)):
        st_.positions[:] = pos
        st_.le_offset = 0.0
        finder.setup(R)
        finder.update(st_)
        assert finder.n_pairs == 0
        # each particle moves 0.45 S towards the other's image, the offset 0.45 S
        st_.positions[0, 0] -= 0.45 * S
        st_.positions[1, 0] += 0.45 * S
        st_.le_offset = 0.45 * S
        d = st_.positions[0] - st_.positions[1] - np.array([st_.le_offset, 0.0, L])
        assert np.linalg.norm(d) < R  # now within reach ...
        finder.update(st_)
        assert finder.n_pairs == 1    # ... so it must be listed


def test_neighbour_list_stays_complete_during_a_fast_le_run():
    """At every step of a strongly sheared run (the offset moves quickly against the
    skin), each pair within the interaction reach is in the candidate list or the list
    is due for a rebuild before the next force evaluation."""
    sim = build_simulation(le_scene({"type": "semi_implicit", "dt": 1e-3, "control": "fixed",
                                     "iterations": 5}, gdot=2.0, phi=0.35,
                                    sd={"type": "bidisperse", "ratio": 1.4}, size=11))
    st_, model = sim.state, sim.model
    nb = model.neighbours
    reach = model.reach_factor
    rebuilds0 = None
    for _ in range(60):
        sim.run(steps=1)
        rebuilds0 = nb.n_builds if rebuilds0 is None else rebuilds0
        if nb.needs_rebuild(st_):
            continue
        i, j, d = bond_vectors(st_.positions, st_.box, reach * st_.radii.max(),
                               le_offset=st_.le_offset)
        r = np.linalg.norm(d, axis=1)
        inside = r < 0.5 * reach * (st_.radii[i] + st_.radii[j])
        want = set(zip(i[inside].tolist(), j[inside].tolist(), strict=True))
        have = set(zip(*(p.tolist() for p in nb.pairs), strict=True))
        assert want <= have
    assert nb.n_builds > rebuilds0  # the offset forced rebuilds along the way


# ---------------------------------------------------------------------------- profile


def test_velocity_profile_is_linear_across_the_whole_box():
    """Mean x-velocity against z over the whole periodic box: linear with slope gdot,
    and continuous through the sliding boundary (no slip there; walls would show a
    jump at each wall). A 72-particle box carries box-scale non-affine velocity
    modes whose sign changes from packing to packing (about +-7 % of the slope
    here), so each seed is checked loosely and the seed average tightly."""
    gdot, nb = 0.2, 5
    rates = []
    for seed in (1, 2, 3, 4):
        obs = [{"type": "shear_rate", "every": 10}]
        sim = build_simulation(le_scene({"type": "semi_implicit", "dt": 1e-3,
                                         "control": "fixed", "iterations": 30},
                                        observables=obs, gdot=gdot, seed=seed))
        st_ = sim.state
        lz = st_.box.lengths[2]
        dev, cnt = np.zeros(nb), np.zeros(nb)
        for _ in range(30):
            sim.run(steps=10)
            z = st_.positions[:, 2]
            b = np.minimum((z / lz * nb).astype(int), nb - 1)
            dev += np.bincount(b, st_.velocities[:, 0] - gdot * (z - lz / 2), nb)
            cnt += np.bincount(b, minlength=nb)
        df = sim.samples
        rate = float(df["shear_rate_eff"].mean())
        rates.append(rate)
        assert rate == pytest.approx(gdot, rel=0.12)
        assert abs(df["slip"].mean()) < 0.12
        dev = dev / cnt / (gdot * lz)            # in units of the velocity jump gdot Lz
        assert np.all(cnt > 0) and np.abs(dev).max() < 0.1   # linear across the box
        assert abs(dev[0] - dev[-1]) < 0.1       # continuous through the sliding boundary
    assert np.mean(rates) == pytest.approx(gdot, rel=0.04)


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
def test_the_sliding_boundary_is_not_a_special_plane(name):
    """Moving the origin in z (particles above the new boundary replaced by their
    Lees-Edwards images below) gives the same trajectory: to round-off for the explicit
    integrators, to well within the iteration tolerance for the semi-implicit one."""
    integ, steps = INTEGRATORS[name]
    gdot = 0.2
    a = build_simulation(le_scene(integ, gdot=gdot, observables=[]))
    b = build_simulation(le_scene(integ, gdot=gdot, observables=[]))
    lx, _, lz = a.state.box.lengths
    delta = 4.3

    def moved(st_):
        pos, vel = st_.positions.copy(), st_.velocities.copy()
        pos[:, 2] += delta
        up = pos[:, 2] >= lz
        pos[up, 2] -= lz
        pos[up, 0] -= st_.le_offset
        vel[up, 0] -= gdot * lz
        pos[:, 0] %= lx
        return pos, vel

    b.state.positions[:], b.state.velocities[:] = moved(a.state)
    a.run(steps=steps)
    b.run(steps=steps)
    pos, vel = moved(a.state)
    dx = b.state.positions - pos
    dx[:, 0] -= lx * np.round(dx[:, 0] / lx)
    tol = 1e-12 if name != "semi_implicit" else 1e-5
    assert np.abs(dx).max() < tol * lz
    assert np.abs(b.state.velocities - vel).max() < tol * gdot * lz
    assert np.abs(b.state.omegas - a.state.omegas).max() < tol * gdot * lz


# ---------------------------------------------------------------------------- stress


class _WholeBox(Observable):
    """Test observable: the virial stress by hand over the whole periodic box."""

    needs_pair_forces = True

    def columns(self):
        return ["hand_xz", "hand_xx", "hand_zz", "n_cross"]

    def sample(self, ctx, row):
        st_, g = ctx.state, ctx.model.geometry
        rate = row["shear_rate_eff"]
        vol = float(np.prod(st_.box.lengths))
        vp = st_.velocities.copy()
        vp[:, 0] -= rate * (st_.positions[:, 2] - 0.5 * st_.box.lengths[2])
        sig = -np.einsum("a,ai,aj->ij", st_.masses, vp, vp) / vol
        rvec = g.r[:, None] * g.e
        sig -= np.einsum("ki,kj->ij", ctx.pair_force, rvec) / vol   # sigma_ab: F_a r_b
        cross = int(np.count_nonzero(g.shift))
        return {"hand_xz": sig[0, 2], "hand_xx": sig[0, 0], "hand_zz": sig[2, 2],
                "n_cross": cross}


def test_stress_integrates_over_the_whole_box():
    box = Box((10.0, 10.0, 10.0), periodic_z=True)
    assert bulk_slab(box, 2.5, True) == (0.0, 10.0)   # a margin is ignored without walls
    obs = [{"type": "shear_rate"}, {"type": "stress", "margin": 3.0}]
    sim = build_simulation(le_scene({"type": "semi_implicit", "dt": 1e-3, "control": "fixed",
                                     "iterations": 30}, observables=obs, phi=0.35))
    hand = _WholeBox(every=10)
    sim.observables.append(hand)
    for c in hand.columns():
        sim.buffer._index[c] = len(sim.buffer.columns)
        sim.buffer.columns.append(c)
    sim.buffer._data = np.full((len(sim.buffer.columns), sim.buffer._data.shape[1]), np.nan)
    sim.run(steps=200)
    df = sim.samples
    assert (df["n_cross"] > 0).all()             # pairs across the sheared boundary count
    for a, b in (("sigma_xz", "hand_xz"), ("sigma_xx", "hand_xx"), ("sigma_zz", "hand_zz")):
        assert np.allclose(df[a], df[b], rtol=1e-10, atol=1e-14)
    assert (df["eta_r"] > 0).all()
    # a slab in the middle of the box would give a different answer: the whole box it is
    st_, g = sim.state, sim.model.geometry
    sig_slab = irving_kirkwood(st_.positions, st_.velocities, st_.masses, g.i, g.j, g.r, g.e,
                               sim.integrator.pair_force, 3.0, 7.0, 100.0, GDOT, 5.0, False)
    assert not np.isclose(sig_slab[0, 2], df["sigma_xz"].iloc[-1], rtol=1e-3)


# ---------------------------------------------------------------------------- momentum


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
def test_momentum_changes_only_at_boundary_crossings(name):
    integ, steps = INTEGRATORS[name]
    sim = build_simulation(le_scene(integ, sd={"type": "bidisperse", "ratio": 1.3}, size=11),
                           speed_limit=np.inf)
    st_ = sim.state
    lz = st_.box.lengths[2]
    dv = GDOT * lz
    rng = np.random.default_rng(1)
    st_.velocities += rng.normal(0, 0.02, st_.velocities.shape)
    st_.velocities[:, 2] += 2.0 if name == "semi_implicit" else 100.0
    m = st_.masses
    p0 = st_.linear_momentum()
    expected = 0.0
    crossed = 0
    for _ in range(steps // 3):
        z0 = st_.positions[:, 2].copy()
        sim.run(steps=1)
        c = _crossings(z0, st_.positions[:, 2], lz)
        expected += float(np.sum(-c * m * dv))   # leaving at the top: v_x -= gdot Lz
        crossed += int(np.abs(c).sum())
    p1 = st_.linear_momentum()
    scale = float(np.abs(m[:, None] * st_.velocities).sum())
    assert crossed > 0 and sim.model.geometry.n > 0
    assert p1[0] - p0[0] == pytest.approx(expected, abs=1e-12 * scale * steps)
    assert np.allclose(p1[1:], p0[1:], rtol=0, atol=1e-12 * scale * steps)


# ---------------------------------------------------------------------------- example


def test_lees_edwards_example_loads_and_builds():
    scene = load_scene(EXAMPLES / "lees_edwards.toml")
    assert scene.boundary == "lees_edwards" and scene.box.periodic_z
    assert "wall_stress" not in [o["type"] for o in scene.resolved["observables"]]
    again = load_scene(scene.resolved, base_dir=scene.base_dir)
    assert again.resolved == scene.resolved
    sim = build_simulation(scene)
    sim.run(steps=5)
    assert np.all(np.isfinite(sim.state.velocities))

"""Tests of lubdyn.packing: dense initial configurations and the gap checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn.box import Box
from lubdyn.errors import SceneError
from lubdyn.packing import (
    closest_pair,
    generate_packing,
    min_surface_gap,
    min_surface_gap_reference,
    min_wall_gap,
    random_velocities_linear_profile,
)

SPHERE = 4.0 / 3.0 * math.pi


def _phi(radii, box):
    return SPHERE * float(np.sum(np.asarray(radii) ** 3)) / box.volume


def _assert_packing(pos, radii, box, min_gap=0.01, wall_gap=None):
    wall_gap = min_gap if wall_gap is None else wall_gap
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(pos),))
    assert pos.dtype == np.float64 and pos.shape == (len(radii), 3)
    assert np.all(np.isfinite(pos))
    lengths = box.array
    for k in range(3 if box.periodic_z else 2):
        assert np.all(pos[:, k] >= 0.0) and np.all(pos[:, k] < lengths[k])
    assert min_surface_gap(pos, radii, box) >= min_gap
    if not box.periodic_z:
        assert min_wall_gap(pos, radii, box) >= wall_gap
        assert np.all(pos[:, 2] - radii >= wall_gap)
        assert np.all(lengths[2] - pos[:, 2] - radii >= wall_gap)


@pytest.fixture(scope="module")
def dense32():
    box = Box((32.0, 32.0, 32.0))
    return box, generate_packing(box, phi=0.50, seed=3)


def test_phi_050_box32_walls(dense32):
    box, pos = dense32
    n_expected = round(0.50 * box.volume / SPHERE)
    assert len(pos) == n_expected == 3911
    _assert_packing(pos, 1.0, box)
    assert abs(_phi(np.ones(len(pos)), box) - 0.50) < 1e-3


def test_phi_050_box16_walls():
    box = Box((16.0, 16.0, 16.0))
    pos = generate_packing(box, phi=0.50, seed=1)
    assert len(pos) == round(0.5 * box.volume / SPHERE)
    _assert_packing(pos, 1.0, box)


def test_deterministic_and_seed_dependent():
    box = Box((12.0, 12.0, 12.0))
    a = generate_packing(box, phi=0.45, seed=11)
    b = generate_packing(box, phi=0.45, seed=11)
    c = generate_packing(box, phi=0.45, seed=12)
    assert np.array_equal(a, b)
    assert a.tobytes() == b.tobytes()
    assert a.shape == c.shape and not np.array_equal(a, c)


def test_bidisperse_14_phi050():
    box = Box((16.0, 16.0, 16.0))
    radii = np.where(np.arange(400) % 2 == 0, 1.0, 1.4)
    pos = generate_packing(box, phi=0.50, radii=radii, seed=2)
    # radii were rescaled by one common factor to reach phi exactly
    scale = (0.50 * box.volume / (SPHERE * np.sum(radii ** 3))) ** (1 / 3)
    scaled = radii * scale
    assert abs(_phi(scaled, box) - 0.50) < 1e-12
    _assert_packing(pos, scaled, box)


def test_uniform_12_phi045():
    box = Box((16.0, 16.0, 16.0))
    rng = np.random.default_rng(5)
    radii = rng.uniform(1.0, 2.0, 200)
    radii *= (0.45 * box.volume / (SPHERE * np.sum(radii ** 3))) ** (1 / 3)
    pos = generate_packing(box, radii=radii, seed=4)  # phi implied by the radii
    _assert_packing(pos, radii, box)
    assert abs(_phi(radii, box) - 0.45) < 1e-12


def test_periodic_z():
    box = Box((14.0, 14.0, 14.0), periodic_z=True)
    pos = generate_packing(box, phi=0.52, seed=7)
    _assert_packing(pos, 1.0, box)
    assert min_wall_gap(pos, 1.0, box) == math.inf
    # near the z faces, spheres must see their periodic images
    assert np.any(pos[:, 2] < 1.0) and np.any(pos[:, 2] > box.lengths[2] - 1.0)


def test_n_and_custom_gaps():
    box = Box((10.0, 10.0, 9.0))
    pos = generate_packing(box, n=50, min_gap=0.05, wall_gap=0.2, seed=0)
    assert pos.shape == (50, 3)
    _assert_packing(pos, 1.0, box, min_gap=0.05, wall_gap=0.2)


def test_slightly_beyond_050():
    box = Box((12.0, 12.0, 12.0))
    pos = generate_packing(box, phi=0.56, seed=0)
    _assert_packing(pos, 1.0, box)


def test_gap_checks_against_brute_force():
    box = Box((6.0, 7.0, 8.0), periodic_z=True)
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 1, (30, 3)) * box.array
    radii = rng.uniform(0.2, 0.5, 30)
    best = math.inf
    for i in range(30):
        for j in range(i + 1, 30):
            d = pos[j] - pos[i]
            d -= box.array * np.rint(d / box.array)
            best = min(best, np.linalg.norm(d) - radii[i] - radii[j])
    assert min_surface_gap_reference(pos, radii, box, chunk=7) == pytest.approx(best,
                                                                                abs=1e-12)
    assert min_surface_gap(pos, radii, box) == pytest.approx(best, abs=1e-12)
    walled = Box(box.lengths)
    z = pos[:, 2]
    assert min_wall_gap(pos, radii, walled) == pytest.approx(
        min((z - radii).min(), (8.0 - z - radii).min()))
    assert min_surface_gap(pos[:1], radii[:1], box) == math.inf


@pytest.mark.parametrize("phi", [0.7, 0.0, -0.1, float("nan")])
def test_bad_phi(phi):
    with pytest.raises(SceneError, match="particles.phi") as info:
        generate_packing(Box((16.0, 16.0, 16.0)), phi=phi)
    assert info.value.field == "particles.phi"
    assert info.value.fix


def test_unreachable_phi_reports_progress():
    # a monolayer slab cannot hold phi = 0.6 (hexagonal monolayer: ~0.55 here)
    box = Box((10.0, 10.0, 2.2))
    with pytest.raises(SceneError, match="particles.phi") as info:
        generate_packing(box, phi=0.6, max_iter=300)
    assert "reached phi" in str(info.value)
    assert "smaller phi" in str(info.value)


def test_other_errors():
    with pytest.raises(SceneError, match="particles.phi"):  # N rounds to 0
        generate_packing(Box((6.0, 6.0, 6.0)), phi=0.001)
    with pytest.raises(SceneError, match="particles.n"):
        generate_packing(Box((8.0, 8.0, 8.0)), n=0)
    with pytest.raises(SceneError, match="particles.radii"):
        generate_packing(Box((8.0, 8.0, 8.0)), radii=np.array([1.0, -1.0]))
    with pytest.raises(SceneError, match="particles.radii"):
        generate_packing(Box((8.0, 8.0, 8.0)), radii=np.array([]))
    with pytest.raises(SceneError, match="box.lengths"):  # too thin for the walls
        generate_packing(Box((8.0, 8.0, 2.0)), n=1)
    with pytest.raises(SceneError, match="box.lengths"):  # periodic length too short
        generate_packing(Box((3.0, 8.0, 8.0)), n=1)
    with pytest.raises(SceneError, match="particles.phi"):  # implied phi > 0.60
        generate_packing(Box((8.0, 8.0, 8.0)), n=100)
    with pytest.raises(SceneError, match="particles.phi"):
        generate_packing(Box((8.0, 8.0, 8.0)))


def test_linear_profile_velocities(dense32):
    box, pos = dense32
    v = random_velocities_linear_profile(pos, box, shear_rate=0.3)
    assert v.shape == pos.shape and v.dtype == np.float64
    np.testing.assert_allclose(v[:, 0], 0.3 * (pos[:, 2] - 16.0))
    assert np.all(v[:, 1:] == 0.0)


@settings(max_examples=10, deadline=None)
@given(
    lx=st.floats(6.0, 10.0), ly=st.floats(6.0, 10.0), lz=st.floats(4.0, 10.0),
    periodic_z=st.booleans(), phi=st.floats(0.05, 0.45),
    seed=st.integers(0, 2**31 - 1),
)
def test_property_small_boxes(lx, ly, lz, periodic_z, phi, seed):
    box = Box((lx, ly, lz), periodic_z=periodic_z and lz >= 4.1)
    count = round(phi * box.volume / SPHERE)
    if count < 1:
        with pytest.raises(SceneError, match="particles.phi"):
            generate_packing(box, phi=phi, seed=seed)
        return
    pos = generate_packing(box, phi=phi, seed=seed)
    assert len(pos) == count
    _assert_packing(pos, 1.0, box)


def test_generated_particles_are_numbered_slab_by_slab():
    from lubdyn.packing import spatial_order
    from lubdyn.scene import build_simulation

    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 10, (500, 3))
    order = spatial_order(pos, [10.0] * 3, 2.0)
    assert sorted(order.tolist()) == list(range(500))
    cz = np.floor(pos[order, 2] / 2.0)
    assert np.all(np.diff(cz) >= 0)
    scene = {"box": {"lengths": [12.0, 12.0, 12.0], "boundary": "walls"},
             "flow": {"shear_rate": 0.05}, "fluid": {"viscosity": 1.0},
             "particles": {"phi": 0.3, "seed": 1},
             "interactions": [{"type": "lubrication", "viscosity": 1.0}],
             "integrator": {"type": "semi_implicit", "dt": 1e-3}}
    z = build_simulation(scene).state.positions[:, 2]
    assert np.all(np.diff(np.floor(z / 2.0)) >= 0)
    # radii the scene lists one by one keep their order (and their positions)
    radii = rng.uniform(0.8, 1.2, 60)
    scene["particles"] = {"n": 60, "radius": radii.tolist(), "seed": 1}
    st = build_simulation(scene).state
    assert np.array_equal(st.radii, radii)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 80), periodic_z=st.booleans(),
       edge=st.floats(2.0, 20.0), spread=st.floats(0.0, 1.0), dup=st.booleans())
def test_closest_pair_matches_the_exhaustive_check(seed, n, periodic_z, edge, spread, dup):
    """k-d tree search against all pairs: small boxes (radii up to a quarter of the
    edge), polydisperse radii, overlaps and coincident centres."""
    rng = np.random.default_rng(seed)
    box = Box((edge, 1.3 * edge, 0.8 * edge), periodic_z=periodic_z)
    pos = rng.uniform(0, 1, (n, 3)) * box.array
    if dup:
        pos[-1] = pos[0]
    radii = 0.05 * edge * (1.0 + 4.0 * spread * rng.uniform(0, 1, n))
    i, j, g = closest_pair(pos, radii, box)
    ref = min_surface_gap_reference(pos, radii, box)
    assert g == pytest.approx(ref, abs=1e-12 * edge)
    assert 0 <= i < j < n
    d = pos[j] - pos[i]
    for k, per in enumerate(box.periodic):
        if per:
            d[k] -= box.array[k] * np.rint(d[k] / box.array[k])
    assert np.linalg.norm(d) - radii[i] - radii[j] == pytest.approx(g, abs=1e-12 * edge)


def test_closest_pair_of_a_large_packing_is_fast_and_exact():
    box = Box((40.0, 40.0, 20.0))
    pos = generate_packing(box, phi=0.40, seed=3)
    i, j, g = closest_pair(pos, 1.0, box)
    assert g == pytest.approx(min_surface_gap_reference(pos, 1.0, box), abs=1e-12)

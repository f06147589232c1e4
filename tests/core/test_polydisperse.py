"""Polydisperse suspensions: the scene's size distribution, packings of unequal
spheres, conservation with random radii and the pair laws for unequal radii."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from lubdyn import Box, Simulation, State
from lubdyn.errors import SceneError
from lubdyn.integrators import Euler, SemiImplicit, VelocityVerlet
from lubdyn.integrators.pair_algebra import explicit_pair_forces
from lubdyn.interactions import BallMelroseLubrication, DLVORepulsion, WallLubrication
from lubdyn.interactions.lubrication import ball_melrose_kernel, squeeze_coefficient
from lubdyn.interactions.repulsion import dlvo_kernel, dlvo_reference
from lubdyn.interactions.wall import wall_lubrication_kernel
from lubdyn.neighbours import BruteForce
from lubdyn.packing import min_surface_gap, min_wall_gap
from lubdyn.polydisperse import mean_cubed_factor, radius_range, sample_radii
from lubdyn.scene import build_simulation, build_state, load_scene
from lubdyn.testing import example_scene
from lubdyn.testing.contracts import run_all_contracts

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ETA = 8.46
SPHERE = 4 / 3 * math.pi


def scene(sd=None, boundary="walls", size=16, **particles) -> dict:
    """Scene dict (``boundary``: "walls" or "lees_edwards"); particles keys given as
    None are left out."""
    return example_scene(boundary, size=size, rotation=None, shear_rate=0.052875,
                         viscosity=ETA, particles={"phi": 0.5, "seed": 2, "min_gap": 0.01,
                                                   **particles, "size_distribution": sd},
                         observables=None, output=None, steps=10)


DISTS = {
    "bidisperse": {"type": "bidisperse", "ratio": 1.4, "number_fraction": 0.5},
    "bidisperse_default_fraction": {"type": "bidisperse", "ratio": 2},
    "uniform": {"type": "uniform", "min": 1.0, "max": 2.0},
    "lognormal": {"type": "lognormal", "sigma": 0.2},
}


# ---------------------------------------------------------------------------- scenes


@pytest.mark.parametrize("name", sorted(DISTS))
def test_scene_round_trip(name):
    s = load_scene(scene(DISTS[name]))
    rec = s.resolved["particles"]["size_distribution"]
    assert rec["type"] == DISTS[name]["type"]
    assert set(rec) > {"type"} and all(isinstance(v, (str, float)) for v in rec.values())
    radii = s.arrays["radii"]
    assert radii.size == s.arrays["n"] > 10 and np.unique(radii).size > 1
    # the resolved scene loads back to itself, with the same radii in the same order
    again = load_scene(copy.deepcopy(s.resolved))
    assert again.resolved == s.resolved
    assert np.array_equal(again.arrays["radii"], radii)
    # and so does its TOML text
    back = load_scene(tomllib.loads(s.to_toml()))
    assert back.resolved == s.resolved and np.array_equal(back.arrays["radii"], radii)
    # another seed, other radii (the bidisperse counts stay, their order changes)
    other = load_scene(scene(DISTS[name], seed=3)).arrays["radii"]
    assert not np.array_equal(other, radii)


def test_scene_defaults_and_radius_meaning():
    s = load_scene(scene({"type": "bidisperse", "ratio": 1.4}))
    assert s.resolved["particles"]["size_distribution"] == {
        "type": "bidisperse", "ratio": 1.4, "number_fraction": 0.5}
    assert s.resolved["particles"]["radius"] == 1.0
    ln = load_scene(scene({"type": "lognormal", "sigma": 0.1}))
    assert ln.resolved["particles"]["size_distribution"]["truncate"] == 3.0
    # radius sets the length: small radius, unit of min/max, mean radius
    s2 = load_scene(scene({"type": "bidisperse", "ratio": 1.4}, radius=0.5, size=8))
    assert set(np.unique(s2.arrays["radii"])) == {0.5, 0.7}
    u = load_scene(scene({"type": "uniform", "min": 1, "max": 2}, radius=0.5, size=8))
    assert 0.5 <= u.arrays["radii"].min() and u.arrays["radii"].max() <= 1.0
    # scenes without a distribution are resolved exactly as before
    assert "size_distribution" not in load_scene(scene()).resolved["particles"]


def test_n_with_distribution_draws_n_radii():
    s = load_scene(scene(DISTS["uniform"], phi=None, n=40))
    assert s.arrays["n"] == 40 and s.arrays["radii"].size == 40
    assert "phi" not in s.resolved["particles"]


def test_build_uses_the_drawn_radii():
    """The state holds exactly the drawn radii, numbered in the packing's spatial
    order (``initial_particles``), and building leaves the scene's radii as drawn."""
    from lubdyn.scene.build import initial_particles

    s = load_scene(scene(DISTS["bidisperse"], size=10, phi=0.3))
    drawn = s.arrays["radii"].copy()
    st_ = build_state(s)
    assert np.array_equal(np.sort(st_.radii), np.sort(drawn))
    assert np.array_equal(st_.radii, initial_particles(s)[1])
    assert np.array_equal(s.arrays["radii"], drawn)
    assert np.allclose(st_.masses, SPHERE * st_.radii ** 3)
    assert np.allclose(st_.inertia, 0.4 * st_.masses * st_.radii ** 2)


BAD = [
    ("not a table", "bidisperse", "particles.size_distribution"),
    ("no type", {"ratio": 1.4}, "particles.size_distribution.type"),
    ("unknown type", {"type": "bidispers", "ratio": 1.4}, "particles.size_distribution.type"),
    ("type not a string", {"type": 3}, "particles.size_distribution.type"),
    ("missing ratio", {"type": "bidisperse"}, "particles.size_distribution.ratio"),
    ("ratio below one", {"type": "bidisperse", "ratio": 0.7},
     "particles.size_distribution.ratio"),
    ("ratio not a number", {"type": "bidisperse", "ratio": "big"},
     "particles.size_distribution.ratio"),
    ("ratio a boolean", {"type": "bidisperse", "ratio": True},
     "particles.size_distribution.ratio"),
    ("ratio infinite", {"type": "bidisperse", "ratio": math.inf},
     "particles.size_distribution.ratio"),
    ("ratio with a unit", {"type": "bidisperse", "ratio": "1.4 a"},
     "particles.size_distribution.ratio"),
    ("fraction above one", {"type": "bidisperse", "ratio": 1.4, "number_fraction": 1.5},
     "particles.size_distribution.number_fraction"),
    ("unknown key", {"type": "bidisperse", "ratio": 1.4, "fraction": 0.5},
     "particles.size_distribution.fraction"),
    ("too wide", {"type": "bidisperse", "ratio": 12}, "particles.size_distribution"),
    ("uniform min zero", {"type": "uniform", "min": 0, "max": 2},
     "particles.size_distribution.min"),
    ("uniform max below min", {"type": "uniform", "min": 2, "max": 1},
     "particles.size_distribution.max"),
    ("uniform missing max", {"type": "uniform", "min": 1}, "particles.size_distribution.max"),
    ("lognormal sigma zero", {"type": "lognormal", "sigma": 0},
     "particles.size_distribution.sigma"),
    ("lognormal sigma huge", {"type": "lognormal", "sigma": 3},
     "particles.size_distribution.sigma"),
    ("lognormal truncate", {"type": "lognormal", "sigma": 0.2, "truncate": -1},
     "particles.size_distribution.truncate"),
    ("lognormal too wide", {"type": "lognormal", "sigma": 0.9},
     "particles.size_distribution"),
    ("lognormal with ratio", {"type": "lognormal", "sigma": 0.2, "ratio": 2},
     "particles.size_distribution.ratio"),
]


@pytest.mark.parametrize("what,sd,field", BAD, ids=[b[0] for b in BAD])
def test_invalid_distributions_name_the_field(what, sd, field):
    with pytest.raises(SceneError) as exc:
        load_scene(scene(sd))
    assert exc.value.field == field
    assert str(exc.value).startswith(field)


def test_distribution_conflicts():
    with pytest.raises(SceneError) as exc:
        load_scene(scene(DISTS["uniform"], radius=[1.0, 1.2], phi=None, n=2))
    assert exc.value.field == "particles.size_distribution"
    d = scene(DISTS["uniform"], phi=None, positions=[[5, 5, 5], [9, 9, 9]])
    with pytest.raises(SceneError) as exc:
        load_scene(d)
    assert exc.value.field == "particles.size_distribution"
    # too many particles is caught before any radius is drawn
    with pytest.raises(SceneError) as exc:
        load_scene(scene(DISTS["lognormal"], size=1e4))
    assert exc.value.field in ("particles.phi", "box.lengths")
    # the largest radius counts for the reach against the box
    with pytest.raises(SceneError) as exc:
        load_scene(scene({"type": "bidisperse", "ratio": 3}, size=11, phi=0.2))
    assert exc.value.field == "box.lengths"


garbage = st.one_of(st.none(), st.booleans(), st.integers(-5, 50), st.floats(),
                    st.text(max_size=5), st.lists(st.integers(), max_size=2),
                    st.sampled_from(["1.4", "2 a", "nan", "bidisperse", "uniform", "lognormal"]))


@given(st.dictionaries(st.sampled_from(["type", "ratio", "number_fraction", "min", "max",
                                        "sigma", "truncate", "other"]), garbage, max_size=4),
       st.sampled_from(["bidisperse", "uniform", "lognormal", None]))
@settings(max_examples=60)
def test_garbage_distributions_give_scene_errors(table, kind):
    if kind is not None:
        table = {**table, "type": kind}
    try:
        s = load_scene(scene(table, size=10, phi=0.3))
    except SceneError as exc:
        assert exc.field.startswith(("particles.size_distribution", "particles.phi",
                                     "particles.n", "box.lengths"))
        return
    a = s.arrays["radii"]
    assert a.size == s.arrays["n"] >= 1 and np.all(np.isfinite(a) & (a > 0))
    assert a.max() / a.min() <= 10 * (1 + 1e-9)


# ---------------------------------------------------------------------------- radii


def test_bidisperse_counts_and_fraction():
    s = load_scene(scene({"type": "bidisperse", "ratio": 1.4, "number_fraction": 0.3}))
    a = s.arrays["radii"]
    small, large = (a == 1.0).sum(), (a == 1.4).sum()
    assert small + large == a.size
    assert large == math.floor(0.3 * a.size + 0.5)
    phi = SPHERE * np.sum(a ** 3) / 16 ** 3
    assert abs(phi - 0.5) < 0.5 * SPHERE * 1.4 ** 3 / 16 ** 3
    # the large spheres are spread over the index range (shuffled)
    idx = np.nonzero(a == 1.4)[0]
    assert idx.min() < 0.1 * a.size and idx.max() > 0.9 * a.size


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_uniform_statistics(seed):
    dist = {"type": "uniform", "min": 1.0, "max": 2.0}
    a = sample_radii(dist, 1.0, seed, n=4000)
    assert a.min() >= 1.0 and a.max() <= 2.0
    assert stats.kstest(a, stats.uniform(loc=1.0, scale=1.0).cdf).pvalue > 1e-3
    assert abs(a.mean() - 1.5) < 4 * (1 / math.sqrt(12)) / math.sqrt(a.size)
    assert mean_cubed_factor(dist) == pytest.approx((2 ** 4 - 1) / 4)


@pytest.mark.parametrize("sigma,truncate", [(0.2, 3.0), (0.3, 1.5), (0.05, 3.0)])
def test_lognormal_statistics(sigma, truncate):
    dist = {"type": "lognormal", "sigma": sigma, "truncate": truncate}
    a = sample_radii(dist, 1.3, 4, n=20000)
    lo, hi = radius_range(dist, 1.3)
    assert lo <= a.min() and a.max() <= hi
    assert hi / lo == pytest.approx(math.exp(2 * sigma * truncate))
    # radius is the number mean of the truncated distribution
    assert abs(a.mean() - 1.3) < 4 * a.std() / math.sqrt(a.size)
    # ln a is a truncated normal of scale sigma
    z = np.log(a)
    tn = stats.truncnorm(-truncate, truncate, loc=z.mean(), scale=sigma)
    assert stats.kstest(z, tn.cdf).pvalue > 1e-3
    assert z.std() == pytest.approx(tn.std(), rel=0.03)
    assert np.mean(a ** 3) == pytest.approx(1.3 ** 3 * mean_cubed_factor(dist), rel=0.02)


@pytest.mark.parametrize("name", ["uniform", "lognormal"])
def test_phi_fixes_the_count(name):
    s = load_scene(scene(DISTS[name]))
    dist = s.resolved["particles"]["size_distribution"]
    a = s.arrays["radii"]
    target = 0.5 * 16 ** 3
    vol = SPHERE * np.sum(a ** 3)
    # within half of the largest possible particle volume of the target
    assert abs(vol - target) <= 0.5 * SPHERE * radius_range(dist, 1.0)[1] ** 3
    if name == "uniform":  # one draw after the other: the best cut of the sequence
        longer = sample_radii(dist, 1.0, 2, n=a.size + 1)
        assert np.array_equal(longer[: a.size], a)
        cum = SPHERE * np.cumsum(longer ** 3)
        err = np.abs(cum - target)
        assert err[a.size - 1] <= err[a.size] and err[a.size - 1] <= err[a.size - 2]


def test_same_seed_same_radii_and_independent_of_packing_stream():
    d = DISTS["lognormal"]
    a = sample_radii(d, 1.0, 11, n=50)
    assert np.array_equal(a, sample_radii(d, 1.0, 11, n=50))
    assert not np.array_equal(a, sample_radii(d, 1.0, 12, n=50))


# ---------------------------------------------------------------------------- packing


@pytest.mark.parametrize("ratio", [1.4, 2.0])
@pytest.mark.parametrize("boundary", ["walls", "lees_edwards"])
def test_packing_phi050_without_overlaps(ratio, boundary):
    s = load_scene(scene({"type": "bidisperse", "ratio": ratio}, boundary=boundary, size=14,
                         seed=5))
    st_ = build_state(s)
    a = st_.radii
    assert set(np.unique(a)) == {1.0, ratio}
    phi = SPHERE * np.sum(a ** 3) / st_.box.volume
    assert phi == pytest.approx(0.5, abs=0.5 * SPHERE * ratio ** 3 / st_.box.volume)
    assert min_surface_gap(st_.positions, a, st_.box) >= 0.01
    if boundary == "walls":
        assert min_wall_gap(st_.positions, a, st_.box) >= 0.01
    assert np.all((st_.positions >= 0) & (st_.positions < st_.box.array))


# ---------------------------------------------------------------------------- conservation


def _random_cluster(seed, n, rmin=0.5, rmax=2.0, L=80.0, vel=0.2):
    """n spheres of random radii, random positions (surface gaps > 0.05) near the box
    centre, random velocities and spins; no walls, a big periodic box."""
    rng = np.random.default_rng(seed)
    radii = rng.uniform(rmin, rmax, n)
    pos: list[np.ndarray] = []
    spread = 1.2 * (np.sum((radii + 0.3) ** 3)) ** (1 / 3) + 1.0
    for a in radii:
        for _ in range(10000):
            p = L / 2 + rng.uniform(-spread, spread, 3)
            if all(np.linalg.norm(p - q) > a + b + 0.05 for q, b in zip(pos, radii, strict=False)):
                pos.append(p)
                break
        else:  # pragma: no cover - spread is generous
            raise RuntimeError("cannot place the cluster")
    box = Box((L, L, L), periodic_z=True)
    return State.from_arrays(np.array(pos), radii, box, velocities=rng.normal(0, vel, (n, 3)),
                             omegas=rng.normal(0, vel, (n, 3)))


def _laws():
    return [BallMelroseLubrication(ETA, 3.0), DLVORepulsion(8.4318e-3, 1000.0)]


INTEGRATORS = {
    "semi_implicit": lambda: SemiImplicit(1e-3, control="fixed", n_sweep=2, iterations=3),
    "velocity_verlet": lambda: VelocityVerlet(1e-5),
    "euler": lambda: Euler(1e-5),
}


def _scales(st_, centre):
    m = st_.masses[:, None]
    p_scale = float(np.abs(m * st_.velocities).sum()) + 1e-300
    rel = st_.positions - centre
    l_scale = float((np.linalg.norm(rel, axis=1) * np.linalg.norm(m * st_.velocities, axis=1)
                     ).sum() + (st_.inertia * np.linalg.norm(st_.omegas, axis=1)).sum())
    return p_scale, l_scale


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
@given(seed=st.integers(0, 2**31), n=st.integers(2, 14))
@settings(max_examples=20)
def test_momentum_conserved_with_random_radii(name, seed, n):
    st_ = _random_cluster(seed, n)
    centre = st_.positions.mean(0)
    p0 = st_.linear_momentum()
    L0 = st_.angular_momentum(centre)
    ps0, ls0 = _scales(st_, centre)
    sim = Simulation(st_, _laws(), INTEGRATORS[name](), neighbours=BruteForce(skin=0.3))
    steps = 8
    sim.run(steps=steps)
    ps1, ls1 = _scales(st_, centre)
    assert np.allclose(st_.linear_momentum(), p0, rtol=0, atol=1e-13 * steps * (ps0 + ps1))
    if name == "semi_implicit":
        # no particle crossed the periodic boundaries: positions are unwrapped
        assert np.all(np.abs(st_.positions - centre) < 30)
        assert np.allclose(st_.angular_momentum(centre), L0, rtol=0,
                           atol=1e-13 * steps * (ls0 + ls1))


def test_cluster_with_random_radii_interacts():
    """The conservation test above is not vacuous: pairs of unequal spheres act."""
    st_ = _random_cluster(3, 12)
    v0 = st_.velocities.copy()
    sim = Simulation(st_, _laws(), INTEGRATORS["semi_implicit"](),
                     neighbours=BruteForce(skin=0.3))
    sim.run(steps=3)
    g = sim.model.geometry
    assert g.n > 0 and np.any(g.ai != g.aj)
    assert not np.allclose(st_.velocities, v0)


# ---------------------------------------------------------------------------- laws


def _bm(s, ai, aj, reach=3.0, rdelta=1e-3, eta=ETA):
    s = np.atleast_1d(np.asarray(s, float))
    ai = np.broadcast_to(np.asarray(ai, float), s.shape).copy()
    aj = np.broadcast_to(np.asarray(aj, float), s.shape).copy()
    out = [np.zeros_like(s) for _ in range(4)]
    ball_melrose_kernel(s, ai, aj, len(s), eta, reach, rdelta, *out)
    return np.array(out)


def _dlvo(s, ai, aj, f0=8.4318e-3, tau=1000.0, reach=3.0):
    s = np.atleast_1d(np.asarray(s, float))
    ai = np.broadcast_to(np.asarray(ai, float), s.shape).copy()
    aj = np.broadcast_to(np.asarray(aj, float), s.shape).copy()
    f, k = np.zeros_like(s), np.zeros_like(s)
    dlvo_kernel(s, ai, aj, len(s), f0, tau, reach, f, k)
    return np.array([f, k])


radius = st.floats(0.3, 3.0)


@given(ai=radius, aj=radius, x=st.floats(1e-4, 1.2))
def test_pair_laws_symmetric_in_the_radii(ai, aj, x):
    ae = 2 * ai * aj / (ai + aj)
    s = x * ae
    assert np.array_equal(_bm(s, ai, aj), _bm(s, aj, ai))
    assert np.array_equal(_dlvo(s * 0.01, ai, aj), _dlvo(s * 0.01, aj, ai))


@given(a=radius, x=st.floats(1e-4, 0.999))
def test_pair_laws_reduce_to_the_equal_radius_law(a, x):
    s = x * a
    got = _bm(s, a, a)
    g = max(s, 1e-3 * a)
    lg = math.log(a / g)
    want = np.array([
        squeeze_coefficient(s, a, ETA, 1e-3),
        math.pi * ETA * a * lg,
        math.pi * ETA * a ** 3 * (3 / 20 * lg + 63 / 500 * (g / a) * lg),
        math.pi * ETA * a ** 3 * (g / a) * lg,
    ])
    assert np.allclose(got[:, 0], want, rtol=1e-12, atol=1e-12 * abs(want).max())
    # the unequal law is continuous at a_i = a_j
    near = _bm(s, a * (1 + 1e-9), a * (1 - 1e-9))
    assert np.allclose(near, got, rtol=1e-7)
    # repulsion: the printed Eq. (5) with h = s / a
    f, k = _dlvo(0.01 * s, a, a)
    fr, kr = dlvo_reference(0.01 * s, a, 8.4318e-3, 1000.0)
    assert f[0] == pytest.approx(fr, rel=1e-9) and k[0] == pytest.approx(kr, rel=1e-9)


@given(ai=radius, aj=radius)
def test_leading_squeeze_is_exact_for_unequal_spheres(ai, aj):
    """s * squeeze -> 6 pi eta (a_i a_j / (a_i + a_j))^2 as s -> 0 (the exact
    two-sphere lubrication singularity), whatever the radii."""
    ae = 2 * ai * aj / (ai + aj)
    s = 1e-9 * ae
    sq = _bm(s, ai, aj, rdelta=1e-12)[0, 0]
    want = 6 * math.pi * ETA * (ai * aj / (ai + aj)) ** 2
    assert s * sq == pytest.approx(want, rel=1e-6)


@pytest.mark.parametrize("beta,squeeze_ratio,shear_ratio", [
    (1.0, 1.0, 1.0), (1.4, 1.0157, 0.9836), (2.0, 1.0658, 0.9375), (4.0, 1.25, 0.8224)])
def test_log_terms_against_the_two_sphere_asymptotics(beta, squeeze_ratio, shear_ratio):
    """The coefficients of ln(1/s) of the a_e law against the exact two-sphere
    asymptotics (squeeze: 6 pi eta a1 beta (1 + 7 beta + beta^2) / (5 (1 + beta)^3),
    tangential: 6 pi eta a1 4 beta (2 + beta + 2 beta^2) / (15 (1 + beta)^3)): the
    ratios quoted in docs/polydisperse.md."""
    a1, a2 = 1.0, beta
    ae = 2 * a1 * a2 / (a1 + a2)
    s1, s2 = 1e-6 * ae, 1e-5 * ae
    c1, c2 = _bm(s1, a1, a2, rdelta=1e-12)[:, 0], _bm(s2, a1, a2, rdelta=1e-12)[:, 0]
    lead = 1.5 * math.pi * ETA * ae ** 2
    sq_log = ((c1[0] - lead / s1) - (c2[0] - lead / s2)) / math.log(s2 / s1)
    sh_log = (c1[1] - c2[1]) / math.log(s2 / s1)
    sq_exact = 6 * math.pi * ETA * a1 * beta * (1 + 7 * beta + beta ** 2) / (5 * (1 + beta) ** 3)
    sh_exact = 6 * math.pi * ETA * a1 * 4 * beta * (2 + beta + 2 * beta ** 2) / \
        (15 * (1 + beta) ** 3)
    # the x ln x terms are below 1e-4 here
    assert sq_log / sq_exact == pytest.approx(squeeze_ratio, abs=2e-4)
    assert sh_log / sh_exact == pytest.approx(shear_ratio, abs=2e-4)
    assert squeeze_ratio == pytest.approx(9 / 4 * (1 + beta) ** 2 / (1 + 7 * beta + beta ** 2),
                                          abs=1e-4)
    assert shear_ratio == pytest.approx(5 / 4 * (1 + beta) ** 2 / (2 + beta + 2 * beta ** 2),
                                        abs=1e-4)


@given(a=radius, x=st.floats(1e-4, 0.999))
def test_wall_law_scales_with_the_radius_and_matches_the_pair_limit(a, x):
    def wall(h, rad, rdelta=1e-3):
        kn, kt = np.zeros(1), np.zeros(1)
        wall_lubrication_kernel(np.array([h]), np.array([rad]), 1, ETA, 1.0, rdelta,
                                0.971264, kn, kt)
        return np.array([kn[0], kt[0]])

    # the law depends on the radius only through h / a and an overall factor a
    assert np.allclose(wall(x * a, a), a * wall(x, 1.0), rtol=1e-12)
    # a sphere against a much larger one sees a wall: the same leading squeeze
    # 6 pi eta a^2 / h (the pair law's a_e tends to 2 a)
    h = 1e-8 * a
    pair = _bm(h, a, 1e9 * a, rdelta=1e-12)[0, 0]
    assert h * pair == pytest.approx(h * wall(h, a, 1e-12)[0], rel=1e-5)
    assert h * pair == pytest.approx(6 * math.pi * ETA * a ** 2, rel=1e-5)


@given(ai=radius, aj=radius, gap=st.floats(1e-3, 0.5), seed=st.integers(0, 2**31))
def test_rigid_rotation_of_an_unequal_pair_is_force_free(ai, aj, gap, seed):
    """With the lever arms l_i = r a_i/(a_i + a_j) (l_i + l_j = r), a pair turning as one
    rigid body feels no force or torque, and translation with it neither."""
    rng = np.random.default_rng(seed)
    e = rng.normal(size=3)
    e /= np.linalg.norm(e)
    r = ai + aj + gap * min(ai, aj)
    omega = rng.normal(size=3)
    u = rng.normal(size=3)
    ri = r * ai / (ai + aj) * e  # any origin works; put it at the lever-arm point
    rj = ri - r * e
    vel = np.array([u + np.cross(omega, ri), u + np.cross(omega, rj)])
    omg = np.array([omega, omega])
    coef = _bm(r - ai - aj, ai, aj)
    force = np.zeros((2, 3))
    torque = np.zeros((2, 3))
    explicit_pair_forces(1, np.array([0]), np.array([1]), e[None, :].copy(), np.array([r]),
                         np.array([ai]), np.array([aj]), np.zeros(1), *coef, np.zeros(1),
                         vel, omg, True, force, torque, False, np.zeros((1, 3)))
    scale = coef[0, 0] * (np.abs(vel).max() + np.abs(omega).max() * r) + 1.0
    assert np.abs(force).max() <= 1e-11 * scale
    assert np.abs(torque).max() <= 1e-11 * scale * r


@given(ai=radius, aj=radius, seed=st.integers(0, 2**31))
def test_rolling_without_slip_at_contact_is_force_free(ai, aj, seed):
    """At contact the lever arms are the radii, so the shear force acts on the relative
    surface velocity at the contact point: sphere i rolling on a resting j (no slip)
    feels no force, only the pump/twist torques of its spin. Equal lever arms
    (r/2 each) would fail this for a_i != a_j."""
    rng = np.random.default_rng(seed)
    e = rng.normal(size=3)
    e /= np.linalg.norm(e)
    w = rng.normal(size=3)
    r = ai + aj
    vel = np.array([ai * np.cross(w, e), np.zeros(3)])
    omg = np.array([w, np.zeros(3)])
    coef = _bm(0.0, ai, aj)
    force = np.zeros((2, 3))
    torque = np.zeros((2, 3))
    explicit_pair_forces(1, np.array([0]), np.array([1]), e[None, :].copy(), np.array([r]),
                         np.array([ai]), np.array([aj]), np.zeros(1), *coef, np.zeros(1),
                         vel, omg, True, force, torque, False, np.zeros((1, 3)))
    scale = coef[1, 0] * ai * np.abs(w).max() + 1e-300
    assert np.abs(force).max() <= 1e-12 * scale
    ee = np.outer(e, e)
    spin = -coef[2, 0] * (np.eye(3) - ee) @ w - coef[3, 0] * ee @ w
    assert np.allclose(torque[0], spin, atol=1e-12 * scale * r)
    assert np.allclose(torque[1], -spin, atol=1e-12 * scale * r)


@pytest.mark.parametrize("law", [BallMelroseLubrication(ETA, 3.0),
                                 DLVORepulsion(8.4318e-3, 1000.0),
                                 WallLubrication(ETA)], ids=lambda x: x.name)
def test_contracts_with_random_unequal_radii(law):
    rng = np.random.default_rng(42)
    radii = [tuple(rng.uniform(0.4, 2.5, 2)) for _ in range(4)] + [(1.0, 1.4), (1.0, 2.0)]
    run_all_contracts(law, radii=radii, conservation=False)


def test_polydisperse_simulation_runs_sheared():
    """A short walled run of a bidisperse 1:2 scene keeps its gaps positive."""
    sim = build_simulation(scene({"type": "bidisperse", "ratio": 2.0}, size=13, phi=0.4))
    sim.run(steps=40)
    (gap, _), (wgap, _) = sim.model.min_gaps()
    assert gap > 0 and wgap > 0
    assert np.all(np.isfinite(sim.state.velocities))

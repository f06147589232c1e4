"""The warm start of the iterated semi-implicit step from the previous step's impulses.

Whatever impulses the pair iteration starts from, its fixed point is the coupled
backward-Euler step: checked against a dense solve of ``(M + h R) x' = M x0`` (R
assembled by probing the explicit force kernel, as in test_relaxation). The
carried impulses are matched by particle indices (checked against a dictionary
reference), momentum is conserved, a checkpoint carries them, and on a sheared
suspension the warm-started step needs fewer iterations for the same trajectory.
"""

import numpy as np
import pytest

from lubdyn.integrators.pair_algebra import sweep_pairs_rot
from lubdyn.integrators.semi_implicit import SemiImplicit
from lubdyn.integrators.warm_start import (
    ImpulseWarmStart,
    carry_pair_impulses,
    carry_pair_impulses_parallel,
    carry_pair_impulses_reference,
    carry_wall_impulses,
    record_pair_impulses,
    record_pair_impulses_parallel,
    seed_pair_impulses,
    seed_pair_impulses_reference,
)
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import (
    check_checkpoint_round_trip,
    check_momentum,
    example_scene,
    integrator_factory,
)
from test_relaxation import _cluster, _direct_solve


@pytest.mark.parametrize("ncol", [3, 6])
def test_carried_impulses_match_the_reference(ncol):
    rng = np.random.default_rng(4)
    npart = 30
    old = sorted({tuple(sorted(rng.choice(npart, 2, replace=False))) for _ in range(60)})
    oi = np.array([a for a, _ in old])
    oj = np.array([b for _, b in old])
    ostore = rng.normal(size=(len(old), ncol))
    # the new list: some old pairs, some flipped, some new ones, shuffled
    keep = [p for p in old if rng.random() < 0.6]
    flip = [(b, a) for a, b in old if rng.random() < 0.2]
    new = keep + flip + [tuple(rng.choice(npart, 2, replace=False)) for _ in range(10)]
    new = [new[k] for k in rng.permutation(len(new))]
    ni = np.array([a for a, _ in new])
    nj = np.array([b for _, b in new])
    out = np.full((len(new), ncol), np.nan)
    found = carry_pair_impulses(len(oi), oi, oj, ostore, len(ni), ni, nj, npart, out)
    want = carry_pair_impulses_reference(oi, oj, ostore, ni, nj)
    assert np.array_equal(out, want)
    assert found == int(np.sum(np.any(want != 0.0, axis=1)))
    assert 0 < found < len(new)
    for nt in (1, 2, 3, 7):  # the threaded lookup: the same records and count
        par = np.full((len(new), ncol), np.nan)
        assert carry_pair_impulses_parallel(nt, len(oi), oi, oj, ostore, len(ni), ni, nj,
                                            npart, par) == found
        assert np.array_equal(par, out)


def test_wall_impulses_follow_particle_and_wall():
    old_p, old_w = np.array([2, 5, 5]), np.array([0, 0, 1])
    st = np.arange(9.0).reshape(3, 3)
    got = carry_wall_impulses(old_p, old_w, st, np.array([5, 3, 2]), np.array([1, 0, 0]), 8)
    assert np.array_equal(got, [st[2], np.zeros(3), st[0]])


def _seeded(c, rec, v, w):
    store = np.zeros((c["n"], 9))
    seed_pair_impulses(c["n"], c["pi"], c["pj"], c["e"], c["r"], c["ai"], c["aj"], rec,
                       store, v, w, c["inv_m"], c["inv_i"], True)
    return store


def test_seeding_matches_the_reference_and_the_record_inverts_it():
    c = _cluster(seed=7)
    rng = c["rng"]
    v = rng.normal(size=(c["npart"], 3))
    w = rng.normal(size=(c["npart"], 3))
    rec = rng.normal(size=(c["n"], 6))
    want, v_ref, w_ref = seed_pair_impulses_reference(c["pi"], c["pj"], c["e"], c["r"],
                                                      c["ai"], c["aj"], rec, v, w,
                                                      c["inv_m"], c["inv_i"])
    store = _seeded(c, rec, v, w)
    assert np.allclose(store, want, rtol=1e-13, atol=1e-13)
    assert np.allclose(v, v_ref, rtol=1e-13, atol=1e-13)
    assert np.allclose(w, w_ref, rtol=1e-13, atol=1e-13)
    back = np.empty((c["n"], 6))
    record_pair_impulses(c["n"], c["e"], c["r"], c["ai"], c["aj"], store, back, True)
    assert np.allclose(back, rec, rtol=1e-12, atol=1e-12)
    for nt in (2, 3):  # per pair: bit for bit on any number of threads
        par = np.empty((c["n"], 6))
        record_pair_impulses_parallel(nt, c["n"], c["e"], c["r"], c["ai"], c["aj"], store,
                                      par, True)
        assert np.array_equal(par, back)


def test_any_warm_start_converges_to_the_direct_backward_euler_solve():
    """Seed the iteration with arbitrary impulses (consistently: the velocities
    carry them); the converged velocities are the dense solve's."""
    c = _cluster(seed=5)
    rng = c["rng"]
    n, npart = c["n"], c["npart"]
    v0 = rng.normal(size=(npart, 3))
    w0 = rng.normal(size=(npart, 3))
    h = 0.05
    v_ref, w_ref = _direct_solve(c, v0, w0, h)
    v, w = v0.copy(), w0.copy()
    store = _seeded(c, 10.0 * rng.normal(size=(n, 6)), v, w)
    for _ in range(20000):
        vp, wp = v.copy(), w.copy()
        sweep_pairs_rot(n, c["pi"], c["pj"], c["e"], c["r"], c["ai"], c["aj"], np.zeros(n),
                        c["sq"], c["sh"], c["pu"], c["tw"], np.zeros(n), np.zeros(n), 0.0, h,
                        v, w, c["inv_m"], c["inv_i"], False, np.zeros((1, 3)), c["gap"], 0.0,
                        1.4, store)
        if max(np.abs(v - vp).max(), np.abs(w - wp).max()) < 1e-14:
            break
    scale = np.abs(v0).max() + np.abs(w0).max()
    assert np.abs(v - v_ref).max() < 1e-9 * scale
    assert np.abs(w - w_ref).max() < 1e-9 * scale


def test_seeding_conserves_linear_and_angular_momentum():
    """Pairs built from positions: the seeded impulses change neither the total
    momentum nor the total angular momentum (orbital plus spin)."""
    c = _cluster(seed=6)
    rng = c["rng"]
    x = rng.uniform(0.0, 5.0, size=(c["npart"], 3))
    d = x[c["pi"]] - x[c["pj"]]
    c["r"] = np.linalg.norm(d, axis=1)
    c["e"] = d / c["r"][:, None]
    v = rng.normal(size=(c["npart"], 3))
    w = rng.normal(size=(c["npart"], 3))
    m, inertia = 1.0 / c["inv_m"], 1.0 / c["inv_i"]

    def totals():
        return (m[:, None] * v).sum(0), (np.cross(x, m[:, None] * v) +
                                          inertia[:, None] * w).sum(0)

    p0, l0 = totals()
    _seeded(c, rng.normal(size=(c["n"], 6)), v, w)
    p1, l1 = totals()
    assert np.allclose(p1, p0, rtol=0, atol=1e-11)
    assert np.allclose(l1, l0, rtol=0, atol=1e-10)
    assert not np.allclose(w, 0.0)


def test_warm_started_integrator_passes_momentum_and_checkpoint_contracts():
    f = integrator_factory({"type": "semi_implicit", "dt": 1e-3, "warm_start": True})
    check_momentum(f)
    check_checkpoint_round_trip(f, steps=5, more=5)


def test_state_dict_round_trip_and_empty_start():
    ws = ImpulseWarmStart()
    ws.pi, ws.pj = np.array([0, 1]), np.array([1, 2])
    ws.rec = np.arange(12.0).reshape(2, 6)
    other = ImpulseWarmStart()
    other.load_state_dict(ws.state_dict())
    assert np.array_equal(other.rec, ws.rec) and np.array_equal(other.pj, ws.pj)
    other.load_state_dict({})  # a checkpoint without a warm start: start from zero
    assert other.state_dict()["n_pairs"] == 0


def test_a_checkpoint_written_before_the_first_step_restores():
    """Nothing carried yet (a checkpoint at step 0, flattened to empty arrays): the
    restored warm start is the cleared one."""
    from lubdyn.io import restore_simulation, simulation_checkpoint, state_from_arrays
    from lubdyn.scene import build_simulation
    from lubdyn.testing import example_scene

    scene = example_scene("periodic", size=10.0, steps=2)
    sim0 = build_simulation(scene)
    assert sim0.integrator._warm is not None
    arrays, meta = simulation_checkpoint(sim0)
    sim = build_simulation(scene, state=state_from_arrays(arrays))
    restore_simulation(sim, arrays, meta)
    fresh = ImpulseWarmStart()
    got = sim.integrator._warm.state_dict()
    for k, v in fresh.state_dict().items():
        assert np.array_equal(got[k], v) and np.shape(got[k]) == np.shape(v), k
    empty = ImpulseWarmStart()
    empty.load_state_dict({k: np.asarray(v).ravel() for k, v in fresh.state_dict().items()
                           if k != "n_pairs"})
    assert empty.rec.shape == (0, 6)


def test_warm_start_applies_only_to_the_single_iterated_sub_step():
    assert SemiImplicit(1e-3, warm_start=True)._warm is not None
    assert SemiImplicit(1e-3, warm_start=False)._warm is None
    assert SemiImplicit(1e-3, warm_start=True, iterations=1)._warm is None
    assert SemiImplicit(1e-4, warm_start=True, control="monitored")._warm is None
    assert SemiImplicit(1e-3, warm_start=True, n_sweep=2)._warm is None


def _sheared(integ):
    d = example_scene("walls", n=120, phi=0.4, seed=2, rotation=True, integrator=integ)
    return build_simulation(load_scene(d))


def test_warm_start_needs_fewer_iterations_for_the_same_step():
    """phi 0.4 between walls at dt 5e-3, iterated tightly: the same trajectory
    (to the iteration tolerance) with fewer Gauss-Seidel iterations."""
    base = {"type": "semi_implicit", "dt": 5e-3, "iteration_tolerance": 1e-7,
            "iterations": 400}
    cold = _sheared(dict(base, warm_start=False))
    warm = _sheared(dict(base, warm_start=True))
    cold.run(steps=30)
    warm.run(steps=30)
    scale = 0.05 * 6.0  # gdot times the box half-height: the wall speed
    assert np.abs(warm.state.velocities - cold.state.velocities).max() < 1e-4 * scale
    assert np.abs(warm.state.positions - cold.state.positions).max() < 1e-6
    assert warm.integrator.iterations_done < 0.75 * cold.integrator.iterations_done


def test_a_reused_integrator_starts_a_new_simulation_from_zero_impulses():
    """The warm start belongs to one simulation: an integrator object used again
    for a fresh simulation gives the fresh integrator's trajectory bit for bit."""
    from lubdyn.integrators import SemiImplicit as SI

    d = example_scene("walls", n=60, phi=0.4, seed=4, rotation=True)
    used = SI(5e-3)
    a = build_simulation(load_scene(d))
    a.integrator = used
    a.run(steps=5)
    b = build_simulation(load_scene(d))
    b.integrator = used  # carries a's last impulses until set-up
    b.run(steps=5)
    c = build_simulation(load_scene(d))
    c.integrator = SI(5e-3)
    c.run(steps=5)
    assert np.array_equal(b.state.velocities, c.state.velocities)
    assert np.array_equal(b.state.positions, c.state.positions)


def _lees_edwards(seed: int, warm: bool, strain: float = 0.1):
    """37 spheres at phi 0.3 in an 8 a Lees-Edwards cube, gdot 0.5, dt 0.01 (the
    replica test's scene, where a warm-started run's shear_rate_eff drifted)."""
    d = {"box": {"lengths": [8, 8, 8], "boundary": "lees_edwards"},
         "flow": {"shear_rate": 0.5}, "fluid": {"viscosity": 8.46},
         "particles": {"phi": 0.3, "seed": seed, "rotation": True,
                       "initial_velocity": "linear"},
         "interactions": [
             {"type": "lubrication", "cutoff": 3.0, "regularisation": 1e-3},
             {"type": "repulsion", "f0": 8.4318e-3, "tau": 1000, "cutoff": 3.0}],
         "integrator": {"type": "semi_implicit", "dt": 0.01, "control": "fixed",
                        "iterations": 30, "tolerance": 1e-3, "warm_start": warm},
         "run": {"strain": strain},
         "output": {"sample_every": 8, "trajectory_every": 0, "checkpoint_every": 0,
                    "plots": False}}
    return build_simulation(load_scene(d))


def _mean_shear_rate(state, v):
    """Least-squares slope of v_x over z [1/time] (the observable shear_rate_eff)."""
    zc = state.positions[:, 2] - state.positions[:, 2].mean()
    return float(np.sum(zc * (v[:, 0] - v[:, 0].mean())) / np.sum(zc * zc))


@pytest.mark.parametrize("warm", [True, False])
def test_the_converged_step_has_no_error_in_the_mean_flow_mode(warm):
    """The drift of shear_rate_eff in warm-started replicas is not a converged-step
    error in the mean flow: from the same developed states, the step at the default
    tolerance (1e-3 gdot a, max norm) and an iteration to 1e-10 agree in the mean
    shear rate of the particles to far below what the max-norm test allows (a carried
    error in a slow uniform-shear mode would be of order tol gdot a / (Lz/2) or more),
    and the error does not keep one sign (no bias)."""
    import copy

    sim = _lees_edwards(seed=0, warm=warm)
    sim.run(steps=150)
    gdot, tol = 0.5, 1e-3
    errors = []
    for _ in range(12):
        sim.run(steps=5)
        a, b = copy.deepcopy(sim), copy.deepcopy(sim)
        b.integrator.iteration_tolerance, b.integrator.iterations = 1e-10, 5000
        for s in (a, b):
            s.integrator.step(s.state, s.model)
        errors.append(_mean_shear_rate(sim.state, a.state.velocities)
                      - _mean_shear_rate(sim.state, b.state.velocities))
        assert b.integrator.iterations_done > a.integrator.iterations_done
    errors = np.array(errors)
    assert np.abs(errors).max() < 0.05 * tol * gdot
    assert (errors > 0).any() and (errors < 0).any()


@pytest.mark.slow
def test_warm_and_cold_replicas_sample_the_same_mean_flow():
    """Over 12 packings of the replica test's scene (strain 40), the mean over strain
    10-40 of shear_rate_eff, every run counted (no steady selection), agrees between
    the warm and the cold start within three combined replica standard errors
    (docs/studies/warm_start_drift: -1.6 at these 12 packings, -1.2 over 20; warm
    minus the converged trajectory -1.0)."""
    late = {True: [], False: []}
    for seed in range(12):
        for warm in (True, False):
            sim = _lees_edwards(seed, warm, strain=40.0)
            sim.run(strain=40.0)
            df = sim.samples
            late[warm].append(float(df[df["strain"] >= 10.0]["shear_rate_eff"].mean()))
    w, c = np.array(late[True]), np.array(late[False])
    se = np.hypot(w.std(ddof=1), c.std(ddof=1)) / np.sqrt(len(w))
    assert abs(w.mean() - c.mean()) < 3.0 * se
    assert not np.array_equal(w, c)  # independent trajectories, not the same run

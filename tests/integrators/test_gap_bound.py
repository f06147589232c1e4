"""The gap limiter's certificate: a lower bound on every gap after the step.

A projection pass that corrects nothing proves ``gap' >= gap + dt vn`` for every
pair (and wall pair); the health check then skips recomputing the gaps. These
tests check the bound against the gaps recomputed at the moved positions, and that
a run with the shortcut is bit for bit the run without it.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdyn.geometry import active_pairs_kernel, current_min_gap
from lubdyn.integrators.pair_algebra import project_gap_limits, project_wall_limits
from lubdyn.scene import build_simulation, load_scene


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), dt=st.sampled_from([1e-4, 1e-3, 1e-2]),
       vscale=st.sampled_from([0.01, 1.0, 30.0]))
def test_pair_bound_is_below_every_new_gap(seed, dt, vscale):
    rng = np.random.default_rng(seed)
    n, box = 40, 8.0
    pos = rng.uniform(0, box, (n, 3))
    radii = rng.uniform(0.2, 0.5, n)
    ci, cj = np.triu_indices(n, 1)
    cap = len(ci)
    out = (np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros((cap, 3)),
           np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap))
    m = active_pairs_kernel(cap, (ci.astype(np.int64), cj.astype(np.int64)), pos, radii,
                            (box, box, box, False, 0.0, 0.0), 4.0, np.inf, out)  # PairArrays
    pi, pj, e, s = out[0][:m], out[1][:m], out[2][:m], out[7][:m]
    keep = s > 0  # the bound is about pairs that start apart
    pi, pj, e, s = pi[keep], pj[keep], e[keep], s[keep]
    vel = rng.normal(scale=vscale, size=(n, 3))
    inv_m = rng.uniform(0.5, 2.0, n)
    bound = np.full(1, np.inf)
    for _ in range(200):  # as the integrator: passes until one corrects nothing
        bound[0] = np.inf
        if project_gap_limits(len(pi), pi, pj, e, np.zeros(len(pi)), s, vel, inv_m, 0.5 / dt,
                              False, np.zeros((1, 3)), dt, bound) == 0:
            break
    else:
        return  # no certificate, nothing to check
    new = pos + dt * vel
    g, _ = current_min_gap(len(pi), (pi, pj), new, radii, (1e9, 1e9, 1e9, False, 0.0, 0.0))
    if len(pi):
        assert bound[0] <= g + 1e-12
        assert g > 0  # the limiter keeps every pair apart
        assert bound[0] > 0


def test_wall_bound_is_the_new_wall_gap():
    rng = np.random.default_rng(1)
    n, lz, dt = 30, 6.0, 1e-2
    z = rng.uniform(0.6, lz - 0.6, n)
    radii = np.full(n, 0.5)
    vel = rng.normal(scale=20.0, size=(n, 3))
    vwall = np.zeros((2, 3))
    wp = np.concatenate([np.arange(n), np.arange(n)])
    ww = np.concatenate([np.zeros(n, np.int64), np.ones(n, np.int64)])
    nz = np.concatenate([np.ones(n), -np.ones(n)])
    h = np.concatenate([z - radii, lz - z - radii])
    bound = np.full(1, np.inf)
    project_wall_limits(2 * n, wp, ww, nz, h, vel, vwall, 0.5 / dt, False, np.zeros((2, 3)),
                        np.ones(n), dt, bound)
    znew = z + dt * vel[:, 2]
    hnew = np.minimum(znew - radii, lz - znew - radii)
    assert np.isclose(bound[0], hnew.min(), rtol=0, atol=1e-12)
    assert hnew.min() > 0


def _dense_scene():
    return {
        "box": {"lengths": [8.0, 8.0, 8.0], "boundary": "walls"},
        "flow": {"shear_rate": 0.05},
        "fluid": {"viscosity": 8.46},
        "particles": {"phi": 0.40, "seed": 2, "rotation": True, "initial_velocity": "linear"},
        "interactions": [
            {"type": "lubrication", "viscosity": 8.46, "cutoff": 3.0},
            {"type": "repulsion", "f0": 0.0084318, "tau": 1000.0, "walls": True},
            {"type": "wall_lubrication", "viscosity": 8.46},
        ],
        "integrator": {"type": "semi_implicit", "dt": 1e-3, "control": "fixed",
                       "iterations": 30, "relaxation": 1.4},
        "observables": [{"type": "diagnostics", "every": 50}],
    }


def test_skipped_health_checks_change_nothing():
    runs = []
    for floor in (None, np.inf):
        sim = build_simulation(load_scene(_dense_scene()))
        if floor is not None:
            sim._gap_floor = floor  # never trust the certificate
        calls = []
        orig = sim.model.gaps_now

        def counted(st, _o=orig, _calls=calls):
            _calls.append(1)
            return _o(st)

        sim.model.gaps_now = counted
        sim.run(steps=200)
        runs.append((sim.state.positions.copy(), sim.samples, len(calls)))
    (p0, s0, c0), (p1, s1, c1) = runs
    assert np.array_equal(p0, p1)
    assert s0.equals(s1)
    assert c1 == 200          # exact check every step
    assert c0 < 50            # certified steps skip it (samples still check)


def test_velocity_verlet_reports_the_gaps_at_the_new_positions():
    d = _dense_scene()
    d["integrator"] = {"type": "velocity_verlet", "dt": 1e-5}
    sim = build_simulation(load_scene(d))
    sim.setup()
    for _ in range(20):
        info = sim.integrator.step(sim.state, sim.model)
        (g, pair), (wg, wp) = info.min_gaps
        (g2, pair2), (wg2, wp2) = sim.model.gaps_now(sim.state)
        assert np.isclose(g, g2, rtol=1e-12, atol=1e-14) and set(pair) == set(pair2)
        assert np.isclose(wg, wg2, rtol=1e-12, atol=1e-14) and wp == wp2


def _pressed_column(gap_aware: bool) -> dict:
    """Four spheres stacked on the bottom wall at gaps of 1e-4, pushed down hard,
    with a step far too large and an iteration tolerance far too loose."""
    pos = [[4.0, 4.0, 1.0 + 1e-4 * (k + 1) + 2.0 * k] for k in range(4)]
    return {"box": {"lengths": [8.0, 8.0, 12.0], "boundary": "walls"},
            "flow": {"shear_rate": 0.0}, "fluid": {"viscosity": 1.0},
            "particles": {"positions": pos, "radius": 1.0, "rotation": True},
            "interactions": [{"type": "lubrication", "viscosity": 1.0},
                             {"type": "repulsion", "f0": 1e-2, "tau": 1000.0, "walls": True},
                             {"type": "wall_lubrication", "viscosity": 1.0},
                             {"type": "constant_force", "force": [0.0, 0.0, -50.0]}],
            "integrator": {"type": "semi_implicit", "dt": 1e-2, "control": "fixed",
                           "iterations": 30, "tolerance": 0.3, "relaxation": 1.0,
                           "gap_aware": gap_aware, "velocity_scale": 1.0}}


def test_gap_aware_iteration_resolves_what_the_velocity_test_misses():
    """A velocity change below the tolerance says nothing about a pair at a tiny
    gap: stopped there, the limiter clamps every step and the column collapses;
    iterating until the limiter would not act keeps every gap open."""
    from lubdyn.errors import InstabilityError

    plain = build_simulation(load_scene(_pressed_column(False)))
    with pytest.raises(InstabilityError):
        plain.run(steps=300)
    assert plain.integrator.limited > 0
    aware = build_simulation(load_scene(_pressed_column(True)))
    aware.run(steps=300)
    (gap, _), (wall_gap, _) = aware.model.gaps_now(aware.state)
    assert gap > 1e-6 and wall_gap > 1e-6
    assert aware.integrator.limited == 0 and aware.integrator.gap_extensions > 0

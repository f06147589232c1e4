"""Stress-controlled shear (lubdyn.stress_control): walls and Lees-Edwards."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lubdyn import Box, LeesEdwards, Simulation, State, Walls
from lubdyn.errors import LubdynError, SceneError
from lubdyn.integrators import Euler, SemiImplicit
from lubdyn.interactions import WallLubrication
from lubdyn.interactions.wall import wall_lubrication_reference
from lubdyn.io import load_state
from lubdyn.neighbours import BruteForce
from lubdyn.observables import StressControlled, WallStress
from lubdyn.runner import run_scene
from lubdyn.scene import build_simulation, load_scene
from lubdyn.stress_control import (
    StressLeesEdwards,
    StressWalls,
    wall_pass_kernel,
    wall_pass_reference,
    wall_update,
)
from lubdyn.testing import example_scene
from test_cli import tiny_scene, write_scene

ETA = 8.46


# ---------------------------------------------------------------------------- the update


@pytest.mark.parametrize("k", [(3.0, 5.0), (0.0, 5.0), (3.0, 0.0)])
def test_wall_update_solves_both_balances(k):
    """The wall velocities balance the two massless walls at the given particle
    velocities (also when one wall has no wall pairs)."""
    k, kv, sigma, area, c = np.array(k), np.array([-0.6, 2.5]), 0.7, 4.0, 1.5
    kv = kv * (k > 0)
    ub, ut = wall_update(k, kv, sigma, area, c, 0.0)
    top = kv[1] - k[1] * ut - c * (ut - ub) + sigma * area
    bot = kv[0] - k[0] * ub + c * (ut - ub) - sigma * area
    assert abs(top) < 1e-12 and abs(bot) < 1e-12


@pytest.mark.parametrize("target", [np.nan, 0.37])
@pytest.mark.parametrize("n", [0, 1, 9])
def test_wall_pass_kernel_matches_reference(target, n):
    rng = np.random.default_rng(n)
    vel = rng.normal(size=(12, 3))
    masses = rng.uniform(1, 3, 12)
    wp = rng.integers(0, 12, n).astype(np.int64)
    ww = rng.integers(0, 2, n).astype(np.int64)
    kt = rng.uniform(0, 2, n)
    vw = np.array([[-0.3, 0, 0], [0.5, 0, 0]])
    v1, v2, w1, w2 = vel.copy(), vel.copy(), vw.copy(), vw.copy()
    assert wall_pass_kernel(n, wp, ww, kt, v1, masses, target, 0.7, 9.0, 1.3, w1, np.zeros(2))
    wall_pass_reference(wp, ww, kt, v2, masses, target, 0.7, 9.0, 1.3, w2)
    assert np.allclose(v1, v2, rtol=1e-13, atol=1e-13)
    assert np.allclose(w1, w2, rtol=1e-13, atol=1e-13)
    if not np.isnan(target):
        assert masses @ v1[:, 0] == pytest.approx(target, abs=1e-12)


def test_free_wall_without_solvent_is_an_error():
    with pytest.raises(LubdynError, match="nothing balances"):
        wall_update([0.0, 1.0], [0.0, 0.0], 1.0, 1.0, 0.0, 0.0)


def test_boundary_objects_validate():
    with pytest.raises(ValueError, match="shear_stress"):
        Walls.stress_controlled(-1.0, ETA)
    with pytest.raises(ValueError, match="viscosity"):
        Walls.stress_controlled(1.0, 0.0)
    with pytest.raises(ValueError, match="gain"):
        LeesEdwards.stress_controlled(1.0, ETA, gain=1.5)
    w = Walls.stress_controlled(2.0, 4.0)
    assert isinstance(w, Walls) and isinstance(w, StressWalls) and w.shear_rate == 0.5
    le = LeesEdwards.stress_controlled(2.0, 4.0, shear_rate=0.1)
    assert isinstance(le, StressLeesEdwards) and le.current_shear_rate() == 0.1


# ---------------------------------------------------------------------------- walls


def _sphere_between_walls(boundary, gap=0.1):
    """One sphere (radius 1) midway between walls a gap ``gap`` away from each, with
    wall lubrication only: the analytic Couette problem of three bodies."""
    lz = 2.0 + 2.0 * gap
    box = Box((10.0, 10.0, lz), periodic_z=False)
    st = State.from_arrays([[5.0, 5.0, 0.5 * lz]], radii=1.0, box=box, rotation=False)
    law = WallLubrication(viscosity=ETA)
    obs = [WallStress(every=10), StressControlled(every=10)]
    return Simulation(st, [law], SemiImplicit(dt=0.01, iteration_tolerance=1e-8),
                      boundary=boundary, neighbours=BruteForce(), observables=obs,
                      viscosity=ETA), lz


def test_newtonian_sphere_between_walls_gives_back_the_rate():
    """Rate control at gdot gives the total stress sigma; stress control at sigma
    gives back gdot, both equal to the analytic three-body result
    ``gdot = sigma / (eta + kt Lz / (2 A))`` (kt: the sphere-wall resistance)."""
    gap, gdot = 0.1, 0.05
    sim, lz = _sphere_between_walls(Walls(gdot), gap)
    df = sim.run(steps=300)
    kt = wall_lubrication_reference(np.array([gap]), np.array([1.0]), ETA, 1.0, 1e-3)[1][0]
    area = 100.0
    sigma = float(df["wall_sigma_xz"].iloc[-1]) + ETA * gdot
    assert sigma == pytest.approx(ETA * gdot + 0.5 * kt * gdot * lz / area, rel=1e-6)
    sim2, _ = _sphere_between_walls(Walls.stress_controlled(sigma, ETA), gap)
    df2 = sim2.run(steps=300)
    assert float(df2["shear_rate_in"].iloc[-1]) == pytest.approx(gdot, rel=1e-6)
    # the wall velocities are symmetric about the sphere, which moves with their mean
    ub, ut = sim2.boundary.control.u
    assert ub == pytest.approx(-ut, rel=1e-6)
    assert sim2.state.velocities[0, 0] == pytest.approx(0.5 * (ub + ut), abs=1e-9)


def test_solvent_only_walls_move_at_sigma_over_eta():
    """Without wall pairs only the solvent carries the stress: gdot = sigma / eta."""
    box = Box((10.0, 10.0, 10.0), periodic_z=False)
    st = State.from_arrays([[5.0, 5.0, 5.0]], radii=1.0, box=box, rotation=False)
    b = Walls.stress_controlled(1.3, ETA, shear_rate=0.01)
    sim = Simulation(st, [WallLubrication(viscosity=ETA)], SemiImplicit(dt=0.01), boundary=b,
                     neighbours=BruteForce(), observables=[StressControlled(every=5)],
                     viscosity=ETA)
    df = sim.run(steps=10)
    assert df["shear_rate_in"].iloc[-1] == pytest.approx(1.3 / ETA, rel=1e-12)
    assert sim.strain == pytest.approx(10 * 0.01 * 1.3 / ETA, rel=1e-12)


def _tiny_stress(**changes):
    d = tiny_scene(**changes)
    d["flow"] = {"shear_stress": 1.7}
    d["particles"]["initial_velocity"] = "rest"
    return d


def test_dense_walls_force_balance_and_momentum(tmp_path):
    """At convergence each massless wall is in force balance (suspension + solvent
    traction = sigma) and the suspension's x-momentum is conserved (the two wall
    tractions cancel)."""
    d = _tiny_stress(integrator={"type": "semi_implicit", "dt": 5e-3,
                                 "iteration_tolerance": 1e-5, "iterations": 200},
                     output={"sample_every": 10, "plots": False})
    sim = build_simulation(load_scene(d))
    p0 = sim.state.linear_momentum().copy()
    df = sim.run(steps=150)
    meas = df["shear_stress_measured"].to_numpy()
    assert np.all(np.abs(meas / 1.7 - 1.0) < 1e-3), meas
    # wall traction from the particles plus the solvent term is the imposed stress
    wall = df["wall_sigma_xz"].to_numpy() + ETA * df["shear_rate_in"].to_numpy()
    assert np.allclose(wall, 1.7, rtol=2e-3)
    m = sim.state.masses.sum()
    scale = m * float(df["shear_rate_in"].mean()) * sim.state.box.lengths[2]
    assert abs(sim.state.linear_momentum()[0] - p0[0]) < 1e-3 * scale
    assert float(df["shear_rate_in"].min()) > 0
    # the sampled rate is the one the viscosities are divided by
    row = df.iloc[-1]
    assert row["eta_r_wall"] == pytest.approx(row["wall_sigma_xz"] / (ETA * row["shear_rate_in"]))


def test_explicit_integrator_walls_balance_at_the_force_velocities():
    """Explicit integrators: the massless walls balance at the velocities the forces
    are evaluated at; the sphere between walls reaches the analytic rate too."""
    gap, gdot = 0.1, 0.05
    kt = wall_lubrication_reference(np.array([gap]), np.array([1.0]), ETA, 1.0, 1e-3)[1][0]
    lz, area = 2.0 + 2.0 * gap, 100.0
    sigma = ETA * gdot + 0.5 * kt * gdot * lz / area
    box = Box((10.0, 10.0, lz), periodic_z=False)
    st = State.from_arrays([[5.0, 5.0, 0.5 * lz]], radii=1.0, box=box, rotation=False,
                           velocities=[[0.01, 0.0, 0.0]])
    b = Walls.stress_controlled(sigma, ETA)
    sim = Simulation(st, [WallLubrication(viscosity=ETA)], Euler(dt=2e-3), boundary=b,
                     neighbours=BruteForce(), observables=[StressControlled(every=10)],
                     viscosity=ETA)
    df = sim.run(steps=400)
    assert df["shear_rate_in"].iloc[-1] == pytest.approx(gdot, rel=1e-9)
    # the sphere's momentum is kept: the wall forces on it cancel
    assert st.velocities[0, 0] == pytest.approx(0.01, rel=1e-12)


def test_strain_run_length_is_refused_in_python():
    sim, _ = _sphere_between_walls(Walls.stress_controlled(1.0, ETA))
    with pytest.raises(ValueError, match="imposed shear rate"):
        sim.run(strain=0.1)


# ---------------------------------------------------------------------------- scenes


def test_scene_key_resolves_and_round_trips():
    sc = load_scene(_tiny_stress())
    assert sc.resolved["flow"] == {"shear_stress": 1.7}
    assert sc.shear_rate == 0.0
    assert [o["type"] for o in sc.resolved["observables"]][-1] == "stress_control"
    again = load_scene(sc.resolved)
    assert again.resolved == sc.resolved
    sim = build_simulation(sc)
    assert isinstance(sim.boundary, StressWalls)
    assert sim.boundary.shear_stress == 1.7 and sim.boundary.viscosity == ETA


@pytest.mark.parametrize("change, field, text", [
    ({"flow": {"shear_stress": 1.0, "shear_rate": 0.1}}, "flow", "both"),
    ({"flow": {"shear_stress": 1.0, "shear_rate": 0.0}}, "flow", "both"),
    ({"flow": {"shear_stress": -1.0}}, "flow.shear_stress", "positive"),
    ({"flow": {"shear_stress": "1 a"}}, "flow.shear_stress", "stress"),
    ({"flow": {"shear_stress": 1.0}, "fluid": {}}, "flow.shear_stress", "viscosity"),
    ({"flow": {"shear_stress": 1.0}, "run": {"strain": 1.0}}, "run.strain", "steps"),
])
def test_scene_errors(change, field, text):
    d = tiny_scene()
    for k, v in change.items():
        d[k] = v
    with pytest.raises(SceneError) as exc:
        load_scene(d)
    assert exc.value.field == field and text in str(exc.value)


def test_scene_without_flow_boundary_refuses_stress():
    d = tiny_scene(box={"lengths": [10, 10, 10], "boundary": "none"},
                   interactions=[{"type": "lubrication", "cutoff": 3.0}])
    d["flow"] = {"shear_stress": 1.0}
    with pytest.raises(SceneError, match="imposes no flow"):
        load_scene(d)


def test_si_scene_time_scale_is_eta_over_sigma():
    """In an SI scene the imposed stress over the viscosity sets the time unit:
    reduced time 1 = eta / sigma, so the reduced sigma / eta is 1."""
    d = _tiny_stress()
    d["particles"].update(radius="1 um", density="1000 kg/m^3")
    d["flow"] = {"shear_stress": "10 Pa"}
    d["fluid"] = {"viscosity": "1 mPa*s"}
    d["integrator"]["dt"] = "1e-7 s"
    d["interactions"] = [{"type": "lubrication", "cutoff": 3.0},
                         {"type": "wall_lubrication"}]
    sc = load_scene(d)
    value, unit = sc.resolved["units"]["time"].split()
    assert unit == "s" and float(value) == pytest.approx(1e-3 / 10.0, rel=1e-12)
    r = sc.resolved
    assert r["flow"]["shear_stress"] / r["fluid"]["viscosity"] == pytest.approx(1.0, rel=1e-12)
    assert r["integrator"]["dt"] == pytest.approx(1e-7 / 1e-4, rel=1e-12)


def test_scene_run_outputs_and_bit_identical_resume(tmp_path):
    """The summary records the imposed stress and the rate; a resume from a
    checkpoint (controller state included) is bit for bit the uninterrupted run."""
    d = _tiny_stress(output={"sample_every": 10, "trajectory_every": 0,
                             "checkpoint_every": 50, "plots": False})
    scene = write_scene(tmp_path / "s.toml", d)
    full, part = tmp_path / "full", tmp_path / "part"
    s = run_scene(scene, full, progress=False)
    assert s["stress_control"]["shear_stress"] == 1.7
    assert s["strain"] == pytest.approx(s["stress_control"]["strain"])
    assert s["strain"] > 0
    run_scene(scene, part, progress=False, until_step=100)
    run_scene(scene, part, progress=False, resume=True)
    a, _, _ = load_state(full / "final_state.npz")
    b, _, _ = load_state(part / "final_state.npz")
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.velocities, b.velocities)
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()
    s2 = json.loads((part / "summary.json").read_text())
    assert s2["stress_control"] == s["stress_control"]


# ---------------------------------------------------------------------------- Lees-Edwards


def _le_scene(flow, steps=300, size=8):
    return example_scene("lees_edwards", size=size, phi=0.25, seed=1, rotation=None,
                         viscosity=ETA, particles={"initial_velocity": "rest"}, flow=flow,
                         integrator={"type": "semi_implicit", "dt": 5e-3}, steps=steps,
                         sample_every=5, output={"plots": False}, observables=None)


def test_lees_edwards_settles_on_the_imposed_stress():
    """The feedback brings the measured total stress sigma_xz + eta gdot to the
    imposed one within a few updates, from a start at the solvent rate (about
    twice the settled one), and the rate then stays put."""
    sim = build_simulation(_le_scene({"shear_stress": 1.0}))
    df = sim.run(steps=300)
    meas = df["shear_stress_measured"].to_numpy()
    rate = df["shear_rate_in"].to_numpy()
    late = slice(len(df) // 3, None)
    assert np.all(np.abs(meas[late] - 1.0) < 0.02), meas[late]
    assert rate[0] < 1.0 / ETA
    # the stress from the stress observable (effective-rate free: the input rate)
    tot = df["sigma_xz"].to_numpy() + ETA * rate
    assert abs(np.mean(tot[late]) - 1.0) < 0.02
    assert np.std(rate[late]) < 0.05 * np.mean(rate[late])
    assert sim.strain == pytest.approx(sim.state.time * np.mean(rate), rel=0.1)


def test_lees_edwards_stress_works_with_an_explicit_integrator():
    box = Box((12.0, 12.0, 12.0), periodic_z=True)
    st = State.from_arrays([[6.0, 6.0, 6.0]], radii=1.0, box=box, rotation=False)
    b = LeesEdwards.stress_controlled(0.5, ETA)
    sim = Simulation(st, [], Euler(dt=1e-3), boundary=b, neighbours=BruteForce(),
                     viscosity=ETA)
    sim.run(steps=5)  # a lone sphere: only the solvent, gdot = sigma / eta at once
    assert b.control.rate == pytest.approx(0.5 / ETA, rel=1e-12)
    assert sim.state.le_offset == pytest.approx(5e-3 * 0.5 / ETA * 12.0, rel=1e-12)


@pytest.mark.parametrize("flow", [{}, {"stress_filter_strain": 0.005},
                                  {"stress_average": "last_step"}],
                         ids=["two_steps", "filter", "last_step"])
def test_lees_edwards_resume_is_bit_identical(tmp_path, flow):
    """The feedback's memory (last viscosities, filtered viscosity, integral term) is
    in the checkpoint: a resumed run is bit for bit the uninterrupted one."""
    d = _le_scene({"shear_stress": 1.0, **flow}, steps=120)
    d["output"].update(checkpoint_every=40, trajectory_every=0)
    scene = write_scene(tmp_path / "le.toml", d)
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    run_scene(scene, part, progress=False, until_step=60)
    run_scene(scene, part, progress=False, resume=True)
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()
    a, _, _ = load_state(full / "final_state.npz")
    b, _, _ = load_state(part / "final_state.npz")
    assert np.array_equal(a.positions, b.positions) and a.le_offset == b.le_offset


# ---------------------------------------------------------------------------- long


def _mean_err(x):
    """Mean and a batch-means standard error (10 batches)."""
    x = np.asarray(x, float)
    b = np.array_split(x, 10)
    m = np.array([np.mean(y) for y in b])
    return float(np.mean(x)), float(np.std(m, ddof=1) / math.sqrt(len(m)))


@pytest.mark.slow
@pytest.mark.parametrize("boundary", ["walls", "lees_edwards"])
def test_dense_stress_control_matches_rate_control(boundary):
    """phi = 0.3, small box: rate control at gdot gives a mean total stress sigma;
    stress control at sigma, from the same packing, gives back gdot and the same
    eta_r within the errors of the runs."""
    gdot, steps = 0.052875, 6000
    d = tiny_scene(output={"sample_every": 20, "plots": False},
                   integrator={"type": "semi_implicit", "dt": 5e-3,
                               "iteration_tolerance": 2.5e-4},
                   particles={"phi": 0.3, "seed": 3, "initial_velocity": "rest"},
                   flow={"shear_rate": gdot}, run={"steps": steps})
    if boundary == "lees_edwards":
        d["box"] = {"size": 10, "boundary": "lees_edwards"}
        d["interactions"] = d["interactions"][:2]
    rate_sim = build_simulation(load_scene(d))
    df = rate_sim.run(steps=steps).iloc[steps // 40:]
    stress_col = "wall_sigma_xz" if boundary == "walls" else "sigma_xz"
    sp, sp_err = _mean_err(df[stress_col])
    sigma = sp + ETA * gdot
    d["flow"] = {"shear_stress": sigma}
    d["integrator"]["iteration_tolerance"] = 1e-3 * gdot / (sigma / ETA)
    sim = build_simulation(load_scene(d))
    df2 = sim.run(steps=steps).iloc[steps // 40:]
    rate, rate_err = _mean_err(df2["shear_rate_in"])
    # sigma = sigma_p(gdot) + eta gdot: the stress error maps to a rate error
    slope = sigma / gdot
    tol = 3 * math.hypot(rate_err, sp_err / slope)
    assert abs(rate - gdot) < tol, (rate, gdot, tol)
    col = "eta_r_wall" if boundary == "walls" else "eta_r_in"
    e1, e1_err = _mean_err(df[col])
    e2, e2_err = _mean_err(df2[col])
    assert abs(e1 - e2) < 3 * math.hypot(e1_err, e2_err), (e1, e2, e1_err, e2_err)

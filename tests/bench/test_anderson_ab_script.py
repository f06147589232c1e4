"""benchmarks/anderson_ab.py --jammed: its per-round counters add up to the solver's."""

import copy
from pathlib import Path

import pytest

import lubdyn.integrators.velocity_solve as vs
from lubdyn.scene import build_simulation, load_scene
from lubdyn.scene.load import read_toml
from script_loader import load_script

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "anderson_ab.py"


@pytest.fixture(scope="module")
def ab():
    return load_script(SCRIPT, "lubdyn_bench_anderson_ab")


def friction_sim():
    raw = read_toml(ROOT / "examples" / "friction.toml")
    raw["integrator"]["iterations"] = 120  # the frictional cap, set explicitly
    raw["output"]["plots"] = False
    return build_simulation(load_scene(raw, base_dir=ROOT / "examples"))


def test_round_counts_add_up_and_the_solver_is_restored(ab):
    originals = (vs.solve_passes, vs.converged)
    sim0 = friction_sim()
    sim0.run(steps=3)
    variants = {"plain": {"kind": "plain"}, "anderson_m3": {"kind": "anderson", "memory": 3}}
    log = ab.RoundLog()
    try:
        out = ab.jammed_case("friction", sim0, variants, 2, log)
    finally:
        log.close()
    assert (vs.solve_passes, vs.converged) == originals
    for name, var in variants.items():
        # the same steps without the counters: passes as counted, and every pass of
        # the first step traced (warm-started, each pass is tested)
        sim = copy.deepcopy(sim0)
        ab.set_variant(sim, var)
        p0 = sim.integrator.iterations_done
        sim.run(steps=1)
        p1 = sim.integrator.iterations_done
        sim.run(steps=1)
        r = out["variants"][name]
        assert r["steps_held"] == 2 and r["failure"] == ""
        assert r["passes_per_step"] * 2 == sim.integrator.iterations_done - p0
        first = r["first_step"]
        assert sum(first["passes"]) == p1 - p0
        assert all(p is None or 0 <= p < n for p, n in
                   zip(first["first_pass_passing"], first["passes"], strict=True))
        assert 1 <= r["rounds_per_step"] and r["rounds_at_cap"] <= r["rounds"]
    assert out["variants"]["plain"]["mixed"] == 0
    assert out["variants"]["anderson_m3"]["mixed"] > 0

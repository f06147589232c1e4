"""benchmarks/profile.py: its wrappers find the phases of today's integrators."""

import time
from pathlib import Path

import pytest

from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene
from script_loader import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "benchmarks" / "profile.py"


@pytest.fixture(scope="module")
def prof():
    return load_script(SCRIPT, "lubdyn_bench_profile")


@pytest.mark.parametrize("integrator", [
    {"type": "semi_implicit", "dt": 1e-3, "control": "fixed", "n_pass": 1, "iterations": 1},
    {"type": "velocity_verlet", "dt": 1e-5}], ids=["si_one_pass", "vv"])
@pytest.mark.parametrize("cpu", [False, True])
def test_profile_times_every_phase_of_a_step(prof, integrator, cpu, monkeypatch):
    if cpu:
        monkeypatch.setitem(prof.CLOCK, "clock", time.process_time)
    sim = build_simulation(load_scene(example_scene("walls", integrator=integrator)))
    sim.run(steps=2)
    timers = prof.Timers()
    prof.instrument(sim, timers)
    steps = 4
    t0 = prof.CLOCK["clock"]()
    sim.run(steps=steps)
    rows = {r["phase"]: r for r in prof.table(timers, prof.CLOCK["clock"]() - t0, steps)}
    main = "sweeps" if integrator["type"] == "semi_implicit" else "explicit forces"
    assert rows[main]["calls_per_step"] == 1.0
    for phase in ("geometry", "lubrication law", "repulsion", "walls", "health check"):
        assert rows[phase]["calls_per_step"] >= 1.0, phase
    assert sum(r["percent"] for r in rows.values()) == pytest.approx(100.0)

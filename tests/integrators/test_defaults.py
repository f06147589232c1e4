"""Integrator defaults: an integrator block with only ``type`` and ``dt`` is the
stable, fast mode (one sub-step, iterated over-relaxed Gauss-Seidel, gap-aware;
docs/accuracy-cost.md, docs/stability.md); the paper's sub-stepped scheme with its
published sweep control is ``type = "semi_implicit_paper"``.

The slow test runs the paper scene (examples/shear_phi040.toml, 3129 spheres) with
the defaults only: ``python -m pytest -m slow tests/test_defaults.py -s``.
"""

from __future__ import annotations

import copy
import math
import time
from pathlib import Path

import numpy as np
import pytest
import tomllib

from lubdyn.integrators import SemiImplicit, SemiImplicitPaper
from lubdyn.integrators.sweep_control import FixedControl, MonitoredControl, PublishedControl
from lubdyn.scene import build_simulation, load_scene
from script_loader import load_script

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: the validated fast setting (docs/accuracy-cost.md, "validated")
FAST = {"control": FixedControl, "n_sweep": 1, "iterations": 30, "iteration_tolerance": 1e-3,
        "relaxation": 1.4, "gap_aware": True, "implicit_repulsion": True, "warm_start": True}


def _assert_fast(integ):
    assert type(integ.control) is FixedControl
    assert integ.control.n == FAST["n_sweep"]
    for k in ("iterations", "iteration_tolerance", "relaxation", "gap_aware",
              "implicit_repulsion", "warm_start"):
        assert getattr(integ, k) == FAST[k], k
    # the warm start is the default (docs/studies/warm_start_replicas, second rule)
    assert integ._warm is not None


def _small_scene(integrator: dict, phi: float = 0.4, rotation: bool = True) -> dict:
    return {
        "box": {"lengths": [10, 10, 10], "boundary": "walls"},
        "flow": {"shear_rate": 0.052875},
        "fluid": {"viscosity": 8.46},
        "particles": {"phi": phi, "seed": 3, "rotation": rotation,
                      "initial_velocity": "linear"},
        "interactions": [
            {"type": "lubrication", "cutoff": 3.0},
            {"type": "repulsion", "f0": 8.4318e-3, "tau": 1000},
            {"type": "wall_lubrication"},
        ],
        "integrator": integrator,
        "observables": [{"type": "diagnostics", "every": 1}],
        "run": {"steps": 40},
    }


def test_python_default_is_the_fast_stable_mode():
    _assert_fast(SemiImplicit(1e-3))


def test_scene_with_only_type_and_dt_resolves_to_the_fast_stable_mode():
    scene = load_scene(_small_scene({"type": "semi_implicit", "dt": 5e-3}))
    integ = build_simulation(scene).integrator
    _assert_fast(integ)
    d = integ.describe()
    assert d["control"]["type"] == "fixed" and d["iterations"] == 30
    # the resolved scene loads back to the same integrator
    again = build_simulation(load_scene(scene.resolved, base_dir=scene.base_dir)).integrator
    assert again.describe() == d


def _warm_start_study():
    """docs/studies/warm_start_replicas/analyse.py (its decision rule) as a module."""
    return load_script("docs/studies/warm_start_replicas/analyse.py",
                       "warm_start_replicas_analyse")


def test_the_first_replica_rule_decided_neither_start():
    """Issue 19, first rule (docs/studies/warm_start_replicas/README.md, written before
    the runs): the warm start fails it, and so does the cold start's own table (seed
    set 12-23 has 7 steady runs; the pooled N2_in chi2/dof is below the band), so the
    replica test of this size cannot decide; the second rule decides the default."""
    import pandas as pd

    study = _warm_start_study()
    sets = pd.read_csv(study.HERE / "sets.csv")
    assert set(sets["seeds"]) == {"0-11", "12-23", "24-35", "0-35"}
    assert set(sets["start"]) == {"cold", "warm"}
    decided, why = study.decide(sets)
    assert not decided and why
    cold = sets[sets["start"] == "cold"].set_index("seeds")
    assert not cold.loc["12-23", "passes_ci_checks"] and not cold.loc["0-35", "N2_in_in"]
    # the cold start's own table is that of the CI scene's study
    assert cold.loc["0-11", "steady"] == 9
    assert cold.loc["0-11", "eta_r_in"] == pytest.approx(2.626, abs=1e-3)


def test_the_default_start_is_the_one_the_second_rule_decided():
    """Issue 19, second rule (README.md there, set before its part B runs): the warm
    start is the default of a block naming only type and dt iff A (warm and cold
    equivalent over the 36 packings) and B (three new full warm runs at dt 2e-2 within
    2.58 combined errors of the cold replicas) hold. The committed tables are what
    the analysis makes of the committed data; they decide, the default follows."""
    import pandas as pd

    study = _warm_start_study()
    part_a = study.equivalence_rows(pd.read_csv(study.HERE / "runs.csv"))
    part_b = study.part_b_rows(pd.read_csv(study.TTS))
    committed_a = pd.read_csv(study.HERE / "second_rule_a.csv")
    committed_b = pd.read_csv(study.HERE / "second_rule_b.csv")
    assert list(committed_a["check"]) == list(part_a["check"])
    assert committed_a["holds"].tolist() == part_a["holds"].tolist()
    np.testing.assert_allclose(committed_a["statistic"], part_a["statistic"], rtol=1e-5)
    assert list(committed_b["check"]) == list(part_b["check"])
    assert list(committed_b["status"]) == list(part_b["status"])
    assert len(part_a) == 6 and part_b["new"].sum() == 4
    decided, why = study.decide_second(part_a, part_b)
    assert decided == study.decide_second(committed_a, committed_b)[0]
    assert (SemiImplicit(1e-3)._warm is not None) == decided, why
    assert SemiImplicit(1e-3).warm_start == decided, why


def _tiny_run_scene(integrator: dict) -> dict:
    raw = _small_scene(integrator)
    raw["box"]["lengths"] = [8, 8, 8]
    raw["run"] = {"steps": 24}
    raw["output"] = {"sample_every": 4, "trajectory_every": 0, "checkpoint_every": 6,
                     "plots": False}
    return raw


def test_warm_start_false_is_the_cold_step_and_every_record_says_which():
    """The cold start stays as ``warm_start = false``; describe(), the resolved scene
    and the run's summary say which start ran."""
    cold = SemiImplicit(1e-3, warm_start=False)
    assert cold._warm is None and cold.describe()["warm_start"] is False
    assert SemiImplicit(1e-3).describe()["warm_start"] is True
    scene = load_scene(_small_scene({"type": "semi_implicit", "dt": 5e-3}))
    assert scene.resolved["integrator"]["warm_start"] is True
    scene = load_scene(_small_scene({"type": "semi_implicit", "dt": 5e-3, "warm_start": False}))
    assert scene.resolved["integrator"]["warm_start"] is False
    assert build_simulation(scene).integrator._warm is None


def test_a_checkpoint_of_a_cold_default_run_resumes_from_its_scene_copy(tmp_path):
    """A run started before the default changed has ``warm_start = false`` in its
    resolved scene (``scene.toml`` of the run folder) and in its checkpoint's key:
    resumed from that copy it continues bit for bit; resumed from a scene naming
    only type and dt (now warm) it is refused with a clear message."""
    from lubdyn.errors import LubdynError
    from lubdyn.io import load_state
    from lubdyn.runner import run_scene

    old = load_scene(_tiny_run_scene({"type": "semi_implicit", "dt": 5e-3,
                                      "warm_start": False}))
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(old, full, progress=False)
    assert run_scene(old, part, progress=False, until_step=12)["status"] == "interrupted"
    new = load_scene(_tiny_run_scene({"type": "semi_implicit", "dt": 5e-3}))
    with pytest.raises(LubdynError, match="different scene") as err:
        run_scene(new, part, progress=False, resume=True)
    assert "scene.toml" in str(err.value) and "--resume" in str(err.value)
    copy_ = load_scene(part / "scene.toml")
    assert copy_.resolved["integrator"]["warm_start"] is False
    s = run_scene(copy_, part, progress=False, resume=True)
    assert s["status"] == "completed" and s["steps"] == 24
    a, _, _ = load_state(full / "final_state.npz")
    b, _, _ = load_state(part / "final_state.npz")
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.velocities, b.velocities) and np.array_equal(a.omegas, b.omegas)
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()


def test_a_scene_without_an_integrator_type_is_fast_too():
    integ = build_simulation(load_scene(_small_scene({"dt": 1e-3}))).integrator
    _assert_fast(integ)


def test_the_default_step_is_one_iterated_sub_step_and_stable_at_large_dt():
    """phi 0.4 at dt = 5e-3 (fifty times the paper's dt): one sub-step per step,
    several Gauss-Seidel iterations in it, no overlap, no wall crossing."""
    sim = build_simulation(load_scene(_small_scene({"type": "semi_implicit", "dt": 5e-3},
                                                   rotation=False)))
    sim.run(steps=40)
    df = sim.samples
    assert (df["n_pass"] == 1).all() and (df["passes_spent"] == 1).all()
    assert sim.integrator.iterations_done > 2 * 40
    assert (df["min_gap"] > 0).all() and (df["min_wall_gap"] > 0).all()


def test_adaptive_controls_keep_the_single_sweep_sub_steps():
    """Asking for an adaptive sweep count means the paper's sub-stepped scheme: one
    sweep per sub-step unless iterations are asked for."""
    for control, cls in (("monitored", MonitoredControl), ("published", PublishedControl)):
        integ = SemiImplicit(1e-4, control=control)
        assert type(integ.control) is cls and integ.iterations == 1
        assert integ.warm_start is False and integ._warm is None  # not applicable
        assert SemiImplicit(1e-4, control=control, iterations=5).iterations == 5
    assert SemiImplicit(1e-3, control="fixed", iterations=1).iterations == 1
    assert SemiImplicit(1e-3, control=FixedControl(2)).iterations == 30


def test_the_paper_scheme_has_its_own_name():
    integ = SemiImplicitPaper(1e-4)
    assert type(integ.control) is PublishedControl
    assert integ.iterations == 1 and integ.implicit_repulsion is False
    assert integ.warm_start is False and integ._warm is None
    assert integ.control.tolerance == 1e-3 and integ.control.max_sweeps == 1024
    scene = load_scene(_small_scene({"type": "semi_implicit_paper", "dt": 1e-4}))
    sim = build_simulation(scene)
    assert isinstance(sim.integrator, SemiImplicitPaper)
    assert sim.integrator.describe()["type"] == "semi_implicit_paper"
    assert sim.integrator.describe()["control"]["type"] == "published"
    sim.run(steps=3)
    assert (sim.samples["passes_spent"] >= 3).all()   # n and n/2 compared every step


@pytest.mark.parametrize("name", ["quickstart", "lees_edwards", "table3_fast"])
def test_fast_examples_use_the_defaults(name):
    _assert_fast(build_simulation(load_scene(EXAMPLES / f"{name}.toml")).integrator)


def test_the_long_paper_example_names_the_paper_scheme():
    integ = build_simulation(load_scene(EXAMPLES / "shear_phi040.toml")).integrator
    assert isinstance(integ, SemiImplicitPaper) and integ.iterations == 1


# ---------------------------------------------------------------- the paper scene, slow


class _Track:
    """Every step: the exact smallest pair and wall gaps; the Gauss-Seidel passes
    spent up to ``window_strain``."""

    every = 1
    reads_gaps = True

    def __init__(self, window_strain: float):
        self.min_gap = math.inf
        self.min_wall_gap = math.inf
        self.window_strain = window_strain
        self.window = None   # (steps, passes) at window_strain

    def __call__(self, sim):
        (g, _), (w, _) = sim.model.min_gaps()
        self.min_gap = min(self.min_gap, g)
        self.min_wall_gap = min(self.min_wall_gap, w)
        if self.window is None and sim.strain >= self.window_strain - 1e-12:
            self.window = (sim.state.step, sim.integrator.iterations_done)


def _paper_scene(dt: float, rotation: bool) -> dict:
    with open(EXAMPLES / "shear_phi040.toml", "rb") as fh:
        raw = tomllib.load(fh)
    raw = copy.deepcopy(raw)
    raw["integrator"] = {"type": "semi_implicit", "dt": dt}   # the defaults only
    raw["particles"]["rotation"] = rotation
    raw["observables"] = [{"type": "diagnostics", "every": 1000}]
    raw["output"] = {"plots": False}
    return raw


def _run_paper(dt: float, rotation: bool, strain: float, window: float) -> dict:
    sim = build_simulation(load_scene(_paper_scene(dt, rotation), base_dir=EXAMPLES))
    track = _Track(window)
    t0 = time.process_time()
    sim.run(strain=strain, callbacks=[track])
    cpu = time.process_time() - t0
    steps = sim.state.step
    passes = sim.integrator.iterations_done
    wsteps, wpasses = track.window
    out = {"dt": dt, "rotation": rotation, "strain": sim.strain, "steps": steps,
           "min_gap": track.min_gap, "min_wall_gap": track.min_wall_gap,
           "passes_per_step": passes / steps, "passes_per_strain": passes / sim.strain,
           "window_passes_per_strain": wpasses / (wsteps * dt * sim.shear_rate),
           "cpu_s_per_strain": cpu / sim.strain, "sweeps_per_step": sim.sweeps_spent / steps,
           "limited": sim.integrator.limited}
    print("\nPAPER-DEFAULTS", out, flush=True)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("rotation", [True, False], ids=["rotation", "no_rotation"])
def test_paper_scene_defaults_only_are_stable_and_cheaper_per_strain(rotation):
    """The paper scene with only type and dt: dt 1e-3 and 5e-3 to strain 1 without
    overlap or wall crossing (the run stops with InstabilityError otherwise, and
    every step's exact gaps are tracked), and Gauss-Seidel passes per unit strain at
    dt 1e-3 below those at dt 1e-4 (over the same first strain 0.02; the dt 1e-4
    run covers only that window)."""
    window = 0.02
    runs = {dt: _run_paper(dt, rotation, 1.0, window) for dt in (1e-3, 5e-3)}
    ref = _run_paper(1e-4, rotation, window, window)
    for r in runs.values():
        assert r["strain"] >= 1.0 - 1e-9
        assert r["min_gap"] > 0 and r["min_wall_gap"] > 0
        assert np.isfinite(r["passes_per_step"])
    assert runs[1e-3]["window_passes_per_strain"] < ref["window_passes_per_strain"]
    assert runs[1e-3]["passes_per_strain"] < ref["passes_per_strain"]


def test_accuracy_cost_rungs_without_a_control_stay_sub_stepped():
    """The study's "as published" rungs name no control: they must keep meaning the
    sub-stepped scheme (monitored control, one sweep per sub-step), not the new
    default; rungs that name their control are passed on unchanged."""
    from lubdyn.builtins import integrators
    from lubdyn.studies.accuracy_cost import FULL_LADDER, _rung_integrator

    published = [r for r in FULL_LADDER if r["type"] == "semi_implicit" and "control" not in r]
    assert published
    for rung in published:
        table = {k: v for k, v in _rung_integrator(rung).items() if k != "type"}
        integ = integrators.get("semi_implicit")(**table)
        assert type(integ.control) is MonitoredControl and integ.iterations == 1
    fixed = next(r for r in FULL_LADDER if r.get("control") == "fixed")
    assert _rung_integrator(fixed) == fixed


def test_frictional_contacts_raise_the_default_iteration_cap():
    """A scene with frictional contacts (mu > 0) and only type + dt iterates up to 120
    Gauss-Seidel iterations (rigid frictional clusters converge slowly; with 30 the
    phi 0.52 stability box overlaps at dt 5e-3); frictionless scenes and an explicit
    ``iterations`` keep theirs."""
    d = tomllib.loads((EXAMPLES / "friction.toml").read_text())
    d["integrator"] = {"type": "semi_implicit", "dt": 1.25e-3}
    sim = build_simulation(load_scene(d))
    sim.run(steps=2)
    assert sim.integrator.iterations == SemiImplicit.DEFAULT_FRICTIONAL_ITERATIONS == 120
    for inter in d["interactions"]:
        if inter["type"] == "contact":
            inter["mu"] = 0.0
    sim = build_simulation(load_scene(d))
    sim.run(steps=2)
    assert sim.integrator.iterations == SemiImplicit.DEFAULT_ITERATIONS == 30
    d["integrator"]["iterations"] = 45
    for inter in d["interactions"]:
        if inter["type"] == "contact":
            inter["mu"] = 1.0
    sim = build_simulation(load_scene(d))
    sim.run(steps=2)
    assert sim.integrator.iterations == 45

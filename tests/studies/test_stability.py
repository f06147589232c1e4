"""Stability on hard cases, clean failure of unstable runs, flat memory.

CI versions (boxes of 8-10 radii, a few hundred steps at dt = 1e-3) of every case
of :mod:`lubdyn.studies.stability` with the semi-implicit integrator in its iterated
mode; the full-size cases (strain 5 at phi 0.45/0.50 in boxes 16 and 32, ...) and
a 1e6-step memory run are marked ``slow`` (``pytest -m slow``; hours for the
32-radius boxes).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
import tomli_w

from lubdyn import InstabilityError
from lubdyn.cli import main
from lubdyn.io import load_checkpoint, load_state, read_table
from lubdyn.packing import min_surface_gap
from lubdyn.scene import build_simulation, load_scene
from lubdyn.studies import stability as S

QUICK = {c.name: c for c in S.cases(quick=True)}
SHEARED = [n for n in QUICK if n != "pressed_pair_equilibrium"]


class _Watch:
    """Every step: positions and velocities finite, smallest gaps (as checked)."""

    every = 1

    def __init__(self):
        self.finite = True
        self.gaps = []
        self.wall_gaps = []
        self.pair_gap = []

    def __call__(self, sim):
        st = sim.state
        self.finite &= bool(np.isfinite(st.positions).all() and np.isfinite(st.velocities).all())
        (g, _), (w, _) = sim.model.min_gaps()
        self.gaps.append(g)
        self.wall_gaps.append(w)
        if st.n == 2:
            self.pair_gap.append(float(np.linalg.norm(st.positions[1] - st.positions[0])
                                       - st.radii.sum()))


# ---------------------------------------------------------------------------- the cases


def test_cases_are_what_they_claim():
    c = QUICK
    assert set(S.INTEGRATORS) == {"si_iterated", "si_published", "velocity_verlet", "euler"}
    # the default cap: 30, or 120 with frictional contacts (set in the step's setup)
    assert "iterations" not in S.INTEGRATORS["si_iterated"]
    assert S.INTEGRATORS["si_iterated"]["control"] == "fixed"
    # touching a wall: some particles start at wall gap 1e-6
    st = S.initial_state(c["wall_touch_phi0.45"])
    h = np.minimum(st.positions[:, 2] - st.radii, st.box.lengths[2] - st.positions[:, 2] - st.radii)
    assert np.sum(np.isclose(h, 1e-6, rtol=1e-3, atol=0)) >= 4
    assert min_surface_gap(st.positions, st.radii, st.box) >= 0.0099
    # weak repulsion: gdot* = 6 pi eta (a/2)^2 gdot / F0 = 1e4, regularisation 1e-4
    weak = c["weak_repulsion_phi0.45"].scene
    rep = next(t for t in weak["interactions"] if t["type"] == "repulsion")
    assert 6 * math.pi * S.ETA * 0.25 * S.GDOT / rep["f0"] == pytest.approx(1e4, rel=1e-3)
    assert all(t["regularisation"] == 1e-4 for t in weak["interactions"] if "regularisation" in t)
    # poly-dispersity through the scene, at phi = 0.50
    for name, ratio in (("bidisperse_1to1.4_phi0.50", 1.4), ("polydisperse_1to2_phi0.50", 2.0)):
        st = S.initial_state(c[name])
        assert st.radii.max() / st.radii.min() == pytest.approx(ratio, rel=1e-9)
        phi = 4 / 3 * math.pi * np.sum(st.radii ** 3) / st.box.volume
        assert phi == pytest.approx(0.50, rel=1e-9)
    # pairs at and below the regularisation gap
    for gap in (1e-3, 1e-4):
        for kind in ("sheared", "pressed"):
            st = S.initial_state(c[f"pair_gap{gap:.0e}_{kind}"])
            assert min_surface_gap(st.positions, st.radii, st.box) == pytest.approx(gap, rel=1e-6)


@pytest.mark.parametrize("name", SHEARED)
def test_iterated_semi_implicit_survives_the_hard_case(name):
    case = QUICK[name]
    watch = _Watch()
    row = S.run_rung(case, "si_iterated", 1e-3, steps=300, monitor=watch)
    assert row["stable"], row["failure"]
    assert row["steps_run"] == 300
    assert watch.finite
    assert min(watch.gaps) > 0 and row["min_gap"] > 0 and row["final_min_gap"] > 0
    if not math.isnan(row["min_wall_gap"]):
        assert min(watch.wall_gaps) > 0 and row["min_wall_gap"] > 0
    # limiter activations and Gauss-Seidel iterations are reported
    assert isinstance(row["limited"], int) and row["limited"] >= 0
    assert 1 <= row["gs_iterations_per_step"] <= 30
    assert row["wall_time"] > 0


def test_pressed_pair_settles_at_the_equilibrium_from_above():
    case = QUICK["pressed_pair_equilibrium"]
    h_star = S.repulsion_equilibrium(5.0)
    assert h_star == pytest.approx(9.8819e-4, rel=1e-4)
    watch = _Watch()
    row = S.run_rung(case, "si_iterated", 1e-3, steps=10_000, monitor=watch)  # t = 10
    gaps = np.array(watch.pair_gap)
    assert row["stable"], row["failure"]
    assert np.all(gaps > 0)
    assert gaps.min() > 0.98 * h_star  # from above: no overshoot through h*, let alone 0
    assert np.all(np.diff(gaps) <= 1e-12)  # monotone approach
    assert gaps[-1] == pytest.approx(h_star, rel=1e-3)
    assert row["final_gap_over_h_eq"] == pytest.approx(1.0, rel=1e-3)


def test_a_pair_that_does_not_settle_is_not_a_pass():
    """A bounded oscillation about the wrong gap fails the pressed-pair criterion."""
    case = QUICK["pressed_pair_equilibrium"]
    row = S.run_rung(case, "velocity_verlet", 2e-3, steps=5000)  # t = 10
    assert not row["stable"] and row["failure_kind"] == "not_settled"


# ---------------------------------------------------------------------------- failures


def test_explicit_run_at_too_large_dt_fails_fast_and_says_why():
    case = QUICK["pair_gap1e-04_pressed"]
    d = dict(case.scene, integrator={"type": "velocity_verlet", "dt": 1e-3})
    sim = build_simulation(load_scene(d))
    with pytest.raises(InstabilityError) as info:
        sim.run(steps=10_000)
    exc = info.value
    # fast: within 20 of the 10,000 steps asked for (a step count, not a timing)
    assert 1 <= exc.step <= 20 and exc.time == pytest.approx(exc.step * 1e-3)
    assert exc.reason == "particle overlap" and exc.particles == (0, 1)
    assert exc.gap is not None and exc.gap < 0
    msg = str(exc)
    for part in (f"step {exc.step}", "t = ", "particles 0, 1", "gap -", "Reduce dt"):
        assert part in msg, (part, msg)
    assert sim.last_good is not None and sim.last_good.step < exc.step
    # the study records the same failure instead of dying
    row = S.run_rung(case, "velocity_verlet", 1e-3)
    assert not row["stable"] and row["failure_kind"] == "overlap"
    assert row["fail_step"] == exc.step and row["fail_particles"] == "0 1"
    assert row["fail_gap"] < 0 and "Reduce dt" in row["failure"]


def test_unstable_cli_run_exits_3_and_leaves_readable_files(tmp_path, capsys):
    """Forward Euler at dt = 1e-3 on the pressed pair fails near step 4950, after four
    checkpoints: the files written before the failure stay intact."""
    scene = dict(QUICK["pressed_pair_equilibrium"].scene)
    scene.update(integrator={"type": "euler", "dt": 1e-3}, run={"steps": 8000},
                 observables=[{"type": "diagnostics", "every": 100}],
                 output={"sample_every": 100, "checkpoint_every": 1000, "plots": False})
    path = tmp_path / "pair.toml"
    path.write_text(tomli_w.dumps(scene))
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    rc = main(["run", str(path), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 3, err
    assert "unstable" in err and "last_good_state.npz" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unstable" and "overlap" in summary["error"]
    fail_step = int(summary["error"].split("at step ")[1].split()[0])
    assert 4000 < fail_step < 8000
    df = read_table(out / "observables.csv")
    steps = df["step"].to_numpy()
    assert len(df) == fail_step // 100 and np.all(np.diff(steps) == 100)
    assert steps[-1] < fail_step and np.isfinite(df["min_gap"]).all()
    assert (df["min_gap"] > 0).all()
    good, _, meta = load_state(out / "last_good_state.npz")
    assert good.step < fail_step and np.isfinite(good.positions).all()
    assert min_surface_gap(good.positions, good.radii, good.box) > 0
    arrays, cmeta = load_checkpoint(out / "checkpoint.npz")
    assert cmeta["step"] == 1000 * (fail_step // 1000)
    ck_samples = arrays["samples"]
    k = ck_samples.shape[1]
    cols = list(cmeta["sample_columns"])
    assert np.allclose(ck_samples[cols.index("min_gap")], df["min_gap"].to_numpy()[:k])
    assert (out / "notes.txt").read_text() == "mine"
    assert not (out / "final_state.npz").exists()


# ---------------------------------------------------------------------------- the study


def test_summary_finds_the_largest_stable_dt_below_the_first_failure():
    rows = []
    for integ, ok in (("a", [1, 1, 0, 1]), ("b", [0]), ("c", [1, 1, 1, 1])):
        for dt, s in zip((1e-5, 1e-4, 1e-3, 5e-3), ok, strict=False):
            rows.append({"case": "x", "integrator": integ, "dt": dt, "stable": bool(s),
                         "failure_kind": "" if s else "overlap"})
    t = S.summarise(pd.DataFrame(rows), ladder=(1e-5, 1e-4, 1e-3, 5e-3)).set_index("integrator")
    assert t.loc["a", "largest_stable_dt"] == 1e-4 and t.loc["a", "first_unstable_dt"] == 1e-3
    assert t.loc["b", "label"] == "< 1e-05" and math.isnan(t.loc["b", "largest_stable_dt"])
    assert t.loc["c", "label"] == "0.005 (top)"


def test_study_command_writes_tables_and_resumes(tmp_path, monkeypatch, capsys):
    real = S.stability_study
    calls = []

    def small(out, quick=False, workers=1):
        calls.append((quick, workers))
        return real(out, quick=quick, workers=workers, only_cases=["pair_gap1e-04_pressed"],
                    integrators=["si_iterated", "euler"], ladder=(1e-4, 2e-4, 1e-3),
                    log=lambda *a: None)

    monkeypatch.setattr(S, "stability_study", small)
    out = tmp_path / "st"
    assert main(["study", "stability", "--quick", "--out", str(out)]) == 0
    assert calls == [(True, 1)]
    res = pd.read_csv(out / "results.csv")
    assert set(res["integrator"]) == {"si_iterated", "euler"}
    si = res[res["integrator"] == "si_iterated"]
    assert list(si["dt"]) == [1e-4, 2e-4, 1e-3] and si["stable"].all()
    eu = res[res["integrator"] == "euler"]
    assert list(eu["dt"]) == [1e-4, 2e-4] and list(eu["stable"]) == [True, False]
    for col in ("failure_kind", "fail_step", "fail_particles", "fail_gap", "min_gap",
                "limited", "gs_iterations_per_step", "wall_time"):
        assert col in res.columns
    md = (out / "stability.md").read_text()
    assert "| `pair_gap1e-04_pressed` | 0.001 (top) | 0.0001 (overlap at 0.0002) |" in md
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 2
    # a second invocation reuses the stored rungs
    before = {p.name: p.stat().st_mtime_ns for p in (out / "rungs").iterdir()}
    assert main(["study", "stability", "--quick", "--out", str(out)]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in (out / "rungs").iterdir()}
    assert before == after
    pd.testing.assert_frame_equal(pd.read_csv(out / "results.csv"), res)


def test_study_command_arguments(capsys):
    assert main(["study", "accuracy-cost"]) == 2
    assert "needs a SCENE" in capsys.readouterr().err
    assert main(["study", "stability", "scene.toml"]) == 2
    assert main(["study", "bogus"]) == 2
    assert main(["study", "stability", "--workers", "0"]) == 2


# ---------------------------------------------------------------------------- memory


def _memory_run(steps: int, every: int = 1000) -> np.ndarray:
    psutil = pytest.importorskip("psutil")
    d = {"box": {"lengths": [8, 8, 8], "boundary": "walls"}, "flow": {"shear_rate": S.GDOT},
         "fluid": {"viscosity": S.ETA}, "particles": {"n": 20, "seed": 0},
         "interactions": [{"type": "lubrication"}, {"type": "repulsion", "f0": S.F0},
                          {"type": "wall_lubrication"}],
         "integrator": dict(S.INTEGRATORS["si_iterated"], dt=1e-3),
         # sample rarely: the sample buffer grows with the samples, by design
         "observables": [{"type": "diagnostics", "every": every},
                         {"type": "stress", "every": every}]}
    sim = build_simulation(load_scene(d))
    proc = psutil.Process()
    rss = []

    class Probe:
        def __init__(self, every):
            self.every = every

        def __call__(self, sim):
            rss.append(proc.memory_info().rss)

    sim.run(steps=1000)  # compile, allocate, settle
    sim.run(steps=steps, callbacks=[Probe(max(1000, steps // 20))])
    assert sim.state.step == steps + 1000 and np.isfinite(sim.state.positions).all()
    return np.array(rss, float)


def test_memory_stays_flat_over_1e4_steps():
    rss = _memory_run(10_000)
    assert rss.max() - rss[0] < 4e6, np.diff(rss)


@pytest.mark.slow
def test_memory_stays_flat_over_1e6_steps():
    rss = _memory_run(1_000_000, every=10_000)
    assert rss.max() - rss[0] < 8e6, np.diff(rss)


# ---------------------------------------------------------------------------- full size


@pytest.mark.slow
@pytest.mark.parametrize("name", [c.name for c in S.cases(quick=False)])
def test_full_case_is_stable_at_dt_1e3_iterated(name):
    """The full hard cases (strain 5; t = 10 / 40 for the pressed pairs) at dt = 1e-3."""
    case = S.case_by_name(name, quick=False)
    watch = _Watch()
    row = S.run_rung(case, "si_iterated", 1e-3, monitor=watch)
    assert row["stable"], row["failure"]
    assert watch.finite and min(watch.gaps) > 0 and row["final_min_gap"] > 0
    if case.strain is not None:
        assert row["strain_run"] >= case.strain - 1e-9
    if case.from_above:
        assert row["final_gap_over_h_eq"] == pytest.approx(1.0, rel=1e-3)


def test_remedies_name_the_knobs_of_the_integrator():
    from lubdyn.integrators.explicit import VelocityVerlet
    from lubdyn.integrators.semi_implicit import SemiImplicit

    it = SemiImplicit(5e-3, control="fixed", iterations=30, tolerance=1e-2).remedy()
    assert "dt (now 0.005)" in it and "iteration tolerance (now 0.01)" in it
    from lubdyn.integrators.semi_implicit_paper import SemiImplicitPaper

    paper = SemiImplicitPaper(1e-3).remedy()   # the sub-stepped, explicit-repulsion scheme
    assert "iterations = 30" in paper and "'semi_implicit' with only dt" in paper
    assert "implicit_repulsion = true" in paper
    assert "implicit_repulsion" not in SemiImplicit(1e-3, control="monitored").remedy()
    assert "semi-implicit" in VelocityVerlet(1e-4).remedy()

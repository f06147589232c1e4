"""The stress-controlled flow curves (lubdyn.studies.stress_flow / _rows / _report).

Default run: the scenes (the flow-curve study's, with the stress imposed and the
critical load set from sigma*), the chain keys, the window rate, the slopes and
hysteresis of the report on synthetic rows, and a smoke run of the machinery (a
tiny fresh run and one chained on it: the chained run starts from the other's
final state, and a second call runs nothing). Opt-in (slow): two stresses at
phi = 0.56 in the study's box.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lubdyn.studies.friction_jamming import ETA, GDOT, append_row, case_scene, read_rows
from lubdyn.studies.stress_flow import (
    STRESS_FIELDS,
    StressCase,
    continued_cases,
    e_ref,
    eref_map,
    main,
    run_study,
    stress_cases,
    sweep_cases,
)
from lubdyn.studies.stress_flow_report import compare, hysteresis, points, slope, write_report
from lubdyn.studies.stress_flow_rows import window_rate


def test_scene_is_the_flow_curve_scene_under_stress_control():
    c = StressCase(0.56, 0.7, strain=1.0)
    sc = c.scene()
    ref = case_scene(0.56, 1.0, box=10.7, seed=1, strain=1.0)
    sigma = ETA * GDOT * e_ref(0.56)
    assert sc["flow"] == {"shear_stress": pytest.approx(sigma)}
    assert e_ref(0.56) == pytest.approx(45.0)
    con = sc["interactions"][2]
    # sigma* = sigma / sigma_CL with sigma_CL = F_CL / (6 pi a^2), a = 1
    assert sigma / (con["f_cl"] / (6 * math.pi)) == pytest.approx(0.7)
    assert con["mu"] == 1.0 and con["kn"] == ref["interactions"][2]["kn"]
    assert sc["run"] == {"steps": math.ceil(1.0 / (GDOT * 2e-3) - 1e-9)}
    assert sc["integrator"] == ref["integrator"]
    for k in ("box", "particles", "fluid", "neighbours"):
        assert sc[k] == ref[k]
    assert sc["interactions"][:2] == ref["interactions"][:2]
    assert StressCase(0.56, math.inf).scene()["interactions"][2]["f_cl"] == 0.0
    with pytest.raises(ValueError, match="sigma"):
        StressCase(0.56, 0.0).scene()
    assert [x.sigma_star for x in stress_cases([0.56], (0.1, 1.0))] == [0.1, 1.0]


def test_sweep_chains_and_keys():
    sw = sweep_cases(0.58, (3.0, 0.3, 1.0))
    assert [(c.sigma_star, c.branch) for c in sw] == [
        (0.3, "fresh"), (1.0, "up"), (3.0, "up"), (1.0, "down"), (0.3, "down")]
    assert sw[0].after is None and all(b.after is a for a, b in zip(sw, sw[1:], strict=False))
    # the same scene started from another state is another case
    fresh = StressCase(0.58, 1.0)
    assert sw[1].scene() == fresh.scene() and sw[1].key() != fresh.key()
    assert sw[1].key() != sw[3].key() and len({c.name for c in sw}) == 5
    # a continued case: the same stress, from the fresh run's final state
    (cont,) = continued_cases([StressCase(0.57, 3.0, e_guess=400.0, start_rate=1.0)], 0.8)
    assert cont.after == StressCase(0.57, 3.0, e_guess=400.0, start_rate=1.0)
    assert (cont.branch, cont.strain, cont.e_guess, cont.start_rate) == ("cont", 0.8, 400.0, 1.0)
    assert cont.name.endswith("_cont") and cont.key() != cont.after.key()
    assert cont.scene()["flow"] == cont.after.scene()["flow"]


def test_e_guess_and_rate_tolerance_set_the_scales():
    """A case's own guess of 1 + eta_r sets the stress (and with it F_CL at the
    same sigma*, so the rate stays near GDOT), and rate_tol gives the iteration
    tolerance in units of GDOT a: iteration_tolerance * sigma/eta = rate_tol * GDOT."""
    base = StressCase(0.57, 3.0, dt=1.25e-3, strain=1.0)
    c = StressCase(0.57, 3.0, dt=1.25e-3, strain=1.0, e_guess=400.0, rate_tol=1e-3)
    sc, sb = c.scene(), base.scene()
    assert c.sigma == pytest.approx(ETA * GDOT * 400.0)
    assert sc["flow"]["shear_stress"] == pytest.approx(ETA * GDOT * 400.0)
    # sigma* = sigma / (F_CL / (6 pi a^2)) is unchanged, F_CL scales with sigma
    assert c.sigma / (sc["interactions"][2]["f_cl"] / (6 * math.pi)) == pytest.approx(3.0)
    assert sc["interactions"][2]["f_cl"] / sb["interactions"][2]["f_cl"] == pytest.approx(
        400.0 / e_ref(0.57))
    tol = sc["integrator"]["iteration_tolerance"]
    assert tol * (c.sigma / ETA) == pytest.approx(1e-3 * GDOT)
    assert "iteration_tolerance" not in sb["integrator"]
    # the spring, the repulsion, dt, steps and sampling are the rate-controlled ones
    for k in ("box", "particles", "fluid", "neighbours", "run", "output"):
        assert sc[k] == sb[k]
    assert sc["interactions"][:2] == sb["interactions"][:2]
    assert sc["interactions"][2]["kn"] == sb["interactions"][2]["kn"]
    assert c.key() != base.key() and c.name == base.name
    with pytest.raises(ValueError, match="e_guess"):
        StressCase(0.57, 3.0, e_guess=0.5).scene()
    with pytest.raises(ValueError, match="rate_tol"):
        StressCase(0.57, 3.0, rate_tol=0.0).scene()
    # the guesses reach every case of a sweep, each stress its own
    sw = sweep_cases(0.57, (0.3, 3.0), eref={0.3: 45.0, 3.0: 400.0}, dt=1.25e-3,
                     rate_tol=1e-3)
    assert [(x.sigma_star, x.branch, x.e_guess) for x in sw] == [
        (0.3, "fresh", 45.0), (3.0, "up", 400.0), (0.3, "down", 45.0)]
    assert all(x.dt == 1.25e-3 and x.rate_tol == 1e-3 for x in sw)
    fr = stress_cases([0.56, 0.57], (1.0,), eref={(0.56, 1.0): 60.0, 1.0: 90.0})
    assert [x.e_guess for x in fr] == [60.0, 90.0]
    assert stress_cases([0.56], (1.0,))[0].e_guess is None


def test_eref_on_the_command_line():
    assert eref_map([0.56], [1.0, 3.0], None) is None
    assert eref_map([0.56], [1.0, 3.0], [70]) == {1.0: 70.0, 3.0: 70.0}
    assert eref_map([0.56, 0.57], [1.0, 3.0], [1, 2, 3, 4]) == {
        (0.56, 1.0): 1.0, (0.56, 3.0): 2.0, (0.57, 1.0): 3.0, (0.57, 3.0): 4.0}
    with pytest.raises(ValueError, match="--eref takes 1, 2"):
        eref_map([0.56], [1.0, 3.0], [1, 2, 3])
    with pytest.raises(SystemExit):   # a usage error, not a traceback
        main(["--runs", "r", "--table", "t.csv", "--phis", "0.56", "--stresses", "1", "3",
              "--eref", "1", "2", "3"])


def test_start_rate_sets_the_first_steps_rate(tmp_path):
    """A fresh case with start_rate begins at start_rate * GDOT (its first step
    makes strain start_rate * GDOT * dt), not at the solvent's sigma/eta = E GDOT,
    and the controller takes over from there; a different start is another case."""
    from lubdyn.io import load_checkpoint
    from lubdyn.studies.stress_flow import run_stress_case, start_at_rate

    dt, steps = 5e-3, 12
    kw = dict(box=9.0, strain=steps * dt * GDOT, dt=dt, sample_strain=dt * GDOT,
              e_guess=200.0)
    c = StressCase(0.55, 0.3, start_rate=2.0, **kw)
    plain = StressCase(0.55, 0.3, **kw)
    assert c.key() != plain.key() and c.scene() == plain.scene()
    start_at_rate(c.scene(), tmp_path / "seed", 2.0 * GDOT)
    arrays, meta = load_checkpoint(tmp_path / "seed" / "checkpoint.npz")
    assert meta["step"] == 0 and arrays["stress_control.scalars"][0] == 2.0 * GDOT
    rows = {}
    for case, name in ((c, "start"), (plain, "plain")):
        row = run_stress_case((case, str(tmp_path / name)))
        assert row["status"] == "completed", row["error"]
        rows[name] = read_rows(tmp_path / name / case.name / "observables.csv")
    assert int(rows["start"][0]["step"]) == 1
    assert float(rows["start"][0]["strain"]) == pytest.approx(2.0 * GDOT * dt, rel=1e-12)
    assert float(rows["plain"][0]["strain"]) == pytest.approx(200.0 * GDOT * dt, rel=1e-12)
    # the controller moves the rate from the start (the stress of the resting packing
    # is below sigma, so the rate rises)
    assert float(rows["start"][-1]["shear_rate_in"]) > 2.0 * GDOT
    with pytest.raises(ValueError, match="start_rate"):
        StressCase(0.55, 0.3, start_rate=300.0, e_guess=200.0).scene()


def test_window_rate_and_slopes():
    t = np.linspace(0.0, 8.0, 33)
    g, e = window_rate(t, 0.5 * t)
    assert g == pytest.approx(0.5) and e == pytest.approx(0.0, abs=1e-15)
    # a rate that changes between blocks has a block error
    g, e = window_rate(t, np.where(t < 4, t, 4 + 3 * (t - 4)))
    assert g == pytest.approx(2.0) and e > 0
    # a rate that falls from 2 to 1 while the stress doubles: slope -1
    s, err, beyond = slope(1.0, 2.0, 0.1, 2.0, 1.0, 0.1)
    assert s == pytest.approx(-1.0) and beyond
    assert err == pytest.approx(math.hypot(0.05, 0.1) / math.log(2.0))
    # overlapping error bars: not beyond, even if the mean falls
    assert not slope(1.0, 2.0, 0.6, 2.0, 1.5, 0.6)[2]


def _row(phi, s, g, ge, branch="fresh"):
    return {"case": f"{phi}_{s}_{branch}", "phi": phi, "branch": branch, "sigma_star": s,
            "gdot_star": g, "gdot_star_err": ge, "one_plus_eta_r": s / g,
            "one_plus_eta_r_err": s / g * ge / g, "z_contact": 2.0, "z_friction": 1.0,
            "steady": False, "stress_within_2pct": 1.0, "stress_dev_mean": 0.001,
            "status": "completed",
            "strain": 1.0}


def test_report_s_shape_and_hysteresis(tmp_path):
    rows = [_row(0.58, s, g, 0.001) for s, g in ((0.3, 0.02), (1.0, 0.03), (3.0, 0.02))]
    rows += [_row(0.58, 1.0, 0.03, 0.001, "up"), _row(0.58, 3.0, 0.02, 0.001, "up"),
             _row(0.58, 1.0, 0.01, 0.002, "down"), _row(0.58, 0.3, 0.02, 0.001, "down")]
    for r in rows:
        append_row(tmp_path / "cases.csv", r, STRESS_FIELDS)
    pts = points(read_rows(tmp_path / "cases.csv"))
    fresh = pts[(0.58, "fresh")]
    assert fresh[0]["slope"] > 0 and fresh[1]["slope"] < 0 and fresh[1]["beyond"]
    h = {x["sigma_star"]: x for x in hysteresis(pts)}
    # the lowest stress's "up" point is the fresh run the sweep starts from
    assert set(h) == {0.3, 1.0} and h[0.3]["z"] == pytest.approx(0.0)
    assert h[1.0]["z"] == pytest.approx(-0.02 / math.hypot(0.001, 0.002))
    # another packing is a branch of its own
    other = dict(_row(0.58, 1.0, 0.03, 0.001), seed=2)
    assert (0.58, "fresh (seed 2)") in points(read_rows(tmp_path / "cases.csv") + [other])
    rate_dir = tmp_path / "rate"
    rate_dir.mkdir()
    (rate_dir / "curves.csv").write_text(
        "phi,seed,gdot_star,sigma_star,one_plus_eta_r,err,frictional_fraction,steady,case\n"
        "0.58,1,0.05,2.0,40,1,0.5,False,x\n0.58,1,inf,0,60,1,1,False,y\n")
    write_report(tmp_path, rate_dir)
    assert (tmp_path / "stress_flow.png").stat().st_size > 0
    assert len(read_rows(tmp_path / "curves.csv")) == 7
    text = (tmp_path / "tables.md").read_text()
    assert "falls beyond the errors" in text and "(down - up) / error" in text


def test_compare_with_rate_control():
    """Interpolation in ln sigma* between the rate points around a stress point,
    the frictionless run below the frictional range (only for a point without
    friction), and nothing outside; a stress point on the curve has ratio 1."""
    rate = [{"phi": 0.56, "gdot_star": g, "sigma_star": s, "one_plus_eta_r": e, "err": ee}
            for g, s, e, ee in ((0.0, 0.0, 30.0, 3.0), (0.02, 10.0, 500.0, 50.0),
                                (0.05, 40.0, 2000.0, 100.0), (math.inf, 0.0, 1400.0, 1.0))]
    pts = {(0.56, "fresh"): [
        {"s": 0.3, "E": 33.0, "Ee": 4.0, "f": 0.0},     # frictionless limit
        {"s": 1.0, "E": 80.0, "Ee": 4.0, "f": 0.2},     # frictional, below the range
        {"s": 20.0, "E": 1000.0, "Ee": 0.0, "f": 0.9},  # on the curve (geometric mean)
        {"s": 100.0, "E": 1.0, "Ee": 1.0, "f": 1.0}]}   # above the range
    c = compare(pts, rate)
    assert [x["how"] for x in c] == ["frictionless", "outside", "interpolated", "outside"]
    assert c[0]["E_rate"] == 30.0 and c[0]["z"] == pytest.approx(3.0 / 5.0)
    assert c[2]["E_rate"] == pytest.approx(1000.0) and c[2]["ratio"] == pytest.approx(1.0)
    assert c[2]["E_rate_err"] == pytest.approx(1000.0 * 0.075)
    assert math.isnan(c[1]["E_rate"]) and math.isnan(c[3]["ratio"])
    assert compare({(0.57, "fresh"): pts[(0.56, "fresh")]}, rate)[2]["how"] == "outside"


def test_smoke_fresh_and_chained(tmp_path):
    """A fresh run (N = 65, 150 steps) and one chained on it at a higher stress,
    through the batch; the chained run starts from the fresh one's final state, the
    stress is held, and a second call reuses the rows."""
    from lubdyn.io import load_checkpoint

    steps = 150
    strain = steps * 5e-3 * GDOT
    base = StressCase(0.55, 0.3, box=9.0, strain=strain, dt=5e-3, sample_strain=0.002)
    up = StressCase(0.55, 3.0, box=9.0, strain=strain, dt=5e-3, sample_strain=0.002,
                    after=base, branch="up")
    table = tmp_path / "cases.csv"
    recs = run_study([base, up], tmp_path / "runs", table, scheduler="inline",
                     progress=False)
    rows = {r["branch"]: r for r in read_rows(table)}
    for r in rows.values():
        assert r["status"] == "completed" and r["error"] == "" and int(r["N"]) == 65
        assert float(r["gdot"]) > 0 and abs(float(r["stress_dev_mean"])) < 0.05
        e = float(r["one_plus_eta_r"])
        assert float(r["gdot_star"]) == pytest.approx(float(r["sigma_star"]) / e)
    end, end_meta = load_checkpoint(tmp_path / "runs" / base.name / "checkpoint.npz")
    _, meta = load_checkpoint(tmp_path / "runs" / up.name / "checkpoint.npz")
    assert meta["step"] == 2 * steps
    # the checkpoint the chained run started from (kept as .prev) is the base run's
    # final state: particles, contact history and controller rate; strain reset
    with np.load(tmp_path / "runs" / up.name / "checkpoint.npz.prev") as seed:
        for k in end:
            if k.startswith(("state_", "model.")):
                assert np.array_equal(seed[k], end[k]), k
        assert seed["stress_control.scalars"][0] == end["stress_control.scalars"][0]
        assert seed["stress_control.scalars"][2] == 0.0
        assert seed["samples"].shape[1] == 0
    assert any(k.startswith("model.") for k in end)     # the contact history is there
    first = read_rows(tmp_path / "runs" / up.name / "observables.csv")[0]
    assert int(first["step"]) > steps and 0.0 < float(first["strain"]) < 0.5 * strain
    again = run_study([base, up], tmp_path / "runs", table, scheduler="inline",
                      progress=False)
    assert len(read_rows(table)) == 2 and again.keys() == recs.keys()


@pytest.mark.slow
def test_stress_control_holds_at_phi_056(tmp_path):
    """Two stresses at phi = 0.56 (box 10.7, N = 111, strain 1): the controller
    holds the stress on average over the window (its per-step measurement
    alternates by several per cent, docs/friction.md), the run is healthy, and the
    higher sigma* has the higher viscosity (thickening) with more frictional
    contacts."""
    cases = stress_cases([0.56], (0.3, 3.0), strain=1.0)
    run_study(cases, tmp_path / "runs", tmp_path / "cases.csv", scheduler="inline",
              progress=False)
    pts = points(read_rows(tmp_path / "cases.csv"))[(0.56, "fresh")]
    # the controller keeps the geometric mean of its per-step measurement at sigma;
    # with frictional contacts that measurement alternates by several per cent and
    # its arithmetic mean lies a few per cent above (docs/friction.md)
    assert abs(pts[0]["dev"]) < 0.01 and abs(pts[1]["dev"]) < 0.1
    assert all(p["status"] == "completed" for p in pts)
    assert pts[1]["E"] > pts[0]["E"] and pts[1]["f"] > pts[0]["f"]

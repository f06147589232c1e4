"""The critical-load flow curves (lubdyn.studies.flow_curve / flow_curve_report).

Default run: the scenes (the jamming study's, mu = 1 and f_cl = F_v/gdot*, and the
two limits), the slope and classification of the report on synthetic curves, and a
smoke run of the machinery (three tiny runs on one packing: a critical load above
every contact force gives the frictionless run to the last digit, a lower one
makes part of the contacts frictional). Opt-in (slow): a flow curve at phi = 0.50.
"""

from __future__ import annotations

import math

import pytest

from lubdyn.studies.flow_curve import FlowCase, flow_cases, rebuild_table, run_study
from lubdyn.studies.flow_curve_report import (
    curves,
    local_slope,
    markdown_tables,
    summarise,
    write_report,
    wyart_cates,
)
from lubdyn.studies.friction_jamming import FV, GDOT, case_scene, read_rows


def test_flow_case_scenes():
    c = FlowCase(0.54, 0.05, box=10.7, seed=2, strain=2.0)
    sc = c.scene()
    ref = case_scene(0.54, 1.0, box=10.7, seed=2, strain=2.0)
    con = sc["interactions"][2]
    assert con["mu"] == 1.0 and con["f_cl"] == pytest.approx(20.0 * FV)
    # everything but the title and the critical load is the jamming study's scene
    ref["interactions"][2]["f_cl"] = con["f_cl"]
    sc.pop("title"), ref.pop("title")
    assert sc == ref
    # the limits: frictionless (mu = 0) and constant friction (f_cl = 0)
    assert FlowCase(0.5, 0.0).scene()["interactions"][2]["mu"] == 0.0
    inf = FlowCase(0.5, math.inf).scene()["interactions"][2]
    assert inf["mu"] == 1.0 and inf["f_cl"] == 0.0
    assert FlowCase(0.5, math.inf).name == "phi0.500_ginf_L10.7_s1"
    with pytest.raises(ValueError, match="gdot"):
        FlowCase(0.5, -1.0).scene()
    assert [c.gdot_star for c in flow_cases([0.5, 0.56], [0.0, 0.1])] == [0.0, 0.1, 0.0, 0.1]


def test_acceleration_option_reaches_the_integrator():
    """``--acceleration none`` regenerates the plain-iteration runs made before Anderson
    became the default: the scene names it (so its key and run folder differ), the
    built integrator uses it; without the option the scene is unchanged and the
    integrator's default (Anderson, the scene has contact laws) applies."""
    from lubdyn.scene import build_simulation, load_scene

    base = FlowCase(0.50, 0.05, box=9.0, strain=0.01)
    assert "acceleration" not in base.scene()["integrator"]
    got = {}
    for acc in (None, "none", "anderson"):
        c = FlowCase(0.50, 0.05, box=9.0, strain=0.01, acceleration=acc)
        sc = c.scene()
        if acc is not None:
            assert sc["integrator"]["acceleration"] == acc and c.name.endswith("_" + acc)
            sc["integrator"].pop("acceleration")
        assert sc == base.scene()
        sim = build_simulation(load_scene(c.scene()))
        sim.run(steps=1)
        got[acc] = sim.integrator.acceleration
    assert got == {None: "anderson", "none": "none", "anderson": "anderson"}
    cases = flow_cases([0.6], [0.01, math.inf], acceleration="none")
    assert [c.acceleration for c in cases] == ["none", "none"]


def _rows(phi, gs, es, fs=None):
    fs = fs or [0.5] * len(gs)
    return [{"case": f"{phi}_{g}", "phi": phi, "seed": 1, "gdot_star": g, "status": "completed",
             "steady": False, "eta_r": "", "eta_r_last_half": e - 1.0,
             "eta_r_last_half_err": 0.01, "z_contact": 2.0, "z_friction": 2.0 * f}
            for g, e, f in zip(gs, es, fs, strict=True)]


def test_slopes_and_classification():
    # d ln E / d ln sigma = 1/2 exactly for E ~ gdot (sigma ~ gdot^2)
    assert local_slope(0.1, 10.0, 1.0, 100.0) == pytest.approx(0.5)
    # a stress that falls while the rate grows: slope above 1 (middle branch)
    assert local_slope(0.1, 100.0, 0.2, 30.0) > 1.0
    inf = math.inf
    # continuous: E rises from 20 to 40 log-linearly in the rate
    gs = [0.0, 0.01, 0.1, 1.0, inf]
    rows = _rows(0.5, gs, [20.0, 20.0, 20.0 * 2 ** 0.5, 40.0, 40.0])
    s = summarise(curves(rows)[(0.5, 1)])
    assert s["kind"] == "continuous" and not s["stress_falls"]
    assert s["ratio"] == pytest.approx(2.0) and s["slope_max"] < 1.0
    # half way (E = 20 sqrt 2) is reached at the middle rate
    assert s["sigma_half"] == pytest.approx(0.1 * 20.0 * 2 ** 0.5)
    # S-shaped: the run at gdot* = 0.15 has a lower stress than the one at 0.1
    rows = _rows(0.56, gs[:3] + [0.15, 1.0, inf], [20, 20, 250, 100, 150, 150])
    s = summarise(curves(rows)[(0.56, 1)])
    assert s["kind"] == "discontinuous (S-shaped)" and s["stress_falls"]
    # Wyart-Cates reading: the limits at f = 0 and 1, E^(-1/2) linear in f between
    assert wyart_cates(20.0, 40.0, 0.0) == pytest.approx(20.0)
    assert wyart_cates(20.0, 40.0, 1.0) == pytest.approx(40.0)
    mid = wyart_cates(20.0, 40.0, 0.5) ** -0.5
    assert mid == pytest.approx(0.5 * (20.0 ** -0.5 + 40.0 ** -0.5))
    # every finite rate already on the frictional branch: the jump is not resolved
    rows = _rows(0.56, [0.0, 0.05, 0.1, inf], [35.0, 60.0, 62.0, 60.0])
    s = summarise(curves(rows)[(0.56, 1)])
    assert s["kind"].startswith("not resolved") and math.isnan(s["sigma_half"])
    # flat: no thickening
    s = summarise(curves(_rows(0.5, gs, [20.0] * 5))[(0.5, 1)])
    assert s["kind"] == "no thickening" and s["ratio"] == 1.0


def test_report_writes_tables_and_figure(tmp_path):
    from lubdyn.studies.flow_curve import FLOW_FIELDS
    from lubdyn.studies.friction_jamming import append_row

    gs = [0.0, 0.03, 0.1, 0.3, math.inf]
    for phi, es in ((0.50, [20, 21, 26, 30, 31]), (0.56, [45, 50, 70, 80, 75])):
        for r in _rows(phi, gs, es, [0.0, 0.2, 0.6, 0.9, 1.0]):
            append_row(tmp_path / "cases.csv", r, FLOW_FIELDS)
    summ = write_report(tmp_path)
    assert set(summ) == {(0.50, 1), (0.56, 1)}
    assert summ[(0.56, 1)]["ratio"] == pytest.approx(75 / 45)
    assert (tmp_path / "flow_curves.png").stat().st_size > 0
    assert len(read_rows(tmp_path / "curves.csv")) == 10
    text = markdown_tables(tmp_path)
    assert text.count("\n| 0.50 | 1 |") == 6 and "continuous" in text


def test_smoke_critical_load_limits(tmp_path):
    """Three tiny runs (200 steps, N = 65) on one packing through the study
    machinery. A critical load far above every contact force (gdot* = 1e-4) is the
    frictionless run (mu = 0) to the last digit; at gdot* = 0.1 part of the
    contacts are frictional. A second call reuses the rows."""
    strain = 200 * 5e-3 * GDOT
    cases = [FlowCase(0.55, g, box=9.0, seed=1, strain=strain, dt=5e-3,
                      sample_strain=0.004) for g in (0.0, 1e-4, 0.1)]
    table = tmp_path / "cases.csv"
    recs = run_study(cases, tmp_path / "runs", table, scheduler="inline", progress=False)
    rows = {float(r["gdot_star"]): r for r in read_rows(table)}
    assert set(rows) == {0.0, 1e-4, 0.1}
    for r in rows.values():
        assert r["status"] == "completed" and r["error"] == "" and int(r["N"]) == 65
    assert rows[1e-4]["eta_r_last_half"] == rows[0.0]["eta_r_last_half"]
    assert float(rows[1e-4]["z_friction"]) == 0.0 and float(rows[0.0]["z_friction"]) == 0.0
    assert float(rows[1e-4]["f_cl_over_fv"]) == pytest.approx(1e4)
    assert 0.0 < float(rows[0.1]["z_friction"]) <= float(rows[0.1]["z_contact"])
    e = 1.0 + float(rows[0.1]["eta_r_last_half"])
    assert float(rows[0.1]["sigma_star"]) == pytest.approx(0.1 * e)
    # too short for lubdyn's steady test, which says how much longer to run
    assert all(r["steady"] == "False" and float(r["more_strain"]) > 0 for r in rows.values())
    again = run_study(cases, tmp_path / "runs", table, scheduler="inline", progress=False)
    assert len(read_rows(table)) == 3 and again.keys() == recs.keys()
    # the table rebuilt from the run folders has the same rows
    rebuilt = rebuild_table(cases, tmp_path / "runs", tmp_path / "again.csv")
    assert [r["eta_r_last_half"] for r in read_rows(tmp_path / "again.csv")] == \
        [r["eta_r_last_half"] for r in read_rows(table)]
    assert len(rebuilt) == 3


@pytest.mark.slow
def test_flow_curve_thickens_at_phi_050(tmp_path):
    """The study at phi = 0.50 (box 10.7, N = 100, strain 2), reduced to four
    rates: the frictional fraction grows with the rate, the viscosity of the highest
    finite rate is above the frictionless one, and the constant-friction limit is
    above the frictionless limit (the thickening the model allows)."""
    cases = flow_cases([0.50], [0.0, 0.03, 0.3, math.inf], box=10.7, strain=2.0)
    run_study(cases, tmp_path / "runs", tmp_path / "cases.csv", scheduler="inline",
              progress=False)
    pts = curves(read_rows(tmp_path / "cases.csv"))[(0.50, 1)]
    assert all(p["status"] == "completed" for p in pts)
    f = [p["f"] for p in pts]
    assert f[0] == 0.0 and f[-1] == pytest.approx(1.0) and f[1] <= f[2] <= f[3]
    s = summarise(pts)
    assert s["ratio"] > 1.2
    assert pts[2]["E"] > pts[0]["E"]

"""Flow curves above phi = 0.60 (lubdyn.studies.dense_flow_report, with the flow_curve
machinery at a compressed packing).

Default run: the S-shape test's slope and error on analytic cases, the report on
synthetic tables (one rate-controlled curve with a falling stress, one
stress-controlled curve), and a tiny run of the study machinery at phi = 0.62.
Opt-in (slow): two points of the phi = 0.60 curve.
"""

from __future__ import annotations

import math

import pytest

from lubdyn.studies.dense_flow_report import classify, rate_points, rate_slope, write_report
from lubdyn.studies.flow_curve import FLOW_FIELDS, FlowCase, run_study
from lubdyn.studies.friction_jamming import GDOT, append_row, read_rows


def test_rate_slope():
    # 1 + eta_r constant: sigma ~ gdot, slope exactly 1
    v, e, falls = rate_slope(0.01, 50.0, 1.0, 0.04, 50.0, 1.0)
    assert v == pytest.approx(1.0) and e == pytest.approx(math.hypot(0.02, 0.02) / math.log(4))
    assert not falls
    # E ~ gdot^-2 between the points: sigma ~ gdot^-1, slope -1
    v, e, falls = rate_slope(0.01, 400.0, 4.0, 0.02, 100.0, 1.0)
    assert v == pytest.approx(-1.0) and falls
    # the same fall inside wide error bars is not counted
    assert not rate_slope(0.01, 400.0, 400.0, 0.02, 100.0, 100.0)[2]


def _rate_rows(phi, gs, es):
    return [{"case": f"{phi}_{g}", "phi": phi, "seed": 1, "gdot_star": g, "status": "completed",
             "steady": False, "eta_r": "", "eta_r_last_half": e - 1.0,
             "eta_r_last_half_err": 0.02 * e, "z_contact": 4.0, "z_friction": 2.0,
             "contact_load_max": 0.5, "min_gap": 1e-4, "strain": 2.0, "cpu_s": 10.0,
             "more_strain": 3.0} for g, e in zip(gs, es, strict=True)]


def test_report_on_synthetic_curves(tmp_path):
    inf = math.inf
    # phi 0.62: the stress falls from gdot* 0.01 to 0.02 (E 400 -> 150), an S-shape
    for r in (_rate_rows(0.60, [0.0, 0.01, 0.1, inf], [100, 110, 160, 170])
              + _rate_rows(0.62, [0.0, 0.005, 0.01, 0.02, inf], [150, 160, 400, 150, 420])):
        append_row(tmp_path / "cases.csv", r, FLOW_FIELDS)
    fields = ("case", "phi", "seed", "branch", "sigma_star", "gdot_star", "gdot_star_err",
              "one_plus_eta_r", "one_plus_eta_r_err", "z_contact", "z_friction", "steady",
              "status", "strain", "stress_within_2pct", "stress_dev_mean")
    for s, g in ((0.3, 0.002), (1.0, 0.004), (3.0, 0.003)):
        append_row(tmp_path / "stress_cases.csv",
                   {"case": f"s{s}", "phi": 0.62, "seed": 1, "branch": "fresh", "sigma_star": s,
                    "gdot_star": g, "gdot_star_err": 1e-4, "one_plus_eta_r": s / g,
                    "one_plus_eta_r_err": 0.05 * s / g, "z_contact": 4.0, "z_friction": 1.0,
                    "steady": False, "status": "completed", "strain": 1.0,
                    "stress_within_2pct": 0.1, "stress_dev_mean": 0.01}, fields)
    cv, spts = write_report(tmp_path, old=tmp_path / "none")
    pts = [p for p in cv[(0.62, 1)] if "slope" in p]
    assert [p["falls"] for p in pts] == [False, True]
    assert pts[1]["slope"] == pytest.approx(1.0 + math.log(150 / 400) / math.log(2))
    assert [p.get("beyond") for p in spts[(0.62, "fresh")]] == [False, True, None]
    rows = read_rows(tmp_path / "curves.csv")
    assert len(rows) == 9 + 3
    assert {r["control"] for r in rows} == {"rate", "stress"}
    text = (tmp_path / "tables.md").read_text()
    assert "(falls beyond the errors)" in text and "S-shaped (beyond the errors)" in text
    # a fall inside wide errors is named as such, not as an S-shape
    wide = _rate_rows(0.60, [0.0, 0.01, 0.02, inf], [100, 400, 150, 420])
    for r in wide[1:3]:
        r["eta_r_last_half_err"] = 300.0
    assert classify(rate_points(wide)[(0.60, 1)]) == "stress falls within the errors"
    assert (tmp_path / "dense_flow.png").stat().st_size > 0


def test_smoke_rate_control_at_phi_062(tmp_path):
    """300 steps of the study's scene at phi = 0.62 (box 9 a, N = 74, compressed
    packing) through the flow_curve machinery: it completes, contacts form and
    some are frictional, no overlap beyond the roughness layer."""
    cases = [FlowCase(0.62, 0.1, box=9.0, seed=1, strain=300 * 2e-3 * GDOT,
                      sample_strain=20 * 2e-3 * GDOT)]
    run_study(cases, tmp_path / "runs", tmp_path / "cases.csv", scheduler="inline",
              progress=False)
    (row,) = read_rows(tmp_path / "cases.csv")
    assert row["status"] == "completed" and row["error"] == ""
    assert int(row["N"]) == 74
    assert float(row["z_contact"]) > 0.0 and float(row["z_friction"]) > 0.0
    assert float(row["min_gap"]) > 0.0
    assert 0.0 < float(row["contact_load_max"]) < 1.0
    assert rate_points(read_rows(tmp_path / "cases.csv"))[(0.62, 1)][0]["E"] > 1.0


@pytest.mark.slow
def test_dense_curve_thickens_at_phi_060(tmp_path):
    """Two points of the phi = 0.60 curve of docs/studies/dense_flow (box 10.7,
    N = 120, strain 1, k_n = 1e7 F_v/a): from the frictionless limit to gdot* = 0.01
    the frictional fraction and the viscosity grow (117 -> 248 in the study), and
    the spring holds (largest load below its capacity in the roughness layer)."""
    cases = [FlowCase(0.60, g, box=10.7, seed=1, strain=1.0, kn=1e7) for g in (0.0, 0.01)]
    run_study(cases, tmp_path / "runs", tmp_path / "cases.csv", scheduler="inline",
              progress=False)
    lo, hi = rate_points(read_rows(tmp_path / "cases.csv"))[(0.60, 1)]
    assert lo["status"] == hi["status"] == "completed"
    assert lo["f"] == 0.0 and hi["f"] > 0.3 and hi["E"] > 1.5 * lo["E"]
    assert all(float(p["row"]["contact_load_max"]) < 1.0 for p in (lo, hi))


def test_stress_cases_take_a_contact_stiffness():
    from lubdyn.studies.friction_jamming import FV
    from lubdyn.studies.stress_flow import StressCase, stress_cases

    (c,) = stress_cases([0.62], [1.0], kn=1e7)
    assert c.scene()["interactions"][2]["kn"] == pytest.approx(1e7 * FV)
    # the default is the earlier study's spring: same scene key as before the option
    (d,) = stress_cases([0.58], [1.5])
    assert d.key() == StressCase(0.58, 1.5).key() and d.kn == 1e6


def test_packing_table_rows(tmp_path):
    from lubdyn.studies.dense_packing import main, packing_row

    ok = packing_row(8.0, True, True, 0.62)
    assert ok["result"] == "ok" and float(ok["min_gap"]) >= 0.01 and ok["N"] == 51
    bad = packing_row(8.0, False, True, 0.64)  # walls lower what a thin box holds
    assert bad["result"] == "fail" and 0.55 < float(bad["reached_phi"]) < 0.64
    main([str(tmp_path / "p.csv"), "--boxes", "8", "--phis", "0.61"])
    rows = read_rows(tmp_path / "p.csv")
    assert len(rows) == 4 and {r["boundary"] for r in rows} == {"periodic", "walls"}

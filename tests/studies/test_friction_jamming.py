"""The frictional jamming study (lubdyn.studies.friction_jamming / _study / _report).

Default run: the scenes (bidisperse 1:1.4 in equal volume fractions, the high-stress
limit), the jamming-fraction fit against synthetic data, and a smoke run of the
study machinery (two tiny runs on one packing: the frictional viscosity exceeds the
frictionless one). Opt-in (slow): the real study at three volume fractions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lubdyn.scene import build_state, load_scene
from lubdyn.studies.friction_jamming import (
    FV,
    GDOT,
    LARGE_FRACTION,
    RATIO,
    Case,
    case_scene,
    dt_for,
    read_rows,
)
from lubdyn.studies.friction_report import fit_free_exponent, fit_phi_j, points, write_report
from lubdyn.studies.friction_study import run_study


def test_bidisperse_equal_volume_fractions():
    sc = load_scene(case_scene(0.50, 1.0, box=10.7, seed=1))
    radii = build_state(sc).radii
    large = radii > 1.2
    assert set(np.round(np.unique(radii), 12)) == {1.0, RATIO}
    vol_large = np.sum(radii[large] ** 3)
    vol_small = np.sum(radii[~large] ** 3)
    # equal volume fractions to within one particle of either kind
    assert abs(vol_large - vol_small) <= RATIO ** 3
    assert 100 <= radii.size <= 300
    phi = 4.0 / 3.0 * math.pi * np.sum(radii ** 3) / 10.7 ** 3
    assert abs(phi - 0.50) < 4.0 / 3.0 * math.pi * RATIO ** 3 / 10.7 ** 3


def test_case_scene_is_the_high_stress_limit():
    sc = case_scene(0.54, 0.5)
    lub, rep, con = sc["interactions"]
    assert rep["f0"] == pytest.approx(1e-3 * FV)
    assert FV == pytest.approx(6 * math.pi * 8.46 * GDOT)
    assert con["type"] == "contact" and con["f_cl"] == 0.0 and con["mu"] == 0.5
    assert con["kn"] == pytest.approx(1e6 * FV)
    assert LARGE_FRACTION * RATIO ** 3 == pytest.approx(1 - LARGE_FRACTION)
    # the time steps of the stability suite (docs/friction.md)
    assert dt_for(0.52) == 5e-3 and dt_for(0.54) == 2e-3
    assert sc["integrator"] == {"type": "semi_implicit", "dt": 2e-3}


def test_fit_recovers_a_jamming_fraction():
    phi = np.array([0.45, 0.50, 0.53, 0.55])
    eta = 0.9 * (1 - phi / 0.585) ** -2 - 1
    fit = fit_phi_j(phi, eta)
    assert fit["phi_J"] == pytest.approx(0.585, abs=1e-12)
    assert fit["A"] == pytest.approx(0.9, rel=1e-10)
    assert math.isnan(fit["phi_J_err"])
    # with errors: weighted, an error bar from three points or more
    fit = fit_phi_j(phi, eta, 0.02 * (1 + eta))
    assert fit["phi_J"] == pytest.approx(0.585, abs=1e-12) and fit["phi_J_err"] > 0
    free = fit_free_exponent(phi, 0.9 * (1 - phi / 0.6) ** -1.5 - 1)
    assert free["phi_J"] == pytest.approx(0.6, abs=1e-5)
    assert free["beta"] == pytest.approx(1.5, abs=1e-4)
    assert fit_free_exponent(phi[:3], eta[:3]) is None
    # far from jamming the exponent is not fixed by the data: no answer
    far = np.array([0.30, 0.32, 0.34, 0.36])
    noisy = (1 - far / 0.6) ** -2 * np.array([1.0, 1.1, 0.9, 1.05]) - 1
    fr = fit_free_exponent(far, noisy)
    assert fr is None or (far.max() < fr["phi_J"] < 1 and 0 < fr["beta"] < 10)
    with pytest.raises(ValueError, match="two volume fractions"):
        fit_phi_j([0.5], [10.0])


def test_fit_error_bar_matches_scatter():
    """The propagated phi_J error agrees with the scatter of fits to noisy data."""
    rng = np.random.default_rng(3)
    phi = np.array([0.45, 0.50, 0.52, 0.54, 0.56])
    true = (1 - phi / 0.6) ** -2
    err = 0.03 * true
    fits = [fit_phi_j(phi, true * (1 + 0.03 * rng.standard_normal(phi.size)) - 1, err)
            for _ in range(400)]
    spread = np.std([f["phi_J"] for f in fits])
    assert np.median([f["phi_J_err"] for f in fits]) == pytest.approx(spread, rel=0.25)
    # points scattering more than their error bars: the error is scaled by
    # sqrt(chi2/dof), so it no longer depends on the (too small) error bars
    data = true * (1 + 0.2 * rng.standard_normal(phi.size)) - 1
    f1, f2 = fit_phi_j(phi, data, err), fit_phi_j(phi, data, 2 * err)
    assert f2["chi2_dof"] > 1 and f1["chi2_dof"] == pytest.approx(4 * f2["chi2_dof"])
    assert f1["phi_J_err"] == pytest.approx(f2["phi_J_err"], rel=1e-9)
    assert np.mean([f["phi_J"] for f in fits]) == pytest.approx(0.6, abs=3 * spread / 20)


def test_smoke_friction_raises_the_viscosity(tmp_path):
    """Two tiny runs (300 steps, N = 65) on one packing through the study machinery:
    with mu = 1 the viscosity is higher than with mu = 0; a second call reuses the
    rows."""
    strain = 300 * 5e-3 * GDOT
    cases = [Case(0.55, mu, box=9.0, seed=1, strain=strain, dt=5e-3, sample_strain=0.004)
             for mu in (0.0, 1.0)]
    table = tmp_path / "cases.csv"
    recs = run_study(cases, tmp_path / "runs", table, scheduler="inline", progress=False)
    rows = {float(r["mu"]): r for r in read_rows(table)}
    assert set(rows) == {0.0, 1.0}
    for r in rows.values():
        assert r["status"] == "completed" and r["error"] == ""
        assert int(r["N"]) == 65 and float(r["strain"]) == pytest.approx(strain, rel=1e-6)
        assert float(r["min_gap"]) > 0
    assert float(rows[1.0]["z_friction"]) > 0 and float(rows[0.0]["z_friction"]) == 0
    assert float(rows[1.0]["eta_r_last_half"]) > 1.05 * float(rows[0.0]["eta_r_last_half"])
    # too short to be steady: the points use the last-half means and say so
    pts = points(read_rows(table))
    assert [p[3] for p in pts[1.0]] == [False]
    again = run_study(cases, tmp_path / "runs", table, scheduler="inline", progress=False)
    assert len(read_rows(table)) == 2 and again.keys() == recs.keys()


def test_report_writes_tables_and_figure(tmp_path):
    from lubdyn.studies.friction_jamming import ROW_FIELDS, append_row

    for mu, pj in ((0.0, 0.64), (1.0, 0.58)):
        for phi in (0.45, 0.50, 0.53):
            eta = (1 - phi / pj) ** -2 - 1
            append_row(tmp_path / "cases.csv",
                       {"case": f"{phi}_{mu}", "phi": phi, "mu": mu, "status": "completed",
                        "steady": True, "eta_r": eta, "eta_r_err": 0.01 * eta})
    assert len(ROW_FIELDS) == len(read_rows(tmp_path / "cases.csv")[0])
    fits = write_report(tmp_path)
    assert fits[0.0]["phi_J"] == pytest.approx(0.64) and fits[1.0]["phi_J"] == pytest.approx(0.58)
    assert (tmp_path / "eta_phi.png").stat().st_size > 0
    assert len(read_rows(tmp_path / "fits.csv")) == 2


@pytest.mark.slow
def test_frictional_jamming_fraction_is_lower(tmp_path):
    """The real thing, reduced: phi 0.45, 0.50, 0.52, mu 0 and 1, box 10.7 (N 95-110),
    strain 2. At every phi mu = 1 is more viscous, and its fitted jamming fraction
    is below the frictionless one (Mari et al. 2014; Singh et al. 2018)."""
    cases = [Case(p, m, box=10.7, seed=1, strain=2.0) for p in (0.45, 0.50, 0.52)
             for m in (0.0, 1.0)]
    run_study(cases, tmp_path / "runs", tmp_path / "cases.csv", scheduler="inline",
              progress=False)
    pts = points(read_rows(tmp_path / "cases.csv"))
    assert len(pts[0.0]) == len(pts[1.0]) == 3
    for p0, p1 in zip(pts[0.0], pts[1.0], strict=True):
        assert p1[1] > p0[1]
    fits = write_report(tmp_path, plot=False)
    assert fits[1.0]["phi_J"] < fits[0.0]["phi_J"]


def test_the_command_line_time_step_reaches_every_scene():
    """``--dt`` sets the step of every case (frictional scenes need a smaller one
    than the frictionless default rule), and without it the rule applies."""
    import argparse

    from lubdyn.studies.friction_jamming import dt_for
    from lubdyn.studies.friction_study import cases_from_args

    a = argparse.Namespace(phis=[0.50, 0.56], mus=[0.0, 1.0], box=10.7, seed=1,
                           strain=1.0, kn=1e6, dt=1.25e-3)
    cases = cases_from_args(a)
    assert len(cases) == 4
    assert {c.scene()["integrator"]["dt"] for c in cases} == {1.25e-3}
    a.dt = None
    assert [c.scene()["integrator"]["dt"] for c in cases_from_args(a)] == \
        [dt_for(0.50), dt_for(0.50), dt_for(0.56), dt_for(0.56)]


def test_the_flow_curve_time_step_reaches_every_scene():
    from lubdyn.studies.flow_curve import flow_cases

    cases = flow_cases([0.54], [0.0, 0.1, float("inf")], dt=1.25e-3)
    assert [c.scene()["integrator"]["dt"] for c in cases] == [1.25e-3] * 3
    assert flow_cases([0.54], [0.1])[0].scene()["integrator"]["dt"] == 2e-3

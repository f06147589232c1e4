"""The tables of docs/studies/friction_steady/collect.py (steady frictional means
against phi and the jamming fit through them): the two-point fit and its error
checked against exact curves and a finite-difference propagation, the packing mean,
and the committed tables against the per-run summaries they are built from."""

import csv
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

DIR = Path(__file__).resolve().parents[2] / "docs" / "studies" / "friction_steady"


def _module():
    spec = importlib.util.spec_from_file_location("friction_steady_collect", DIR / "collect.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _curve(phi, a=1.3, phi_j=0.575):
    return a * (1.0 - np.asarray(phi, float) / phi_j) ** -2.0


def test_two_point_fit_recovers_an_exact_curve():
    m = _module()
    phi = [0.50, 0.52]
    f = m.fit_two_or_more(phi, _curve(phi), [3.0, 9.0])
    assert f["phi_J"] == pytest.approx(0.575, rel=1e-10)
    assert f["A"] == pytest.approx(1.3, rel=1e-10)
    assert f["n"] == 2 and math.isnan(f["chi2_dof"])


def test_two_point_error_is_the_propagated_one():
    m = _module()
    phi, err = [0.50, 0.52], np.array([3.0, 9.0])
    y = _curve(phi)
    f = m.fit_two_or_more(phi, y, err)
    # finite differences of phi_J in each point, combined in quadrature
    parts = []
    for i in range(2):
        h = 1e-4 * y[i]
        up, dn = y.copy(), y.copy()
        up[i] += h
        dn[i] -= h
        d = (m.fit_two_or_more(phi, up, err)["phi_J"]
             - m.fit_two_or_more(phi, dn, err)["phi_J"]) / (2 * h)
        parts.append(d * err[i])
    assert f["phi_J_err"] == pytest.approx(math.hypot(*parts), rel=1e-5)
    assert f["phi_J_err"] > 0


def test_three_points_use_the_weighted_fit():
    m = _module()
    phi = [0.50, 0.52, 0.54]
    f = m.fit_two_or_more(phi, _curve(phi), [3.0, 9.0, 20.0])
    assert f["phi_J"] == pytest.approx(0.575, rel=1e-10)
    assert f["chi2_dof"] == pytest.approx(0.0, abs=1e-12)


def test_mean_of_two_packings_and_their_agreement():
    m = _module()
    pts = [{"phi": 0.5, "seed": s, "steady": True, "one_plus_eta_r": v,
            "one_plus_eta_r_err": e} for s, v, e in ((1, 82.0, 5.0), (3, 76.0, 3.0))]
    pts.append({"phi": 0.5, "seed": 4, "steady": False, "one_plus_eta_r": math.nan,
                "one_plus_eta_r_err": math.nan})
    (row,) = m.mean_rows(pts)
    assert row["steady_packings"] == 2 and row["seeds"] == "1 3"
    assert row["steady_mean"] == pytest.approx(79.0)
    assert row["steady_err"] == pytest.approx(3.0)  # half the difference
    assert row["packings_differ_by_errors"] == pytest.approx(6.0 / math.hypot(5.0, 3.0))
    # the transient side is the replica table's mean at phi 0.50 (three packings)
    assert row["transient_packings"] == 3
    assert row["transient_over_steady"] == pytest.approx(row["transient_mean"] / 79.0)


def test_committed_points_match_the_run_summaries():
    m = _module()
    rows = m.point_rows(DIR)
    with open(DIR / "points.csv") as fh:
        committed = list(csv.DictReader(fh))
    assert [r["case"] for r in committed] == [r["case"] for r in rows]
    for c, r in zip(committed, rows, strict=True):
        assert (c["steady"] == "True") == r["steady"]
        if r["steady"]:
            assert float(c["one_plus_eta_r"]) == pytest.approx(r["one_plus_eta_r"], rel=1e-5)
    with open(DIR / "means.csv") as fh:
        means = list(csv.DictReader(fh))
    assert {float(r["phi"]) for r in means} == {r["phi"] for r in rows}


def test_committed_means_are_the_packing_means_of_the_points():
    """means.csv counts every steady packing of points.csv at its phi (phi 0.56 has a
    second packing, seed 2) and its mean, error and agreement are theirs."""
    with open(DIR / "points.csv") as fh:
        pts = list(csv.DictReader(fh))
    with open(DIR / "means.csv") as fh:
        means = list(csv.DictReader(fh))
    assert any(float(p["phi"]) == 0.56 and p["seed"] == "2" for p in pts)
    for row in means:
        st = [p for p in pts if float(p["phi"]) == float(row["phi"]) and p["steady"] == "True"]
        assert int(row["steady_packings"]) == len(st)
        assert row["seeds"] == " ".join(p["seed"] for p in st)
        if not st:
            continue
        v = np.array([float(p["one_plus_eta_r"]) for p in st])
        e = np.array([float(p["one_plus_eta_r_err"]) for p in st])
        assert float(row["steady_mean"]) == pytest.approx(v.mean(), rel=1e-5)
        want = e[0] if v.size == 1 else v.std(ddof=1) / math.sqrt(v.size)
        assert float(row["steady_err"]) == pytest.approx(want, rel=1e-5)
        if v.size == 2:
            z = abs(v[0] - v[1]) / math.hypot(*e)
            assert float(row["packings_differ_by_errors"]) == pytest.approx(z, rel=1e-4)

"""The tables of docs/studies/flow_curves_returnmap/phi057.py (rate control at phi 0.57
against the stress-controlled curves): the log-log reading of a curve and the slopes,
checked by hand-computed cases, and the committed phi057.csv against its source table."""

import csv
import math
from pathlib import Path

import pytest

from script_loader import load_script

DIR = Path(__file__).resolve().parents[2] / "docs" / "studies" / "flow_curves_returnmap"


def _module():
    return load_script(DIR / "phi057.py", "phi057")


def test_crossings_find_every_branch_of_an_s_curve():
    m = _module()
    # gdot* rises from 0.01 to 0.02, falls to 0.005, rises to 0.02: three branches at 0.01
    pts = [(1.0, 0.01), (2.0, 0.02), (4.0, 0.005), (8.0, 0.02)]
    got = m.crossings(pts, 0.01)
    # lower branch at its first point; middle: ln g half way between 0.02 and 0.005 ->
    # s = 2 * 2**0.5; upper: ln(0.01/0.005)/ln(0.02/0.005) = 0.5 -> s = 4 * 2**0.5
    assert got == pytest.approx([1.0, 2.0 * math.sqrt(2.0), 4.0 * math.sqrt(2.0)])
    assert m.crossings(pts, 0.03) == []


def test_interp_is_linear_in_ln_sigma_and_nan_outside():
    m = _module()
    assert m.interp([(1.0, 10.0), (4.0, 40.0)], 2.0) == pytest.approx(25.0)
    assert math.isnan(m.interp([(1.0, 10.0), (4.0, 40.0)], 5.0))


def test_slopes_of_a_power_law():
    m = _module()
    # sigma* = gdot*^2 with 10 % errors: slope 2, error hypot(0.1, 0.1) / ln 2
    pts = [dict(phi=0.57, seed=1, run="0.5", gdot_star=g, sigma_star=g * g,
                sigma_star_err=0.1 * g * g) for g in (0.01, 0.02)]
    m.add_slopes(pts)
    assert pts[0]["slope"] == pytest.approx(2.0)
    assert pts[0]["slope_err"] == pytest.approx(math.hypot(0.1, 0.1) / math.log(2.0))
    assert math.isnan(pts[1]["slope"])


def test_committed_table_matches_its_source():
    m = _module()
    pts = m.rate_points(DIR / "phi057_cases.csv")
    with open(DIR / "phi057.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["run"] == "0.5"]
    assert len(rows) == len(pts) > 0
    for p, r in zip(pts, rows, strict=True):
        assert float(r["gdot_star"]) == p["gdot_star"]
        assert float(r["sigma_star"]) == pytest.approx(p["sigma_star"], rel=1e-12)
        # sigma* = (1 + eta_r) gdot* of the same row
        assert float(r["sigma_star"]) == pytest.approx(
            float(r["one_plus_eta_r"]) * float(r["gdot_star"]), rel=1e-12)

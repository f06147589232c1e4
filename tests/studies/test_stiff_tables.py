"""The tables of docs/studies/stress_flow_returnmap/stiff.py (the S-shape at phi 0.57 with
kn 1e7, phi 0.60): the slopes by a hand-computed case, and the committed stiff.csv against
its source tables."""

import csv
import importlib.util
import math
from pathlib import Path

import pytest

DIR = Path(__file__).resolve().parents[2] / "docs" / "studies" / "stress_flow_returnmap"


def _module():
    spec = importlib.util.spec_from_file_location("stiff", DIR / "stiff.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_series_sorts_and_gives_the_slope_to_the_next_stress():
    m = _module()
    # gdot* = 0.02, 0.01 at sigma* 1, 4 with 5 % errors: slope -1/2, falls beyond the errors
    rows = [dict(sigma_star="4", gdot_star="0.01", gdot_star_err="0.0005", seed="2"),
            dict(sigma_star="1", gdot_star="0.02", gdot_star_err="0.001", seed="2")]
    a, b = m.series(rows, 1e7)
    assert (a["sigma_star"], b["sigma_star"]) == (1.0, 4.0)
    assert a["slope"] == pytest.approx(-0.5)
    assert a["slope_err"] == pytest.approx(math.hypot(0.05, 0.05) / math.log(4.0))
    assert a["falls_beyond_errors"] is True and b["slope"] == ""
    assert a["kn"] == 1e7 and a["seed"] == 2


def test_series_skips_a_point_without_a_rate():
    m = _module()
    rows = [dict(sigma_star="1", gdot_star="0.02", gdot_star_err="0.001"),
            dict(sigma_star="3", gdot_star="", gdot_star_err="")]
    assert m.series(rows)[0]["slope"] == ""


def test_committed_stiff_table_matches_its_sources():
    m = _module()
    pts = m.phi057_points()
    with open(DIR / "stiff.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(pts) > 0
    for p, r in zip(pts, rows, strict=True):
        assert (float(r["kn"]), int(r["seed"])) == (p["kn"], p["seed"])
        assert float(r["sigma_star"]) == p["sigma_star"] <= m.SMAX
        assert float(r["gdot_star"]) == pytest.approx(p["gdot_star"], rel=1e-12)
        # gdot* = sigma* / (1 + eta_r) of the same row
        assert float(r["gdot_star"]) == pytest.approx(
            float(r["sigma_star"]) / float(r["one_plus_eta_r"]), rel=1e-9)
    # both stiffnesses in every packing
    assert {(float(r["kn"]), r["seed"]) for r in rows} >= {
        (kn, s) for kn in (1e6, 1e7) for s in ("1", "2", "3")}


def test_a_run_in_two_tables_counts_once():
    m = _module()
    rows = [dict(key="k1", sigma_star="2"), dict(key="k2", sigma_star="3"),
            dict(key="k1", sigma_star="2")]
    assert [r["key"] for r in m.unique(rows)] == ["k1", "k2"]
    pts = m.phi057_points()
    keys = [(p["kn"], p["seed"], p["branch"], p["sigma_star"]) for p in pts]
    assert len(keys) == len(set(keys))

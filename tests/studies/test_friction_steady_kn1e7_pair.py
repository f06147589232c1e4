"""docs/studies/friction_steady/kn1e7/pair.py (the kn = 1e7 run against the
kn = 1e6 run of the same packing): same-window means, their ratio and the paired
unit-strain difference checked on synthetic runs with known answers, the loads and
gaps of health.csv, and the committed tables against the run they are built from."""

import csv
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

DIR = Path(__file__).resolve().parents[2] / "docs" / "studies" / "friction_steady" / "kn1e7"


def _module():
    spec = importlib.util.spec_from_file_location("friction_steady_kn1e7_pair", DIR / "pair.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _run(folder: Path, eta, load, gap, steady, window=(0.6, 7.98)) -> Path:
    """A run folder with 400 samples every 0.02 strain (strain 0.02-8)."""
    folder.mkdir()
    strain = 0.02 * np.arange(1, 401)
    pd.DataFrame({"strain": strain, "eta_r": eta(strain), "contact_load_max": load,
                  "min_gap": gap}).to_csv(folder / "observables.csv", index=False)
    s = {"strain": 8.0, "passes_per_step": 2.0, "uncertified_projections": 0,
         "cpu_time_s": 400.0, "scene": {"output": {"steady_strain": 0.6}},
         "steady": {"detected": steady, "eta_r": 99.0, "eta_r_err": 5.0},
         "steady_window": {"strain_from": window[0], "strain_to": window[1],
                           "samples": 370}}
    (folder / "summary.json").write_text(json.dumps(s))
    return folder


def test_same_window_means_ratio_and_paired_difference(tmp_path):
    m = _module()
    rng = np.random.default_rng(7)
    noise = rng.normal(0.0, 1.0, 400)
    stiff = _run(tmp_path / "stiff", lambda z: 150.0 + noise, 0.1, 1e-3, True, (2.0, 6.0))
    soft = _run(tmp_path / "soft", lambda z: 100.0 + noise, 0.99, 1e-5, True)
    rows = m.pair_rows(stiff, soft)
    sel = np.array([(s >= 2.0 - 1e-9) and (s <= 6.0 + 1e-9) for s in 0.02 * np.arange(1, 401)])
    assert rows[0]["samples"] == rows[1]["samples"] == int(sel.sum())
    assert rows[0]["one_plus_eta_r"] == pytest.approx(151.0 + noise[sel].mean(), rel=1e-12)
    assert rows[1]["one_plus_eta_r"] == pytest.approx(101.0 + noise[sel].mean(), rel=1e-12)
    assert rows[2]["one_plus_eta_r"] == 100.0 and rows[2]["err"] == 5.0  # soft run's own
    r = rows[3]
    assert r["one_plus_eta_r"] == pytest.approx(rows[0]["one_plus_eta_r"]
                                                / rows[1]["one_plus_eta_r"], rel=1e-12)
    # the same noise in both: every unit strain 2-3, 3-4, 4-5, 5-6 differs by exactly 50
    d = rows[4]
    assert d["samples"] == 4
    assert d["one_plus_eta_r"] == pytest.approx(50.0, rel=1e-12)
    assert d["err"] == pytest.approx(0.0, abs=1e-9)


def test_a_transient_stiff_run_uses_strain_0p6_to_its_end(tmp_path):
    m = _module()
    stiff = _run(tmp_path / "stiff", lambda z: 10.0 + z, 0.1, 1e-3, False)
    soft = _run(tmp_path / "soft", lambda z: 10.0 + z, 0.99, 1e-5, True)
    lo, hi, steady = m.window(*m._load(stiff))
    assert (lo, hi, steady) == (0.6, pytest.approx(8.0), False)
    rows = m.pair_rows(stiff, soft)
    assert rows[3]["one_plus_eta_r"] == pytest.approx(1.0, rel=1e-12)
    assert rows[4]["samples"] == 7                      # unit strains 1-2 ... 7-8


def test_health_rows_give_the_extreme_load_and_gap(tmp_path):
    m = _module()
    load = np.linspace(0.0, 0.3, 400)
    gap = np.linspace(1e-3, 2e-4, 400)
    stiff = _run(tmp_path / "stiff", lambda z: 1.0 + 0 * z, load, gap, False)
    soft = _run(tmp_path / "soft", lambda z: 1.0 + 0 * z, load[::-1], gap[::-1], True)
    h = m.health_rows(stiff, soft)
    assert h[0]["contact_load_max"] == pytest.approx(0.3) and h[0]["min_gap"] == pytest.approx(2e-4)
    assert h[0]["cpu_s_per_strain"] == pytest.approx(50.0)
    # the soft run up to the stiff run's strain (here the same 8): the same extremes
    assert h[2]["contact_load_max"] == pytest.approx(0.3) and h[2]["samples"] == 400


def test_committed_tables_agree_with_their_summary():
    out = DIR / "phi0.520_mu1_L10.7_s3"
    with open(out / "summary.csv") as fh:
        s = next(csv.DictReader(fh))
    with open(out / "health.csv") as fh:
        h = list(csv.DictReader(fh))
    with open(out / "pair.csv") as fh:
        p = list(csv.DictReader(fh))
    assert float(h[0]["strain"]) == pytest.approx(float(s["strain"]), rel=1e-5)
    assert float(h[0]["contact_load_max"]) < 1.0            # within what the spring holds
    if s["steady"] == "True":
        # the stiff run's own steady mean is the same-window mean of pair.csv
        assert float(p[0]["one_plus_eta_r"]) == pytest.approx(float(s["one_plus_eta_r"]),
                                                              rel=1e-5)
        assert float(p[0]["err"]) == pytest.approx(float(s["one_plus_eta_r_err"]), rel=1e-5)
    assert math.isfinite(float(p[1]["one_plus_eta_r"]))

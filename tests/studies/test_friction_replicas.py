"""Replicas of the frictional jamming study (lubdyn.studies.friction_replicas) and the
``more_strain`` column of its table (lubdyn.studies.friction_jamming)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lubdyn.studies.friction_jamming import ROW_FIELDS, Case, append_row, read_rows
from lubdyn.studies.friction_replicas import (
    fit_sets,
    main,
    pooled_chi2,
    recollect_table,
    replica_points,
)


def _row(phi, mu, box, seed, eta, err, steady=False):
    r = {"case": Case(phi, mu, box, seed).name, "phi": phi, "mu": mu, "box": box,
         "seed": seed, "status": "completed", "steady": steady}
    if steady:
        r.update(eta_r=eta, eta_r_err=err)
    else:
        r.update(eta_r_last_half=eta, eta_r_last_half_err=err)
    return r


def test_replica_statistics_by_hand():
    rows = [_row(0.5, 1.0, 10.7, s, v, e) for s, v, e in ((1, 40.0, 1.0), (2, 44.0, 2.0),
                                                           (3, 45.0, 1.0))]
    rows.append(_row(0.5, 1.0, 15.0, 1, 50.0, 3.0))            # another box: its own group
    rows.append(_row(0.5, 0.0, 10.7, 1, 17.0, 0.5, steady=True))
    rows.append({**_row(0.5, 1.0, 10.7, 4, 99.0, 1.0), "status": "unstable"})  # left out
    g = replica_points(rows)
    assert set(g) == {(0.0, 10.7), (1.0, 10.7), (1.0, 15.0)}
    p = g[(1.0, 10.7)][0.5]
    x = np.array([40.0, 44.0, 45.0])
    assert p["n"] == 3 and p["mean"] == pytest.approx(43.0)
    assert p["replica_se"] == pytest.approx(x.std(ddof=1) / math.sqrt(3))
    assert p["chi2"] == pytest.approx(9 / 1 + 1 / 4 + 4 / 1)
    assert p["chi2_per_dof"] == pytest.approx((9 + 0.25 + 4) / 2)
    assert p["consistent"] is False                            # 6.6 > 5.3, the 99 % top
    assert p["rms_run_error"] == pytest.approx(math.sqrt(2.0))
    assert [q[0] for q in p["runs"]] == [1, 2, 3] and p["n_steady"] == 0
    # a steady row gives its steady mean; a single run has no replica error
    s = g[(0.0, 10.7)][0.5]
    assert s["mean"] == 17.0 and s["n_steady"] == 1 and math.isnan(s["replica_se"])
    assert pooled_chi2(g[(1.0, 10.7)])["chi2"] == pytest.approx(13.25)
    assert pooled_chi2(g[(1.0, 15.0)])["dof"] == 0


def test_pooled_chi2_tells_too_small_error_bars():
    """Runs scattering as their error bars say pass the test; scattering three
    times as much they fail it."""
    rng = np.random.default_rng(7)
    phis = np.round(np.linspace(0.40, 0.55, 16), 3)

    def rows(spread):
        return [_row(p, 1.0, 10.7, s, 30.0 + spread * rng.standard_normal(), 1.0)
                for p in phis for s in (1, 2, 3)]

    ok, bad = (pooled_chi2(replica_points(rows(k))[(1.0, 10.7)]) for k in (1.0, 3.0))
    assert ok["dof"] == bad["dof"] == 32
    assert ok["band"][0] <= ok["chi2_per_dof"] <= ok["band"][1]
    assert bad["chi2_per_dof"] > bad["band"][1]


def test_fits_of_replicas_seeds_and_runs():
    """Each seed's 1 + eta_r is the true curve times a constant factor (which leaves
    phi_J unchanged) and the factors average to one: the fits of the replica means
    and of each seed find phi_J exactly; the fit of all runs (one line through
    three curves) nearly."""
    phis = (0.45, 0.50, 0.52, 0.54)
    true = {p: 0.9 * (1 - p / 0.58) ** -2 for p in phis}
    rows = [_row(p, 1.0, 10.7, s, c * true[p] - 1, 0.05 * true[p])
            for p in phis for s, c in ((1, 1.1), (2, 0.9), (3, 1.0))]
    rows.append(_row(0.56, 1.0, 10.7, 1, 0.9 * (1 - 0.56 / 0.58) ** -2 - 1, 10.0))
    fits = {f["method"]: f for f in fit_sets(replica_points(rows)[(1.0, 10.7)])}
    assert set(fits) == {"replicas", "runs", "seed 1", "seed 2", "seed 3", "seed scatter"}
    for m, f in fits.items():
        assert f["phi_J"] == pytest.approx(0.58, abs=1e-6 if m != "runs" else 1e-3)
    # the single run at 0.56 enters only the fit of all runs
    assert fits["replicas"]["phis"] == list(phis) and fits["runs"]["n"] == 13
    assert fits["replicas"]["A"] == pytest.approx(0.9, rel=1e-6)
    assert fits["seed scatter"]["phi_J_err"] < 1e-6
    assert fits["runs"]["phi_J_err"] > 0


def _fake_run(folder, more_strain):
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({
        "status": "completed", "N": 12, "strain": 1.0, "cpu_time_s": 3.0,
        "steady": {"detected": False, "more_strain": more_strain}}))
    s = np.linspace(0.02, 1.0, 50)
    (folder / "observables.csv").write_text(
        "strain,eta_r\n" + "".join(f"{a},{10 + (i % 4)}\n" for i, a in enumerate(s)))


def test_more_strain_column_and_recollect(tmp_path):
    case = Case(0.5, 1.0, 10.7, 2, 1.0, 1e6, 5e-3)
    _fake_run(tmp_path / "runs" / case.name, 12.5)
    row = case.collect(tmp_path / "runs" / case.name)
    assert row["more_strain"] == 12.5 and row["steady"] is False
    s = np.linspace(0.02, 1.0, 50)
    half = [10 + (i % 4) for i in range(50) if s[i] >= 0.5]
    assert row["eta_r_last_half"] == pytest.approx(np.mean(half), rel=1e-12)
    # a table begun with the earlier columns keeps them when a longer row is added
    old = tmp_path / "old.csv"
    old.write_text(",".join(ROW_FIELDS[:-1]) + "\n")
    append_row(old, {**row, "scene_key": "k0", "strain": 1.0, "dt": 5e-3,
                     "kn_over_fv": 1e6})
    append_row(old, {**row, "case": "other_case", "scene_key": "k1"})
    back = read_rows(old)
    assert len(back) == 2 and len(back[0]) == len(ROW_FIELDS) - 1
    assert "more_strain" not in back[0]
    # collected again into the current columns; the row without a run is copied
    n = recollect_table(old, [tmp_path / "nothing", tmp_path / "runs"], tmp_path / "new.csv")
    new = read_rows(tmp_path / "new.csv")
    assert n == 1 and list(new[0]) == list(ROW_FIELDS)
    assert float(new[0]["more_strain"]) == 12.5 and new[0]["scene_key"] == "k0"
    assert new[1]["case"] == "other_case" and new[1]["more_strain"] == ""


def test_report_command_writes_its_files(tmp_path, capsys):
    phis = (0.45, 0.50, 0.54)
    for p in phis:
        for s, c in ((1, 1.05), (2, 0.95)):
            append_row(tmp_path / "cases.csv",
                       _row(p, 0.0, 10.7, s, c * (1 - p / 0.64) ** -2 - 1, 0.3))
    append_row(tmp_path / "cases.csv", _row(0.5, 0.0, 15.0, 1, (1 - 0.5 / 0.63) ** -2 - 1, 0.3))
    assert main([str(tmp_path)]) == 0
    for f in ("replicas.csv", "fits.csv", "tables.md", "eta_phi.png"):
        assert (tmp_path / f).stat().st_size > 0
    assert len(read_rows(tmp_path / "replicas.csv")) == 4
    text = (tmp_path / "tables.md").read_text()
    assert "| 0 | 10.7 | replicas | 3 (0.45, 0.5, 0.54) | 0.640" in text
    # the box-15 run against the box-10.7 replicas at phi 0.50: the true ratio
    ratio = (1 - 0.5 / 0.63) ** -2 / (1 - 0.5 / 0.64) ** -2
    assert f"| 0 | 0.50 | 10.7 | {(1 - 0.5 / 0.64) ** -2:.3g} ± " in text
    assert f"| {ratio:.2f} ± " in text
    assert main([]) == 2 and "usage" in capsys.readouterr().err


def test_box_ratio_and_the_fit_at_the_larger_box_phis(tmp_path):
    """Box 15 runs at two of the three phi of box 10.7: the ratio carries both
    errors, and box 10.7 gets a fit over those two phi alone."""
    from lubdyn.studies.friction_replicas import box_ratios, write_replica_report

    for p in (0.45, 0.50, 0.54):
        for s, c in ((1, 1.1), (2, 0.9)):
            append_row(tmp_path / "cases.csv",
                       _row(p, 1.0, 10.7, s, c * 2 * (1 - p / 0.6) ** -2 - 1, 0.5))
    for p in (0.50, 0.54):
        append_row(tmp_path / "cases.csv", _row(p, 1.0, 15.0, 1, (1 - p / 0.6) ** -2 - 1, 1.0))
    groups, fits = write_replica_report(tmp_path, plot=False)
    r = box_ratios(groups)
    assert [x["phi"] for x in r] == [0.50, 0.54]
    a = 2 * (1 - 0.5 / 0.6) ** -2
    assert r[0]["ratio"] == pytest.approx(0.5) and r[0]["small"] == pytest.approx(a)
    se = 0.1 * a                          # sd of 1.1 a and 0.9 a over sqrt(2)
    assert r[0]["ratio_err"] == pytest.approx(0.5 * math.hypot(se / a, 1.0 / (0.5 * a)))
    sub = {f["method"]: f for f in fits[(1.0, 10.7)]}["replicas at the phi of box 15"]
    assert sub["phis"] == [0.50, 0.54] and sub["phi_J"] == pytest.approx(0.6)
    # once box 15 has replicas at two phi, a single run at a third is left out
    for p, s in ((0.50, 2), (0.54, 2), (0.45, 1)):
        append_row(tmp_path / "cases.csv", _row(p, 1.0, 15.0, s, (1 - p / 0.6) ** -2 - 1, 1.0))
    _, fits = write_replica_report(tmp_path, plot=False)
    sub = {f["method"]: f for f in fits[(1.0, 10.7)]}["replicas at the phi of box 15"]
    assert sub["phis"] == [0.50, 0.54]


def test_strain_windows(tmp_path):
    from lubdyn.studies.friction_replicas import strain_windows

    d = tmp_path / "run"
    d.mkdir()
    s = np.round(np.arange(1, 150) * 0.02, 6)          # strain 0.02 ... 2.98: 3 windows
    eta = np.where(s <= 1.0, 10.0, np.where(s <= 2.0, 20.0, 30.0)) + (np.arange(149) % 2)
    (d / "observables.csv").write_text(
        "strain,eta_r\n" + "".join(f"{a},{b}\n" for a, b in zip(s, eta, strict=True)))
    rows = strain_windows([d], tmp_path / "w.csv")
    assert [(r["from"], r["to"]) for r in rows] == [(0.5, 1.0), (1.0, 2.0), (2.0, 3.0)]
    # window 1-2 holds strain 1.0 (eta 10 or 11) and 1.02-2.0 (20 or 21)
    w = eta[(s >= 1.0) & (s <= 2.0)]
    assert rows[1]["one_plus_eta_r"] == pytest.approx(1 + w.mean())
    assert rows[2]["one_plus_eta_r"] == pytest.approx(1 + eta[s >= 2.0].mean())
    assert rows[0]["block_err"] >= 0 and len(read_rows(tmp_path / "w.csv")) == 3

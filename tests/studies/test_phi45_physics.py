"""The analysis script of the phi = 0.45 physics study (docs/studies/phi45_physics/
analyse.py) on tiny fake run folders: the table's columns, the law and friction read
from the scene, the window means against the known means of the series, the ratio
and gap against the reference and experiment, and the step test's paired z-scores."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from script_loader import load_script

analyse = load_script("docs/studies/phi45_physics/analyse.py", "phi45_physics_analyse")


def _fake_run(root: Path, name: str, interactions: list, eta_r: float, n: int,
              dt: float = 2e-2, seed: int = 0, noise: float = 0.2,
              contacts: bool = False) -> Path:
    """A run folder with the files the script reads: white-noise series of known
    mean (eta_r; N1 = -2, N2 = -1.5), one sample per strain 0.0053; with
    ``contacts`` also the contact series (z_contact 1.6, z_sliding 0.3, the stress
    split 6 + 1 + the rest, the load rising linearly to 0.9)."""
    d = root / name
    d.mkdir()
    rng = np.random.default_rng(seed)
    strain = 0.0052875 * np.arange(1, n + 1)
    df = pd.DataFrame({
        "step": np.arange(1, n + 1) * 5, "strain": strain,
        "eta_r": eta_r + noise * rng.standard_normal(n),
        "N1": -2.0 + noise * rng.standard_normal(n),
        "N2": -1.5 + noise * rng.standard_normal(n),
        "shear_rate_eff": 0.05 + 1e-4 * rng.standard_normal(n),
        "slip": 0.07 + 1e-3 * rng.standard_normal(n),
        "min_gap": 1e-4 + 1e-5 * rng.random(n), "min_wall_gap": 2e-4 + 1e-5 * rng.random(n)})
    if contacts:
        df["z_contact"] = 1.6 + 0.01 * rng.standard_normal(n)
        df["z_friction"] = df["z_contact"]
        df["z_sliding"] = 0.3 + 0.01 * rng.standard_normal(n)
        df["eta_r_lubrication"] = 6.0 + 0.01 * rng.standard_normal(n)
        df["eta_r_repulsion"] = 1.0 + 0.01 * rng.standard_normal(n)
        df["eta_r_contact"] = df["eta_r"] - 7.0
        df["contact_load_max"] = np.linspace(0.1, 0.9, n)
    df.to_csv(d / "observables.csv", index=False)
    summary = {"status": "completed", "dt": dt, "cpu_time_s": 12.5,
               "gs_iterations_per_step": 20.0,
               "scene": {"interactions": interactions, "output": {"steady_strain": 0.5}}}
    (d / "summary.json").write_text(json.dumps(summary))
    return d


BM = [{"type": "lubrication", "pump_form": "jeffrey_onishi"}, {"type": "repulsion"}]
NF_MU1 = [{"type": "lubrication_near_field"}, {"type": "repulsion"},
          {"type": "contact", "mu": 1.0}, {"type": "wall_contact", "mu": 1.0}]


def test_results_table_and_figure(tmp_path):
    runs = [_fake_run(tmp_path, "a_bm_dt2e-2", BM, eta_r=11.0, n=3000),
            _fake_run(tmp_path, "d_nf_mu1_dt1e-2", NF_MU1, eta_r=20.0, n=300, dt=1e-2, seed=1,
                      noise=0.0)]
    # a series that only rises is not steady (drift), even with many samples
    obs = pd.read_csv(runs[1] / "observables.csv")
    obs["eta_r"] = 20.0 + np.linspace(0.0, 4.0, len(obs)) + 0.01 * np.sin(np.arange(len(obs)))
    obs.to_csv(runs[1] / "observables.csv", index=False)
    out = tmp_path / "out"
    assert analyse.main([str(r) for r in runs] + ["--out", str(out)]) == 0
    table = pd.read_csv(out / "results.csv")
    assert (out / "results.png").stat().st_size > 0
    for col in ("case", "law", "friction_mu", "dt", "strain", "steady", "window_from",
                "effective_samples", "one_plus_eta_r", "one_plus_eta_r_err", "N1", "N1_err",
                "N2", "N2_err", "cpu_s", "ratio_to_printed_pump", "gap_to_zarraga"):
        assert col in table, col
    a, d = table.iloc[0], table.iloc[1]
    assert a["case"] == "a_bm" and a["law"] == "ball_melrose (jeffrey_onishi pump)"
    assert a["friction_mu"] == 0.0 and d["friction_mu"] == 1.0 and d["law"] == "near_field"
    assert d["dt"] == pytest.approx(1e-2)
    # white noise of 3000 samples is steady; its mean within 4 standard errors of 11
    assert bool(a["steady"]) and a["window_from"] >= 0.5
    assert abs(a["eta_r"] - 11.0) < 4 * a["eta_r_err"] and a["eta_r_err"] < 0.02
    assert a["one_plus_eta_r"] == pytest.approx(1.0 + a["eta_r"])
    assert a["ratio_to_printed_pump"] == pytest.approx(a["one_plus_eta_r"] / 11.65)
    assert a["gap_to_zarraga"] == pytest.approx(a["one_plus_eta_r"] / 16.28 - 1.0)
    assert a["gap_closed"] == pytest.approx((a["one_plus_eta_r"] - 11.65) / (16.28 - 11.65))
    assert abs(a["N1"] + 2.0) < 4 * a["N1_err"]
    # the gaps are the smallest over the window, not means
    obs = pd.read_csv(runs[0] / "observables.csv")
    assert a["min_gap"] == pytest.approx(obs.loc[obs["strain"] >= a["window_from"] - 1e-9,
                                                 "min_gap"].min())
    # the drifting run is reported, with its window mean, as not steady
    assert not bool(d["steady"]) and np.isfinite(d["one_plus_eta_r"])
    assert "no steady state" in d["message"]


def test_step_test_z_scores(tmp_path):
    runs = [_fake_run(tmp_path, "a_bm_dt2e-2", BM, eta_r=11.0, n=190, seed=2),
            _fake_run(tmp_path, "a_bm_dt1e-2", BM, eta_r=11.0, n=190, dt=1e-2, seed=3),
            _fake_run(tmp_path, "b_nf_dt2e-2", BM, eta_r=15.0, n=190, seed=4),
            _fake_run(tmp_path, "b_nf_dt1e-2", BM, eta_r=13.0, n=190, dt=1e-2, seed=5)]
    out = tmp_path / "out"
    assert analyse.main([str(r) for r in runs] + ["--step-test", "--out", str(out)]) == 0
    assert (out / "step_test.png").stat().st_size > 0
    st = pd.read_csv(out / "step_test.csv").set_index("run")
    # the smallest dt of each case is its reference
    assert st.loc["a_bm_dt1e-2", "eta_r_z"] == 0.0 and st.loc["b_nf_dt1e-2", "eta_r_z"] == 0.0
    # same mean: within errors; a shift of 2 with errors ~0.02: far outside
    assert abs(st.loc["a_bm_dt2e-2", "eta_r_z"]) < 4.0
    assert st.loc["b_nf_dt2e-2", "eta_r_z"] > 20.0
    assert st.loc["b_nf_dt2e-2", "eta_r_diff"] == pytest.approx(
        st.loc["b_nf_dt2e-2", "eta_r"] - st.loc["b_nf_dt1e-2", "eta_r"])
    # the window starts at strain 0.25
    assert (st["samples"] == (0.0052875 * np.arange(1, 191) >= 0.25).sum()).all()


def test_step_test_paired_difference(tmp_path):
    """Two runs whose samples differ by a constant 0.1 at the same strains: the paired
    difference is 0.1 with zero error although each series is noisy."""
    a = _fake_run(tmp_path, "a_bm_dt2e-2", BM, eta_r=11.0, n=190, seed=6, noise=1.0)
    b = _fake_run(tmp_path, "a_bm_dt1e-2", BM, eta_r=11.0, n=190, dt=1e-2, seed=6, noise=1.0)
    obs = pd.read_csv(a / "observables.csv")
    obs["eta_r"] += 0.1
    obs.to_csv(a / "observables.csv", index=False)
    st = analyse.step_test([a, b]).set_index("run")
    assert st.loc["a_bm_dt2e-2", "eta_r_paired"] == pytest.approx(0.1, abs=1e-12)
    assert st.loc["a_bm_dt2e-2", "eta_r_paired_err"] == pytest.approx(0.0, abs=1e-12)
    assert st.loc["a_bm_dt2e-2", "eta_r_z"] < 1.0      # unpaired: hidden in the noise
    assert np.isnan(st.loc["a_bm_dt1e-2", "eta_r_paired"])


def test_step_test_window_to(tmp_path):
    """A longer run is compared over the shorter one's window only (window_to)."""
    a = _fake_run(tmp_path, "c_dt1e-2", BM, eta_r=11.0, n=400, noise=0.0)
    b = _fake_run(tmp_path, "c_dt5e-3", BM, eta_r=11.0, n=100, dt=5e-3, noise=0.0)
    obs = pd.read_csv(a / "observables.csv")
    obs.loc[obs["strain"] > 0.6, "eta_r"] = 30.0       # only after the common window
    obs.to_csv(a / "observables.csv", index=False)
    st = analyse.step_test([a, b], window_from=0.25, window_to=0.5).set_index("run")
    assert st.loc["c_dt1e-2", "eta_r"] == pytest.approx(11.0)
    assert st.loc["c_dt1e-2", "window_to"] <= 0.5 and st.loc["c_dt1e-2", "samples"] == \
        st.loc["c_dt5e-3", "samples"]
    assert analyse.step_test([a, b], window_from=0.25).set_index("run").loc[
        "c_dt1e-2", "eta_r"] > 11.5


def test_step_test_reference_run(tmp_path):
    """With a named reference, runs of different cases are compared with it."""
    a = _fake_run(tmp_path, "c_dt1e-2", BM, eta_r=11.0, n=190, seed=7, noise=1.0)
    b = _fake_run(tmp_path, "c_stiff_dt1e-2", BM, eta_r=11.0, n=190, seed=7, noise=1.0)
    obs = pd.read_csv(b / "observables.csv")
    obs["eta_r"] -= 0.5
    obs.to_csv(b / "observables.csv", index=False)
    st = analyse.step_test([a, b], window_from=0.0, reference="c_dt1e-2").set_index("run")
    assert st.loc["c_stiff_dt1e-2", "eta_r_paired"] == pytest.approx(-0.5, abs=1e-12)
    assert np.isnan(st.loc["c_dt1e-2", "eta_r_paired"])
    # without it each is its own case's reference
    st = analyse.step_test([a, b], window_from=0.0).set_index("run")
    assert np.isnan(st["eta_r_paired"]).all()


def test_results_markdown_and_page(tmp_path, capsys):
    """The renderer on a fake run; the table of docs/near_field.md is what it renders
    from the committed results.csv."""
    run = _fake_run(tmp_path, "a_bm_dt2e-2", BM, eta_r=11.0, n=3000)
    out = tmp_path / "out"
    assert analyse.main([str(run), "--out", str(out), "--no-plot"]) == 0
    capsys.readouterr()
    assert analyse.main(["--markdown", "--out", str(out)]) == 0
    md = capsys.readouterr().out
    lines = md.splitlines()
    # the results table, and the contact table (no frictional row here: header only)
    assert lines[0].startswith("| case | dt |") and len(lines) == 6
    assert lines[4].startswith("| case | dt | window (strain) | eta_r | contact |")
    row = pd.read_csv(out / "results.csv").iloc[0]
    assert lines[2].startswith("| a: Ball–Melrose, corrected pump | 0.02 | 15.86 | yes |")
    assert f"{100 * row['gap_to_zarraga']:+.1f} %" in lines[2]
    root = Path(__file__).resolve().parents[2]
    page = (root / "docs" / "near_field.md").read_text()
    committed = root / "docs" / "studies" / "phi45_physics" / "results.csv"
    assert analyse.results_markdown(committed) in page
    assert analyse.contacts_markdown(committed) in page


def test_contact_rule_and_contact_columns(tmp_path, capsys):
    """Frictional runs: the rule column (return map unless the folder is named with
    --earlier-rule; none without contacts), the contact split and z's as window
    means, the spring load as its largest value, and the contact table."""
    runs = [_fake_run(tmp_path, "a_bm_dt2e-2", BM, eta_r=11.0, n=600),
            _fake_run(tmp_path, "c_bm_mu1_dt1.25e-3", NF_MU1, eta_r=27.0, n=600, seed=1,
                      dt=1.25e-3, contacts=True),
            _fake_run(tmp_path, "c_bm_mu1_dt2.5e-3", NF_MU1, eta_r=25.0, n=600, seed=2,
                      dt=2.5e-3, contacts=True)]
    out = tmp_path / "out"
    assert analyse.main([str(r) for r in runs] + ["--out", str(out), "--no-plot",
                                                  "--earlier-rule", str(runs[1])]) == 0
    t = pd.read_csv(out / "results.csv").set_index("run")
    assert t.loc["a_bm_dt2e-2", "contact_rule"] == "none"
    assert t.loc["c_bm_mu1_dt1.25e-3", "contact_rule"] == "earlier rule"
    assert t.loc["c_bm_mu1_dt2.5e-3", "contact_rule"] == "return map"
    new = t.loc["c_bm_mu1_dt2.5e-3"]
    assert abs(new["z_sliding"] - 0.3) < 4 * new["z_sliding_err"] + 1e-3
    for col, mean in (("eta_r_lubrication", 6.0), ("eta_r_repulsion", 1.0),
                      ("eta_r_contact", 18.0), ("z_contact", 1.6)):
        assert abs(new[col] - mean) < 4 * new[col + "_err"] + 1e-3, col
    assert new["contact_load_max"] == pytest.approx(0.9)
    capsys.readouterr()
    assert analyse.main(["--markdown", "--out", str(out)]) == 0
    md = capsys.readouterr().out
    assert "| c: corrected pump + contacts mu = 1 (earlier rule) | 0.00125 |" in md
    assert "| c: corrected pump + contacts mu = 1 | 0.0025 |" in md
    contact_rows = [ln for ln in analyse.contacts_markdown(out / "results.csv").splitlines()
                    if ln.startswith("| c:")]
    assert len(contact_rows) == 2 and contact_rows[1].endswith("| 0.90 |")
    # the step test: the contact series over the window (mean; the load: largest)
    st = analyse.step_test(runs[1:], window_from=0.0, window_to=0.15).set_index("run")
    obs = pd.read_csv(runs[2] / "observables.csv")
    w = obs[obs["strain"] <= 0.15]
    assert st.loc["c_bm_mu1_dt2.5e-3", "z_sliding"] == pytest.approx(w["z_sliding"].mean())
    assert st.loc["c_bm_mu1_dt2.5e-3", "contact_load_max"] == pytest.approx(
        w["contact_load_max"].max())
    # frictionless runs have no contact columns to report
    assert "z_sliding" not in analyse.step_test(runs[:1], window_from=0.0)

"""Replicas: the per-run error bars against the scatter between independent packings."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from lubdyn.cli import main
from lubdyn.errors import LubdynError
from lubdyn.sweep.replicas import chi2_consistency, replica_spec, run_replicas
from script_loader import REPO, load_script


def tiny_le(strain: float = 40.0, box: float = 8.0, phi: float = 0.3) -> dict:
    """37 spheres at phi = 0.3 in an 8 a Lees-Edwards cube (by default): the rate is
    imposed in the whole box (no walls), and a strain of 40 holds 20 to 45 effectively
    independent samples of every key series. The high rate and the step (0.005
    strain per step) keep it cheap; Stokes number 0.01, still overdamped."""
    from lubdyn.testing import example_scene

    return {
        **example_scene("lees_edwards", size=[box, box, box], phi=phi, seed=0, rotation=True,
                        shear_rate=0.5, particles={"initial_velocity": "linear"},
                        lubrication={"regularisation": 1e-3}, repulsion={"cutoff": 3.0},
                        observables=None, title="tiny_le"),
        # named explicitly: the test must not depend on the integrator defaults. It
        # is the cold start's test (warm_start = false); the default's (warm) replica
        # statistics are the 36-packing study docs/studies/warm_start_replicas, tied
        # to the default by tests/integrators/test_defaults.py
        "integrator": {"type": "semi_implicit", "dt": 0.01, "control": "fixed",
                       "iterations": 30, "tolerance": 1e-3, "warm_start": False},
        "run": {"strain": strain},
        "output": {"sample_every": 8, "trajectory_every": 0, "checkpoint_every": 0,
                   "plots": False, "steady_fraction": 1.0},
    }


def test_chi2_consistency_known_values():
    x = np.array([1.0, 2.0, 3.0, 4.0])
    s = np.array([1.0, 1.0, 2.0, np.nan])     # the last one is left out
    r = chi2_consistency(x, s)
    assert r["n"] == 3 and r["dof"] == 2 and r["mean"] == 2.0
    assert r["chi2"] == pytest.approx(1.0 + 0.0 + 0.25)
    assert r["replica_sd"] == pytest.approx(1.0) and r["replica_se"] == pytest.approx(1 / 3**0.5)
    assert r["band"] == pytest.approx([stats.chi2.ppf(0.005, 2) / 2, stats.chi2.ppf(0.995, 2) / 2])
    assert r["consistent"] is True
    # error bars ten times too small: chi2/dof far above the band
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 1.0, 10)
    assert chi2_consistency(x, np.full(10, 0.1))["consistent"] is False
    assert chi2_consistency(x, np.full(10, 1.0))["consistent"] is True
    assert chi2_consistency([1.0], [0.1])["consistent"] is None


def test_replica_spec_checks(tmp_path):
    spec = replica_spec(tiny_le(), [3, 4, 5], tmp_path)
    assert spec["grid"] == {"particles.seed": [3, 4, 5]}
    with pytest.raises(LubdynError, match="two different seeds"):
        replica_spec(tiny_le(), [1, 1], tmp_path)
    fixed = tiny_le()
    fixed["particles"]["positions"] = "start.npz"
    with pytest.raises(LubdynError, match="positions"):
        replica_spec(fixed, [0, 1], tmp_path)


#: the replica scene: 84 spheres at phi 0.35 in a 10 a cube, 12 packings (see the test)
REPLICA_BOX, REPLICA_PHI, REPLICA_SEEDS = 10.0, 0.35, 12


def test_per_run_errors_cover_the_replica_scatter(tmp_path):
    """Issue 15, finding 2: over independent packings (seeds 0-11), each run's own
    error bar (statistical inefficiency of its steady window) accounts for the
    scatter between the runs of the stresses over the imposed rate: chi2 / dof of
    eta_r_in, N1_in and N2_in inside its two-sided 99 % band, over at least 8
    steady replicas. The particle-velocity slope ``shear_rate_eff`` has a mode slower
    than a run (nothing but pair forces pins the particles' mean flow); the replica
    check reports it (chi2 / dof 3-17) and it is not asserted here.

    The scene (84 spheres, phi 0.35, 10 a Lees-Edwards cube, gdot 0.5, dt 0.01,
    strain 40; about 11 CPU-s a run) was chosen offline on disjoint seed sets, not
    on these seeds (docs/studies/replica_scene): seeds 0-11 / 12-23 / 24-35 give
    9 / 7 / 9 steady runs and chi2/dof of eta_r_in 2.63 / 1.68 / 0.63, N1_in
    0.44 / 0.92 / 0.78, N2_in 0.45 / 0.34 / 0.33 (all inside the band). Not robust
    yet: seeds 12-23 give 7 steady runs, one short of 8 (the others lack a few
    effective samples of shear_rate_eff). At strain 60 (measured on seeds 0-23
    only) seeds 0-11 / 12-23 give 9 / 9 steady, eta_r_in 2.01 / 1.54, N1_in
    0.38 / 0.60, N2_in 0.29 / 0.27: the likely fix, at 1.5 times the cost.
    The earlier scene (37 spheres, phi 0.3, 8 a) passed on seeds 0-9 and 20-29 but
    not on 10-19 (6 steady, eta_r_in 4.35); at phi 0.2 the mean-flow mode freezes
    per packing (eta_r_in 14-40), at phi 0.3 in a 10 a box the N2_in errors are too
    large (0.057) and at phi 0.4 in an 8 a box eta_r_in or N1_in is above the band
    on one set each. The scene names ``warm_start = false``, the cold start these
    numbers are of: with ``warm_start = true`` (the default since the second rule of
    docs/studies/warm_start_replicas) seeds 0-11 / 12-23 / 24-35 give 5 / 7 / 12
    steady runs, N1_in 0.41 / 0.097 / 0.38 and N2_in 0.47 / 0.27 / 0.16 (below the
    band on two sets); over the 36 packings the two starts are alike (replica means
    within 0.9 combined errors, 24 / 25 steady), which that study's analysis checks."""
    seeds = REPLICA_SEEDS
    table, summary = run_replicas(tiny_le(box=REPLICA_BOX, phi=REPLICA_PHI), seeds=seeds,
                                  out=tmp_path / "rep", n_workers=2, progress=False)
    assert len(table) == seeds and (table["status"] == "completed").all()
    assert sorted(table["seed"]) == list(range(seeds))
    assert table["steady"].sum() >= 8, table["message"].tolist()
    by = summary.set_index("column")
    for col in ("eta_r_in", "N1_in", "N2_in"):
        r = by.loc[col]
        assert r["n"] == table["steady"].sum()
        assert r["band_lo"] <= r["chi2_per_dof"] <= r["band_hi"], (col, r.to_dict())
        assert r["consistent"]
    ok = table[table["steady"]]
    # the runs differ (independent packings), and the replica error is reported
    assert ok["eta_r_in"].nunique() == len(ok)
    assert by.loc["eta_r_in", "replica_se"] == pytest.approx(
        ok["eta_r_in"].std(ddof=1) / len(ok) ** 0.5)
    saved = json.loads((tmp_path / "rep" / "replicas.json").read_text())
    assert saved["seeds"] == list(range(seeds)) and len(saved["runs"]) == seeds
    assert (tmp_path / "rep" / "replica_stats.csv").is_file()


def test_replicas_command(tmp_path, capsys):
    """The command line: two very short replicas (a transient, said so)."""
    import tomli_w

    scene = tmp_path / "tiny.toml"
    scene.write_text(tomli_w.dumps(tiny_le(strain=0.5)))
    rc = main(["replicas", str(scene), "--seeds", "2", "--out", str(tmp_path / "r"),
               "--workers", "1", "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "2 seeds, 0 reached a steady state" in out
    assert "no steady state reached: run longer" in out
    assert "nothing to compare" in out
    assert main(["replicas", str(scene), "--seeds", "1"]) == 2


def _doc_script(rel: str):
    return load_script(rel), (REPO / rel).parent


def test_two_replica_sets_compare_by_combined_standard_error():
    """docs/studies/table3_fast/replica_sets.py: the difference of two replica means
    over their combined standard error, on a table built by hand, and the committed
    comparison of the dt 2e-2 set against the reference is what its inputs give."""
    import pandas as pd

    mod, here = _doc_script("docs/studies/table3_fast/replica_sets.py")
    a = pd.DataFrame({"column": ["eta_r", "N1"], "n": [4, 4], "mean": [6.0, -1.0],
                      "replica_se": [0.3, 0.1], "chi2_per_dof": [1.0, 1.0],
                      "consistent": [True, True]})
    b = pd.DataFrame({"column": ["eta_r", "only_b"], "n": [6, 6], "mean": [6.5, 2.0],
                      "replica_se": [0.4, 0.1], "chi2_per_dof": [3.0, 1.0],
                      "consistent": [False, True]})
    out = mod.compare(a, b)
    assert list(out["column"]) == ["eta_r"]  # only the columns both sets have
    r = out.iloc[0]
    assert r["z"] == pytest.approx(0.5 / 0.5) and r["relative"] == pytest.approx(0.5 / 6.0)
    assert r["chi2_per_dof_b"] == 3.0 and not r["consistent_b"]
    # the committed table is reproduced from the committed replica tables
    ref = pd.read_csv(here.parent / "table3_replicas" / "replicas.csv")
    new = pd.read_csv(here / "replicas_dt2e-2" / "replicas.csv")
    committed = pd.read_csv(here / "replicas_dt2e-2" / "against_reference.csv")
    again = mod.compare(ref, new)
    assert list(again["column"]) == list(committed["column"])
    np.testing.assert_allclose(again["z"], committed["z"], rtol=1e-4)

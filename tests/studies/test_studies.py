"""Smoke tests of the accuracy-cost and validation studies (--quick): the plumbing,
not the numbers."""

from pathlib import Path

import pandas as pd

from lubdyn.cli import main

EXAMPLE = str(Path(__file__).resolve().parents[2] / "examples" / "shear_phi040.toml")


def test_accuracy_cost_quick(tmp_path):
    out = tmp_path / "ac"
    assert main(["study", "accuracy-cost", EXAMPLE, "--out", str(out), "--quick"]) == 0
    for name in ("results.csv", "analysed.csv", "table.csv", "speedups.json", "pareto.png",
                 "report.md", "study.json"):
        assert (out / name).exists(), name
    df = pd.read_csv(out / "analysed.csv")
    for col in ("integrator", "dt", "stable", "eta_r", "error_eta_r", "cpu_time",
                "wall_per_strain"):
        assert col in df
    # the reference rung has zero error; an unstable rung says why
    ref = df[df["is_reference"].astype(str) == "True"]
    assert len(ref) >= 1 and (ref["error_eta_r"].fillna(0) == 0).all()
    bad = df[~df["stable"].astype(bool)]
    assert bad["failure"].astype(str).str.len().gt(0).all()
    # a second call skips the finished rungs
    before = (out / "results.csv").stat().st_mtime_ns
    assert main(["study", "accuracy-cost", EXAMPLE, "--out", str(out), "--quick"]) == 0
    assert len(pd.read_csv(out / "results.csv")) == len(df)
    assert (out / "results.csv").stat().st_mtime_ns == before


def test_validation_quick(tmp_path):
    out = tmp_path / "val"
    assert main(["study", "validation", EXAMPLE, "--out", str(out), "--quick"]) == 0
    df = pd.read_csv(out / "results.csv")
    for col in ("phi", "rc", "box", "eta_r", "eta_r_err", "N1", "N1_err", "N2", "N2_err"):
        assert col in df
    assert (df["status"] == "completed").all()
    assert (out / "rheology.png").exists()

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


def test_a_failed_task_makes_the_study_exit_non_zero(tmp_path, monkeypatch, capsys):
    """One grid point of the study cannot be packed (phi 0.55 in 50 passes): the
    study keeps the finished run, names the failed one (task, scene key, error) in
    one error paragraph and exits 3, now and when started again."""
    import tomli_w

    from lubdyn.batch import scene_key
    from lubdyn.scene import load_scene
    from lubdyn.studies import validation as V
    from lubdyn.testing import example_scene

    scene = example_scene("lees_edwards", size=8.0, phi=0.2)
    scene["particles"]["max_iter"] = 50
    path = tmp_path / "base.toml"
    path.write_text(tomli_w.dumps(scene))
    runs = [{"phi": p, "rc": 3.0, "box": 8.0, "tolerance": 1e-3, "strain": 0.005,
             "dt": 1e-3, "group": "main"} for p in (0.2, 0.55)]
    monkeypatch.setattr(V, "plan", lambda *a, **k: [dict(r) for r in runs])
    monkeypatch.setattr(V, "make_figures", lambda df, out: None)
    bad_key = scene_key(load_scene(V.scene_for(load_scene(path).resolved, runs[1])).resolved)
    out = tmp_path / "val"
    args = ["study", "validation", str(path), "--out", str(out), "--scheduler", "inline"]
    for attempt in range(2):
        rc = main(args)
        err = capsys.readouterr().err
        assert rc == 3, err
        assert err.count("lubdyn: error:") == 1 and "Traceback" not in err
        line = " ".join(err.split())
        assert "study validation: 1 of 2 tasks failed:" in line
        assert f"{V.run_id(runs[1])} (scene {bad_key}): " in line
        assert "packing did not converge in 50 passes" in line
        df = pd.read_csv(out / "results.csv")
        assert sorted(df["status"]) == ["completed", "failed"]
        done = df[df["status"] == "completed"]
        assert list(done["phi"]) == [0.2]
        if attempt == 0:
            stamp = (out / "runs" / V.run_id(runs[0]) / "summary.json").stat().st_mtime_ns
    # the finished task was kept, not run again
    assert (out / "runs" / V.run_id(runs[0]) / "summary.json").stat().st_mtime_ns == stamp


def test_study_rows_read_back_from_csv_are_not_failures():
    from lubdyn.studies.common import study_summary

    assert study_summary({"stable": True, "batch_error": float("nan")}) == ("completed", None)
    assert study_summary({"stable": False, "batch_error": "boom"}) == ("failed", "boom")

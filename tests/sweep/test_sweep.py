"""Parameter sweeps: the sweep file, the results table, restarts, failures, dead workers."""

from __future__ import annotations

import copy
import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w

from lubdyn.cli import main
from lubdyn.io import load_state, read_table
from lubdyn.runner import run_scene
from lubdyn.sweep import (
    SweepError,
    apply_override,
    load_sweep,
    parse_key,
    plan_sweep,
    run_id,
    run_sweep,
)
from lubdyn.testing import example_scene, write_scene


def tiny_base(steps: int = 150, **changes) -> dict:
    d = example_scene("walls", size=[9, 9, 9], phi=0.3, seed=3, rotation=None, steps=steps,
                      observables=None, title="tiny",
                      output={"checkpoint_every": 50, "plots": False})
    for sec, kv in changes.items():
        d[sec].update(kv)
    return d


def sweep_dict(out: Path, base=None, grid=None, runs=None, steps=None) -> dict:
    d = {"base": base or tiny_base(), "sweep": {"out": str(out)}}
    if steps is not None:
        d["sweep"]["steps"] = steps
    if grid is not None:
        d["grid"] = grid
    if runs is not None:
        d["runs"] = runs
    return d


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster

    cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0")
    client = Client(cl, set_as_default=False)
    yield cl, client
    client.close()
    cl.close()


# ---------------------------------------------------------------------------- the file


def test_keys_and_overrides():
    assert parse_key("particles.phi") == ["particles", "phi"]
    assert parse_key("interactions[0].cutoff") == ["interactions", 0, "cutoff"]
    assert parse_key("box.lengths[2]") == ["box", "lengths", 2]
    for bad in ("", "particles..phi", "interactions[x].cutoff", "a b"):
        with pytest.raises(ValueError):
            parse_key(bad)
    scene = tiny_base()
    apply_override(scene, "interactions[1].tau", 500)
    apply_override(scene, "neighbours.skin", 0.3)      # a missing table is created
    apply_override(scene, "box.lengths[0]", 12)
    assert scene["interactions"][1]["tau"] == 500 and scene["neighbours"] == {"skin": 0.3}
    assert scene["box"]["lengths"] == [12, 9, 9]
    with pytest.raises(ValueError, match="3 entries"):
        apply_override(scene, "interactions[7].cutoff", 2.0)
    with pytest.raises(ValueError, match="not a table"):
        apply_override(scene, "particles.phi.x", 1)
    # the id depends on the overrides only, not on the order they are written in
    assert run_id({"a.b": 1, "c.d": 2}) == run_id({"c.d": 2, "a.b": 1})
    assert run_id({"a.b": 1}) != run_id({"a.b": 2})
    assert len(run_id({})) == 10


def test_grid_runs_and_file(tmp_path):
    write_scene(tmp_path / "base.toml", tiny_base())
    (tmp_path / "s.toml").write_text("""
base = "base.toml"
[sweep]
out = "results/s"
steps = 40
[grid]
"particles.seed" = [0, 1, 2]
particles.phi = [0.25, 0.3]          # a dotted bare key works as well
[[runs]]
"interactions[0].cutoff" = 2.5
[[runs]]
"interactions[0].cutoff" = 3.0
integrator = {dt = 5e-4}             # tables are merged key by key
""")
    spec = load_sweep(tmp_path / "s.toml")
    assert spec.out == tmp_path / "results/s" and spec.steps == 40
    assert spec.base_dir == tmp_path
    variations = plan_sweep(spec)
    assert len(variations) == 12
    assert len({v.id for v in variations}) == 12
    v = variations[-1]
    assert v.overrides == {"particles.seed": 2, "particles.phi": 0.3,
                           "interactions[0].cutoff": 3.0, "integrator.dt": 5e-4}
    assert v.scene["integrator"] == {"type": "semi_implicit", "dt": 5e-4}
    assert v.resolved.resolved["interactions"][0]["cutoff"] == 3.0
    assert all(x.target_steps == 40 for x in variations)
    # the same file gives the same ids
    assert [x.id for x in plan_sweep(tmp_path / "s.toml")] == [x.id for x in variations]


@pytest.mark.parametrize("change, field, words", [
    ({"grid": {"particles.phi": [0.3, 0.9]}}, "particles.phi", "outside"),
    ({"grid": {"integrator.dt": [1e-3, "3 m"]}}, "integrator.dt", ""),
    ({"grid": {"particles.phy": [0.3]}}, "particles.phy", "Did you mean"),
    ({"grid": {"interactions[5].cutoff": [2.0]}}, "interactions[5].cutoff", "does not exist"),
    ({"grid": {"particles.phi": []}}, 'grid."particles.phi"', "empty"),
    ({"grid": {"particles.phi": 0.3}}, 'grid."particles.phi"', "list"),
    ({"grid": {"particles.phi": [0.3, 0.3]}}, "grid", "identical"),
    ({"frobnicate": 1}, "frobnicate", "unknown"),
    ({"sweep": {"steps": 0}}, "sweep.steps", ">= 1"),
    ({"sweep": {"outt": "x"}}, "sweep.outt", "unknown"),
])
def test_invalid_sweeps_name_the_variation_and_field(tmp_path, change, field, words):
    d = sweep_dict(tmp_path / "out")
    for k, v in change.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k].update(v)
        else:
            d[k] = v
    with pytest.raises(SweepError) as info:
        plan_sweep(d)
    assert field in info.value.field
    assert words in str(info.value)
    if "particles.phi" in change.get("grid", {}) and field == "particles.phi":
        assert "variation 2 of 2" in info.value.field and "0.9" in info.value.field


def test_nothing_starts_when_one_variation_is_invalid(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(sweep_dict(tmp_path / "out",
                                             grid={"particles.phi": [0.3, 0.7]})))
    rc = main(["sweep", str(path), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("lubdyn: error:") and "Traceback" not in err
    assert "particles.phi" in err and "0.7" in err
    assert not (tmp_path / "out").exists()
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err


# ---------------------------------------------------------------------------- running


def test_results_restart_failures_and_extension(tmp_path, cluster):
    cl, client = cluster
    out = tmp_path / "sw"
    runs = [{},                                               # the base integrator
            {"integrator": {"type": "euler", "dt": 0.5}},     # blows up at once
            {"particles.max_iter": 1}]                        # the packing fails
    spec = sweep_dict(out, grid={"particles.seed": [0, 1]}, runs=runs)
    df = run_sweep(spec, scheduler=cl.scheduler_address, progress=False)
    assert len(df) == 6
    assert list(df.columns[:4]) == ["run_id", "particles.seed", "integrator.type",
                                    "integrator.dt"]
    for col in ("status", "error", "eta_r", "eta_r_err", "N1", "N2", "wall_time",
                "ms_per_step", "particles.max_iter"):
        assert col in df.columns, col
    ok = df[df["status"] == "completed"]
    assert sorted(ok["particles.seed"]) == [0, 1] and ok["integrator.type"].isna().all()
    bad = df[df["integrator.type"] == "euler"]
    assert (bad["status"] == "unstable").all() and bad["error"].str.contains("at step").all()
    nopack = df[df["particles.max_iter"] == 1]
    assert (nopack["status"] == "failed").all()
    assert nopack["error"].str.contains("packing did not converge").all()
    # the table holds the summary values; the runs are the same as run directly
    for _, row in ok.iterrows():
        d = out / row["run_dir"]
        summary = json.loads((d / "summary.json").read_text())
        assert summary["status"] == "completed" and row["steps"] == 150
        # 150 steps are a transient: no mean in the summary (null), NaN in the table
        for col in ("eta_r", "N1_err"):
            v = summary["steady"][col]
            assert (np.isnan(row[col]) and v is None) or row[col] == v
        assert row["wall_time"] == summary["wall_time_s"]
        assert (d / "scene.toml").is_file()
    seed0 = ok[ok["particles.seed"] == 0].iloc[0]
    direct = run_scene(tiny_base(particles={"seed": 0}), tmp_path / "direct", progress=False)
    v = direct["steady"]["eta_r"]
    assert (np.isnan(seed0["eta_r"]) and v is None) or seed0["eta_r"] == v
    assert (out / seed0["run_dir"] / "observables.csv").read_bytes() == \
        (tmp_path / "direct" / "observables.csv").read_bytes()
    # the files hold the same table
    csv = pd.read_csv(out / "results.csv")
    pq = pd.read_parquet(out / "results.parquet")
    assert list(csv["run_id"]) == list(df["run_id"]) == list(pq["run_id"])
    assert list(pq["status"]) == list(df["status"])
    np.testing.assert_array_equal(pq["eta_r"].to_numpy(float), df["eta_r"].to_numpy(float))
    np.testing.assert_array_equal(csv["eta_r"].to_numpy(float), df["eta_r"].to_numpy(float))

    # started again: the finished runs (completed or unstable) are not run again,
    # the failed ones are
    stamps = {r: (out / "runs" / r / "summary.json").stat().st_mtime_ns
              for r in df.loc[df["status"] != "failed", "run_id"]}
    df2 = run_sweep(spec, scheduler=client, progress=False)
    for r, t in stamps.items():
        assert (out / "runs" / r / "summary.json").stat().st_mtime_ns == t
    again = df2.set_index("run_id")
    assert (again.loc[list(stamps), "attempts"] == 1).all()
    assert (again.loc[nopack["run_id"], "attempts"] == 2).all()
    pd.testing.assert_series_equal(df2["eta_r"], df["eta_r"])

    # more steps: the completed runs continue from their final checkpoint
    spec200 = {**spec, "sweep": {**spec["sweep"], "steps": 200}}
    df3 = run_sweep(spec200, scheduler=client, progress=False).set_index("run_id")
    rid = seed0["run_id"]
    assert df3.loc[rid, "status"] == "completed" and df3.loc[rid, "steps"] == 200
    assert df3.loc[rid, "resumed_from"] == 150 and df3.loc[rid, "attempts"] == 2
    run_scene(tiny_base(200, particles={"seed": 0}), tmp_path / "direct200", progress=False)
    assert (out / "runs" / rid / "observables.csv").read_bytes() == \
        (tmp_path / "direct200" / "observables.csv").read_bytes()

    # a changed base scene is not mixed with the old runs
    changed = copy.deepcopy(spec)
    changed["base"]["fluid"]["viscosity"] = 5.0
    with pytest.raises(SweepError, match="different scene"):
        run_sweep(changed, scheduler=client, progress=False)


def test_cli_on_its_own_local_cluster(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(sweep_dict(
        tmp_path / "out", runs=[{"particles.seed": 0},
                                {"integrator.type": "euler", "integrator.dt": 0.5}],
        steps=60)))
    assert main(["sweep", str(path), "--dry-run"]) == 0
    assert "2 runs" in capsys.readouterr().out and not (tmp_path / "out").exists()
    rc = main(["sweep", str(path), "--workers", "1", "--out", str(tmp_path / "cli")])
    cap = capsys.readouterr()
    assert rc == 3, cap.err                       # one run became unstable
    assert "1 completed, 1 unstable" in cap.out and "results.csv" in cap.out
    assert "2/2 done" in cap.err and "unstable" in cap.err and "Traceback" not in cap.err
    df = pd.read_csv(tmp_path / "cli" / "results.csv")
    assert sorted(df["status"]) == ["completed", "unstable"]
    assert df.loc[df["status"] == "completed", "steps"].item() == 60


def test_cli_exits_non_zero_when_a_run_failed(tmp_path, capsys):
    """A variation whose packing fails (an invalid parameter for that grid point):
    exit 3, the run and its error named, the finished run kept."""
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(sweep_dict(
        tmp_path / "out", runs=[{"particles.seed": 0}, {"particles.max_iter": 1}], steps=20)))
    rc = main(["sweep", str(path), "--scheduler", "inline", "--no-progress"])
    cap = capsys.readouterr()
    assert rc == 3, cap.err
    assert "1 completed, 1 failed" in cap.out and "Traceback" not in cap.err
    assert cap.err.count("lubdyn: error:") == 1
    assert "failed" in cap.err and "packing did not converge" in " ".join(cap.err.split())
    df = pd.read_csv(tmp_path / "out" / "results.csv")
    assert sorted(df["status"]) == ["completed", "failed"]


def test_worker_killed_mid_run_is_retried_from_its_checkpoint(tmp_path, cluster):
    cl, client = cluster
    out = tmp_path / "kill"
    base = tiny_base(2500, output={"sample_every": 10, "checkpoint_every": 100,
                                   "trajectory_every": 250})
    spec = sweep_dict(out, base=base, grid={"particles.seed": [5]})
    rid = plan_sweep(spec)[0].id
    rundir = out / "runs" / rid
    result: dict = {}

    def sweep():
        try:
            result["df"] = run_sweep(spec, scheduler=cl.scheduler_address, progress=False)
        except BaseException as exc:  # pragma: no cover - reported below
            result["error"] = exc

    th = threading.Thread(target=sweep, daemon=True)
    th.start()
    deadline = time.monotonic() + 60
    pid = None
    while time.monotonic() < deadline:
        meta = {}
        if (rundir / "sweep_run.json").exists():
            meta = json.loads((rundir / "sweep_run.json").read_text())
        if meta.get("status") == "running" and (rundir / "checkpoint.npz").exists():
            pid = meta["pid"]
            break
        time.sleep(0.01)
    assert pid is not None, "the run never reached its first checkpoint"
    assert pid in client.run(os.getpid).values()       # a worker of the cluster
    assert not (rundir / "summary.json").exists()       # still running
    os.kill(pid, signal.SIGKILL)                        # the nanny starts a new worker
    th.join(120)
    assert not th.is_alive(), "the sweep did not finish"
    assert "error" not in result, result.get("error")
    row = result["df"].iloc[0]
    assert row["status"] == "completed", row["error"]
    assert row["attempts"] == 2 and row["resumed_from"] > 0
    assert row["steps"] == 2500
    df = read_table(rundir / "observables.csv")
    steps = df["step"].to_numpy()
    assert len(steps) == 250 and np.all(np.diff(steps) == 10) and steps[0] == 10
    # identical to an uninterrupted run of the same scene
    run_scene(copy.deepcopy(plan_sweep(spec)[0].scene), tmp_path / "ref", progress=False)
    assert (rundir / "observables.csv").read_bytes() == \
        (tmp_path / "ref" / "observables.csv").read_bytes()
    a, _, _ = load_state(rundir / "final_state.npz")
    b, _, _ = load_state(tmp_path / "ref" / "final_state.npz")
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.omegas, b.omegas)
    import gsd.hoomd

    with gsd.hoomd.open(str(rundir / "trajectory.gsd")) as traj:
        assert [int(f.configuration.step) for f in traj] == list(range(0, 2501, 250))

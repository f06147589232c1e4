"""The one batch runner: one scene key and one strain -> steps rule for sweeps,
studies and benchmarks; a failing task is recorded and the others finish."""

from __future__ import annotations

import copy
import json

import pytest

from lubdyn.batch import BatchTask, run_batch, scene_key, steps_for_strain
from lubdyn.batch import keys as K
from lubdyn.errors import LubdynError
from lubdyn.testing import example_scene


def tiny(steps=None, strain=None) -> dict:
    return example_scene("walls", size=[9, 9, 9], phi=0.2, seed=3, rotation=None,
                         wall_lubrication=False, observables=None, title="tiny",
                         run={"strain": strain} if strain is not None else {"steps": steps or 20},
                         output={"checkpoint_every": 0, "plots": False})


# ---------------------------------------------------------------------------- the key


def test_one_scene_key_for_sweeps_studies_runs_and_benchmarks(tmp_path):
    from lubdyn.bench.runs import bench_key
    from lubdyn.run_support import _scene_key
    from lubdyn.scene import load_scene
    from lubdyn.studies.common import job_key
    from lubdyn.studies.stability_cases import case_by_name
    from lubdyn.studies.stability_rungs import rung_key, rung_scene
    from lubdyn.sweep import prepare_sweep
    from lubdyn.sweep import spec as sweep_spec

    base = tiny()
    resolved = load_scene(base).resolved
    key = scene_key(resolved)
    # a sweep of the scene itself, with a different run length and title
    _, _, _, tasks = prepare_sweep({"base": base, "sweep": {"out": str(tmp_path / "sw"),
                                                            "steps": 7},
                                    "runs": [{"title": "other"}]})
    assert tasks[0]["scene_key"] == key
    # the checkpoint key of the runner and the sweep module's name are the same function
    assert _scene_key(resolved) == key and sweep_spec.scene_key is K.scene_key
    # a study job of the same (resolved) scene
    assert job_key({"scene": copy.deepcopy(resolved), "labels": {"key": "x"}}) == key
    # a stability rung: its key is the sweep key of its scene
    case = case_by_name("pair_gap1e-04_pressed", quick=True)
    d = rung_scene(case, "euler", 1e-4)
    _, _, _, tasks = prepare_sweep({"base": d, "sweep": {"out": str(tmp_path / "st"),
                                                         "steps": 3}})
    assert rung_key(case, "euler", 1e-4) == tasks[0]["scene_key"]
    # a benchmark record: the scene key, then the timing settings
    spec = {"scene": base, "threads": 1, "warmup": 1, "steps": 2, "repeats": 1}
    assert bench_key(spec).split("-")[0] == key
    assert bench_key(spec) != bench_key({**spec, "threads": 2})
    # and the key sees what changes a trajectory, not the run length or the outputs
    other = copy.deepcopy(base)
    other["fluid"]["viscosity"] = 5.0
    assert scene_key(load_scene(other).resolved) != key
    longer = copy.deepcopy(base)
    longer["run"] = {"steps": 500}
    longer["title"] = "a longer run"
    assert scene_key(load_scene(longer).resolved) == key


# ---------------------------------------------------------------------------- strain


def test_one_strain_to_steps_rule_everywhere():
    from lubdyn.scene import build_simulation, load_scene
    from lubdyn.studies import common, stability_cases
    from lubdyn.studies.stability_cases import Case

    # 0.003 / (0.3 * 1e-3) = 10.000000000000002 in floating point: 10 steps, not 11
    assert 0.003 / (0.3 * 1e-3) > 10
    assert steps_for_strain(0.003, 0.3, 1e-3) == 10
    assert steps_for_strain(0.003, -0.3, 1e-3) == 10              # the sign of gdot
    assert steps_for_strain(0.0031, 0.3, 1e-3) == 11
    assert steps_for_strain(0.01, 0.052875, 1e-3, rounding="nearest") == 189
    with pytest.raises(ValueError, match="shear rate"):
        steps_for_strain(1.0, 0.0, 1e-3)
    # the studies use the function itself
    assert stability_cases.steps_for_strain is K.steps_for_strain
    assert common.steps_for_strain is K.steps_for_strain

    def fast(**kw):
        d = tiny(**kw)
        d["flow"]["shear_rate"] = 0.3
        return d

    # the scene's run length, a stability case, a study job and Simulation.run agree
    assert load_scene(fast(strain=0.006)).target_steps() == 20
    assert Case("c", "", fast(), strain=0.006).steps(1e-3) == 20
    sim = build_simulation(load_scene(fast()))
    sim.run(strain=0.003)
    assert sim.state.step == 10
    row = common.run_job({"scene": fast(), "window_strain": 0.003, "labels": {"key": "k"}})
    assert row["stable"] and row["steps"] == 10


# ---------------------------------------------------------------------------- failures


def _square(x):
    if x == 3:
        raise RuntimeError("three is not allowed")
    return {"status": "completed", "error": None, "value": x * x}


@pytest.fixture(scope="module")
def threads_cluster():
    from distributed import Client, LocalCluster

    cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=":0")
    client = Client(cl, set_as_default=False)
    yield client
    client.close()
    cl.close()


@pytest.mark.parametrize("where", ["inline", "cluster"])
def test_a_failing_task_is_recorded_and_the_rest_finish(where, threads_cluster, capsys):
    scheduler = "inline" if where == "inline" else threads_cluster
    tasks = [BatchTask(id=f"t{k}", fn=_square, arg=k, describe=f"x = {k}") for k in range(6)]
    seen = []
    recs = run_batch(tasks, on_record=lambda t, r: seen.append(t.id), scheduler=scheduler,
                     progress=True, prefix="lubdyn test", retries=0)
    assert sorted(seen) == sorted(recs) == [t.id for t in tasks]   # every record passed on
    assert recs["t3"]["status"] == "failed"
    assert "RuntimeError: three is not allowed" in recs["t3"]["error"]
    assert [recs[f"t{k}"]["value"] for k in (0, 1, 2, 4, 5)] == [0, 1, 4, 16, 25]
    err = capsys.readouterr().err
    assert "6/6 done" in err and "1 failed" in err and "Traceback" not in err


@pytest.mark.parametrize("where", ["inline", "cluster"])
def test_failed_tasks_are_collected_for_the_exit_code(where, threads_cluster):
    """Inside ``collect_failures`` every batch adds its failed tasks (id, scene key,
    error), also a failed record that ``done`` found; outside nothing is kept."""
    from lubdyn.batch.failures import FailedTask, collect_failures, failure_line

    scheduler = "inline" if where == "inline" else threads_cluster
    tasks = [BatchTask(id=f"t{k}", fn=_square, arg=k, key=f"key{k}") for k in range(5)]
    stored = {"t4": {"status": "failed", "error": "lost before"}}
    with collect_failures() as failed:
        run_batch(tasks[:3], scheduler="inline", progress=False)    # no failure
        run_batch(tasks[3:], done=lambda t: stored.get(t.id), scheduler=scheduler,
                  progress=False, retries=0)
    assert failed.total == 5
    assert failed == [FailedTask("t4", "key4", "lost before"),
                      FailedTask("t3", "key3", "RuntimeError: three is not allowed")]
    assert failure_line(failed) == ("2 of 5 tasks failed: t4 (scene key4): lost before; "
                                    "t3 (scene key3): RuntimeError: three is not allowed")
    with collect_failures() as again:
        pass
    run_batch(tasks[3:4], scheduler="inline", progress=False)      # outside: not collected
    assert again == [] and again.total == 0 and len(failed) == 2


def test_resume_skips_finished_tasks_and_force_runs_them(tmp_path):
    store = tmp_path / "done.json"
    store.write_text(json.dumps({"t1": {"status": "completed", "error": None, "value": -1}}))

    def done(task):
        return json.loads(store.read_text()).get(task.id)

    tasks = [BatchTask(id=f"t{k}", fn=_square, arg=k) for k in (1, 2)]
    ran = []
    recs = run_batch(tasks, done=done, on_record=lambda t, r: ran.append(t.id),
                     scheduler="inline", progress=False)
    assert ran == ["t2"] and recs["t1"]["value"] == -1 and recs["t2"]["value"] == 4
    ran.clear()
    recs = run_batch(tasks, done=done, force=True, on_record=lambda t, r: ran.append(t.id),
                     scheduler="inline", progress=False)
    assert ran == ["t1", "t2"] and recs["t1"]["value"] == 1
    with pytest.raises(ValueError, match="unique"):
        run_batch(tasks + tasks[:1], scheduler="inline", progress=False)


def test_workers_default_to_the_cores_and_bad_counts_are_refused():
    from lubdyn.batch.cluster import WORKER_ENV, cores, default_workers

    assert default_workers() == cores()
    assert default_workers(wanted=1) == 1
    assert default_workers(3, wanted=1) == 3
    assert WORKER_ENV["NUMBA_NUM_THREADS"] == "1"
    for bad in (0, -1, 1.5):
        with pytest.raises(LubdynError, match="workers"):
            default_workers(bad)


# ---------------------------------------------------------------------------- resume


def test_sweep_force_runs_finished_variations_again(tmp_path):
    from lubdyn.sweep import run_sweep

    spec = {"base": tiny(steps=20), "sweep": {"out": str(tmp_path / "sw")},
            "grid": {"particles.seed": [1]}}
    df = run_sweep(spec, scheduler="inline", progress=False)
    rid = df["run_id"].item()
    summary = tmp_path / "sw" / "runs" / rid / "summary.json"
    stamp = summary.stat().st_mtime_ns
    again = run_sweep(spec, scheduler="inline", progress=False)       # resumed: skipped
    assert again["attempts"].item() == 1 and summary.stat().st_mtime_ns == stamp
    forced = run_sweep(spec, scheduler="inline", progress=False, force=True)
    assert forced["status"].item() == "completed" and forced["attempts"].item() == 2
    assert forced["resumed_from"].item() == 0 and summary.stat().st_mtime_ns != stamp
    assert forced["eta_r"].equals(df["eta_r"])


def test_a_stored_rung_of_another_scene_is_run_again(tmp_path):
    from lubdyn.studies import stability as S

    kw = {"quick": True, "only_cases": ["pair_gap1e-04_pressed"], "integrators": ["euler"],
          "ladder": (1e-4,), "scheduler": "inline", "log": lambda *a: None}
    S.stability_study(tmp_path, **kw)
    (rung,) = (tmp_path / "rungs").iterdir()
    row = json.loads(rung.read_text())
    case = S.case_by_name("pair_gap1e-04_pressed", quick=True)
    assert row["scene_key"] == S.rung_key(case, "euler", 1e-4) and row["stable"]
    stamp = rung.stat().st_mtime_ns
    S.stability_study(tmp_path, **kw)                                  # reused
    assert rung.stat().st_mtime_ns == stamp
    row["scene_key"] = "0" * 16                                        # another scene
    rung.write_text(json.dumps(row))
    S.stability_study(tmp_path, **kw)
    assert json.loads(rung.read_text())["scene_key"] == S.rung_key(case, "euler", 1e-4)
    stamp = rung.stat().st_mtime_ns
    S.stability_study(tmp_path, **kw, force=True)                     # --force
    assert rung.stat().st_mtime_ns != stamp

"""The sweep planner recognises a run folder by the rule of ``lubdyn run --resume``
(lubdyn.run_support._same_run): naming in the base scene the solver setting a run
already used (or an old folder without the record) is the same run, done and not
run again; a setting that really differs is another scene."""

from __future__ import annotations

import copy
import json
import shutil

import pytest

from lubdyn.io import load_checkpoint, save_checkpoint
from lubdyn.sweep import SweepError, prepare_sweep, run_sweep
from lubdyn.sweep.engine import RUN_FILE
from lubdyn.testing import example_scene


def tiny_spec(out) -> dict:
    """Two seeds of a small wall-bounded box (phi 0.3), 40 steps, solver automatic."""
    base = example_scene("walls", size=[9, 9, 9], phi=0.3, seed=3, rotation=None, steps=40,
                         observables=None, title="tiny",
                         output={"checkpoint_every": 50, "plots": False})
    return {"base": base, "sweep": {"out": str(out)}, "grid": {"particles.seed": [0, 1]}}


def _named(spec: dict, out, **integrator) -> dict:
    s = copy.deepcopy(spec)
    s["base"]["integrator"].update(integrator)
    s["sweep"]["out"] = str(out)
    return s


def _make_old(out) -> None:
    """Make every run folder of ``out`` look like an earlier version's: no solver
    settings in the checkpoint, no solver-free keys."""
    for d in (out / "runs").iterdir():
        ck = d / "checkpoint.npz"
        arrays, meta = load_checkpoint(ck)
        meta["values"] = {k: v for k, v in meta["values"].items()
                          if not k.startswith("integrator.solver.")}
        meta["dicts"] = [k for k in meta["dicts"] if k != "integrator.solver"]
        meta.pop("solver_free_key")
        save_checkpoint(ck, arrays, meta)
        ck.with_name(ck.name + ".prev").unlink(missing_ok=True)
        run = json.loads((d / RUN_FILE).read_text())
        run.pop("solver_free_key", None)
        (d / RUN_FILE).write_text(json.dumps(run))


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A finished sweep of two seeds (its solver left automatic) and the acceleration
    its runs used."""
    out = tmp_path_factory.mktemp("sw") / "sw"
    spec = tiny_spec(out)
    df = run_sweep(spec, scheduler="inline", progress=False)
    assert (df["status"] == "completed").all()
    _, meta = load_checkpoint(out / df["run_dir"].iloc[0] / "checkpoint.npz")
    return spec, out, meta["values"]["integrator.solver.acceleration"]


def _stamps(out):
    return {d.name: (d / "summary.json").stat().st_mtime_ns for d in (out / "runs").iterdir()}


@pytest.mark.parametrize("old", [False, True], ids=["recorded", "old_folder"])
def test_naming_the_used_acceleration_keeps_the_runs(tmp_path, swept, old):
    spec, out0, used = swept
    out = tmp_path / "sw"
    shutil.copytree(out0, out)
    if old:
        _make_old(out)
    stamps = _stamps(out)
    df = run_sweep(_named(spec, out, acceleration=used), scheduler="inline",
                   progress=False)
    assert (df["status"] == "completed").all() and (df["attempts"] == 1).all()
    assert _stamps(out) == stamps  # recognised as done: not run again
    # planned again with the solver left automatic: still the same runs
    prepare_sweep(_named(spec, out))


def test_a_really_different_setting_is_another_scene(tmp_path, swept):
    spec, out0, used = swept
    out = tmp_path / "sw"
    shutil.copytree(out0, out)
    other = "anderson" if used == "none" else "none"
    with pytest.raises(SweepError, match=f'acceleration = "{other}", its run used '
                                         f'acceleration = "{used}"'):
        prepare_sweep(_named(spec, out, acceleration=other))
    with pytest.raises(SweepError, match="iterations = 7"):
        prepare_sweep(_named(spec, out, iterations=7))
    _make_old(out)  # without the record: the keys still tell another dt
    with pytest.raises(SweepError, match="different scene"):
        prepare_sweep(_named(spec, out, dt=spec["base"]["integrator"]["dt"] / 2))

"""A folder that holds a run is never overwritten silently: ``lubdyn run`` refuses and
says what is there; ``--resume`` continues it and ``--force`` replaces it."""

from __future__ import annotations

import json

import pytest

from lubdyn.cli import main
from lubdyn.errors import EXIT_REFUSED, RunExistsError
from lubdyn.rundir import describe_existing, existing_run
from lubdyn.runner import run_scene
from test_cli import tiny_scene, write_scene


@pytest.fixture
def scene(tmp_path):
    return write_scene(tmp_path / "tiny.toml", tiny_scene(run={"steps": 60},
                                                          output={"checkpoint_every": 20,
                                                                  "plots": False}))


def test_finished_run_is_not_overwritten(tmp_path, scene, capsys):
    out = tmp_path / "o"
    assert main(["run", str(scene), "--out", str(out), "--no-progress"]) == 0
    before = (out / "observables.csv").read_bytes()
    stamp = (out / "summary.json").stat().st_mtime_ns
    other = write_scene(tmp_path / "other.toml", tiny_scene(run={"steps": 20},
                                                            particles={"seed": 9}))
    capsys.readouterr()
    rc = main(["run", str(other), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == EXIT_REFUSED == 5
    assert err.startswith("lubdyn: error:") and "Traceback" not in err
    text = " ".join(err.split())
    assert "completed run" in text and "step 60 of 60" in text and "tiny.toml" in text
    assert "--force" in text
    assert (out / "observables.csv").read_bytes() == before
    assert (out / "summary.json").stat().st_mtime_ns == stamp
    # --force replaces it
    assert main(["run", str(other), "--out", str(out), "--no-progress", "--force"]) == 0
    assert json.loads((out / "summary.json").read_text())["steps"] == 20


def test_interrupted_run_offers_resume(tmp_path, scene, capsys):
    out = tmp_path / "o"
    run_scene(scene, out, progress=False, until_step=40)
    capsys.readouterr()
    rc = main(["run", str(scene), "--out", str(out), "--no-progress"])
    text = " ".join(capsys.readouterr().err.split())
    assert rc == 5
    assert "interrupted run (step 40 of 60" in text and "--resume" in text
    assert existing_run(out)["checkpoint_step"] == 40       # the checkpoint is kept
    assert main(["run", str(scene), "--out", str(out), "--no-progress", "--resume"]) == 0


def test_killed_run_without_summary(tmp_path, scene):
    out = tmp_path / "o"
    run_scene(scene, out, progress=False, until_step=40)
    (out / "summary.json").unlink()                          # as after a SIGKILL
    info = existing_run(out)
    assert info["status"] == "unfinished" and info["step"] == 40
    assert "unfinished run" in describe_existing(info)
    with pytest.raises(RunExistsError, match="unfinished run.*--resume"):
        run_scene(scene, out, progress=False)


def test_python_api_overwrite_flag(tmp_path, scene):
    out = tmp_path / "o"
    run_scene(scene, out, progress=False)
    with pytest.raises(RunExistsError, match="overwrite=True"):
        run_scene(scene, out, progress=False)
    s = run_scene(scene, out, progress=False, overwrite=True, steps=20)
    assert s["status"] == "completed" and s["steps"] == 20


def test_empty_or_unrelated_folder_is_fine(tmp_path, scene):
    out = tmp_path / "o"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    assert existing_run(out) is None
    assert run_scene(scene, out, progress=False)["status"] == "completed"
    assert (out / "notes.txt").read_text() == "mine\n"


def test_resume_and_force_exclude_each_other(tmp_path, scene, capsys):
    rc = main(["run", str(scene), "--out", str(tmp_path / "o"), "--resume", "--force"])
    assert rc == 2 and "not allowed with" in capsys.readouterr().err


def test_validation_study_restarts_its_own_unfinished_folder(tmp_path):
    """The validation study owns its run folders: one holding a run killed before its
    first checkpoint is started again (overwrite), not refused."""
    from lubdyn.studies.validation import _one

    base = tiny_scene(output={"plots": False})
    r = {"box": 10.0, "phi": 0.3, "rc": 3.0, "dt": 1e-3, "tolerance": 1e-3,
         "strain": 0.004}
    folder = tmp_path / "v"
    folder.mkdir()
    (folder / "observables.csv").write_text("step,time\n")      # killed at once
    row = _one((base, r, str(folder)))
    assert row["status"] == "completed", row

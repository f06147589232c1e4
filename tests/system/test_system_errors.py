"""System errors end in one ``lubdyn: error:`` paragraph and a documented exit code,
never a traceback: a full disk or a read-only file system while writing any output,
an ``--out`` that is a file, permission denied, scene files that are binary or not
UTF-8, a closed standard output. A run whose outputs could not all be written never
says "completed": the summary lists what is missing, the exit code is 4, and once
the cause is gone ``--resume`` finishes the run bit for bit."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lubdyn.cli import main
from lubdyn.errors import EXIT_BROKEN_PIPE, EXIT_OUTPUT, EXIT_SCENE, OutputError
from lubdyn.io import load_state
from test_cli import tiny_scene, write_scene

STEPS = 80


def scene_dict():
    return tiny_scene(run={"steps": STEPS},
                      output={"sample_every": 10, "trajectory_every": 20,
                              "checkpoint_every": 20, "plots": True})


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("sys")
    scene = write_scene(d / "tiny.toml", scene_dict())
    assert main(["run", str(scene), "--out", str(d / "ref"), "--no-progress"]) == 0
    return scene, d / "ref"


def one_paragraph(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.rstrip("\n").splitlines()
    starts = [k for k, ln in enumerate(lines) if ln.startswith("lubdyn: error:")]
    assert len(starts) == 1, err
    assert all(ln.startswith("    ") for ln in lines[starts[0] + 1:]), err
    return " ".join(" ".join(lines[starts[0]:]).split())


def same_as_reference(out: Path, ref: Path) -> None:
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "completed" and s["steps"] == STEPS and "missing_outputs" not in s
    assert (out / "observables.csv").read_bytes() == (ref / "observables.csv").read_bytes()
    a, b = load_state(out / "final_state.npz")[0], load_state(ref / "final_state.npz")[0]
    for attr in ("positions", "velocities", "omegas"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr)), attr
    import gsd.hoomd

    with gsd.hoomd.open(str(out / "trajectory.gsd")) as t1, \
            gsd.hoomd.open(str(ref / "trajectory.gsd")) as t2:
        assert [int(f.configuration.step) for f in t1] == \
            [int(f.configuration.step) for f in t2] == list(range(0, STEPS + 1, 20))
    for name in ("observables.png", "observables.parquet", "checkpoint.npz"):
        assert (out / name).is_file(), name


# ---------------------------------------------------------------------------- faults


def fail_after(monkeypatch, owner, name, calls: int, code: int = errno.ENOSPC):
    """Make ``owner.name`` raise OSError(code) from its ``calls + 1``-th call on."""
    orig = getattr(owner, name)
    count = {"n": 0}

    def wrapper(*args, **kwargs):
        count["n"] += 1
        if count["n"] > calls:
            raise OSError(code, os.strerror(code), "injected")
        return orig(*args, **kwargs)

    monkeypatch.setattr(owner, name, wrapper)
    return count


def _targets():
    from lubdyn import runner
    from lubdyn.io import plots, sim_checkpoint, summary, table, trajectory

    return {
        "samples": (table.SampleTable, "append", 2, "observables.csv"),
        "checkpoint": (sim_checkpoint, "save_checkpoint", 1, "checkpoint.npz"),
        "trajectory": (trajectory.TrajectoryWriter, "write", 2, "trajectory.gsd"),
        "plots": (plots, "plot_observables", 0, "observables.png"),
        "final state": (runner, "save_state", 0, "final_state.npz"),
        "summary": (summary, "atomic_write_json", 0, "summary.json"),
    }


CASES = [(what, code) for what in ("samples", "checkpoint", "trajectory", "plots",
                                   "final state", "summary")
         for code in (errno.ENOSPC,)] + [("checkpoint", errno.EROFS),
                                         ("samples", errno.EACCES), ("trajectory", errno.EIO)]


@pytest.mark.parametrize("what,code", CASES)
def test_write_failure_then_resume(reference, tmp_path, capsys, monkeypatch, what, code):
    scene, ref = reference
    out = tmp_path / "o"
    owner, name, calls, filename = _targets()[what]
    with monkeypatch.context() as m:
        fail_after(m, owner, name, calls, code)
        rc = main(["run", str(scene), "--out", str(out), "--no-progress"])
    cap = capsys.readouterr()
    assert rc == EXIT_OUTPUT == 4, cap.err
    text = one_paragraph(cap.err)
    assert "completed" not in cap.out
    words = {errno.ENOSPC: "disk is full", errno.EROFS: "read-only",
             errno.EACCES: "permission denied", errno.EIO: "input/output error"}[code]
    assert words in text and filename in text and "--resume" in text, text
    if what != "summary":
        s = json.loads((out / "summary.json").read_text())
        assert s["status"] == "incomplete" and filename in s["missing_outputs"], s
        assert filename not in s["outputs"]
    else:
        assert not (out / "summary.json").exists()
    # the cause is gone: --resume finishes the run, identical to the reference
    assert main(["run", str(scene), "--out", str(out), "--no-progress", "--resume"]) == 0
    same_as_reference(out, ref)


def test_python_api_raises_output_error(reference, tmp_path, monkeypatch):
    from lubdyn import runner
    from lubdyn.io import sim_checkpoint

    scene, _ = reference
    fail_after(monkeypatch, sim_checkpoint, "save_checkpoint", 1)
    with pytest.raises(OutputError) as info:
        runner.run_scene(scene, tmp_path / "o", progress=False)
    exc = info.value
    assert exc.errno == errno.ENOSPC and exc.what == "checkpoint"
    assert exc.summary["status"] == "incomplete" and exc.summary["resume_from_step"] == 20
    assert "checkpoint.npz" in exc.missing


def test_no_checkpoint_at_all_says_start_again(reference, tmp_path, capsys, monkeypatch):
    from lubdyn.io import sim_checkpoint

    scene, _ = reference
    fail_after(monkeypatch, sim_checkpoint, "save_checkpoint", 0)
    rc = main(["run", str(scene), "--out", str(tmp_path / "o"), "--no-progress"])
    text = one_paragraph(capsys.readouterr().err)
    assert rc == 4 and "--force" in text and "start again" in text


# ---------------------------------------------------------------------------- real disks


def _mount_tmpfs(path: Path, size: str, ro: bool = False) -> bool:
    if not shutil.which("mount") or os.geteuid() != 0:
        return False
    path.mkdir(parents=True, exist_ok=True)
    opts = f"size={size}" + (",ro" if ro else "")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(path)],
                       capture_output=True)
    return r.returncode == 0


def _umount(path: Path) -> None:
    subprocess.run(["umount", "-l", str(path)], capture_output=True)


def test_real_full_disk_then_resume(reference, tmp_path, capsys):
    """A tiny tmpfs fills up during the run (whichever output hits it); after the
    file system is enlarged, --resume finishes the run bit for bit."""
    scene, ref = reference
    disk = tmp_path / "disk"
    if not _mount_tmpfs(disk, "96k"):
        pytest.skip("cannot mount a tmpfs here (needs root); the fault-injection tests "
                    "cover the same paths")
    try:
        out = disk / "o"
        rc = main(["run", str(scene), "--out", str(out), "--no-progress"])
        cap = capsys.readouterr()
        assert rc == 4, cap.err
        text = one_paragraph(cap.err)
        assert "disk is full" in text and "--resume" in text
        assert "completed" not in cap.out
        subprocess.run(["mount", "-o", "remount,size=20m", str(disk)], check=True)
        rc = main(["run", str(scene), "--out", str(out), "--no-progress", "--resume"])
        assert rc == 0, capsys.readouterr().err
        same_as_reference(out, ref)
    finally:
        _umount(disk)


def test_read_only_file_system(reference, tmp_path, capsys):
    scene, _ = reference
    disk = tmp_path / "ro"
    if not _mount_tmpfs(disk, "1m", ro=True):
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        rc = main(["run", str(scene), "--out", str(disk / "o"), "--no-progress"])
        text = one_paragraph(capsys.readouterr().err)
        assert rc == 4 and "read-only" in text
    finally:
        _umount(disk)


# ---------------------------------------------------------------------------- paths


def test_out_is_a_file_or_below_a_file(reference, tmp_path, capsys):
    scene, _ = reference
    f = tmp_path / "afile"
    f.write_text("x")
    assert main(["run", str(scene), "--out", str(f), "--no-progress"]) == 4
    assert "is a file, not a folder" in one_paragraph(capsys.readouterr().err)
    assert main(["run", str(scene), "--out", str(f / "sub" / "o"), "--no-progress"]) == 4
    assert "lies below" in one_paragraph(capsys.readouterr().err)
    assert f.read_text() == "x"


def test_permission_denied_on_the_output_folder(reference, tmp_path, capsys, monkeypatch):
    scene, _ = reference
    locked = tmp_path / "locked"
    locked.mkdir()
    if os.geteuid() != 0:
        locked.chmod(0o500)
    else:  # root may write anywhere: pretend the folder is not writable
        real = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, **kw:
                            False if Path(p) == locked else real(p, mode, **kw))
    try:
        rc = main(["run", str(scene), "--out", str(locked), "--no-progress"])
        text = one_paragraph(capsys.readouterr().err)
        assert rc == 4 and "permission denied" in text
    finally:
        locked.chmod(0o700)


def test_permission_denied_reading_the_scene(tmp_path, capsys, monkeypatch):
    scene = write_scene(tmp_path / "s.toml", scene_dict())
    import lubdyn.scene.load as load

    def denied(self):
        raise PermissionError(errno.EACCES, "Permission denied", str(self))

    monkeypatch.setattr(load.Path, "read_bytes", denied)
    rc = main(["run", str(scene), "--out", str(tmp_path / "o"), "--no-progress"])
    text = one_paragraph(capsys.readouterr().err)
    assert rc == 2 and "ermission denied" in text and "s.toml" in text


# ---------------------------------------------------------------------------- scene files


def _scene_text():
    import tomli_w

    return tomli_w.dumps(scene_dict())


@pytest.mark.parametrize("kind,data,words", [
    ("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary"),
    ("utf16", None, "UTF-16"),
    ("utf16-nobom", None, "UTF-16"),
    ("latin1", "title = 'caf\xe9'\n".encode("latin-1"), "not UTF-8"),
    ("folder", None, "is a folder"),
])
def test_unreadable_scene_files(tmp_path, capsys, kind, data, words):
    path = tmp_path / "scene.toml"
    if kind == "utf16":
        data = _scene_text().encode("utf-16")
    elif kind == "utf16-nobom":
        data = _scene_text().encode("utf-16-le")
    if kind == "folder":
        path = tmp_path / "scenes"
        path.mkdir()
        (path / "a.toml").write_text(_scene_text())
    else:
        path.write_bytes(data)
    rc = main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"])
    text = one_paragraph(capsys.readouterr().err)
    assert rc == EXIT_SCENE and words in text, text
    if kind == "folder":
        assert "a.toml" in text and "does not exist" not in text
    assert not (tmp_path / "o").exists()


def test_utf8_byte_order_mark_is_accepted(tmp_path, capsys):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + _scene_text().replace("80", "20").encode())
    rc = main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress",
               "--steps", "10"])
    assert rc == 0, capsys.readouterr().err


# ---------------------------------------------------------------------------- pipes


LAUNCH = "import sys; from lubdyn.cli import main; sys.exit(main(sys.argv[1:]))"


@pytest.mark.parametrize("args", [["plugins"], ["run", None, "--steps", "10"]])
def test_broken_pipe(tmp_path, args):
    """``lubdyn ... | head -0``: standard output is closed before lubdyn writes."""
    if None in args:
        scene = write_scene(tmp_path / "s.toml", scene_dict())
        args = [a if a is not None else str(scene) for a in args] + \
            ["--out", str(tmp_path / "o"), "--no-progress"]
    r, w = os.pipe()
    os.close(r)  # the reader is gone before anything is written
    proc = subprocess.run([sys.executable, "-c", LAUNCH, *args], stdout=w,
                          stderr=subprocess.PIPE, text=True, timeout=300)
    os.close(w)
    assert proc.returncode == EXIT_BROKEN_PIPE == 141, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    assert "broken pipe" in proc.stderr
    if args[0] == "run":  # the run itself finished
        assert json.loads((tmp_path / "o" / "summary.json").read_text())["status"] == \
            "completed"

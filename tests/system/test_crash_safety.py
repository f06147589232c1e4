"""``lubdyn run`` killed at a random moment, then resumed: nothing lost, nothing doubled,
and the result identical bit for bit to an uninterrupted run."""

from __future__ import annotations

import json
import os
import random
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import gsd.hoomd
import numpy as np
import pandas as pd
import pytest

from lubdyn.io import load_checkpoint, load_state, read_table
from lubdyn.runner import run_scene
from lubdyn.testing import example_scene, write_scene

STEPS = 1500
SAMPLE = 10
TRAJ = 50
CHECK = 25

LAUNCH = "import sys; from lubdyn.cli import main; sys.exit(main(sys.argv[1:]))"


def crash_scene() -> dict:
    return example_scene("walls", size=[9, 9, 9], phi=0.3, seed=11, rotation=None,
                         steps=STEPS, sample_every=SAMPLE, observables=None, title="crash",
                         output={"checkpoint_every": CHECK, "trajectory_every": TRAJ,
                                 "plots": False})


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The scene file and an uninterrupted run of it."""
    d = tmp_path_factory.mktemp("crash")
    scene = d / "crash.toml"
    write_scene(scene, crash_scene())
    ref = d / "ref"
    summary = run_scene(scene, ref, progress=False)
    assert summary["status"] == "completed"
    return scene, ref


def launch(*args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", LAUNCH, *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(cond, proc, timeout=60.0) -> bool:
    """Poll ``cond()`` until true; False if the process ended first."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        if proc.poll() is not None:
            return cond()
        time.sleep(0.005)
    raise AssertionError("timed out waiting for the run")


def checkpoint_step(out: Path) -> int | None:
    try:
        return int(load_checkpoint(out / "checkpoint.npz")[1]["step"])
    except Exception:
        return None


def check_consistent(out: Path, ref: Path, what: str) -> None:
    """Whatever a crash left behind is readable and agrees with the reference so far."""
    step = checkpoint_step(out)
    assert step is not None and step % CHECK == 0, f"{what}: unreadable checkpoint"
    full = read_table(ref / "observables.csv")
    df = read_table(out / "observables.csv")
    steps = df["step"].to_numpy()
    assert np.all(np.diff(steps) > 0), f"{what}: steps not strictly increasing"
    assert list(steps) == list(range(SAMPLE, SAMPLE * (len(steps) + 1), SAMPLE)), \
        f"{what}: missing samples"
    pd.testing.assert_frame_equal(df, full.iloc[: len(df)].reset_index(drop=True),
                                  check_exact=True, obj=f"{what}: samples")
    with gsd.hoomd.open(str(out / "trajectory.gsd"), "r") as traj:
        frames = [int(f.configuration.step) for f in traj]
    assert frames == list(range(0, TRAJ * len(frames), TRAJ)), f"{what}: frames {frames}"
    for name in ("summary.json",):
        if (out / name).exists():
            json.loads((out / name).read_text())
    if (out / "final_state.npz").exists():
        load_state(out / "final_state.npz")


def check_complete(out: Path, ref: Path) -> None:
    """A finished run: every output readable and identical to the uninterrupted run."""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["steps"] == STEPS
    assert (out / "observables.csv").read_bytes() == (ref / "observables.csv").read_bytes()
    df = read_table(out / "observables.csv")
    assert list(df["step"]) == list(range(SAMPLE, STEPS + 1, SAMPLE))
    pd.testing.assert_frame_equal(pd.read_parquet(out / "observables.parquet"), df,
                                  check_dtype=False)
    ref_summary = json.loads((ref / "summary.json").read_text())
    assert summary["steady"] == ref_summary["steady"]
    a, _, _ = load_state(out / "final_state.npz")
    b, _, _ = load_state(ref / "final_state.npz")
    assert a.step == b.step == STEPS and a.time == b.time
    for attr in ("positions", "velocities", "omegas"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr)), attr
    assert checkpoint_step(out) == STEPS
    with gsd.hoomd.open(str(out / "trajectory.gsd"), "r") as t1, \
            gsd.hoomd.open(str(ref / "trajectory.gsd"), "r") as t2:
        assert [int(f.configuration.step) for f in t1] == \
            [int(f.configuration.step) for f in t2] == list(range(0, STEPS + 1, TRAJ))
        assert np.array_equal(t1[-1].particles.position, t2[-1].particles.position)


def test_sigkill_at_random_moments_then_resume(reference, tmp_path):
    scene, ref = reference
    out = tmp_path / "run"
    seed = int.from_bytes(os.urandom(4), "little")
    rng = random.Random(seed)
    killed = []
    for attempt in range(3):
        args = ["run", scene, "--out", out, "--no-progress"] + (["--resume"] if attempt else [])
        before = checkpoint_step(out) if attempt else None
        proc = launch(*args)
        # after the first checkpoint of this process exists, at a random moment
        wait_for(lambda before=before: checkpoint_step(out) not in (None, before), proc)
        time.sleep(rng.uniform(0.0, 0.6))
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            killed.append(checkpoint_step(out))
        proc.communicate(timeout=60)
        check_consistent(out, ref, f"after kill {attempt + 1} (seed {seed})")
    proc = launch("run", scene, "--out", out, "--resume", "--no-progress")
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert killed, f"no process was killed (seed {seed})"
    check_complete(out, ref)


def test_sigint_checkpoints_and_prints_the_resume_command(reference, tmp_path):
    scene, ref = reference
    out = tmp_path / "run"
    proc = launch("run", scene, "--out", out, "--no-progress")
    assert wait_for(lambda: checkpoint_step(out) is not None, proc)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["steps"] < STEPS
    # the final checkpoint is at the step where the run stopped
    assert checkpoint_step(out) == summary["steps"]
    state, _, _ = load_state(out / "final_state.npz")
    assert state.step == summary["steps"]
    df = read_table(out / "observables.csv")
    assert df["step"].iloc[-1] == summary["steps"] - summary["steps"] % SAMPLE
    # the message gives the command that continues the run
    m = re.search(r"^\s*(lubdyn run .* --resume)\s*$", stderr, re.M)
    assert m, stderr
    command = shlex.split(m.group(1))
    assert command[2] == str(scene) and command[command.index("--out") + 1] == str(out)
    proc = launch(*command[1:], "--no-progress")
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    check_complete(out, ref)

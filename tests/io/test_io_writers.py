"""The public writers of lubdyn.io, attached to a plain Simulation.run, and the runner
writing its outputs with exactly these writers."""

import json
import os

import numpy as np
import pandas as pd
import pytest

from lubdyn.errors import OutputError
from lubdyn.io import (
    CheckpointWriter,
    FrameWriter,
    SummaryWriter,
    TableWriter,
    load_checkpoint,
    read_frames,
    read_table,
    restore_simulation,
    state_from_arrays,
)
from lubdyn.runner import run_scene
from lubdyn.scene import build_simulation
from lubdyn.testing import example_scene

STEPS = 12


def _scene(**kw):
    return example_scene("walls", size=10.0, steps=STEPS, sample_every=2,
                         output={"sample_every": 2, "trajectory_every": 4,
                                 "checkpoint_every": 6, "plots": False}, **kw)


def _plain_run(out, steps=STEPS):
    sim = build_simulation(_scene())
    with TableWriter(out / "observables.csv", sim, every=6,
                     parquet=out / "observables.parquet") as table, \
            FrameWriter(out / "trajectory.gsd", sim, every=4) as frames, \
            SummaryWriter(out / "summary.json", sim):
        ck = CheckpointWriter(out / "checkpoint.npz", every=6, table=table)
        sim.run(steps=steps, callbacks=[frames, ck, table])
    return sim


def test_writers_attached_to_a_plain_run_write_readable_files(tmp_path):
    sim = _plain_run(tmp_path)
    # samples: every row, exactly (17 significant digits), in CSV and Parquet
    df = read_table(tmp_path / "observables.csv")
    pd.testing.assert_frame_equal(df, sim.samples, check_dtype=False)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "observables.parquet"), df)
    assert df["step"].tolist() == list(range(2, STEPS + 1, 2))
    # trajectory: the initial frame and one every 4 steps, the last one the final state
    frames = read_frames(tmp_path / "trajectory.gsd")
    assert [f[0] for f in frames] == [0, 4, 8, 12]
    assert frames[-1][1].shape == sim.state.positions.shape
    # checkpoint at the last multiple of 6, with the table flushed up to it
    arrays, meta = load_checkpoint(tmp_path / "checkpoint.npz")
    assert meta["step"] == 12 and meta["samples_flushed"] == len(df)
    np.testing.assert_array_equal(arrays["state_positions"], sim.state.positions)
    # summary
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "completed" and s["steps"] == STEPS and s["N"] == sim.state.n
    assert {"observables.csv", "trajectory.gsd", "checkpoint.npz", "summary.json"} <= \
        set(s["outputs"])


def test_a_checkpoint_continues_bit_for_bit(tmp_path):
    full = build_simulation(_scene())
    full.run(steps=STEPS)
    part = build_simulation(_scene())
    part.run(steps=6, callbacks=[CheckpointWriter(tmp_path / "ck.npz", every=6)])
    arrays, meta = load_checkpoint(tmp_path / "ck.npz")
    again = build_simulation(_scene(), state=state_from_arrays(arrays))
    restore_simulation(again, arrays, meta)
    again.run(until_step=STEPS)
    np.testing.assert_array_equal(again.state.positions, full.state.positions)
    np.testing.assert_array_equal(again.state.velocities, full.state.velocities)
    pd.testing.assert_frame_equal(again.samples, full.samples)


def test_summary_status_follows_the_with_block(tmp_path):
    sim = build_simulation(_scene())
    with pytest.raises(KeyboardInterrupt):
        with SummaryWriter(tmp_path / "summary.json", sim):
            sim.run(steps=2)
            raise KeyboardInterrupt
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "interrupted"


def test_write_errors_name_the_output(tmp_path):
    sim = build_simulation(_scene())
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro").chmod(0o500)
    try:
        if os.access(tmp_path / "ro", os.W_OK):  # root ignores the mode
            pytest.skip("permissions are not enforced for this user")
        with pytest.raises(OutputError) as info:
            FrameWriter(tmp_path / "ro" / "t.gsd", sim, every=1)
        assert "trajectory" in str(info.value)
    finally:
        (tmp_path / "ro").chmod(0o700)


def test_the_runner_writes_the_same_files_with_the_same_writers(tmp_path, monkeypatch):
    calls = {}

    def count(cls, name):
        orig = getattr(cls, name)

        def wrapper(self, *a, **k):
            calls[cls.__name__] = calls.get(cls.__name__, 0) + 1
            return orig(self, *a, **k)

        monkeypatch.setattr(cls, name, wrapper)

    for cls, name in ((TableWriter, "flush"), (FrameWriter, "__call__"),
                      (CheckpointWriter, "write"), (SummaryWriter, "write")):
        count(cls, name)
    s = run_scene(_scene(), tmp_path / "run", progress=False)
    assert s["status"] == "completed"
    assert set(calls) == {"TableWriter", "FrameWriter", "CheckpointWriter", "SummaryWriter"}
    # the runner keeps no private copies of the writers
    from lubdyn import run_support

    assert not hasattr(run_support, "_Trajectory") and not hasattr(run_support, "_Checkpoint")
    # and a plain run with the public writers gives the same samples and frames
    (tmp_path / "plain").mkdir()
    _plain_run(tmp_path / "plain")
    assert (tmp_path / "run" / "observables.csv").read_bytes() == \
        (tmp_path / "plain" / "observables.csv").read_bytes()
    a = read_frames(tmp_path / "run" / "trajectory.gsd")
    b = read_frames(tmp_path / "plain" / "trajectory.gsd")
    assert [f[0] for f in a] == [f[0] for f in b]
    for fa, fb in zip(a, b, strict=True):
        np.testing.assert_array_equal(fa[1], fb[1])

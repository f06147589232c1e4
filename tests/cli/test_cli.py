"""The runner and the ``lubdyn`` command line: outputs, errors, resume, instability."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from lubdyn.cli import commands, main, register_command
from lubdyn.io import load_state, read_table
from lubdyn.runner import run_scene
from lubdyn.testing import example_scene, write_scene

PNG = b"\x89PNG\r\n\x1a\n"


def tiny_scene(**changes) -> dict:
    """72 spheres at phi 0.3 between walls 10 a apart, 200 steps, every output
    (changes: a dict updates that section, anything else replaces it)."""
    d = example_scene("walls", size=[10, 10, 10], phi=0.3, seed=3, rotation=None,
                      steps=200, observables=None, title="tiny",
                      output={"trajectory_every": 25, "checkpoint_every": 50})
    for sec, kv in changes.items():
        if isinstance(kv, dict) and isinstance(d.get(sec), dict):
            d[sec].update(kv)
        else:
            d[sec] = kv
    return d


def test_run_writes_every_output(tmp_path, capsys):
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    out = tmp_path / "out"
    rc = main(["run", str(scene), "--out", str(out), "--steps", "50", "--no-progress"])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    # 50 steps are a transient: said so, with no mean printed
    assert "no steady state reached: run longer" in captured.out and str(out) in captured.out
    for name in ("observables.csv", "summary.json", "trajectory.gsd", "checkpoint.npz",
                 "final_state.npz", "observables.png", "velocity_profile.png"):
        assert (out / name).is_file(), name
    df = read_table(out / "observables.csv")
    for col in ("step", "time", "strain", "eta_r", "N1", "N2", "shear_rate_eff", "n_pass",
                "min_gap", "sigma_xz", "eta_r_wall"):
        assert col in df.columns, col
    assert list(df["step"]) == [10, 20, 30, 40, 50]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["steps"] == 50 and summary["N"] == 72
    for key in ("scene", "lubdyn_version", "numba_version", "steady", "wall_time_s",
                "ms_per_step", "steps", "N", "status"):
        assert key in summary, key
    for col in ("eta_r", "N1", "N2", "eta_r_wall", "shear_rate_eff", "n_pass"):
        assert col in summary["steady"] and col + "_err" in summary["steady"]
    assert summary["steady"]["detected"] is False and summary["steady"]["eta_r"] is None
    assert summary["scene"]["integrator"]["dt"] == 1e-3
    import gsd.hoomd

    with gsd.hoomd.open(str(out / "trajectory.gsd"), "r") as traj:
        assert [int(f.configuration.step) for f in traj] == [0, 25, 50]
        assert traj[0].particles.N == 72
    for png in ("observables.png", "velocity_profile.png"):
        assert (out / png).read_bytes()[:8] == PNG
    state, _, _ = load_state(out / "final_state.npz")
    assert state.step == 50 and state.n == 72
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        pass
    else:
        pd.testing.assert_frame_equal(pd.read_parquet(out / "observables.parquet"), df,
                                      check_dtype=False)


def test_bad_scene_exit_2_without_traceback(tmp_path, capsys):
    scene = write_scene(tmp_path / "bad.toml", tiny_scene(integrator={"dt": "3 m"}))
    rc = main(["run", str(scene), "--out", str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("lubdyn: error:") and "integrator.dt" in err
    assert "Traceback" not in err
    assert not (tmp_path / "o" / "summary.json").exists()
    rc = main(["run", str(tmp_path / "missing.toml"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "does not exist" in err and "Traceback" not in err
    (tmp_path / "broken.toml").write_text("[box\nsize = 3")
    assert main(["run", str(tmp_path / "broken.toml")]) == 2
    assert "TOML" in capsys.readouterr().err


def test_help_and_plugins(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "lubdyn run examples/quickstart.toml" in out and "plugins" in out
    assert main(["run", "--help"]) == 0
    assert "--resume" in capsys.readouterr().out
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.split()[:1] == ["lubrication"])
    assert "BallMelroseLubrication" in line and line.rstrip().endswith("built-in")
    assert "semi_implicit" in out and "cell_list" in out and "stress" in out
    assert main([]) == 2
    assert main(["frobnicate"]) == 2


def test_register_command(capsys):
    seen = {}

    def add(p):
        p.add_argument("--x", type=int, default=1)

    def handler(args):
        seen["x"] = args.x
        return 0

    register_command("_test_cmd", "a test command", add, handler)
    try:
        assert main(["_test_cmd", "--x", "7"]) == 0
        assert seen == {"x": 7}
    finally:
        from lubdyn import cli

        cli._COMMANDS.pop("_test_cmd")
    assert "_test_cmd" not in commands()


def test_resume_is_bit_identical(tmp_path):
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    full, part = tmp_path / "full", tmp_path / "part"
    s_full = run_scene(scene, full, progress=False)
    assert s_full["status"] == "completed" and s_full["steps"] == 200
    s_part = run_scene(scene, part, progress=False, until_step=100)
    assert s_part["status"] == "interrupted" and s_part["steps"] == 100
    # what a crash might leave behind after the checkpoint: extra rows, extra frames
    s_res = run_scene(scene, part, progress=False, resume=True)
    assert s_res["status"] == "completed" and s_res["steps"] == 200
    a, _, _ = load_state(full / "final_state.npz")
    b, _, _ = load_state(part / "final_state.npz")
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.velocities, b.velocities)
    assert np.array_equal(a.omegas, b.omegas)
    assert a.time == b.time and a.step == b.step
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()
    import gsd.hoomd

    with gsd.hoomd.open(str(full / "trajectory.gsd")) as f1, \
            gsd.hoomd.open(str(part / "trajectory.gsd")) as f2:
        assert [int(f.configuration.step) for f in f2] == \
            [int(f.configuration.step) for f in f1]
        assert np.array_equal(f1[-1].particles.position, f2[-1].particles.position)
    assert s_res["steady"]["eta_r"] == s_full["steady"]["eta_r"]


def test_resume_after_crash_truncates_outputs(tmp_path):
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    run_scene(scene, part, progress=False, until_step=100)
    # simulate a crash between checkpoints: rows past the checkpoint in the table
    # and a half-written last line
    with open(part / "observables.csv", "a") as fh:
        fh.write("110,0.11,0.0055" + ",1.0" * 27 + "\n120,0.1")
    run_scene(scene, part, progress=False, resume=True)
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()


def test_resume_without_checkpoint(tmp_path, capsys):
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    rc = main(["run", str(scene), "--out", str(tmp_path / "none"), "--resume",
               "--no-progress"])
    assert rc == 2 and "checkpoint" in capsys.readouterr().err


def test_unstable_run_exit_3(tmp_path, capsys):
    scene = write_scene(tmp_path / "boom.toml",
                        tiny_scene(integrator={"type": "euler", "dt": 0.5},
                                   output={"sample_every": 1}))
    out = tmp_path / "boom"
    rc = main(["run", str(scene), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 3
    assert err.startswith("lubdyn: error:") and "unstable" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unstable" and "overlap" in summary["error"]
    state, _, meta = load_state(out / "last_good_state.npz")
    assert state.n == 72 and state.step <= summary["steps"]
    df = read_table(out / "observables.csv")
    assert "eta_r" in df.columns


def test_ctrl_c_checkpoints_and_resumes(tmp_path, capsys):
    import os
    import signal

    from lubdyn.simulation import Callback

    class CtrlC(Callback):
        every = 120

        def __call__(self, sim):
            os.kill(os.getpid(), signal.SIGINT)  # as if the user pressed Ctrl-C here

    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    s = run_scene(scene, part, progress=False, callbacks=[CtrlC()])
    assert s["status"] == "interrupted" and s["steps"] == 120
    assert "--resume" in capsys.readouterr().err
    assert json.loads((part / "summary.json").read_text())["status"] == "interrupted"
    rc = main(["run", str(scene), "--out", str(part), "--resume", "--no-progress"])
    assert rc == 0
    a, _, _ = load_state(full / "final_state.npz")
    b, _, _ = load_state(part / "final_state.npz")
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.omegas, b.omegas)


def test_resume_is_bit_identical_with_an_adapting_skin(tmp_path):
    """Fast shear: the adaptive skin changes at rebuilds before and after the
    checkpoint; the resumed run still matches the uninterrupted one bit for bit."""
    d = tiny_scene(flow={"shear_rate": 2.0},
                   integrator={"type": "semi_implicit", "dt": 2e-3, "control": "fixed",
                               "iterations": 5, "relaxation": 1.4})
    scene = write_scene(tmp_path / "fast.toml", d)
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    run_scene(scene, part, progress=False, until_step=110)
    run_scene(scene, part, progress=False, resume=True)
    a, _, _ = load_state(full / "final_state.npz")
    b, _, _ = load_state(part / "final_state.npz")
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.velocities, b.velocities)
    ck = json.loads((part / "summary.json").read_text())
    assert ck["status"] == "completed"
    from lubdyn.scene import build_simulation, load_scene

    sim = build_simulation(load_scene(scene))
    sim.run(steps=200)
    assert sim.model.neighbours.n_builds >= 4  # the skin did adapt along the way

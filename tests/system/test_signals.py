"""SIGTERM and SIGHUP stop a run like Ctrl-C: at the end of the step, with a
checkpoint and the outputs, a resume command and exit code 128 + N; the resumed run
is identical bit for bit to an uninterrupted one. Sweeps: a stopped client or worker
leaves every finished run intact and the next session runs only what is missing."""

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

import numpy as np
import pytest
import tomli_w

from lubdyn.errors import EXIT_HANGUP, EXIT_TERMINATED, signal_exit_code
from lubdyn.io import load_state, read_table
from lubdyn.runner import run_scene
from lubdyn.signals import StopSignals
from lubdyn.simulation import Callback
from test_cli import tiny_scene, write_scene
from test_crash_safety import (
    CHECK,
    SAMPLE,
    STEPS,
    check_complete,
    checkpoint_step,
    launch,
    reference,  # noqa: F401  (the module fixture: scene file + uninterrupted run)
    wait_for,
)


class SendSignal(Callback):
    """Sends ``signum`` to this process at step ``at`` (``times`` times)."""

    reads_gaps = False

    def __init__(self, signum, at, times=1):
        self.every, self.signum, self.times = at, signum, times
        self.sent = False

    def __call__(self, sim):
        if not self.sent:
            self.sent = True
            for _ in range(self.times):
                os.kill(os.getpid(), self.signum)


def test_exit_codes_follow_the_shell_convention():
    assert signal_exit_code(signal.SIGTERM) == EXIT_TERMINATED == 143
    assert signal_exit_code(signal.SIGHUP) == EXIT_HANGUP == 129
    assert signal_exit_code(signal.SIGINT) == 130 == signal_exit_code(None)


def test_handlers_are_restored():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    with StopSignals() as sig:
        assert signal.getsignal(signal.SIGTERM) == sig._handler
        os.kill(os.getpid(), signal.SIGTERM)
        assert sig.requested and sig.name == "SIGTERM"
    assert {s: signal.getsignal(s) for s in before} == before


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_signal_stops_at_the_step_and_resume_is_bit_identical(tmp_path, capsys, signum):
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    s = run_scene(scene, part, progress=False, callbacks=[SendSignal(signum, 120)])
    name = signal.Signals(signum).name
    assert s["status"] == "interrupted" and s["steps"] == 120 and s["stop_signal"] == name
    err = capsys.readouterr().err
    assert f"stopped by {name} at step 120 of 200" in err and "--resume" in err
    assert checkpoint_step(part) == 120                 # a checkpoint at the stop
    assert load_state(part / "final_state.npz")[0].step == 120
    s2 = run_scene(scene, part, progress=False, resume=True)
    assert s2["status"] == "completed"
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()
    a, b = load_state(full / "final_state.npz")[0], load_state(part / "final_state.npz")[0]
    for attr in ("positions", "velocities", "omegas"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr)), attr
    # the handlers of the caller are back
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_second_signal_stops_at_once_keeping_the_last_checkpoint(tmp_path, capsys):
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene())
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    s = run_scene(scene, part, progress=False,
                  callbacks=[SendSignal(signal.SIGTERM, 120, times=2)])
    assert s["status"] == "interrupted" and s["stop_signal"] == "SIGTERM"
    assert checkpoint_step(part) == 100                 # the last regular one
    run_scene(scene, part, progress=False, resume=True)
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()


def test_wall_and_cpu_time_are_in_every_checkpoint(tmp_path):
    """A checkpoint written during the run carries the time spent so far (it used to
    carry only that of earlier sessions: a run killed and resumed lost it all)."""
    scene = write_scene(tmp_path / "tiny.toml", tiny_scene(output={"checkpoint_every": 50}))
    from lubdyn.io import load_checkpoint

    seen = []

    class Peek(Callback):
        every = 50
        reads_gaps = False

        def __call__(self, sim):  # after the checkpoint callback of this step
            meta = load_checkpoint(tmp_path / "o" / "checkpoint.npz")[1]
            seen.append((meta["step"], meta["steps_run"], meta["wall_time_s"],
                         meta["cpu_time_s"]))

    s = run_scene(scene, tmp_path / "o", progress=False, callbacks=[Peek()], until_step=150)
    assert [x[:2] for x in seen] == [(50, 50), (100, 100), (150, 150)]
    walls = [x[2] for x in seen]
    assert 0 < walls[0] < walls[1] < walls[2] <= s["wall_time_s"]
    assert all(x[3] > 0 for x in seen)
    s2 = run_scene(scene, tmp_path / "o", progress=False, resume=True)
    assert s2["wall_time_s"] > s["wall_time_s"] and s2["cpu_time_s"] > s["cpu_time_s"]


def test_sigterm_at_a_random_moment_then_resume(reference, tmp_path):  # noqa: F811
    """A subprocess run gets SIGTERM at a random moment: exit 143, a checkpoint at the
    step where it stopped, the resume command printed; the resumed run equals the
    uninterrupted one bit for bit (samples, trajectory, final state)."""
    scene, ref = reference
    out = tmp_path / "run"
    seed = int.from_bytes(os.urandom(4), "little")
    rng = random.Random(seed)
    proc = launch("run", scene, "--out", out, "--no-progress")
    assert wait_for(lambda: checkpoint_step(out) is not None, proc)
    time.sleep(rng.uniform(0.0, 1.0))
    if proc.poll() is not None:  # pragma: no cover - a very fast machine
        pytest.skip("the run finished before the signal")
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    if proc.returncode in (0, -signal.SIGTERM):  # pragma: no cover - a very fast machine
        # the run ended between poll() and the signal: it exited 0, or the signal
        # reached it after its handlers were restored (killed by SIGTERM on the way
        # out). Either way the run must be complete and equal to the reference.
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "completed" and summary["steps"] == STEPS, (seed, stderr)
        check_complete(out, ref)
        pytest.skip("the run finished while the signal was being sent")
    assert proc.returncode == 143, (seed, proc.returncode, stderr)
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stop_signal"] == "SIGTERM"
    stopped = summary["steps"]
    assert 0 < stopped < STEPS and checkpoint_step(out) == stopped, seed
    df = read_table(out / "observables.csv")
    assert list(df["step"]) == list(range(SAMPLE, stopped + 1, SAMPLE)), seed
    m = re.search(r"^\s*(lubdyn run .* --resume)\s*$", stderr, re.M)
    assert m, stderr
    command = shlex.split(m.group(1))
    proc = launch(*command[1:], "--no-progress")
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    check_complete(out, ref)
    print(f"SIGTERM at step {stopped} of {STEPS} (seed {seed}; checkpoints every {CHECK})")


# ---------------------------------------------------------------------------- sweeps


def _sweep_file(tmp_path: Path, steps: int, seeds, runs=None) -> Path:
    from test_sweep import sweep_dict, tiny_base

    base = tiny_base(steps, output={"sample_every": 10, "checkpoint_every": 100})
    path = tmp_path / "sweep.toml"
    kw = {"runs": runs} if runs else {"grid": {"particles.seed": list(seeds)}}
    path.write_text(tomli_w.dumps(sweep_dict(tmp_path / "sw", base=base, **kw)))
    return path


def test_sigterm_to_the_sweep_client_then_resume(tmp_path):
    """``lubdyn sweep`` gets SIGTERM while its second run is going: the finished run is
    untouched, the running one stops with a checkpoint, exit 143; ``--resume`` runs only
    what is missing and every run equals a direct run bit for bit."""
    from lubdyn.sweep import plan_sweep

    # a short first run and a second one long enough that the stop (seen within a
    # second) lands well before its end (18000 steps: the default warm start takes
    # about 3x fewer iterations per step than the cold start 6000 were sized for)
    path = _sweep_file(tmp_path, 1500, None, runs=[{"particles.seed": 1, "run.steps": 200},
                                                  {"particles.seed": 2, "run.steps": 18000}])
    ids = [v.id for v in plan_sweep(path)]
    runs = tmp_path / "sw" / "runs"
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from lubdyn.cli import main; "
                             "sys.exit(main(sys.argv[1:]))", "sweep", str(path), "--workers",
                             "1", "--no-progress"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)

    def second_running():
        return (runs / ids[0] / "summary.json").exists() and \
            checkpoint_step(runs / ids[1]) is not None

    assert wait_for(second_running, proc, timeout=300)
    first = (runs / ids[0] / "summary.json").stat().st_mtime_ns
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr and "--resume" in stderr
    s1 = json.loads((runs / ids[1] / "summary.json").read_text())
    assert s1["status"] == "interrupted" and checkpoint_step(runs / ids[1]) == s1["steps"]
    stopped = s1["steps"]
    assert 0 < stopped < 18000
    rc = subprocess.run([sys.executable, "-m", "lubdyn", "sweep", str(path), "--workers", "1",
                         "--no-progress", "--resume"], capture_output=True, text=True,
                        timeout=300)
    assert rc.returncode == 0, rc.stderr
    assert (runs / ids[0] / "summary.json").stat().st_mtime_ns == first   # not run again
    meta0 = json.loads((runs / ids[0] / "sweep_run.json").read_text())
    meta1 = json.loads((runs / ids[1] / "sweep_run.json").read_text())
    assert meta0["attempts"] == 1
    assert meta1["attempts"] == 2 and meta1["resumed_from"] == stopped
    for rid, v in zip(ids, plan_sweep(path), strict=True):
        ref = tmp_path / f"ref_{rid}"
        run_scene(v.scene, ref, progress=False)
        assert (runs / rid / "observables.csv").read_bytes() == \
            (ref / "observables.csv").read_bytes(), rid
    assert not (tmp_path / "sw" / "STOP").exists()


def test_sweep_resume_needs_a_sweep(tmp_path, capsys):
    from lubdyn.cli import main

    path = _sweep_file(tmp_path, 50, [1])
    assert main(["sweep", str(path), "--resume", "--no-progress"]) == 2
    assert "no plan.json" in capsys.readouterr().err


def test_stop_file_stops_a_running_run(tmp_path, monkeypatch):
    """The stop request the client writes on a signal: a run sees it, stops with a
    checkpoint and is recorded as interrupted; a task started after it does not run."""
    from lubdyn.sweep import engine
    from lubdyn.sweep.engine import execute_run, prepare_sweep

    monkeypatch.setattr(engine, "STOP_CHECK_SECONDS", 0.0)
    path = _sweep_file(tmp_path, 400, [1])
    _, out, _, tasks = prepare_sweep(path)
    task = tasks[0]

    class Stop(Callback):
        every = 130

        def __call__(self, sim):
            Path(task["stop_file"]).write_text("stop\n")

    from lubdyn import runner

    orig = runner.run_scene
    monkeypatch.setattr(runner, "run_scene",
                        lambda *a, **kw: orig(*a, callbacks=[Stop()], **kw))
    rec = execute_run(task)
    monkeypatch.setattr(runner, "run_scene", orig)
    assert rec["status"] == "interrupted" and "continues" in rec["error"]
    d = Path(task["dir"])
    step = json.loads((d / "summary.json").read_text())["steps"]
    assert 130 <= step < 400 and checkpoint_step(d) == step
    # a new session removes the request and continues from the checkpoint
    _, _, _, tasks = prepare_sweep(path)
    assert not (out / "STOP").exists()
    rec = execute_run(tasks[0])
    assert rec["status"] == "completed" and rec["resumed_from"] == step

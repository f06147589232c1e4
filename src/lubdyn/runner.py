"""Run a scene with files: samples, trajectory, checkpoints, summary, plots.

:func:`run_scene` writes into one output directory:

``observables.csv``
    One row per sample (the Simulation's sample columns), appended at every
    checkpoint and at the end; ``observables.parquet`` at the end.
``summary.json``
    The resolved scene, versions, the steady-state means with blocking error bars,
    timings and the status (``completed``, ``unstable``, ``interrupted`` or
    ``incomplete``: some outputs could not be written, ``missing_outputs`` says
    which).
``trajectory.gsd``
    A frame every ``[output] trajectory_every`` steps (if > 0).
``checkpoint.npz``
    Everything needed to continue bit for bit (state, integrator and observable
    state, sample buffer), every ``checkpoint_every`` steps and at the end.
``final_state.npz``
    The last state (``particles.positions = "final_state.npz"`` starts a new scene
    from it).
``last_good_state.npz``
    After an instability: the last healthy state.
``observables.png``, ``velocity_profile.png``, ``gap.png``
    Quick-look plots (``gap.png``: two-particle scenes, the surface gap against time).

The files are written by the public writers of :mod:`lubdyn.io` (a user of
:meth:`Simulation.run <lubdyn.simulation.Simulation.run>` can attach the same
ones); ``lubdyn.run_session`` decides which, where and when.

A run continued with ``resume=True`` reloads ``checkpoint.npz``, cuts the sample
table and the trajectory back to the checkpoint step and goes on to the same final
step; the result is identical, bit for bit, to an uninterrupted run.

Robustness (see docs/robustness.md): SIGINT, SIGTERM and SIGHUP stop the run at the
next step boundary with a checkpoint; a folder that holds a run is not overwritten
unless ``overwrite=True``; a file that cannot be written (disk full, read-only, ...)
stops the run with the last good checkpoint kept and raises
:class:`~lubdyn.errors.OutputError` naming the missing outputs.
"""

from __future__ import annotations

import sys
import time as _time
from pathlib import Path

from . import __version__
from .errors import InstabilityError, OutputError
from .io import (
    TrajectoryWriter,  # noqa: F401  (benchmarks patch its write here)
    atomic_write_text,
    save_state,
)
from .io.sim_checkpoint import CHECKPOINT_FORMAT
from .io.summary import SUMMARY_COLUMNS
from .run_session import OUTPUT_FILES, _guard, _Run
from .run_support import _last, _Progress, _Stop, _StopCheck  # noqa: F401 (_last: old layout)
from .rundir import make_out_dir, refuse_existing
from .scene import Scene, load_scene
from .signals import StopSignals

__all__ = ["run_scene", "SUMMARY_COLUMNS", "OUTPUT_FILES", "CHECKPOINT_FORMAT"]


def _resume_hint(run: _Run, scene: Scene, out: Path) -> str:
    where = scene.source if scene.source else "SCENE"
    if run.checkpoint_step is None and not run.path("checkpoint.npz").exists():
        return (f"No checkpoint could be written, so the run must start again: "
                f"lubdyn run {where} --out {out} --force")
    return f"continue it with  lubdyn run {where} --out {out} --resume"


def run_scene(scene, out_dir, steps: int | None = None, progress: bool = True,
              resume: bool = False, until_step: int | None = None,
              callbacks=(), overwrite: bool = False, should_stop=None) -> dict:
    """Run a scene and write its outputs (see the module docstring).

    Parameters
    ----------
    scene : Scene, path of a TOML file, or dict
    out_dir : output directory (created if needed)
    steps : total number of steps from step 0 (overrides ``[run]``)
    progress : show a progress bar on stderr (only on a terminal)
    resume : continue from ``out_dir/checkpoint.npz`` to the same final step
    until_step : stop early at this absolute step, as if interrupted there (the run
        can then be resumed)
    callbacks : further :class:`~lubdyn.simulation.Callback` objects, called after the
        built-in ones (trajectory, checkpoint, progress) at their interval
    overwrite : replace a run already in ``out_dir``; without it (and without
        ``resume``) a folder holding a run is refused with :class:`RunExistsError`
    should_stop : optional ``f() -> bool`` checked at every step boundary; True stops
        the run there as if interrupted (checkpoint written, resumable)

    Returns
    -------
    dict
        The summary (also written to ``summary.json``); ``summary["status"]`` is
        ``"completed"`` or ``"interrupted"`` (``summary["stop_signal"]`` names the
        signal, e.g. ``"SIGTERM"``, when one stopped it).

    Raises
    ------
    SceneError
        For an invalid scene, before anything is written.
    RunExistsError
        ``out_dir`` holds a run and neither ``resume`` nor ``overwrite`` was given.
    TooLargeError
        The scene would not fit in this machine's memory.
    InstabilityError
        After the last good state, the samples so far and a summary with status
        ``"unstable"`` were written.
    OutputError
        Some outputs could not be written (disk full, read-only file system, ...):
        the run stopped with its last good checkpoint kept, the summary (status
        ``"incomplete"``, if it could be written) lists ``missing_outputs``;
        ``exc.summary`` is the summary. Resume once the cause is fixed.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn.runner import run_scene
    >>> from lubdyn.testing import example_scene
    >>> scene = example_scene("periodic", size=10.0, steps=4, sample_every=2,
    ...                       output={"sample_every": 2, "plots": False})
    >>> summary = run_scene(scene, d / "run", progress=False)
    >>> summary["status"], summary["steps"], (d / "run" / "observables.csv").exists()
    ('completed', 4, True)
    """
    from .scene.estimate import check_resources

    scene = load_scene(scene)
    out = Path(out_dir)
    target = scene.target_steps(steps) if (steps is not None or not resume) else None
    check_resources(scene, target if target is not None else scene.target_steps())
    make_out_dir(out)
    if not resume and not overwrite:
        refuse_existing(out, scene.source)
    with StopSignals() as signals:
        return _run(scene, out, target, progress, resume, until_step, callbacks, signals,
                    should_stop)


def _run(scene, out, target, progress, resume, until_step, extra, signals, should_stop):
    run = _Run(scene, out, target, progress)
    if resume:
        run.restore()
    else:
        run.fresh()
    sim = run.sim
    target = run.target
    stop_at = target if until_step is None else min(int(until_step), target)
    if not resume:
        with _guard("scene copy", run.path("scene.toml")):
            atomic_write_text(run.path("scene.toml"), scene.to_toml())
    o = scene.resolved["output"]
    callbacks: list = []
    stopper = _StopCheck(signals, should_stop)
    status, error, consistent, failure = "completed", None, True, None
    try:
        frames = run.frames(resume)
        if frames is not None:
            callbacks.append(frames)
        if o["checkpoint_every"] > 0:
            callbacks.append(run.checkpoints)
        show = progress and sys.stderr.isatty()
        callbacks.append(_Progress(sim.state.step, stop_at, show, scene.name))
        callbacks.extend(extra)
        callbacks.append(stopper)
        if sim.state.step < stop_at and not signals.requested:
            run.live = (_time.perf_counter(), _time.process_time(), int(sim.state.step))
            try:
                sim.run(until_step=stop_at, callbacks=callbacks)
            except ArithmeticError as exc:  # a division by zero or overflow in a kernel
                raise InstabilityError(
                    f"arithmetic failure ({type(exc).__name__}: {exc})", sim.state.step + 1,
                    sim.state.time, remedy="Check the parameters for extreme values "
                    "(interaction strengths and ranges, dt).") from exc
            finally:
                run.live = None
        if sim.state.step < target:
            status = "interrupted"
    except InstabilityError as exc:
        status, error = "unstable", str(exc)
        good = sim.last_good if sim.last_good is not None else sim.state
        run.attempt("last_good_state.npz", save_state, run.path("last_good_state.npz"), good,
                    meta={"step": int(good.step), "error": str(exc),
                          "lubdyn_version": __version__})
        _close(callbacks, sim)
        run.attempt("observables.csv", run.flush_samples)
        run.finish_files()
        run.summary(status, error)
        raise
    except _Stop:
        status = "interrupted"
    except OutputError as exc:
        # a write failed during the run: keep the last good checkpoint (every file
        # agrees with it) and write nothing more but the summary
        status, failure = "incomplete", exc
        run.missing[Path(exc.path).name if exc.path else str(exc.what)] = str(exc)
    except KeyboardInterrupt:
        # a second signal may land inside a step: keep the last regular checkpoint
        status, consistent = "interrupted", False
    finally:
        if status != "unstable":
            _close(callbacks, sim)
    if status == "interrupted" and (signals.requested or not consistent):
        run.extra["stop_signal"] = signals.name or "SIGINT"
    if status == "incomplete":
        pass
    elif consistent:
        if run.checkpoint_step != sim.state.step:
            run.attempt("checkpoint.npz", run.checkpoint)
        else:
            run.attempt("observables.csv", run.flush_samples)
        run.attempt("final_state.npz", save_state, run.path("final_state.npz"), sim.state,
                    meta={"step": int(sim.state.step), "status": status,
                          "lubdyn_version": __version__})
        run.finish_files()
    else:
        run.attempt("observables.csv", run.flush_samples)
        run.finish_files()
    if run.missing:
        status = "incomplete"
        run.extra["stopped_at_step"] = int(sim.state.step)
        run.extra["resume_from_step"] = run.checkpoint_step
    if stopper.by_request:
        run.extra["stop_requested"] = True
    summary = run.summary(status, error if failure is None else str(failure))
    if run.missing:
        names = ", ".join(sorted(run.missing))
        first = str(failure) if failure is not None else next(iter(run.missing.values()))
        done = "finished" if sim.state.step >= target else \
            f"stopped at step {sim.state.step} of {target}"
        exc = OutputError(
            f"{first} The run {done}, but these outputs are missing or incomplete: {names}"
            f" (details in {run.path('summary.json')} if it could be written). Once the "
            f"cause is fixed, {_resume_hint(run, scene, out)}"
            + (f" (from the checkpoint at step {run.checkpoint_step})."
               if run.checkpoint_step is not None else "."),
            failure.path if failure is not None else None,
            failure.errno if failure is not None else None,
            failure.what if failure is not None else None)
        exc.summary = summary
        exc.missing = dict(run.missing)
        raise exc
    if status == "interrupted":
        why = f" by {run.extra['stop_signal']}" if "stop_signal" in run.extra else ""
        hint = _resume_hint(run, scene, out)
        if "--resume" in hint:
            hint = "continue it with\n    " + hint.split("  ")[1]
        print(f"lubdyn: run stopped{why} at step {sim.state.step} of {target}; {hint}",
              file=sys.stderr)
    return summary


def _close(callbacks, sim) -> None:
    for cb in callbacks:
        close = getattr(cb, "close", None)
        if close is not None:
            try:
                close(sim)
            except Exception:  # closing must not hide the real outcome
                pass

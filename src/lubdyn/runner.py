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

import math
import platform
import sys
import time as _time
import warnings
from pathlib import Path

import numpy as np

from . import __version__
from .errors import InstabilityError, LubdynError, OutputError
from .io import (
    SampleTable,
    atomic_write_json,
    atomic_write_text,
    export_parquet,
    load_checkpoint,
    save_checkpoint,
    save_state,
    save_state_arrays,
    state_from_arrays,
    truncate_trajectory,
)
from .io.checkpoint import CheckpointFallbackWarning
from .run_support import (
    _Checkpoint,
    _flatten,
    _last,  # noqa: F401  (used by callers of the old module layout)
    _neighbour_reference,
    _now,
    _numba_version,
    _Progress,
    _restore_neighbour_list,
    _scene_key,
    _Stop,
    _StopCheck,
    _Trajectory,
    _unflatten,
)
from . import stress_control
from .rundir import make_out_dir, refuse_existing
from .scene import Scene, build_simulation, load_scene
from .signals import StopSignals

__all__ = ["run_scene", "SUMMARY_COLUMNS", "OUTPUT_FILES"]

#: sample columns averaged over the steady state in summary.json
SUMMARY_COLUMNS = ("eta_r", "N1", "N2", "eta_r_in", "N1_in", "N2_in", "eta_r_wall",
                   "shear_rate_eff", "slip", "n_sweep", "sweeps_spent", "n_neigh", "min_gap",
                   # stress control (observable stress_control)
                   "shear_rate_in", "shear_stress_measured", "wall_velocity_bottom",
                   "wall_velocity_top")

OUTPUT_FILES = ("observables.csv", "observables.parquet", "summary.json", "trajectory.gsd",
                "checkpoint.npz", "checkpoint.npz.prev", "final_state.npz",
                "last_good_state.npz", "observables.png", "velocity_profile.png",
                "velocity_profile.csv", "gap.png", "scene.toml")

CHECKPOINT_FORMAT = 1


def _guard(what: str, path: Path):
    """Context manager: an OSError inside becomes an OutputError naming ``what``."""
    import contextlib

    @contextlib.contextmanager
    def cm():
        try:
            yield
        except OSError as exc:
            raise OutputError.from_os_error(exc, path, what) from None

    return cm()


# ---------------------------------------------------------------------------- the run


class _Run:
    """State of one invocation of :func:`run_scene`."""

    def __init__(self, scene: Scene, out: Path, target: int, progress: bool):
        self.scene = scene
        self.out = out
        self.target = target
        self.progress = progress
        self.sim = None
        self.table = None
        self.flushed = 0
        self.checkpoint_step = None
        self.wall_before = 0.0
        self.cpu_before = 0.0
        self.steps_before = 0
        self.started = _now()
        self.live = None        # (perf_counter, process_time, step) while sim.run runs
        self.extra: dict = {}   # further summary fields (stop signal, missing outputs)
        self.missing: dict = {}  # output file name -> why it is missing

    # -- times -------------------------------------------------------------------
    def times(self) -> tuple[float, float]:
        """(wall, cpu) seconds of stepping over every session of the run so far,
        including the session running now (sim.wall_time only grows when
        ``sim.run`` returns, so a checkpoint written during the run adds the time
        since it started)."""
        sim = self.sim
        wall, cpu = sim.wall_time, sim.cpu_time
        if self.live is not None:
            wall += _time.perf_counter() - self.live[0]
            cpu += _time.process_time() - self.live[1]
        return self.wall_before + wall, self.cpu_before + cpu

    def steps_run(self) -> int:
        n = self.sim.steps_run
        if self.live is not None:
            n += int(self.sim.state.step) - self.live[2]
        return self.steps_before + n

    # -- files -----------------------------------------------------------------
    def path(self, name: str) -> Path:
        return self.out / name

    def flush_samples(self) -> None:
        buf = self.sim.buffer
        if buf.n > self.flushed:
            with _guard("samples", self.path("observables.csv")):
                self.table.append(buf.frame(self.flushed))
            self.flushed = buf.n

    def checkpoint(self) -> None:
        sim = self.sim
        self.flush_samples()
        arrays = save_state_arrays(sim.state)
        values: dict = {}
        _flatten(sim.integrator.state_dict(), "integrator", arrays, values)
        _flatten(stress_control.checkpoint_state(sim), "stress_control", arrays, values)
        for k, ob in enumerate(sim.observables):
            _flatten(ob.state_dict(), f"observable{k}", arrays, values)
        buf = sim.buffer.state_dict()
        arrays["samples"] = np.ascontiguousarray(buf["data"])
        nb_ref = _neighbour_reference(sim)
        if nb_ref is not None:
            arrays["neighbours.ref_pos"] = nb_ref[0]
        dicts = values.pop("__dicts__", [])
        wall, cpu = self.times()
        meta = {
            "format": CHECKPOINT_FORMAT,
            "lubdyn_version": __version__,
            "step": int(sim.state.step),
            "target_step": int(self.target),
            "scene_key": _scene_key(self.scene.resolved),
            "scene_file": str(self.scene.source) if self.scene.source else None,
            "sample_columns": list(buf["columns"]),
            "samples_flushed": int(self.flushed),
            "wall_time_s": wall,
            "cpu_time_s": cpu,
            "steps_run": self.steps_run(),
            "sweeps_spent": int(sim.sweeps_spent),
            "values": values,
            "dicts": dicts,
            "observables": [type(ob).__name__ for ob in sim.observables],
        }
        if nb_ref is not None:
            meta["neighbours_ref_offset"] = nb_ref[1]
            nb = sim.model.neighbours
            if hasattr(nb, "state_dict"):
                meta["neighbours_state"] = nb.state_dict()
        with _guard("checkpoint", self.path("checkpoint.npz")):
            save_checkpoint(self.path("checkpoint.npz"), arrays, meta)
        self.checkpoint_step = int(sim.state.step)

    def _load_checkpoint(self, ck: Path):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", CheckpointFallbackWarning)
            arrays, meta = load_checkpoint(ck)
        for w in caught:
            if issubclass(w.category, CheckpointFallbackWarning):
                print(f"lubdyn: warning: {w.message} (step {meta.get('step')}); the steps "
                      "after it are computed again.", file=sys.stderr)
            else:  # pragma: no cover - pass other warnings on
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return arrays, meta

    def restore(self) -> None:
        """Load checkpoint.npz into a fresh simulation and cut the files back."""
        ck = self.path("checkpoint.npz")
        if not ck.exists() and not ck.with_name(ck.name + ".prev").exists():
            raise LubdynError(f"cannot resume: {ck} does not exist. Run without --resume "
                              "to start from the beginning (with --force if the folder "
                              "holds other outputs of a run).")
        arrays, meta = self._load_checkpoint(ck)
        if meta.get("scene_key") != _scene_key(self.scene.resolved):
            raise LubdynError(f"cannot resume from {ck}: it was written by a different scene "
                              "(the box, particles, interactions, integrator or observables "
                              "differ). Use a new --out directory or run without --resume.")
        state = state_from_arrays(arrays)
        sim = build_simulation(self.scene, state=state)
        if list(meta["sample_columns"]) != list(sim.buffer.columns):
            raise LubdynError(f"cannot resume from {ck}: its sample columns differ.")
        sim.setup()
        sim.integrator.load_state_dict(_unflatten("integrator", arrays, meta))
        stress_control.restore_state(sim, _unflatten("stress_control", arrays, meta))
        for k, ob in enumerate(sim.observables):
            ob.load_state_dict(_unflatten(f"observable{k}", arrays, meta))
        sim.buffer.load_state_dict({"data": arrays["samples"], "columns": sim.buffer.columns})
        _restore_neighbour_list(sim, arrays, meta)
        sim.sweeps_spent = int(meta.get("sweeps_spent", 0))
        self.wall_before = float(meta.get("wall_time_s", 0.0))
        self.cpu_before = float(meta.get("cpu_time_s", 0.0))
        self.steps_before = int(meta.get("steps_run", 0))
        if self.target is None:
            self.target = int(meta["target_step"])
        self.sim = sim
        step = state.step
        self.checkpoint_step = int(step)
        csv = self.path("observables.csv")
        with _guard("samples", csv):
            self.table = SampleTable(csv, sim.buffer.columns)
            kept = self.table.truncate_after(step)
            if kept != sim.buffer.n:  # the table lost or gained rows: rewrite it from memory
                atomic_write_text(csv, "")
                self.table = SampleTable(csv, sim.buffer.columns)
                self.flushed = 0
                self.flush_samples()
        self.flushed = sim.buffer.n
        traj = self.path("trajectory.gsd")
        if traj.exists():
            with _guard("trajectory", traj):
                truncate_trajectory(traj, step)

    def fresh(self) -> None:
        self.sim = build_simulation(self.scene)  # packing errors surface before any file
        self.sim.setup()
        for name in OUTPUT_FILES:
            p = self.path(name)
            if p.exists():
                with _guard("old outputs", p):
                    p.unlink()
        with _guard("samples", self.path("observables.csv")):
            self.table = SampleTable(self.path("observables.csv"), self.sim.buffer.columns)
        self.flushed = 0

    # -- summary -----------------------------------------------------------------
    def steady_state(self):
        """``(SteadyState, columns)`` of the samples so far. The window is decided from
        the data; ``steady_strain`` / ``steady_fraction`` only bound how early it may
        start."""
        from .analysis.steady import steady_state
        from .analysis.viscosity import with_rate_columns

        out = self.scene.resolved["output"]
        df = with_rate_columns(self.sim.samples, self.sim.shear_rate)
        cols = [c for c in (*SUMMARY_COLUMNS, "eta_r_wall_eff") if c in df.columns]
        return steady_state(df, cols, min_strain=out.get("steady_strain"),
                            fraction=out["steady_fraction"]), cols

    def summary(self, status: str, error: str | None = None) -> dict:
        from .analysis.viscosity import DEFINITIONS

        sim = self.sim
        found, cols = self.steady_state()
        steady, window = found.to_summary(cols)
        st = sim.state
        wall, cpu = self.times()
        s = {
            "status": status,
            "scene_name": self.scene.name,
            "scene_file": str(self.scene.source) if self.scene.source else None,
            "lubdyn_version": __version__,
            "numba_version": _numba_version(),
            "numpy_version": np.__version__,
            "python_version": platform.python_version(),
            "N": int(st.n),
            "steps": int(st.step),
            "target_steps": int(self.target),
            "time": float(st.time),
            "strain": float(sim.strain),
            "dt": float(sim.integrator.dt),
            "wall_time_s": wall,
            # CPU time of this process (one core's work, robust to other load)
            "cpu_time_s": cpu,
            "ms_per_step": sim.ms_per_step,
            "sweeps_per_step": (sim.sweeps_spent / st.step) if st.step else math.nan,
            # iterated semi-implicit step: Gauss-Seidel iterations per step (this process)
            "gs_iterations_per_step": (sim.integrator.iterations_done / sim.steps_run
                                       if sim.steps_run and
                                       hasattr(sim.integrator, "iterations_done")
                                       else None),
            "steady": steady,
            "steady_window": window,
            # which stress over which rate (README "Reading the outputs")
            "viscosities": {"shear_rate_in": float(sim.shear_rate),
                            **{c: DEFINITIONS[c] for c in cols if c in DEFINITIONS}},
            "started": self.started,
            "finished": _now(),
            "output_dir": str(self.out),
            "scene": self.scene.resolved,
        }
        s.update(stress_control.summary_fields(sim))
        if error:
            s["error"] = error
        s.update(self.extra)
        res = sim.results()
        prof = res.get("velocity_profile")
        if prof is not None:
            s["velocity_profile"] = {k: np.asarray(v).tolist() for k, v in prof.items()}
        return self.write_summary(s)

    def write_summary(self, s: dict) -> dict:
        """Write summary.json (the outputs listed are those present and complete). If it
        cannot be written, an older summary.json is removed so that no file claims a
        state the run is not in."""
        present = {p.name for p in self.out.iterdir()
                   if p.name in OUTPUT_FILES or p.name == "summary.json"}
        present.add("summary.json")
        s["outputs"] = sorted(present - set(self.missing))
        if self.missing:
            s["missing_outputs"] = dict(sorted(self.missing.items()))
        try:
            atomic_write_json(self.path("summary.json"), s)
        except OSError as exc:
            err = OutputError.from_os_error(exc, self.path("summary.json"), "summary")
            self.missing["summary.json"] = str(err)
            s["outputs"] = sorted(set(s["outputs"]) - {"summary.json"})
            s["missing_outputs"] = dict(sorted(self.missing.items()))
            try:
                self.path("summary.json").unlink()
            except OSError:
                pass
        return s

    def attempt(self, name: str, fn, *args, **kwargs) -> bool:
        """Write one output; on failure note it as missing (and why) and go on."""
        try:
            fn(*args, **kwargs)
            return True
        except OutputError as exc:
            self.missing[name] = str(exc)
        except OSError as exc:
            self.missing[name] = str(OutputError.from_os_error(exc, self.path(name), name))
        except Exception as exc:  # a plot or Parquet failure must not lose the run
            self.missing[name] = f"{type(exc).__name__}: {exc}"
        return False

    def finish_files(self) -> None:
        """Parquet copy, velocity profile table and plots; failures are noted in
        :attr:`missing`."""
        sim = self.sim
        self.attempt("observables.parquet", export_parquet, self.path("observables.csv"),
                     self.path("observables.parquet"))
        prof = sim.results().get("velocity_profile")
        if prof is not None:
            lines = ["z,vx,count\n"] + [f"{z:.17g},{v:.17g},{c:.17g}\n" for z, v, c in
                                        zip(prof["z"], prof["vx"], prof["count"], strict=True)]
            self.attempt("velocity_profile.csv", atomic_write_text,
                         self.path("velocity_profile.csv"), "".join(lines))
        if not self.scene.resolved["output"]["plots"]:
            return
        from .io.plots import plot_observables, plot_velocity_profile

        df = sim.samples
        if sim.state.n == 2:  # a pair: the gap against time, with the squeeze law
            from .io.plots_gap import plot_pair_gap

            self.attempt("gap.png", plot_pair_gap, df, self.path("gap.png"), self.scene,
                         title=self.scene.name)
        if sim.state.n != 2 or any(c in df.columns for c in ("eta_r", "N1", "N2")):
            self.attempt("observables.png", plot_observables, df,
                         self.path("observables.png"), title=self.scene.name,
                         steady=self.steady_state()[0])
        if prof is not None:
            lz = sim.state.box.lengths[2]
            wall = None
            if self.scene.boundary == "walls":
                wall = 0.5 * sim.shear_rate * lz
            self.attempt("velocity_profile.png", plot_velocity_profile, prof["z"], prof["vx"],
                         sim.shear_rate, lz, self.path("velocity_profile.png"),
                         wall_velocity=wall, title=self.scene.name)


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
        if o["trajectory_every"] > 0:
            callbacks.append(_Trajectory(run.path("trajectory.gsd"), o["trajectory_every"],
                                         sim, append=resume and
                                         run.path("trajectory.gsd").exists()))
        if o["checkpoint_every"] > 0:
            callbacks.append(_Checkpoint(run, o["checkpoint_every"]))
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

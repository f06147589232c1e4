"""One invocation of :func:`lubdyn.runner.run_scene`: its simulation, its writers and
the files of its output folder.

A run is made of sessions (a fresh start, then any number of resumes); the times and
step counts written into checkpoints and the summary add up over all of them. The
files are written by the public writers of :mod:`lubdyn.io`
(:class:`~lubdyn.io.TableWriter`, :class:`~lubdyn.io.FrameWriter`,
:class:`~lubdyn.io.CheckpointWriter`, :class:`~lubdyn.io.SummaryWriter`); this module
only decides which, where and when, and records what could not be written.
"""

from __future__ import annotations

import sys
import time as _time
import warnings
from pathlib import Path

from . import stress_control
from .errors import LubdynError, OutputError
from .io import (
    CheckpointWriter,
    FrameWriter,
    SummaryWriter,
    TableWriter,
    atomic_write_text,
    load_checkpoint,
    restore_simulation,
    state_from_arrays,
    truncate_trajectory,
)
from .io.checkpoint import CheckpointFallbackWarning
from .io.sim_checkpoint import SolverSettingsWarning
from .io.summary import SUMMARY_COLUMNS
from .run_support import _checkpoint_matches, _now, _scene_key, _solver_free_key
from .scene import Scene, build_simulation

#: every file a run may leave in its folder
OUTPUT_FILES = ("observables.csv", "observables.parquet", "summary.json", "trajectory.gsd",
                "checkpoint.npz", "checkpoint.npz.prev", "final_state.npz",
                "last_good_state.npz", "observables.png", "velocity_profile.png",
                "velocity_profile.csv", "gap.png", "scene.toml")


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


class _Run:
    """State of one invocation of :func:`run_scene`."""

    def __init__(self, scene: Scene, out: Path, target: int, progress: bool):
        self.scene = scene
        self.out = out
        self.target = target
        self.progress = progress
        self.sim = None
        self.table: TableWriter | None = None
        self.checkpoints: CheckpointWriter | None = None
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

    @property
    def checkpoint_step(self) -> int | None:
        """Step of the last checkpoint written or resumed from (None: none yet)."""
        return None if self.checkpoints is None else self.checkpoints.step

    def flush_samples(self) -> None:
        self.table.flush(self.sim)

    def _checkpoint_meta(self, sim) -> dict:
        wall, cpu = self.times()
        return {"target_step": int(self.target),
                "scene_key": _scene_key(self.scene.resolved),
                "solver_free_key": _solver_free_key(self.scene.resolved),
                "scene_file": str(self.scene.source) if self.scene.source else None,
                "wall_time_s": wall, "cpu_time_s": cpu, "steps_run": self.steps_run()}

    def _writers(self, resume_step: int | None) -> None:
        o = self.scene.resolved["output"]
        self.table = TableWriter(self.path("observables.csv"), self.sim,
                                 parquet=self.path("observables.parquet"),
                                 resume_step=resume_step)
        self.checkpoints = CheckpointWriter(self.path("checkpoint.npz"), o["checkpoint_every"],
                                            table=self.table, meta=self._checkpoint_meta)
        self.checkpoints.step = resume_step
        self.summary_writer = SummaryWriter(
            self.path("summary.json"), self.sim, SUMMARY_COLUMNS, fraction=o["steady_fraction"],
            min_strain=o.get("steady_strain"))
        self.summary_writer.started = self.started

    def checkpoint(self) -> None:
        self.checkpoints.write(self.sim)

    def frames(self, resume: bool) -> FrameWriter | None:
        """The trajectory writer of this session (None: no trajectory)."""
        every = self.scene.resolved["output"]["trajectory_every"]
        if every <= 0:
            return None
        traj = self.path("trajectory.gsd")
        return FrameWriter(traj, self.sim, every, append=resume and traj.exists())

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
        if not _checkpoint_matches(meta, self.scene.resolved):
            raise LubdynError(f"cannot resume from {ck}: it was written by a different scene "
                              "(the box, particles, interactions, integrator or observables "
                              "differ). Use a new --out directory or run without --resume; "
                              "a run started under other defaults continues from the scene "
                              f"copy it holds: lubdyn run {self.path('scene.toml')} --out "
                              f"{self.out} --resume")
        state = state_from_arrays(arrays)
        sim = build_simulation(self.scene, state=state)
        if list(meta["sample_columns"]) != list(sim.buffer.columns):
            raise LubdynError(f"cannot resume from {ck}: its sample columns differ.")
        _restore(ck, sim, arrays, meta)
        self.wall_before = float(meta.get("wall_time_s", 0.0))
        self.cpu_before = float(meta.get("cpu_time_s", 0.0))
        self.steps_before = int(meta.get("steps_run", 0))
        if self.target is None:
            self.target = int(meta["target_step"])
        self.sim = sim
        step = int(state.step)
        self._writers(resume_step=step)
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
        self._writers(resume_step=None)

    # -- summary -----------------------------------------------------------------
    def steady_state(self):
        """``(SteadyState, columns)`` of the samples so far. The window is decided from
        the data; ``steady_strain`` / ``steady_fraction`` only bound how early it may
        start."""
        return self.summary_writer.steady_window()

    def summary(self, status: str, error: str | None = None) -> dict:
        s = self.summary_writer.summary(status, error)
        wall, cpu = self.times()
        s.update({
            "scene_name": self.scene.name,
            "scene_file": str(self.scene.source) if self.scene.source else None,
            "target_steps": int(self.target),
            "wall_time_s": wall,
            "cpu_time_s": cpu,
            "output_dir": str(self.out),
            "scene": self.scene.resolved,
        })
        s.update(stress_control.summary_fields(self.sim))
        s.update(self.extra)
        return self.write_summary(s)

    def write_summary(self, s: dict) -> dict:
        """Write summary.json (the outputs listed are those present and complete). If it
        cannot be written, an older summary.json is removed so that no file claims a
        state the run is not in."""
        present = {p.name for p in self.out.iterdir() if p.name in OUTPUT_FILES}
        s = self.summary_writer.write(s, outputs=present, missing=self.missing)
        self.missing = self.summary_writer.missing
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
        """Parquet copy, velocity profile table and plots (:func:`finish_files`)."""
        finish_files(self)


def _restore(ck: Path, sim, arrays: dict, meta: dict) -> None:
    """:func:`restore_simulation`; the warning of a checkpoint without solver settings
    goes to stderr, a solver setting that differs names the checkpoint."""
    from .integrators.solver_settings import SolverMismatchError

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SolverSettingsWarning)
        try:
            restore_simulation(sim, arrays, meta)
        except SolverMismatchError as exc:
            raise SolverMismatchError(exc.name, exc.scene_value, exc.stored,
                                      where=str(ck)) from None
    for w in caught:
        if issubclass(w.category, SolverSettingsWarning):
            print(f"lubdyn: warning: {ck}: {w.message}", file=sys.stderr)
        else:  # pragma: no cover - pass other warnings on
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def finish_files(run: _Run) -> None:
    """The files written once the stepping is over: the Parquet copy of the table, the
    velocity profile table (z [length], vx [length/time], count) and the quick-look
    plots; failures are noted in ``run.missing``."""
    sim = run.sim
    run.attempt("observables.parquet", run.table.write_parquet)
    prof = sim.results().get("velocity_profile")
    if prof is not None:
        lines = ["z,vx,count\n"] + [f"{z:.17g},{v:.17g},{c:.17g}\n" for z, v, c in
                                    zip(prof["z"], prof["vx"], prof["count"], strict=True)]
        run.attempt("velocity_profile.csv", atomic_write_text,
                    run.path("velocity_profile.csv"), "".join(lines))
    if not run.scene.resolved["output"]["plots"]:
        return
    from .io.plots import plot_observables, plot_velocity_profile

    df = sim.samples
    if sim.state.n == 2:  # a pair: the gap against time, with the squeeze law
        from .io.plots_gap import plot_pair_gap

        run.attempt("gap.png", plot_pair_gap, df, run.path("gap.png"), run.scene,
                    title=run.scene.name)
    if sim.state.n != 2 or any(c in df.columns for c in ("eta_r", "N1", "N2")):
        run.attempt("observables.png", plot_observables, df,
                    run.path("observables.png"), title=run.scene.name,
                    steady=run.steady_state()[0])
    if prof is not None:
        lz = sim.state.box.lengths[2]
        wall = None
        if run.scene.boundary == "walls":
            wall = 0.5 * sim.shear_rate * lz
        run.attempt("velocity_profile.png", plot_velocity_profile, prof["z"], prof["vx"],
                    sim.shear_rate, lz, run.path("velocity_profile.png"),
                    wall_velocity=wall, title=run.scene.name)

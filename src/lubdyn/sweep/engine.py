"""One run of a sweep (the batch task) and the preparation of a sweep's folders.

Layout of a sweep's output folder::

    out/
      plan.json               the variations: id, overrides, folder
      results.csv             one row per run (rewritten atomically after every run)
      results.parquet         the same table
      runs/<id>/              one run: scene.toml (resolved), sweep_run.json (state of
                              the run in the sweep) and everything lubdyn run writes

Every task is :func:`execute_run`: it continues the run from its checkpoint when
one exists, so a task retried after its worker died, or a sweep started again after
the client stopped, loses at most the steps since the last checkpoint. Runs whose
``summary.json`` says ``completed`` (or ``unstable``: the outcome is deterministic)
for the requested number of steps are not run again.

Stopping: SIGINT, SIGTERM or SIGHUP to the client (``lubdyn sweep``) writes the file
``out/STOP``; every running run sees it within a second, stops at the end of its
step with a checkpoint and is recorded as ``interrupted``, runs not yet started do
not start, and the client exits once they have (a second signal stops it at once).
Creating ``out/STOP`` by hand does the same. A worker stopped by a signal loses the
steps since its run's last checkpoint; dask runs the task again elsewhere and it
continues from there. The next ``lubdyn sweep`` (or ``--resume``) removes the stop
file and runs only what is missing.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import socket
import time
import traceback
from pathlib import Path

from ..batch.keys import scene_key
from ..errors import InstabilityError
from ..io import atomic_write_json, atomic_write_text
from ..io.checkpoint import CheckpointError, load_checkpoint
from ..run_support import _same_run, _solver_free_key
from ..runner import SUMMARY_COLUMNS
from .spec import SweepError, SweepSpec, Variation, load_sweep, plan_sweep

__all__ = ["execute_run", "prepare_sweep", "RESULT_COLUMNS"]

RUN_FILE = "sweep_run.json"
#: a file in the sweep's output folder asking every run to stop (see the module doc)
STOP_FILE = "STOP"
#: steady-state values copied from each run's summary.json (with their "_err"): the
#: columns the runner averages (eta_r, N1, N2, eta_r_wall, shear_rate_eff, n_pass, ...)
STEADY_COLUMNS = tuple(SUMMARY_COLUMNS)
#: further per-run columns of the results table
RUN_COLUMNS = ("N", "steps", "target_steps", "strain", "wall_time", "ms_per_step",
               "passes_per_step", "attempts", "resumed_from", "run_dir")
RESULT_COLUMNS = ("run_id", "status", "error",
                  *[c for s in STEADY_COLUMNS for c in (s, s + "_err")], *RUN_COLUMNS)
FINISHED = ("completed", "unstable", "failed")


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _read_json(path: Path) -> dict | None:
    try:
        with open(path) as fh:
            data = json.load(fh)
        return data if isinstance(data, dict) else None
    except (OSError, ValueError):
        return None


def _done_summary(d: Path, target: int) -> dict | None:
    """The summary of a run folder whose run is finished for good at ``target`` steps
    (completed, or deterministically unstable), else None."""
    s = _read_json(d / "summary.json")
    if not s or s.get("target_steps") != target:
        return None
    if s.get("status") == "completed" and s.get("steps") == target:
        return s
    if s.get("status") == "unstable":
        return s
    return None


def _record(task: dict, status: str, error: str | None, summary: dict | None,
            meta: dict | None) -> dict:
    """One row of the results table (without the override columns)."""
    rec = {"run_id": task["id"], "status": status, "error": error}
    steady = (summary or {}).get("steady") or {}
    for col in STEADY_COLUMNS:
        for c in (col, col + "_err"):
            v = steady.get(c)
            rec[c] = float(v) if isinstance(v, (int, float)) else math.nan
    s = summary or {}
    rec["N"] = s.get("N")
    rec["steps"] = s.get("steps")
    rec["target_steps"] = task.get("steps")
    rec["strain"] = s.get("strain", math.nan)
    rec["wall_time"] = s.get("wall_time_s", math.nan)
    rec["ms_per_step"] = s.get("ms_per_step", math.nan)
    rec["passes_per_step"] = s.get("passes_per_step", s.get("sweeps_per_step", math.nan))
    rec["attempts"] = (meta or {}).get("attempts", 0)
    rec["resumed_from"] = (meta or {}).get("resumed_from", 0)
    rec["run_dir"] = task.get("rel_dir", task.get("dir"))
    return rec


# ---------------------------------------------------------------------------- the task


def _checkpoint_step(d: Path) -> int | None:
    """Step of the usable checkpoint in ``d`` (or its backup), or None."""
    if not ((d / "checkpoint.npz").exists() or (d / "checkpoint.npz.prev").exists()):
        return None
    try:
        _, meta = load_checkpoint(d / "checkpoint.npz")
        return int(meta["step"])
    except (CheckpointError, OSError, KeyError, ValueError, TypeError):
        return None


def execute_run(task: dict) -> dict:
    """Run (or continue) one variation of a sweep; the batch task.

    ``task`` holds ``id``, ``dir`` (the run folder), ``scene`` (the raw scene dict),
    ``base_dir`` and ``steps`` (the total number of steps); ``force`` (optional)
    runs it again from step 0 even when it finished. Returns the run's row of the
    results table. Errors of the run are recorded in the row (status ``failed``
    or ``unstable``), not raised.

    Examples
    --------
    >>> from lubdyn.sweep import execute_run, prepare_sweep       # doctest: +SKIP
    >>> _, out, _, tasks = prepare_sweep("examples/sweep_phi.toml") # doctest: +SKIP
    >>> execute_run(tasks[0])["status"]                            # doctest: +SKIP
    'completed'
    """
    from ..runner import run_scene
    from ..scene import load_scene

    d = Path(task["dir"])
    d.mkdir(parents=True, exist_ok=True)
    target = int(task["steps"])
    meta = _read_json(d / RUN_FILE) or {}
    force = bool(task.get("force"))
    done = None if force else _done_summary(d, target)
    if done is not None:  # finished by an earlier attempt whose result got lost
        return _record(task, done["status"], done.get("error"), done, meta)
    should_stop = _stop_check(task.get("stop_file"))
    if should_stop is not None and should_stop():
        return _record(task, "interrupted", "not started: the sweep was stopped", None, meta)

    start = None if force else _checkpoint_step(d)
    if start is not None and start > target:  # asked for fewer steps than already run
        start = None
    meta.update({"id": task["id"], "overrides": task.get("overrides", {}),
                 "scene_key": task.get("scene_key"),
                 "solver_free_key": task.get("solver_free_key"), "status": "running",
                 "attempts": int(meta.get("attempts", 0)) + 1,
                 "resumed_from": int(start or 0), "host": socket.gethostname(),
                 "pid": os.getpid(), "started": _now(), "error": None})
    atomic_write_json(d / RUN_FILE, meta)
    status, error, summary = "failed", None, None
    try:
        scene = load_scene(task["scene"], base_dir=task["base_dir"])
        # the folder belongs to the sweep: continue its checkpoint, or start afresh
        try:
            summary = run_scene(scene, d, steps=target, progress=False,
                                resume=start is not None, overwrite=start is None,
                                should_stop=should_stop)
        except CheckpointError:
            # both checkpoint copies unreadable: start the run again from step 0
            meta["resumed_from"] = 0
            summary = run_scene(scene, d, steps=target, progress=False, overwrite=True,
                                should_stop=should_stop)
        status = summary["status"]
        if status == "interrupted" and (summary.get("stop_requested")
                                        or summary.get("stop_signal")):
            error = (f"stopped at step {summary['steps']} of {summary['target_steps']} "
                     "(the sweep was stopped); it continues from there next time")
        elif status != "completed":
            error = f"the run stopped at step {summary['steps']} of {summary['target_steps']}"
            status = "failed"
    except InstabilityError as exc:
        status, error = "unstable", str(exc)
        summary = _read_json(d / "summary.json")
    except Exception as exc:  # recorded, so that the other runs go on
        status, error = "failed", f"{type(exc).__name__}: {exc}"
        try:
            atomic_write_text(d / "error.txt", traceback.format_exc())
        except OSError:
            pass
    if status != "failed" and (d / "error.txt").exists():
        (d / "error.txt").unlink()
    meta.update({"status": status, "error": error, "finished": _now()})
    atomic_write_json(d / RUN_FILE, meta)
    return _record(task, status, error, summary, meta)


#: seconds between two looks for the stop file (cheap on a network file system)
STOP_CHECK_SECONDS = 1.0


def _stop_check(stop_file: str | None):
    """``f() -> bool``: whether ``stop_file`` exists, looked up at most every
    :data:`STOP_CHECK_SECONDS`; None without a file."""
    if not stop_file:
        return None
    last = [-math.inf, False]

    def check() -> bool:
        now = time.monotonic()
        if not last[1] and now - last[0] >= STOP_CHECK_SECONDS:
            last[0] = now
            last[1] = os.path.exists(stop_file)
        return last[1]

    return check


# ---------------------------------------------------------------------------- planning


def _folder_differs(d: Path, resolved: dict) -> str | None:
    """Why the run folder ``d`` holds a run of another scene than ``resolved``, or None
    (the same scene, or no run yet). The rule of ``lubdyn run --resume``
    (:func:`lubdyn.run_support._same_run`): the scene keys match up to the solver
    settings a scene may leave automatic, and a solver setting the scene names is the
    one the run used. The run's checkpoint records both; without a readable one,
    ``sweep_run.json`` holds the keys the folder was planned with."""
    meta = None
    if (d / "checkpoint.npz").exists() or (d / "checkpoint.npz.prev").exists():
        try:
            _, meta = load_checkpoint(d / "checkpoint.npz")
        except (CheckpointError, OSError, ValueError, KeyError):
            meta = None
    if meta is None:
        meta = _read_json(d / RUN_FILE)
        if meta is None or meta.get("scene_key") is None:
            return None
        meta = {k: meta[k] for k in ("scene_key", "solver_free_key") if meta.get(k)}
    same = _same_run(meta, resolved)
    if same is True:
        return None
    if same is False:
        return "the base scene or the overrides changed since it was made"
    name, named, recorded = same
    return (f"the scene sets [integrator] {name} = {json.dumps(named)}, its run used "
            f"{name} = {json.dumps(recorded)}")


def prepare_sweep(spec, out=None, force: bool = False
                  ) -> tuple[SweepSpec, Path, list[Variation], list[dict]]:
    """Validate every variation, check the output folder and write the run folders
    (``scene.toml``, ``sweep_run.json``) and ``plan.json``. Nothing runs.

    Returns ``(spec, out, variations, tasks)``. Raises :class:`SweepError` for an
    invalid variation, or when a run folder holds a run of a different scene
    (:func:`~lubdyn.batch.keys.scene_key` of the resolved scene, up to the solver
    settings a scene may leave automatic: the rule of ``lubdyn run --resume``, see
    :func:`_folder_differs`), unless ``force``: then every task starts its run afresh.

    Examples
    --------
    >>> from lubdyn.sweep import prepare_sweep                      # doctest: +SKIP
    >>> spec, out, variations, tasks = prepare_sweep(
    ...     "examples/sweep_phi.toml")                             # doctest: +SKIP
    >>> len(tasks) == len(variations)                              # doctest: +SKIP
    True
    """
    spec = load_sweep(spec)
    out = Path(out) if out is not None else Path(spec.out)
    variations = plan_sweep(spec)
    tasks = []
    for v in variations:
        d = out / "runs" / v.id
        key = scene_key(v.resolved.resolved)
        differs = None if force else _folder_differs(d, v.resolved.resolved)
        if differs is not None:
            raise SweepError(f"sweep variation {v.index + 1} [{v.describe()}] (run {v.id})",
                             f"the folder {d} holds a run of a different scene ({differs}).",
                             "use another output folder (--out), or delete that run folder "
                             "to compute it again.")
        tasks.append({"id": v.id, "index": v.index, "dir": str(d.resolve()),
                      "rel_dir": f"runs/{v.id}", "scene": v.scene,
                      "stop_file": str((out / STOP_FILE).resolve()),
                      "base_dir": str(Path(spec.base_dir).resolve()), "steps": v.target_steps,
                      "overrides": v.overrides, "scene_key": key,
                      "solver_free_key": _solver_free_key(v.resolved.resolved),
                      "force": bool(force)})
    try:
        (out / STOP_FILE).unlink()  # a stop request of an earlier session
    except FileNotFoundError:
        pass
    for v, task in zip(variations, tasks, strict=True):
        d = Path(task["dir"])
        d.mkdir(parents=True, exist_ok=True)
        meta = _read_json(d / RUN_FILE) or {"attempts": 0, "resumed_from": 0,
                                             "status": "pending", "error": None}
        meta.update({"id": v.id, "overrides": v.overrides, "scene_key": task["scene_key"],
                     "solver_free_key": task["solver_free_key"],
                     "target_steps": v.target_steps})
        atomic_write_json(d / RUN_FILE, meta)
        if force or not (d / "summary.json").exists():
            atomic_write_text(d / "scene.toml", v.resolved.to_toml())
    atomic_write_json(out / "plan.json", {
        "name": spec.name,
        "sweep_file": str(spec.source) if spec.source else None,
        "base_file": str(spec.base_file) if spec.base_file else None,
        "steps": spec.steps,
        "grid": spec.grid,
        "runs": [{"id": v.id, "overrides": v.overrides, "dir": t["rel_dir"],
                  "target_steps": v.target_steps} for v, t in zip(variations, tasks, strict=True)],
    })
    return spec, out, variations, tasks



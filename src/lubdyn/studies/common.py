"""Shared machinery of the studies: one run of a scene variant from a given state.

A *job* is a plain dict (picklable, a batch task's argument): the resolved scene
dict, overrides for the integrator, the path of a start state (``.npz`` written by
:func:`save_start_state`), and the strain window to integrate. :func:`run_job`
returns one flat result row; :func:`run_jobs` runs many through the batch runner
(:func:`lubdyn.batch.run_batch`: a local dask cluster by default, or ``scheduler``)
and keeps each row in a :class:`ResultsFile` as soon as it exists, with the
:func:`~lubdyn.batch.keys.scene_key` of its scene so that a changed scene is run
again.
"""

from __future__ import annotations

import copy
import csv
import math
import os
import time
import traceback
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.statistics import block_standard_error
from ..batch.keys import scene_key, steps_for_strain
from ..errors import InstabilityError
from ..io.atomic import atomic_write_text
from ..io.checkpoint import load_state, save_state
from ..legacy_names import renamed_keys

RESULT_KEYS = ("eta_r", "N1", "N2", "eta_r_in", "eta_r_wall", "shear_rate_eff", "n_neigh",
               "min_gap")


def save_start_state(path, state) -> None:
    save_state(path, state)


def load_start_state(path):
    state, _extra, _meta = load_state(path)
    return state


def scene_variant(resolved: dict, integrator: dict | None = None, sample_every=None,
                  observables=None) -> dict:
    """A copy of a resolved scene dict with the integrator table replaced/updated."""
    d = copy.deepcopy(resolved)
    if integrator:
        same_type = integrator.get("type", d["integrator"]["type"]) == d["integrator"]["type"]
        d["integrator"] = {**(d["integrator"] if same_type else {}), **integrator}
    if sample_every is not None:
        d.setdefault("output", {})["sample_every"] = int(sample_every)
        for ob in d.get("observables", []):
            ob["every"] = int(sample_every)
    if observables is not None:
        d["observables"] = observables
    return d


def _window_means(df: pd.DataFrame, start_strain: float) -> dict:
    out = {}
    w = df[df["strain"] > start_strain + 1e-12]
    for k in RESULT_KEYS:
        if k in w and len(w):
            x = w[k].to_numpy(float)
            x = x[np.isfinite(x)]
            out[k] = float(np.mean(x)) if len(x) else math.nan
            out[k + "_err"] = float(block_standard_error(x)) if len(x) >= 4 else math.nan
        else:
            out[k] = math.nan
            out[k + "_err"] = math.nan
    if "min_gap" in w and len(w):
        out["min_gap"] = float(np.nanmin(w["min_gap"]))
    return out


def run_job(job: dict) -> dict:
    """Run one job; never raises (errors become ``stable = False`` rows)."""
    from ..scene import build_simulation, load_scene

    row = {k: v for k, v in job.get("labels", {}).items()}
    t0 = time.perf_counter()
    try:
        scene = load_scene(job["scene"])
        state = load_start_state(job["start_state"]) if job.get("start_state") else None
        sim = build_simulation(scene, state=state)
        start_strain = sim.strain
        dt = sim.integrator.dt
        steps = steps_for_strain(job["window_strain"], sim.shear_rate, dt) \
            if job.get("window_strain") else int(job["steps"])
        row.update(steps=steps, dt=dt, N=sim.state.n)
        sim.setup()
        try:
            df = sim.run(steps=steps)
            row["stable"] = True
            row["failure"] = ""
        except InstabilityError as exc:
            df = sim.samples
            row["stable"] = False
            row["failure"] = str(exc)
            row["failed_at_strain"] = sim.strain
        row["wall_time"] = sim.wall_time
        row["cpu_time"] = sim.cpu_time
        row["ms_per_step"] = sim.ms_per_step
        row["cpu_ms_per_step"] = 1e3 * sim.cpu_time / max(sim.steps_run, 1)
        row["passes_per_step"] = sim.passes_spent / max(sim.steps_run, 1)
        row["gs_iterations_per_step"] = (getattr(sim.integrator, "iterations_done", 0) /
                                         max(sim.steps_run, 1))
        row["mean_n_pass"] = float(df["n_pass"].mean()) if "n_pass" in df and len(df) \
            else math.nan
        row.update(_window_means(df, start_strain))
        if job.get("save_state"):
            save_start_state(job["save_state"], sim.state)
        if job.get("samples_csv") and len(df):
            df.to_csv(job["samples_csv"], index=False)
    except Exception as exc:  # a study never dies of one run
        row["stable"] = False
        row["failure"] = f"error: {exc!r}"
        row["traceback"] = traceback.format_exc(limit=3)
    row["elapsed"] = time.perf_counter() - t0
    return row


class ResultsFile:
    """A CSV of result rows (one per ``key``), rewritten atomically after each new row.

    Rows may carry the ``scene_key`` of their scene: :meth:`row` then returns a
    stored row only for the same key (rows written without one are kept as they are).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = ResultsFile(pathlib.Path(tempfile.mkdtemp()) / "results.csv")
    >>> f.add({"key": "a", "scene_key": "0123abcd", "eta_r": 1.5})
    >>> f.done("a"), f.row("a", "0123abcd")["eta_r"], f.row("a", "ffff0000")
    (True, 1.5, None)
    """

    def __init__(self, path):
        self.path = Path(path)
        self.rows: list[dict] = []
        if self.path.exists():
            try:
                self.rows = [renamed_keys(r) for r in  # old tables: n_sweep, ...
                             pd.read_csv(self.path, dtype={"scene_key": str}).to_dict("records")]
            except Exception:  # unreadable: start afresh, keep the old file aside
                os.replace(self.path, self.path.with_suffix(".corrupt.csv"))

    def done(self, key: str) -> bool:
        """Whether a row with this ``key`` is stored."""
        return any(r.get("key") == key for r in self.rows)

    def row(self, key: str, scene: str | None = None) -> dict | None:
        """The stored row of ``key`` if its scene key is ``scene`` (or it has none)."""
        for r in self.rows:
            if r.get("key") == key:
                stored = r.get("scene_key")
                if scene is None or not isinstance(stored, str) or stored == scene:
                    return r
        return None

    def add(self, row: dict) -> None:
        """Store ``row`` (replacing the one with the same ``key``) and rewrite the file."""
        self.rows = [r for r in self.rows if r.get("key") != row.get("key")] + [row]
        cols: list[str] = []
        for r in self.rows:
            for k in r:
                if k not in cols:
                    cols.append(k)
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=cols)
        w.writeheader()
        for r in self.rows:
            w.writerow({k: r.get(k, "") for k in cols})
        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.path, buf.getvalue())

    def frame(self) -> pd.DataFrame:
        """The rows as a table."""
        return pd.DataFrame(self.rows)


def job_key(job: dict) -> str:
    """:func:`~lubdyn.batch.keys.scene_key` of a job's scene (the start state and
    the window are part of the job's id, not of its scene)."""
    return scene_key(job["scene"])


def study_summary(row: dict) -> tuple[str, str | None]:
    """``(status, error)`` of a study row for the batch runner: a stable run is
    ``completed``, an unstable one is a result (``unstable``), a row of a task
    that raised is ``failed``."""
    if isinstance(row.get("batch_error"), str) and row["batch_error"]:  # NaN: read back
        return "failed", row["batch_error"]                             # from the CSV
    return ("completed", None) if row.get("stable") else ("unstable", row.get("failure"))


def run_jobs(jobs: list[dict], results: ResultsFile, workers: int | None = None, log=print,
             scheduler=None, force: bool = False, progress: bool = False) -> dict:
    """Run the jobs not yet in ``results`` as one batch and store each row as it
    arrives.

    Parameters
    ----------
    jobs : job dicts (``labels.key`` names each)
    results : where the rows go (and where finished ones are found)
    workers : workers of the local cluster (default: the cores)
    log : ``f(text)`` for one line per finished job
    scheduler : None (local cluster), ``"inline"``, or an existing cluster
    force : run every job again
    progress : the batch runner's progress lines on stderr as well

    Returns
    -------
    dict
        ``{key: row}`` of every job.
    """
    from ..batch.runner import BatchTask, run_batch

    tasks = [BatchTask(id=j["labels"]["key"], fn=run_job, arg=j, key=job_key(j),
                       describe=j["labels"]["key"]) for j in jobs]

    def on_record(task, row):
        results.add({**row, "scene_key": task.key})
        log(_line(row))

    def failed(task, message):
        labels = dict(task.arg.get("labels", {}))
        return {**labels, "stable": False, "failure": f"error: {message}",
                "batch_error": message}

    return run_batch(tasks, on_record=on_record, done=lambda t: results.row(t.id, t.key),
                     force=force, failed=failed, summary=study_summary, scheduler=scheduler,
                     n_workers=workers, progress=progress, name="study",
                     prefix="lubdyn study", unit="job")


def clip_text(text, width: int = 160) -> str:
    """``text`` on one line, shortened at a word boundary (never mid-word) to at most
    ``width`` characters, with " ..." where words were left out."""
    import textwrap

    return textwrap.shorten(" ".join(str(text or "").split()), width=width,
                            placeholder=" ...")


def _line(row: dict) -> str:
    status = "ok" if row.get("stable") else f"UNSTABLE ({clip_text(row.get('failure', ''))})"
    return (f"  {row.get('key')}: {status}; eta_r = {row.get('eta_r', math.nan):.4g}, "
            f"{row.get('ms_per_step', math.nan):.3g} ms/step, "
            f"{row.get('wall_time', math.nan):.1f} s")

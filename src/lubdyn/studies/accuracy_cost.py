"""What accuracy costs in time: integrators over a ladder of time steps.

Design (issue: "show what accuracy costs in time"):

1. *Pre-shear*: from the scene's initial state, shear with a cheap stable setting
   (semi-implicit iterated backward Euler, dt = 1e-3) to ``preshear_strain``; the state
   there, and after each further ``window_gap`` of strain, are the start states of
   independent windows.
2. *Ladder*: every rung (integrator, dt, tolerance, ...) runs from each start state
   over the same strain window ``window_strain``; it records wall time, steps,
   sweeps, stability (and why not), and the window means of eta_r, N1, N2.
3. *Reference*: the finest rung (semi-implicit, smallest dt, tightest tolerance),
   checked against the next finest one (their difference is reported).
4. *Error*: ``|eta_r(rung) - eta_r(ref)| / eta_r(ref)`` per window; the spread over
   windows is the error bar (differences smaller than it are not resolved).
5. *Cost*: CPU time of the single-threaded run per unit strain (robust to other
   load on the machine; equal to wall time on an idle core), also projected to a
   given strain, and the operation-count model of the paper's Sec. 3.1: per step
   142 Nn N S operations semi-implicit (S sweeps spent per step) against
   (113 Nn + 6) N explicit, Nn the mean number of interacting partners per particle.

All times are in the scene's (simulation) units.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..batch.keys import steps_for_strain
from ..errors import LubdynError
from ..io.atomic import atomic_write_text
from .accuracy_cost_report import (  # noqa: F401 - the study's public names
    PAPER_TABLE3,
    docs_page,
    pareto_plot,
    report,
    rung_table,
    speedups,
)
from .common import (
    ResultsFile,
    load_start_state,
    run_job,
    run_jobs,
    save_start_state,
    scene_variant,
)

FULL_LADDER = [
    # semi-implicit, iterated backward Euler (stable at large dt)
    {"type": "semi_implicit", "dt": 5e-3, "tolerance": 1e-3, "control": "fixed",
     "iterations": 30, "warm_start": False},
    {"type": "semi_implicit", "dt": 2e-3, "tolerance": 1e-2, "control": "fixed",
     "iterations": 30, "warm_start": False},
    {"type": "semi_implicit", "dt": 2e-3, "tolerance": 1e-3, "control": "fixed",
     "iterations": 30, "warm_start": False},
    {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-3, "control": "fixed",
     "iterations": 30, "warm_start": False},
    {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-3, "control": "fixed",
     "iterations": 30, "implicit_repulsion": False, "warm_start": False},
    {"type": "semi_implicit", "dt": 5e-4, "tolerance": 1e-3, "control": "fixed",
     "iterations": 30, "warm_start": False},
    # semi-implicit as published (sub-stepped sweeps, adaptive count)
    {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-2},
    {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-3},
    {"type": "semi_implicit", "dt": 5e-4, "tolerance": 1e-3},
    {"type": "semi_implicit", "dt": 2.5e-4, "tolerance": 1e-3},
    {"type": "semi_implicit", "dt": 1e-4, "tolerance": 1e-2},
    {"type": "semi_implicit", "dt": 1e-4, "tolerance": 1e-3},
    {"type": "semi_implicit", "dt": 1e-4, "tolerance": 1e-3, "control": "published"},
    {"type": "semi_implicit", "dt": 5e-5, "tolerance": 1e-4},
    # explicit baselines
    {"type": "velocity_verlet", "dt": 1e-3},
    {"type": "velocity_verlet", "dt": 1e-4},
    {"type": "velocity_verlet", "dt": 5e-5},
    {"type": "velocity_verlet", "dt": 2e-5},
    {"type": "velocity_verlet", "dt": 1e-5},
    {"type": "euler", "dt": 1e-4},
    {"type": "euler", "dt": 2e-5},
]
FULL_REFERENCE = {"type": "semi_implicit", "dt": 2.5e-5, "tolerance": 1e-4}

QUICK_LADDER = [
    {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-2},
    {"type": "semi_implicit", "dt": 2e-4, "tolerance": 1e-3},
    {"type": "velocity_verlet", "dt": 1e-3},
    {"type": "velocity_verlet", "dt": 1e-4},
    {"type": "euler", "dt": 1e-4},
]
QUICK_REFERENCE = {"type": "semi_implicit", "dt": 1e-4, "tolerance": 1e-4}


def rung_key(rung: dict, window: int) -> str:
    # relaxation 1 (plain Gauss-Seidel) is left out: the keys of rungs run before the
    # option existed stay valid
    parts = [rung["type"]] + [f"{k}={rung[k]}" for k in sorted(rung)
                              if k != "type" and not (k == "relaxation" and rung[k] == 1.0)]
    return "|".join(parts) + f"|w{window}"


def _rung_integrator(rung: dict) -> dict:
    """The integrator table of a rung: a semi-implicit rung without a control is the
    sub-stepped scheme with the monitored control and one sweep per sub-step (the
    integrator's defaults before they became the iterated step; the rung keys stay)."""
    if rung["type"] == "semi_implicit" and "control" not in rung:
        return {"control": "monitored", "iterations": 1, **rung}
    return rung


def _observables(every: int, walls: bool) -> list[dict]:
    obs = [{"type": "shear_rate", "every": every}, {"type": "stress", "every": every}]
    if walls:
        obs.append({"type": "wall_stress", "every": every})
    obs.append({"type": "diagnostics", "every": every})
    return obs


def quick_changes(before: dict, after: dict, n_before: int, n_after: int) -> str:
    """What ``--quick`` changed in the scene, in one line."""
    def box(r):
        return " x ".join(f"{float(x):g}" for x in r["box"]["lengths"])

    changes = []
    if box(before) != box(after):
        changes.append(f"box {box(after)} (was {box(before)})")
    pb, pa = before["particles"].get("phi"), after["particles"].get("phi")
    if pb != pa:
        changes.append(f"phi {pa:g} (was {pb:g})" if pb is not None else f"phi {pa:g}")
    if n_before != n_after:
        changes.append(f"N {n_after} (was {n_before})")
    what = ", ".join(changes) if changes else "nothing in the scene"
    return (f"accuracy-cost --quick: a plumbing check, not a result: changed {what}; "
            "short windows and a short rung ladder.")


def accuracy_cost_study(scene, out_dir, quick: bool = False, workers: int | None = None,
                        ladder: list[dict] | None = None, reference: dict | None = None,
                        windows: int | None = None, window_strain: float | None = None,
                        preshear_strain: float | None = None, window_gap: float | None = None,
                        project_strain: float = 10.56, log=print, scheduler=None,
                        force: bool = False) -> pd.DataFrame:
    """Run (or continue) the study; returns the tidy results with errors.

    Parameters
    ----------
    scene : path, dict or Scene
    out_dir : results folder (``results.csv``, ``start_w*.npz``, plots, ``report.md``)
    quick : small box and short windows (a plumbing check, for CI)
    workers : worker processes of the local cluster running the rungs (one core
        each; default: the cores)
    scheduler : None (a local cluster), ``"inline"`` (this process) or an existing
        dask cluster (see :func:`lubdyn.batch.run_batch`)
    force : run every rung again, also those in ``results.csv``

    Examples
    --------
    >>> from lubdyn.studies.accuracy_cost import accuracy_cost_study   # doctest: +SKIP
    >>> df = accuracy_cost_study("examples/shear_phi040.toml", "/tmp/ac",
    ...                          quick=True)                     # doctest: +SKIP
    """
    from ..scene import load_scene

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sc = load_scene(scene)
    resolved = copy.deepcopy(sc.resolved)
    if quick:
        before = copy.deepcopy(resolved)
        resolved["box"]["lengths"] = [8.0, 8.0, 8.0]
        resolved["particles"].pop("n", None)
        resolved["particles"]["phi"] = min(resolved["particles"].get("phi", 0.35) or 0.35, 0.35)
        log(quick_changes(before, resolved, sc.arrays["n"], load_scene(resolved).arrays["n"]))
    ladder = ladder or (QUICK_LADDER if quick else FULL_LADDER)
    reference = reference or (QUICK_REFERENCE if quick else FULL_REFERENCE)
    windows = windows or (1 if quick else 2)
    window_strain = window_strain or (0.005 if quick else 0.2)
    preshear_strain = preshear_strain if preshear_strain is not None else (
        0.005 if quick else 1.0)
    window_gap = window_gap or (0.005 if quick else 0.5)
    walls = resolved["box"].get("boundary", "walls") == "walls"
    gd = float(resolved["flow"]["shear_rate"])
    # samples every ~strain/100 of a window
    sample_strain = window_strain / 100.0

    # 1. pre-shear and the start states
    starts = []
    pre_int = {"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-3, "control": "fixed",
               "iterations": 30, "warm_start": False}
    prev = None
    for w in range(windows):
        path = out / f"start_w{w}.npz"
        starts.append(str(path))
        if path.exists():
            prev = str(path)
            continue
        strain = preshear_strain if w == 0 else window_gap
        job = {"labels": {"key": f"preshear{w}"},
               "scene": scene_variant(resolved, pre_int,
                                      steps_for_strain(0.01, gd, 1e-3, rounding="nearest"),
                                      _observables(1000, walls)),
               "start_state": prev, "window_strain": strain, "save_state": str(path)}
        if strain <= 0:
            from ..scene import build_simulation

            save_start_state(path, build_simulation(load_scene(resolved)).state)
        else:
            row = run_job(job)
            if not row.get("stable"):
                raise LubdynError(f"the pre-shear of the accuracy-cost study failed: "
                                  f"{row.get('failure')}")
            log(f"pre-shear window {w}: strain {strain} in {row['wall_time']:.1f} s")
        prev = str(path)
    meta = {"scene": resolved, "windows": windows, "window_strain": window_strain,
            "preshear_strain": preshear_strain, "window_gap": window_gap,
            "reference": reference, "N": int(load_start_state(starts[0]).n)}
    atomic_write_text(out / "study.json", json.dumps(meta, indent=2, default=str))

    # 2. the rungs
    jobs = []
    for rung in [reference] + list(ladder):
        for w, start in enumerate(starts):
            every = steps_for_strain(sample_strain, gd, rung["dt"], rounding="nearest")
            jobs.append({"labels": {"key": rung_key(rung, w), "window": w,
                                    "integrator": rung["type"],
                                    "tolerance": rung.get("tolerance", math.nan),
                                    "control": rung.get("control", "monitored"
                                                        if rung["type"] == "semi_implicit"
                                                        else ""),
                                    "iterations": rung.get("iterations", 1),
                                    "relaxation": rung.get("relaxation", 1.0),
                                    "implicit_repulsion": rung.get("implicit_repulsion",
                                                                   rung["type"] ==
                                                                   "semi_implicit"),
                                    "is_reference": rung is reference},
                         "scene": scene_variant(resolved, _rung_integrator(rung), every,
                                                _observables(every, walls)),
                         "start_state": start, "window_strain": window_strain})
    results = ResultsFile(out / "results.csv")
    run_jobs(jobs, results, workers=workers, log=log, scheduler=scheduler, force=force)
    df = analyse(results.frame(), window_strain, project_strain, gd)
    df.to_csv(out / "analysed.csv", index=False)
    report(df, out, meta, project_strain)
    return df


def analyse(df: pd.DataFrame, window_strain: float, project_strain: float,
            shear_rate: float) -> pd.DataFrame:
    """Add errors against the reference, per window, and cost per strain."""
    df = df.copy()
    df["stable"] = df["stable"].astype(str).str.lower().isin(["true", "1"])
    ref = df[df["is_reference"].astype(str).str.lower().isin(["true", "1"])]
    ref_eta = {int(r.window): r.eta_r for r in ref.itertuples()}
    for k in ("N1", "N2"):
        df[f"ref_{k}"] = df["window"].map({int(r.window): getattr(r, k)
                                           for r in ref.itertuples()})
    df["ref_eta_r"] = df["window"].map(ref_eta)
    df["error_eta_r"] = np.where(df["stable"], (df["eta_r"] - df["ref_eta_r"]).abs() /
                                 df["ref_eta_r"].abs(), np.nan)
    # cost = CPU time of the (single-threaded) run process: one core's work,
    # unaffected by other load on the machine
    # the over-relaxation weight of iterated rungs (1: plain Gauss-Seidel), from the key
    # for results written before it was a label
    rx = df["key"].astype(str).str.extract(r"relaxation=([0-9.eE+-]+)")[0].astype(float)
    if "relaxation" in df:
        rx = df["relaxation"].astype(float).fillna(rx)
    df["relaxation"] = rx.fillna(1.0)
    if "gs_iterations_per_step" not in df:
        df["gs_iterations_per_step"] = np.nan
    cost = df["cpu_time"] if "cpu_time" in df else df["wall_time"]
    df["wall_per_strain"] = cost / window_strain
    df["projected_wall_time"] = df["wall_per_strain"] * project_strain
    return df

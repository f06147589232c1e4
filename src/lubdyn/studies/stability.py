"""Stability of the integrators on hard cases: the largest stable time step.

For every *case* (a start state and a set of interactions chosen to be hard for a
time integrator) and every *integrator* of :data:`INTEGRATORS`, the study climbs a
ladder of time steps (:data:`LADDER`, smallest first) and stops at the first rung
that fails. A rung runs the case for its fixed run length (a strain for sheared
cases, a time for the quiescent ones; at most ``max_steps`` steps) and counts as
stable when

* the simulation's health checks raise no :class:`~lubdyn.errors.InstabilityError`
  (overlap, non-finite velocity, runaway speed, wall crossing),
* the final state, re-examined after the last step, has no overlap and no NaN, and
* for the pressed pair, the gap never undershoots the analytic equilibrium
  (it must settle from above) and, in a run reaching t = 10, ends within 1 % of it
  (a bounded oscillation about a wrong gap is not a pass).

Each rung records the failure (kind, step, time, particles, gap), the smallest
pair and wall gaps over the run, the gap-limiter activations of the semi-implicit
integrator (``integrator.limited``), the Gauss-Seidel iterations and sweeps per
step and the wall time. Results go to ``rungs/*.json`` as they finish (a study
that is stopped and restarted skips the rungs already done), to the tidy
``results.csv``, to ``summary.csv`` (one row per case and integrator) and to the
Markdown report ``stability.md`` (ready to be copied to ``docs/stability.md``).

Cases (``quick=True``: the same physics in boxes of 8-10 radii and a few hundred
steps per rung, a plumbing check; the default is the full study)

``susp_phi0.45_L16``, ``susp_phi0.50_L16``, ``susp_phi0.45_L32``, ``susp_phi0.50_L32``
    Random packings between sliding walls, the paper's shear-test interactions
    (Ball-Melrose lubrication, DLVO repulsion F0 = 8.4318e-3, tau = 1000, wall
    lubrication), sheared to strain 5 (the semi-implicit dt = 1e-3 claim).
``pair_gap1e-3_sheared``, ``pair_gap1e-4_sheared``
    Two spheres at surface gap 1e-3 (the regularisation gap) and 1e-4 (below it),
    on the compressional axis of a Lees-Edwards shear flow (driven together).
``pair_gap1e-3_pressed``, ``pair_gap1e-4_pressed``
    The same pairs in quiescent fluid pressed together by a constant force F = 20,
    whose repulsion equilibrium (3.5e-4) lies between the two start gaps.
``wall_touch_phi0.45``
    A phi = 0.45 packing in which every particle that fits is moved to a wall gap
    of 1e-6 radii (both walls), then sheared.
``weak_repulsion_phi0.45``
    Repulsion 40 times weaker than the paper's (F0 = 8.4318e-3 / 40, i.e.
    gdot* = 6 pi eta a_red^2 gdot / F0 = 1e4 with a_red = a/2) and a small
    regularisation gap 1e-4 (pairs and walls).
``bidisperse_1to1.4_phi0.50``, ``polydisperse_1to2_phi0.50``
    phi = 0.50 with half the spheres of radius 1 and half of radius 1.4, and with
    radii uniform in [2/3, 4/3] (ratio 1:2, mean 1), between walls.
``pressed_pair_equilibrium``
    Two spheres at gap 0.05 pressed together by F = 5 (viscosity 1,
    regularisation 1e-4): the gap must settle at the analytic repulsion equilibrium
    ``h* = ln(1 + F0 tau / F) / tau`` from above, without undershooting it, and be
    within 1 % of it at t = 10 (runs that reach it).

The gaps reported over a run are those the health check sees, i.e. of the pair
geometry evaluated at the start of each step, plus those of the final state.

Use :func:`stability_study` (``lubdyn study stability``), or :func:`run_rung` for
one case, integrator and time step.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd

from ..io.atomic import atomic_write_text
from .stability_cases import (  # noqa: F401 - the study's public names
    ETA,
    F0,
    FAILURE_KINDS,
    FULL_START,
    GDOT,
    INTEGRATOR_LABELS,
    INTEGRATORS,
    LADDER,
    TAU,
    Case,
    case_by_name,
    cases,
    repulsion_equilibrium,
)
from .stability_report import markdown_report, summarise
from .stability_rungs import (  # noqa: F401
    _line,
    cached_ladder,
    initial_state,
    ladder_job,
    run_ladder,
    run_rung,
    rung_key,
    rung_scene,
)

__all__ = ["INTEGRATORS", "LADDER", "Case", "cases", "case_by_name", "initial_state",
           "run_rung", "run_ladder", "stability_study", "summarise", "markdown_report"]


# ---------------------------------------------------------------------------- the study


def stability_study(out_dir, quick: bool = False, workers: int | None = None,
                    integrators=None, only_cases=None, ladder=LADDER, start=None,
                    log=print, scheduler=None, force: bool = False) -> pd.DataFrame:
    """Run (or continue) the stability study; returns the summary table.

    Parameters
    ----------
    out_dir : results folder (``rungs/``, ``results.csv``, ``summary.csv``,
        ``stability.md``, ``study.json``)
    quick : boxes of 8-10 radii and a few hundred steps per rung
    workers : worker processes of the local cluster running the ladders (one core
        each; default: the cores); every ladder (case x integrator) is one task of
        :func:`lubdyn.batch.run_batch`
    scheduler : None (a local cluster), ``"inline"`` (this process) or an existing
        dask cluster
    force : run every rung again, also those stored in ``rungs/``
    integrators, only_cases : restrict to these names (default: all)
    ladder : the time steps to try
    start : ``{integrator: dt}``, the first rung of that integrator's ladder
        (default: none with ``quick``, :data:`FULL_START` without)
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    all_cases = cases(quick)
    if only_cases:
        unknown = set(only_cases) - {c.name for c in all_cases}
        if unknown:
            raise KeyError(f"unknown stability cases: {', '.join(sorted(unknown))}")
        all_cases = [c for c in all_cases if c.name in set(only_cases)]
    integs = list(integrators or INTEGRATORS)
    ladder = tuple(sorted(float(x) for x in ladder))
    start = dict(start if start is not None else ({} if quick else FULL_START))
    ladders = {i: tuple(d for d in ladder if d >= start.get(i, 0.0) * (1 - 1e-12))
               for i in integs}
    note = ("boxes of 8-10 radii, at most 300 steps per rung for suspensions, 1000 for "
            "pairs" if quick else "boxes of 16 and 32 radii, strain 5 (at most 1e5 steps "
            "per rung: dt >= 1e-3 reach strain 5, smaller dt less)")
    if any(ladders[i] != ladder for i in integs):
        note += "; ladders start at " + ", ".join(f"{start[i]:g} ({i})" for i in integs
                                                   if ladders[i] != ladder)
    meta = {"quick": bool(quick), "ladder": list(ladder), "start": start, "integrators": integs,
            "integrator_tables": {i: INTEGRATORS[i] for i in integs}, "note": note,
            "cases": [c.name for c in all_cases],
            "descriptions": {c.name: c.description for c in all_cases}}
    atomic_write_text(out / "study.json", json.dumps(meta, indent=2))
    from ..batch.runner import BatchTask, run_batch

    by_name = {c.name: c for c in all_cases}
    tasks = [BatchTask(id=f"{c.name}__{i}", fn=ladder_job,
                       arg=(c.name, quick, i, ladders[i], str(out), force),
                       describe=f"{c.name} / {i}") for c in all_cases for i in integs]
    rows: list[dict] = []
    t0 = time.perf_counter()

    def done(task):
        name, _, integ, lad = task.arg[:4]
        return cached_ladder(by_name[name], integ, lad, out)

    def record(task, got):
        for r in got:
            log(_line(r))
        rows.extend(got)
        _write(out, rows, meta, ladder)

    def failed(task, message):
        name, q, integ, lad = task.arg[:4]
        return [{"case": name, "integrator": integ, "dt": float(min(lad)), "quick": bool(q),
                 "stable": False, "failure_kind": "error", "failure": f"error: {message}",
                 "batch_error": message}]

    def summary_of(got):
        bad = [r for r in got if r.get("failure_kind") == "error"]
        return ("failed", bad[0].get("failure")) if bad else ("completed", None)

    finished = run_batch(tasks, on_record=record, done=None if force else done, force=force,
                         failed=failed, summary=summary_of, scheduler=scheduler,
                         n_workers=workers, progress=False, name="stability",
                         prefix="lubdyn study", unit="ladder")
    rows = [r for t in tasks for r in finished[t.id]]
    summary = _write(out, rows, meta, ladder)
    log(f"stability study ({'quick' if quick else 'full'}): {len(rows)} rungs in "
        f"{time.perf_counter() - t0:.0f} s; report in {out / 'stability.md'}")
    return summary


def _write(out: Path, rows: list[dict], meta: dict, ladder) -> pd.DataFrame:
    df = pd.DataFrame(rows)
    order = {c: k for k, c in enumerate(meta["cases"])}
    iorder = {c: k for k, c in enumerate(meta["integrators"])}
    df = df.assign(_c=df["case"].map(order), _i=df["integrator"].map(iorder)) \
        .sort_values(["_c", "_i", "dt"]).drop(columns=["_c", "_i"])
    atomic_write_text(out / "results.csv", df.to_csv(index=False))
    summary = summarise(df, ladder, meta.get("start"))
    atomic_write_text(out / "summary.csv", summary.to_csv(index=False))
    atomic_write_text(out / "stability.md", markdown_report(summary, meta))
    return summary

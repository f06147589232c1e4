"""Replicas: one scene run from several independent packings, to check the error bars.

A run's error bar comes from the correlation of its own samples
(:mod:`lubdyn.analysis.steady`). Whether it is honest can only be checked against
runs that are independent by construction: the same scene from different random
packings (``particles.seed``). :func:`run_replicas` runs those as a sweep (one dask
task per seed, restartable like any sweep) and reports for each observable

* the replica mean ``xbar`` and the replica standard error ``sd / sqrt(n)``, an
  error bar that covers every slow mode the runs sample independently (a wall
  layer, say, that a single run keeps for its whole length);
* the chi-square of the per-run error bars ``s_i``,
  ``chi2 = sum_i (x_i - xbar)^2 / s_i^2`` with ``n - 1`` degrees of freedom: if the
  ``s_i`` are right, ``chi2 / (n - 1)`` lies inside its two-sided 99 % band
  (``scipy.stats.chi2``); above it the per-run errors are too small.

Only runs whose steady state was detected enter the statistics (a transient has
no mean); the others are listed with their reason.

The command line is ``lubdyn replicas SCENE.toml --seeds 8``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from ..cli import EXIT_INTERRUPTED, EXIT_OK, EXIT_UNSTABLE, register_command, report_error
from ..errors import LubdynError

__all__ = ["REPLICA_COLUMNS", "chi2_consistency", "replica_spec", "replica_table",
           "run_replicas", "summarize_replicas"]

#: observables compared across replicas
REPLICA_COLUMNS = ("eta_r", "N1", "N2", "shear_rate_eff", "slip", "eta_r_wall_eff",
                   "eta_r_wall", "eta_r_in", "N1_in", "N2_in")


def chi2_consistency(values, errors, confidence: float = 0.99) -> dict:
    """Replica mean, replica standard error and the chi-square test of the errors.

    Parameters
    ----------
    values, errors : array_like, shape (n,)
        Each replica's mean and its own standard error; pairs with a non-finite or
        non-positive error are left out.
    confidence : float
        Probability of the two-sided band of ``chi2 / dof``.

    Returns
    -------
    dict
        ``n``, ``mean``, ``replica_sd`` (with ``n - 1``), ``replica_se``
        (``sd / sqrt(n)``), ``rms_run_error`` (root mean square of the ``s_i``),
        ``chi2``, ``dof``, ``chi2_per_dof``, ``band`` (``[lo, hi]`` of
        ``chi2 / dof``), ``consistent`` (``chi2 / dof`` inside the band; None for
        fewer than 2 replicas).
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    s = np.asarray(errors, dtype=np.float64).ravel()
    if x.shape != s.shape:
        raise ValueError(f"values and errors differ in length ({x.size} vs {s.size})")
    ok = np.isfinite(x) & np.isfinite(s) & (s > 0)
    x, s = x[ok], s[ok]
    n = int(x.size)
    out = {"n": n, "mean": math.nan, "replica_sd": math.nan, "replica_se": math.nan,
           "rms_run_error": math.nan, "chi2": math.nan, "dof": max(n - 1, 0),
           "chi2_per_dof": math.nan, "band": [math.nan, math.nan], "consistent": None}
    if n == 0:
        return out
    out["mean"] = float(x.mean())
    out["rms_run_error"] = float(np.sqrt(np.mean(s * s)))
    if n < 2:
        return out
    dof = n - 1
    sd = float(x.std(ddof=1))
    chi2 = float(np.sum((x - x.mean()) ** 2 / (s * s)))
    alpha = 1.0 - confidence
    lo, hi = (float(stats.chi2.ppf(alpha / 2, dof)) / dof,
              float(stats.chi2.ppf(1 - alpha / 2, dof)) / dof)
    out.update(replica_sd=sd, replica_se=sd / math.sqrt(n), chi2=chi2, dof=dof,
               chi2_per_dof=chi2 / dof, band=[lo, hi],
               consistent=bool(lo <= chi2 / dof <= hi))
    return out


def replica_spec(scene, seeds, out, steps: int | None = None) -> dict:
    """The sweep (as a dict) that runs ``scene`` once per seed in ``seeds``.

    ``scene`` is a scene file or a raw scene dict; a scene that reads its
    positions from a file has no random packing to vary and is refused."""
    from ..scene.load import read_toml

    base = str(Path(scene).resolve()) if isinstance(scene, (str, Path)) else dict(scene)
    raw = read_toml(base) if isinstance(base, str) else base
    if (raw.get("particles") or {}).get("positions") is not None:
        raise LubdynError("replicas need random packings, but the scene reads its "
                          "positions from a file (particles.positions); remove it so that "
                          "particles.seed chooses the packing.")
    seeds = [int(k) for k in seeds]
    if len(seeds) < 2 or len(set(seeds)) != len(seeds):
        raise LubdynError(f"replicas need at least two different seeds, got {seeds}.")
    spec = {"base": base, "sweep": {"out": str(out), "name": "replicas"},
            "grid": {"particles.seed": seeds}}
    if steps is not None:
        spec["sweep"]["steps"] = int(steps)
    return spec


def _read(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def replica_table(results: pd.DataFrame, out, columns=REPLICA_COLUMNS) -> pd.DataFrame:
    """One row per replica: seed, status, steady verdict, window, ``col`` and
    ``col_err`` for each column (from the runs' summary.json)."""
    rows = []
    for _, r in results.iterrows():
        s = _read(Path(out) / str(r["run_dir"]) / "summary.json")
        st = s.get("steady") or {}
        win = s.get("steady_window") or {}
        row = {"seed": r["particles.seed"], "run_id": r["run_id"], "status": r["status"],
               "steady": bool(st.get("detected", False)),
               "strain": s.get("strain", math.nan),
               "strain_from": win.get("strain_from"),
               "effective_samples": win.get("effective_samples"),
               "cpu_time_s": s.get("cpu_time_s", math.nan),
               "message": st.get("message") or r.get("error")}
        for c in columns:
            for k in (c, c + "_err"):
                v = st.get(k)
                row[k] = float(v) if isinstance(v, (int, float)) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def summarize_replicas(table: pd.DataFrame, columns=REPLICA_COLUMNS,
                       confidence: float = 0.99) -> pd.DataFrame:
    """One row per observable: :func:`chi2_consistency` over the steady replicas."""
    ok = table[table["steady"] & (table["status"] == "completed")]
    rows = []
    for c in columns:
        if c not in ok.columns:
            continue
        r = chi2_consistency(ok[c], ok[c + "_err"], confidence=confidence)
        if r["n"] == 0:
            continue
        band = r.pop("band")
        rows.append({"column": c, **r, "band_lo": band[0], "band_hi": band[1]})
    return pd.DataFrame(rows)


def run_replicas(scene, seeds=8, out=None, steps: int | None = None, scheduler=None,
                 n_workers: int | None = None, progress: bool = True,
                 columns=REPLICA_COLUMNS, confidence: float = 0.99, force: bool = False):
    """Run a scene from several packings and compare the error bars with the scatter.

    Parameters
    ----------
    scene : scene file or raw scene dict
    seeds : int or list of int
        Number of replicas (seeds ``s0, s0 + 1, ...`` from the scene's own seed), or
        the seeds themselves.
    out : output folder (default ``runs/<scene name>_replicas``)
    steps, scheduler, n_workers, progress, force
        As for :func:`~lubdyn.sweep.run_sweep`.
    columns : observables to compare
    confidence : probability of the chi-square band

    Returns
    -------
    (runs, stats) : pandas.DataFrame, pandas.DataFrame
        :func:`replica_table` and :func:`summarize_replicas`; also written to
        ``out/replicas.csv`` and ``out/replica_stats.csv`` (and ``replicas.json``).
    """
    from ..io import atomic_write_json, atomic_write_text
    from ..scene.load import read_toml
    from .run import run_sweep

    raw = read_toml(scene) if isinstance(scene, (str, Path)) else dict(scene)
    if isinstance(seeds, (int, np.integer)):
        if seeds < 2:
            raise LubdynError(f"--seeds must be at least 2, got {seeds}.")
        s0 = int((raw.get("particles") or {}).get("seed", 0))
        seeds = list(range(s0, s0 + int(seeds)))
    if out is None:
        name = Path(scene).stem if isinstance(scene, (str, Path)) else raw.get("title", "scene")
        out = Path("runs") / f"{name}_replicas"
    out = Path(out)
    spec = replica_spec(scene, seeds, out, steps=steps)
    results = run_sweep(spec, scheduler=scheduler, n_workers=n_workers, out=out,
                        progress=progress, force=force)
    table = replica_table(results, out, columns)
    summary = summarize_replicas(table, columns, confidence)
    atomic_write_text(out / "replicas.csv", table.to_csv(index=False))
    atomic_write_text(out / "replica_stats.csv", summary.to_csv(index=False))
    atomic_write_json(out / "replicas.json", {
        "seeds": seeds, "confidence": confidence,
        "runs": table.to_dict("records"), "stats": summary.to_dict("records")})
    return table, summary


# ---------------------------------------------------------------------------- CLI


def _g(v, fmt=".4g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else \
        format(v, fmt)


def print_replicas(table: pd.DataFrame, summary: pd.DataFrame, stream=None) -> None:
    """The per-run table and the replica statistics, as text."""
    stream = stream or sys.stdout
    show = [c for c in ("eta_r", "N1", "N2", "slip") if c in table.columns]
    print("  seed  steady  " + "  ".join(f"{c:>18}" for c in show), file=stream)
    for _, r in table.iterrows():
        vals = "  ".join(f"{_g(r[c]):>8} +- {_g(r[c + '_err'], '.2g'):<6}" for c in show)
        print(f"  {r['seed']:>4}  {'yes' if r['steady'] else 'no':>6}  {vals}", file=stream)
    for _, r in table[~table["steady"]].iterrows():
        print(f"  seed {r['seed']}: {r['message']}", file=stream)
    if summary.empty:
        print("  no replica reached a steady state: nothing to compare", file=stream)
        return
    print("  observable       n   replica mean +- se     rms run error  chi2/dof  "
          "99% band        consistent", file=stream)
    for _, r in summary.iterrows():
        cons = {True: "yes", False: "NO"}.get(r["consistent"], "-")
        print(f"  {r['column']:<15} {r['n']:>2}   {_g(r['mean']):>9} +- "
              f"{_g(r['replica_se'], '.2g'):<7}  {_g(r['rms_run_error'], '.2g'):>12}  "
              f"{_g(r['chi2_per_dof'], '.3g'):>8}  "
              f"[{_g(r['band_lo'], '.2f')}, {_g(r['band_hi'], '.2f')}]  {cons:>10}", file=stream)


def _add_arguments(p) -> None:
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--seeds", type=int, default=8, metavar="N",
                   help="number of replicas: seeds s0 .. s0+N-1 from the scene's seed "
                        "(default 8)")
    p.add_argument("--out", "-o", metavar="DIR",
                   help="output folder (default runs/<scene>_replicas)")
    p.add_argument("--steps", type=int, metavar="N", help="total steps of every run")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running dask scheduler")
    p.add_argument("--no-progress", action="store_true", help="do not report progress")
    p.add_argument("--force", action="store_true",
                   help="run every replica again, also the finished ones")


def _cmd_replicas(args) -> int:
    if args.workers is not None and args.workers < 1:
        raise LubdynError(f"--workers must be >= 1, got {args.workers}.")
    try:
        table, summary = run_replicas(args.scene, seeds=args.seeds, out=args.out,
                                      steps=args.steps, scheduler=args.scheduler,
                                      n_workers=args.workers,
                                      progress=not args.no_progress, force=args.force)
    except KeyboardInterrupt:
        report_error("interrupted. Start the same command again to continue: finished "
                     "replicas are kept.")
        return EXIT_INTERRUPTED
    n_ok = int(table["steady"].sum())
    print(f"lubdyn replicas: {args.scene}: {len(table)} seeds, {n_ok} reached a steady state")
    print_replicas(table, summary)
    out = args.out or str(Path("runs") / f"{Path(args.scene).stem}_replicas")
    print(f"  tables in {out}/replicas.csv and replica_stats.csv; runs in {out}/runs/")
    return EXIT_OK if (table["status"] == "completed").all() else EXIT_UNSTABLE


register_command("replicas", "run a scene from several packings and check its error bars",
                 _add_arguments, _cmd_replicas,
                 description="Run one scene from N random packings (particles.seed) on a "
                             "dask cluster and compare each run's error bars with the "
                             "scatter between runs: replica mean and standard error, and "
                             "the chi-square of the per-run errors with its 99% band.",
                 epilog="example:\n  lubdyn replicas examples/quickstart.toml --seeds 8\n")

"""Validation: the rheology of the paper's shear test (its Sec. 4) against references.

Runs the simple shear test between walls over volume fractions, cut-offs, box
sizes and sweep tolerances through :func:`lubdyn.runner.run_scene` (each run in
its own folder, checkpointed and resumable; finished runs are skipped), spreads
them over processes, gathers the steady-state means with blocking error bars into
``results.csv`` and draws the figures from that file alone.

Correlations drawn for eta_r (relative viscosity including the solvent):

* Krieger-Dougherty: ``(1 - phi/phi_m)^(-2.5 phi_m)``, ``phi_m = 0.64``;
* Zarraga, Hill and Leighton (J. Rheol. 44, 2000, 185), their fit
  ``exp(-2.34 phi) (1 - phi/phi_m)^(-3)``, ``phi_m = 0.62``.

lubdyn's eta_r is the particle stress of the paper's Eq. (33) (lubrication and
repulsion only, no solvent term), so the plots show ``1 + eta_r`` against the
correlations, and say so.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..batch.keys import scene_key, steps_for_strain
from ..io.atomic import atomic_write_text

PHIS = (0.05, 0.10, 0.20, 0.30, 0.35, 0.40, 0.45, 0.48)


def krieger_dougherty(phi, phi_m=0.64, intrinsic=2.5):
    return (1 - np.asarray(phi) / phi_m) ** (-intrinsic * phi_m)


def zarraga(phi, phi_m=0.62):
    phi = np.asarray(phi)
    return np.exp(-2.34 * phi) * (1 - phi / phi_m) ** (-3.0)


# over-relaxation of the iterated Gauss-Seidel step (same converged step as 1.0, about
# 1.5x fewer iterations at phi >= 0.3; see docs/accuracy-cost.md)
RELAXATION = 1.4


def default_dt(box: float) -> float:
    """The time step of the committed runs: 5e-3 in box 32 (the accuracy-cost study
    puts the iterated step there within 0.01 % of the reference in eta_r at phi 0.30
    and 0.40), 1e-3 in the smaller boxes (run first, kept)."""
    return 5e-3 if box >= 32.0 else 1e-3


def plan(quick: bool = False, strain: float = 10.0, dt: float | None = None) -> list[dict]:
    """The runs of the study, as override dicts (phi, rc, box, tolerance, ...);
    ``dt`` None: :func:`default_dt` of each box."""
    if quick:
        return [{"phi": p, "rc": 3.0, "box": 8.0, "tolerance": 1e-3, "strain": 0.02,
                 "dt": dt or 1e-3, "group": "main"} for p in (0.30, 0.40)]
    runs = []
    for p in PHIS:
        runs.append({"phi": p, "rc": 3.0, "box": 32.0, "group": "main"})
    for p in PHIS:
        runs.append({"phi": p, "rc": 3.0, "box": 16.0, "group": "box"})
    for p in PHIS:
        runs.append({"phi": p, "rc": 2.5, "box": 32.0, "group": "cutoff"})
    for p in (0.30, 0.40, 0.45):
        for tol in (1e-2, 1e-4):
            runs.append({"phi": p, "rc": 3.0, "box": 32.0, "tolerance": tol,
                         "group": "tolerance"})
    for r in runs:
        r.setdefault("tolerance", 1e-3)
        r.setdefault("strain", strain)
        r.setdefault("dt", dt or default_dt(r["box"]))
    return runs


def run_id(r: dict) -> str:
    return f"phi{r['phi']:.2f}_rc{r['rc']:g}_L{r['box']:g}_tol{r['tolerance']:g}_dt{r['dt']:g}"


def scene_for(base: dict, r: dict) -> dict:
    d = copy.deepcopy(base)
    d["box"]["lengths"] = [r["box"]] * 3
    d["particles"]["phi"] = r["phi"]
    d["particles"].pop("n", None)
    for it in d["interactions"]:
        if it["type"] in ("lubrication", "repulsion") and "cutoff" in it:
            it["cutoff"] = r["rc"]
    d["integrator"] = {"type": "semi_implicit", "dt": r["dt"], "tolerance": r["tolerance"],
                       "control": "fixed", "iterations": 30, "relaxation": RELAXATION,
                       "warm_start": False}
    if r.get("sweeps") == "published":
        d["integrator"].update(control="monitored", iterations=1)
    d["run"] = {"strain": r["strain"]}
    sample = steps_for_strain(0.01, d["flow"]["shear_rate"], r["dt"], rounding="nearest")
    d["output"].update(sample_every=sample, trajectory_every=0,
                       checkpoint_every=max(sample, 20 * sample), plots=True,
                       steady_strain=min(2.0, 0.3 * r["strain"]))
    d["output"].pop("steady_fraction", None)
    for ob in d.get("observables", []):
        ob["every"] = sample
    return d


def _one(args) -> dict:
    """One validation run (a batch task): ``(base, r, folder[, force])``."""
    base, r, folder, *rest = args
    force = bool(rest and rest[0])
    from ..runner import run_scene
    from ..scene import load_scene

    folder = Path(folder)
    summ = folder / "summary.json"
    if summ.exists() and not force:
        try:
            s = json.loads(summ.read_text())
            if s.get("status") == "completed":
                return {**r, **_flat(s)}
        except ValueError:
            pass
    resume = (folder / "checkpoint.npz").exists() and not force
    try:
        # the study owns the folder: continue its checkpoint, else start it afresh
        s = run_scene(load_scene(scene_for(base, r)), folder, progress=False, resume=resume,
                      overwrite=not resume)
    except Exception as exc:  # recorded, the study goes on
        return {**r, "status": "failed", "error": str(exc)}
    return {**r, **_flat(s)}


def _flat(s: dict) -> dict:
    out = {"status": s.get("status"), "N": s.get("N"), "wall_time_s": s.get("wall_time_s"),
           "cpu_time_s": s.get("cpu_time_s"),
           "ms_per_step": s.get("ms_per_step"), "strain_done": s.get("strain"),
           "passes_per_step": s.get("passes_per_step", s.get("sweeps_per_step"))}
    # a run with no steady state has null means: NaN in the table
    out.update({k: math.nan if v is None else v for k, v in s.get("steady", {}).items()})
    return out


def _stored(rec: dict, key: str) -> bool:
    """Whether a stored row is a completed run of the scene with ``key`` (rows
    written before the key was recorded count as that scene)."""
    stored = rec.get("scene_key")
    return rec.get("status") == "completed" and (not isinstance(stored, str) or stored == key)


def validation_study(scene, out_dir, quick: bool = False, workers: int | None = None,
                     only_groups=None, strain: float = 10.0, dt: float | None = None,
                     log=print, scheduler=None, force: bool = False) -> pd.DataFrame:
    """Run (or continue) the validation study and rebuild its figures.

    Every run is one task of :func:`lubdyn.batch.run_batch` (a local dask cluster of
    ``workers`` processes by default, ``scheduler`` for an existing one,
    ``"inline"`` for this process); each finished row goes to ``results.csv`` at
    once, with the :func:`~lubdyn.batch.keys.scene_key` of its scene. Completed
    runs of the same scene are skipped unless ``force``.

    Examples
    --------
    >>> from lubdyn.studies.validation import validation_study      # doctest: +SKIP
    >>> df = validation_study("examples/shear_phi040.toml", "/tmp/val",
    ...                       quick=True)                        # doctest: +SKIP
    """
    from ..batch.runner import BatchTask, run_batch
    from ..scene import load_scene

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = copy.deepcopy(load_scene(scene).resolved)
    runs = plan(quick, strain=strain, dt=dt)
    if only_groups:
        runs = [r for r in runs if r["group"] in only_groups]
    results_path = out / "results.csv"
    rows = {}
    if results_path.exists():
        for rec in pd.read_csv(results_path, dtype={"scene_key": str}).to_dict("records"):
            rows[run_id(rec)] = rec
    # the cheap runs first (small N), so results appear early
    runs = sorted(runs, key=lambda r: r["phi"] * r["box"] ** 3)
    tasks = [BatchTask(id=run_id(r), fn=_one, arg=(base, r, str(out / "runs" / run_id(r)), force),
                       key=scene_key(load_scene(scene_for(base, r)).resolved),
                       describe=run_id(r)) for r in runs]

    def done(task):
        rec = rows.get(task.id)
        return rec if rec is not None and _stored(rec, task.key) else None

    def record(task, row):
        rows[task.id] = {**row, "scene_key": task.key}
        df = pd.DataFrame(list(rows.values()))
        atomic_write_text(results_path, df.to_csv(index=False))
        log(f"  {task.id}: {row.get('status')} eta_r = {row.get('eta_r', math.nan):.4g}"
            f" ± {row.get('eta_r_err', math.nan):.2g} ({row.get('wall_time_s', 0) or 0:.0f} s)")

    def failed(task, message):
        return {**task.arg[1], "status": "failed", "error": message}

    run_batch(tasks, on_record=record, done=done, force=force, failed=failed,
              summary=lambda r: (r.get("status"), r.get("error")), scheduler=scheduler,
              n_workers=workers, progress=False, name="validation", prefix="lubdyn study",
              unit="run")
    df = pd.DataFrame(list(rows.values())) if rows else pd.DataFrame()
    if len(df):
        make_figures(df, out)
    return df


def _reference():
    here = Path(__file__).resolve()
    for cand in [here.parents[3] / "docs" / "validation" / "rheology_reference.csv",
                 here.parents[4] / "shared" / "reference" / "rheology_reference.csv"]:
        if cand.exists():
            return pd.read_csv(cand, comment="#")
    return None


def make_figures(df: pd.DataFrame, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = df[df["status"] == "completed"].copy()
    if not len(df):
        return
    ref = _reference()
    main = df[(df["rc"] == 3.0) & (df["box"] == df["box"].max()) & (df["tolerance"] == 1e-3)]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    phis = np.linspace(0.0, 0.5, 200)
    for ax, q in zip(axes, ("eta_r", "N1", "N2"), strict=True):
        for (rc, box, dt), g in df[df["tolerance"] == 1e-3].groupby(["rc", "box", "dt"]):
            g = g.sort_values("phi")
            y = g[q] + (1.0 if q == "eta_r" else 0.0)
            ax.errorbar(g["phi"], y, yerr=g.get(q + "_err"), marker="o", capsize=2,
                        label=f"lubdyn rc={rc:g}, box {box:g}, dt {dt:g}")
        if ref is not None:
            for series, r in ref[ref["quantity"] == q].groupby("series"):
                ax.plot(r["phi"], r["value"], "s--", mfc="none", label=series)
        if q == "eta_r":
            ax.plot(phis, krieger_dougherty(phis), "k:", label="Krieger-Dougherty (0.64)")
            ax.plot(phis, zarraga(phis), "k-.", label="Zarraga et al. fit")
            ax.set_yscale("log")
            ax.set_ylabel("relative viscosity (1 + particle eta_r)")
        else:
            ax.set_ylabel(q)
        ax.set_xlabel("phi")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "rheology.png", dpi=130)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for (rc, box, dt), g in df[df["tolerance"] == 1e-3].groupby(["rc", "box", "dt"]):
        g = g.sort_values("phi")
        lab = f"rc={rc:g}, box {box:g}, dt {dt:g}"
        if "n_neigh" in g:
            axes[0].plot(g["phi"], g["n_neigh"], "o-", label=lab)
        if "slip" in g:
            axes[1].plot(g["phi"], 1 - g["slip"], "o-", label=lab)
        if "eta_r_wall" in g:
            axes[2].plot(g["phi"], g["eta_r_wall"], "o-", label=lab + " wall")
            axes[2].plot(g["phi"], g["eta_r_in"], "x--", label=lab + " bulk (input rate)")
    axes[0].set_ylabel("mean interacting neighbours")
    axes[1].set_ylabel("gdot_eff / gdot_in")
    axes[2].set_ylabel("eta_r: wall stress vs bulk")
    for ax in axes:
        ax.set_xlabel("phi")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "neighbours_slip_wall.png", dpi=130)
    plt.close(fig)

    tol = df[(df["rc"] == 3.0) & (df["box"] == df["box"].max())]
    tol = tol[tol["dt"] == tol.loc[tol["group"] == "tolerance", "dt"].max()] \
        if (tol["group"] == "tolerance").any() else tol
    if tol["tolerance"].nunique() > 1:
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
        ref = tol[tol["tolerance"] == 1e-3].set_index("phi")
        for t, g in tol.groupby("tolerance"):
            g = g.sort_values("phi")
            axes[0].errorbar(g["phi"], g["eta_r"], yerr=g.get("eta_r_err"), marker="o",
                             label=f"tol {t:g}")
            if t == 1e-3:
                continue
            g = g[g["phi"].isin(ref.index)]
            r = ref.loc[g["phi"]]
            rel = 100 * (g["eta_r"].to_numpy() / r["eta_r"].to_numpy() - 1)
            err = 100 * np.hypot(g["eta_r_err"].to_numpy(), r["eta_r_err"].to_numpy()) \
                / r["eta_r"].to_numpy()
            shift = 0.004 if t > 1e-3 else -0.004  # side by side, not on top
            axes[1].errorbar(g["phi"] + shift, rel, yerr=err, marker="o", capsize=3,
                             ls="none", label=f"tol {t:g}")
        axes[1].axhline(0.0, color="0.5", lw=0.8)
        axes[0].set_ylabel("eta_r (particle)")
        axes[1].set_ylabel("eta_r against tolerance 1e-3 [%]")
        for ax in axes:
            ax.set_xlabel("phi")
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "tolerance.png", dpi=130)
        plt.close(fig)
    _ = main


def docs_page(out_dir, path) -> str:
    """Write ``docs/validation.md`` from ``results.csv`` and the figures."""
    out = Path(out_dir)
    path = Path(path)
    df = pd.read_csv(out / "results.csv") if (out / "results.csv").exists() else pd.DataFrame()
    rel = out.relative_to(path.parent) if out.is_relative_to(path.parent) else out
    lines = ["# Validation: the rheology of the shear test", "",
             "Reproduce with `lubdyn study validation examples/shear_phi040.toml --out "
             "docs/validation` (runs in `docs/validation/runs/`, finished runs are skipped, "
             "unfinished ones resume from their checkpoint; the figures are redrawn from "
             "`results.csv` alone).", "",
             "Set-up: the paper's simple shear test between walls (eta = 8.46, input rate "
             "0.052875, F0 = 8.4318e-3, tau = 1000, r_delta = 0.001 a), semi-implicit "
             "integrator in its iterated mode (`control = \"fixed\", iterations = 30`, "
             "iteration tolerance 1e-3). Box 32 runs: dt = 5e-3 (fifty times the paper's "
             "1e-4, simulation units) with over-relaxation 1.4; the accuracy-cost study "
             "(docs/accuracy-cost.md) finds this rung within 0.01 % of the converged "
             "reference in eta_r at phi = 0.30, 0.40 and 0.45. Box 16 runs (and the first "
             "box 32 runs at phi <= 0.20, kept for comparison): dt = 1e-3, plain "
             "Gauss-Seidel. Each run to strain 10, averaged from strain 2 on; error bars "
             "are blocking standard errors of the mean.", "",
             "lubdyn's eta_r is the particle stress of the paper's Eq. (33) (lubrication "
             "and repulsion only, in the bulk slab, divided by eta times the *effective* "
             "bulk shear rate); the plots add the solvent's 1 to compare with the "
             "relative viscosity of experiments and correlations.", ""]
    if len(df):
        d = df[df["status"] == "completed"].sort_values(["group", "rc", "box", "dt",
                                                         "tolerance", "phi"])
        lines += ["| group | phi | rc | box | dt | tolerance | N | eta_r | N1 | N2 | "
                  "eta_r (input rate) | eta_r wall | gdot_eff/gdot_in | neighbours | "
                  "s/strain |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        def pm(r, q):
            v = getattr(r, q, math.nan)
            e = getattr(r, q + "_err", math.nan)
            return f"{v:.4g} ± {e:.2g}"

        for r in d.itertuples():
            ratio = 1 - getattr(r, "slip", math.nan)
            sps = (r.wall_time_s / r.strain_done) if getattr(r, "strain_done", 0) else math.nan
            lines.append(f"| {r.group} | {r.phi:.2f} | {r.rc:g} | {r.box:g} | {r.dt:g} | "
                         f"{r.tolerance:g} | {int(r.N)} | "
                         f"{pm(r, 'eta_r')} | {pm(r, 'N1')} | {pm(r, 'N2')} | "
                         f"{getattr(r, 'eta_r_in', math.nan):.4g} | "
                         f"{getattr(r, 'eta_r_wall', math.nan):.4g} | {ratio:.3f} | "
                         f"{getattr(r, 'n_neigh', math.nan):.2f} | {sps:.3g} |")
        missing = [run_id(r) for r in plan() if run_id(r) not in set(run_id(x) for x in
                                                                     d.to_dict("records"))]
        if missing:
            lines += ["", f"Not yet run in this session ({len(missing)} runs): "
                      + ", ".join(f"`{m}`" for m in missing) + "."]
    for fig, cap in (("rheology.png", "eta_r (with the solvent's 1), N1 and N2 against phi, "
                      "over the reference data and correlations"),
                     ("neighbours_slip_wall.png", "mean number of interacting neighbours, "
                      "effective over input shear rate (wall slip), and the wall-stress "
                      "against the bulk-stress viscosity"),
                     ("tolerance.png", "sensitivity to the iteration tolerance: eta_r, and its "
                      "change against tolerance 1e-3 with combined standard errors "
                      "(strain-10 runs; iterations per step in the table below)")):
        if (out / fig).exists():
            lines += ["", f"![{cap}]({rel}/{fig})", "", f"*{cap}.*"]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return str(path)

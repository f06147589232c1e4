"""Critical-load flow curves: eta_r against the stress at phi = 0.50-0.56.

The critical load model of Seto et al. (PRL 111, 218301, 2013) and Mari et al.
(J. Rheol. 58, 1693, 2014): a contact is frictionless while its normal spring force
is below ``F_CL`` and frictional (``mu = 1``, Coulomb bound ``mu (F_n - F_CL)``)
above it. The only scale the model adds to an overdamped suspension is ``F_CL``, so
the rheology depends on the rate through the one number

    gdot* = F_v / F_CL,        F_v = 6 pi eta a^2 gdot   [force]

and the stress through ``sigma* = sigma / sigma_CL`` with ``sigma_CL = F_CL /
(6 pi a^2)`` (``a`` the small radius), so that

    sigma* = (1 + eta_r) gdot*.

Each case is the scene of :mod:`lubdyn.studies.friction_jamming` (Lees-Edwards,
bidisperse 1:1.4 in equal volume fractions, Ball-Melrose lubrication, the repulsion
at ``1e-3 F_v``, contact spring ``k_n = 1e6 F_v/a``) at its fixed rate, with
``mu = 1`` and ``f_cl = F_v / gdot*``: varying ``F_CL`` at a fixed rate is varying
the rate at a fixed ``F_CL`` (rate control at several rates; the run length, time
step and sampling stay those of the jamming study). Two limits close the curve:
``gdot* = 0`` is ``mu = 0`` (no contact reaches the critical load: frictionless)
and ``gdot* = inf`` is ``f_cl = 0`` (constant friction); they are the scenes of the
jamming study's ``mu = 0`` and ``mu = 1`` cases.

A discontinuous (S-shaped) flow curve shows, at imposed rate, as a stress that
falls while the rate grows (``d ln sigma / d ln gdot < 0``; at imposed stress: a
rate that is not monotonic); continuous thickening as ``0 < d ln eta / d ln sigma
< 1`` (see :mod:`lubdyn.studies.flow_curve_report`).

::

    python -m lubdyn.studies.flow_curve --runs RUN_DIR \\
        --table docs/studies/flow_curves/cases.csv --phis 0.50 --strain 2 \\
        [--rates 0 0.02 0.05 0.1 0.3 1 inf] [--box 10.7] [--seed 1] [--inline] [--rebuild]
        [--acceleration none]
    python -m lubdyn.studies.flow_curve_report docs/studies/flow_curves

Every case is one :class:`~lubdyn.batch.BatchTask`; its row is appended to the
table when it finishes, and a case whose scene key already has a row is not run
again.

Examples
--------
>>> c = FlowCase(0.54, 0.1, box=10.7)
>>> con = c.scene()["interactions"][2]
>>> con["mu"], round(con["f_cl"] / FV, 6), c.name
(1.0, 10.0, 'phi0.540_g0.1_L10.7_s1')
>>> FlowCase(0.54, 0.0).scene()["interactions"][2]["mu"]
0.0
>>> FlowCase(0.54, math.inf).scene()["interactions"][2]["f_cl"]
0.0
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

from . import friction_study
from .friction_jamming import FV, case_scene, collect_row, run_case

__all__ = ["FlowCase", "FLOW_FIELDS", "flow_cases", "run_flow_case", "collect_flow_row",
           "build_tasks", "run_study", "rebuild_table", "main"]

#: columns of a flow-curve row (cases.csv)
FLOW_FIELDS = ("case", "phi", "gdot_star", "mu", "f_cl_over_fv", "box", "seed", "N",
               "kn_over_fv", "dt", "strain", "status", "steady", "eta_r", "eta_r_err",
               "eta_r_last_half", "eta_r_last_half_err", "sigma_star", "sigma_star_err",
               "eta_r_contact", "z_contact", "z_friction", "z_sliding",
               "contact_load_max", "min_gap", "cpu_s", "more_strain", "scene_key", "error")


@dataclass(frozen=True)
class FlowCase:
    """One point of a flow curve: volume fraction, ``gdot* = F_v/F_CL`` (0: the
    frictionless limit, inf: constant friction), box [a], packing seed, strain,
    contact stiffness [F_v/a], time step (None: the jamming study's), the
    strain between samples and the acceleration of the iterated step (None: the
    integrator's default, Anderson with contact laws; ``"none"``: the plain
    Gauss-Seidel iteration the runs before that default were made with)."""

    phi: float
    gdot_star: float
    box: float = 10.7
    seed: int = 1
    strain: float = 2.0
    kn: float = 1e6
    dt: float | None = None
    sample_strain: float = 0.02
    acceleration: str | None = None

    @property
    def mu(self) -> float:
        return 0.0 if self.gdot_star == 0.0 else 1.0

    @property
    def f_cl(self) -> float:
        """The critical load [force]."""
        if self.gdot_star == 0.0 or math.isinf(self.gdot_star):
            return 0.0
        return FV / self.gdot_star

    @property
    def name(self) -> str:
        acc = "" if self.acceleration is None else f"_{self.acceleration}"
        return f"phi{self.phi:.3f}_g{self.gdot_star:g}_L{self.box:g}_s{self.seed}{acc}"

    #: the columns of this study's rows (cases.csv)
    fields = FLOW_FIELDS

    def describe(self) -> str:
        return f"phi = {self.phi}, gdot* = {self.gdot_star:g}"

    def collect(self, out, error: str = "") -> dict:
        """The row of this case from its run folder (:func:`collect_flow_row`)."""
        return collect_flow_row(self, out, error)

    def scene(self) -> dict:
        if not (self.gdot_star >= 0.0):
            raise ValueError(f"gdot* must be >= 0 (0: frictionless, inf: constant "
                             f"friction), got {self.gdot_star}")
        sc = case_scene(self.phi, self.mu, self.box, self.seed, self.kn, self.strain,
                        self.sample_strain, self.dt)
        sc["title"] = f"flow_curve_phi{self.phi:.3f}_g{self.gdot_star:g}"
        sc["interactions"][2]["f_cl"] = self.f_cl
        if self.acceleration is not None:
            sc["integrator"]["acceleration"] = self.acceleration
        return sc


def flow_cases(phis, rates, box: float = 10.7, seed: int = 1, strain: float = 2.0,
               kn: float = 1e6, dt: float | None = None,
               acceleration: str | None = None) -> list:
    """The cases of the given volume fractions and rates ``gdot*`` (``dt`` None: the
    jamming study's rule, :func:`~lubdyn.studies.friction_jamming.dt_for`;
    ``acceleration`` None: the integrator's default)."""
    return [FlowCase(float(p), float(g), box, seed, strain, kn, dt,
                     acceleration=acceleration) for p in phis for g in rates]


def run_flow_case(arg) -> dict:
    """Run one case (``arg = (case, out_dir)``) and return its row
    (:func:`~lubdyn.studies.friction_jamming.run_case`, which collects it with
    :func:`collect_flow_row`)."""
    return run_case(arg)


def collect_flow_row(case: FlowCase, out, error: str = "") -> dict:
    """The row of a case from its run folder: the jamming study's row
    (:func:`~lubdyn.studies.friction_jamming.collect_row`: steady mean when
    lubdyn's steady test finds one, else the last-half mean) plus the rate, the
    critical load, ``z_sliding``, the strain lubdyn's steady test still asks for
    (``more_strain``; empty when steady) and ``sigma* = (1 + eta_r) gdot*`` of the value
    used (steady mean if detected, else last half)."""
    import pandas as pd

    row = collect_row(case, out, error)
    row = {k: row.get(k, "") for k in FLOW_FIELDS}
    row.update(gdot_star=case.gdot_star, mu=case.mu, f_cl_over_fv=case.f_cl / FV)
    summ = Path(out) / "summary.json"
    if summ.exists():
        more = (json.loads(summ.read_text()).get("steady") or {}).get("more_strain")
        row["more_strain"] = "" if more is None else float(more)
    obs = Path(out) / "observables.csv"
    if obs.exists():
        df = pd.read_csv(obs)
        if len(df) and "z_sliding" in df:
            half = df[df["strain"] >= 0.5 * df["strain"].max()]
            row["z_sliding"] = float(half["z_sliding"].mean())
    steady = row["steady"] is True and row["eta_r"] != ""
    eta = row["eta_r"] if steady else row["eta_r_last_half"]
    err = row["eta_r_err"] if steady else row["eta_r_last_half_err"]
    if eta != "" and math.isfinite(float(eta)) and math.isfinite(case.gdot_star):
        row["sigma_star"] = (1.0 + float(eta)) * case.gdot_star
        row["sigma_star_err"] = float(err) * case.gdot_star if err != "" else ""
    return row


def build_tasks(cases, runs_dir) -> list:
    """One :class:`~lubdyn.batch.BatchTask` per case
    (:func:`lubdyn.studies.friction_study.build_tasks`)."""
    return friction_study.build_tasks(cases, runs_dir)


def run_study(cases, runs_dir, table, scheduler=None, workers: int = 1,
              force: bool = False, progress: bool = True) -> dict:
    """Run the cases not yet in ``table`` (by scene key) and append their rows
    (:func:`lubdyn.studies.friction_study.run_study`)."""
    return friction_study.run_study(cases, runs_dir, table, scheduler=scheduler,
                                    workers=workers, force=force, progress=progress,
                                    name="flow_curve")


def rebuild_table(cases, runs_dir, table) -> list:
    """Write ``table`` anew from the run folders of ``cases`` that exist (e.g. after
    the row format changed); returns the rows."""
    return friction_study.rebuild_table(cases, runs_dir, table)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubdyn.studies.flow_curve",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--runs", required=True, help="folder for the run folders")
    ap.add_argument("--table", required=True, help="cases.csv to append to")
    ap.add_argument("--phis", type=float, nargs="+", default=[0.50])
    ap.add_argument("--rates", type=float, nargs="+",
                    default=[0.0, 0.02, 0.05, 0.1, 0.3, 1.0, math.inf],
                    help="gdot* = F_v/F_CL (0: frictionless, inf: constant friction)")
    ap.add_argument("--box", type=float, default=10.7)
    ap.add_argument("--strain", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kn", type=float, default=1e6, help="contact stiffness [F_v/a]")
    ap.add_argument("--dt", type=float, default=None,
                    help="time step of every case (default: 5e-3 up to phi 0.52, 2e-3 above)")
    ap.add_argument("--acceleration", choices=("anderson", "none"), default=None,
                    help="acceleration of the iterated step (default: the integrator's, "
                         "anderson with contact laws; none: plain Gauss-Seidel)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--inline", action="store_true", help="run in this process")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--rebuild", action="store_true",
                    help="only rewrite the table from the existing run folders")
    a = ap.parse_args(argv)
    cases = flow_cases(a.phis, a.rates, a.box, a.seed, a.strain, a.kn, a.dt, a.acceleration)
    if a.rebuild:
        rows = rebuild_table(cases, a.runs, a.table)
        print(f"{len(rows)} rows written to {a.table}")
        return 0
    run_study(cases, a.runs, a.table, scheduler="inline" if a.inline else None,
              workers=a.workers, force=a.force)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

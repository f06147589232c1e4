"""Stress-controlled critical-load flow curves: the rate against the imposed stress.

The companion of :mod:`lubdyn.studies.flow_curve` (rate control) with the shear
stress imposed instead (``[flow] shear_stress``: the Lees-Edwards rate follows the
stress by feedback, docs/stress-control.md), so that an S-shaped flow curve, a
rate that falls while the stress grows, can be held.

Scales. The critical load ``F_CL`` is the model's only force scale, and the reduced
stress and rate are those of the rate-controlled study,

    sigma* = sigma / sigma_CL,   sigma_CL = F_CL / (6 pi a^2)   [force/length^2]
    gdot*  = 6 pi eta a^2 gdot / F_CL = sigma* / (1 + eta_r),

with ``a`` the small radius (``sigma_CL`` is ``F_CL / a^2`` divided by 6 pi), so the
points of both studies lie on one set of axes. As there the model is held in its
rigid-contact limit and one scale is varied: every case of a volume fraction
imposes the same stress ``sigma_ref(phi) = eta GDOT E_ref(phi)`` and sets
``F_CL = 6 pi a^2 sigma_ref / sigma*``. ``E_ref`` is a guess of ``1 + eta_r``
(:func:`e_ref`) that only chooses the scales: the rate then stays near the jamming
study's ``GDOT``, so its time step, contact stiffness ``1e6 F_v/a`` and repulsion
``1e-3 F_v`` (``F_v = 6 pi eta a^2 GDOT``) and sampling carry over. The iteration
tolerance is the default ``1e-3`` of the integrator's reference rate, which under
stress control is the solvent's ``sigma/eta``: ``E_ref`` times looser than the
rate-controlled study's (docs/friction.md says what that changes). The run length
is given in steps for the strain the run would reach at ``1 + eta_r = E_ref``; the
strain reached is an output.

Two options make a case match the rate-controlled study more closely where the
viscosity changes by much along a curve: ``e_guess`` replaces ``E_ref(phi)`` for that
case (a guess of ``1 + eta_r`` at that ``phi`` and ``sigma*``, e.g. read off the
rate-controlled curve, so that the rate, and with it every scale above, stays near
``GDOT`` at every stress), and ``rate_tol`` gives the iteration tolerance in units
of ``GDOT a`` as the rate-controlled study does (the scene's
``iteration_tolerance = rate_tol * eta GDOT / sigma = rate_tol / E``), instead of in
units of the solvent's rate. A fresh case starts at rest with the controller at the
solvent's rate ``sigma/eta = E GDOT``; ``start_rate`` starts it at ``start_rate *
GDOT`` instead (the rate it settles at if ``1 + eta_r = E``): with ``E`` in the
hundreds the solvent's rate makes strain 0.1 in the first step and an overlap.

Chains. A case may start from the final state of another (``after``): positions,
velocities, Lees-Edwards offset, contact history, the controller's rate, the
integrator's warm start and the neighbour list, from the other run's final
checkpoint, with the samples and the strain counter reset
(:func:`seed_checkpoint`). :func:`sweep_cases` builds one sweep up (from the fresh
run at the lowest stress) and down (from the top of the up sweep).

::

    python -m lubdyn.studies.stress_flow --runs RUN_DIR \\
        --table docs/studies/stress_flow/cases.csv --phis 0.56 0.598 [--sweep 0.58] \\
        [--stresses 0.1 0.3 0.7 1.5 3 10] [--strain 1.5] [--chain-strain 1] [--inline]
    python -m lubdyn.studies.stress_flow_report docs/studies/stress_flow

Every case is one :class:`~lubdyn.batch.BatchTask`; its row is appended to the
table when it finishes, and a case whose key already has a row is not run again
(a chained case first runs the cases it starts from if their folders are not
finished).

Examples
--------
>>> c = StressCase(0.58, 1.5)
>>> sc = c.scene()
>>> round(sc["flow"]["shear_stress"] / (ETA * GDOT), 3) == round(e_ref(0.58), 3)
True
>>> round(sc["interactions"][2]["f_cl"] * c.sigma_star / (6 * math.pi * c.sigma), 12)
1.0
>>> up = sweep_cases(0.58, (0.1, 1.0, 10.0))
>>> [(x.name, x.after.name if x.after else None) for x in up][3:4]
[('phi0.580_S1_L10.7_s1_down', 'phi0.580_S10_L10.7_s1_up')]
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..batch import BatchTask, run_batch, scene_key
from .friction_jamming import ETA, GDOT, append_row, case_scene, read_rows
from .stress_flow_start import seed_checkpoint, start_at_rate

__all__ = ["STRESSES", "STRESS_FIELDS", "StressCase", "e_ref", "eref_map", "stress_cases",
           "continued_cases",
           "sweep_cases", "seed_checkpoint", "start_at_rate", "run_stress_case", "run_study",
           "main"]

#: the imposed stresses sigma* of a curve
STRESSES = (0.1, 0.3, 0.7, 1.5, 3.0, 10.0)


def e_ref(phi: float) -> float:
    """A guess of ``1 + eta_r`` at ``phi`` that sets the study's scales (not a
    result): 45 at phi = 0.56, the middle of the rate-controlled curve there,
    growing as ``(0.66 - phi)^-2``."""
    return 45.0 * (0.10 / (0.66 - float(phi))) ** 2


@dataclass(frozen=True)
class StressCase:
    """One point: volume fraction, ``sigma* = sigma/sigma_CL`` (inf: constant
    friction), box [a], packing seed, strain (at ``E_ref``), contact stiffness
    [F_v/a], time step (None: the jamming study's), strain between samples, the
    case whose final state it starts from (None: a fresh packing) and the branch
    label (``fresh``, ``up``, ``down``, ``cont``: a continued fresh run)."""

    phi: float
    sigma_star: float
    box: float = 10.7
    seed: int = 1
    strain: float = 1.5
    kn: float = 1e6
    dt: float | None = None
    sample_strain: float = 0.02
    after: StressCase | None = None
    branch: str = "fresh"
    e_guess: float | None = None
    rate_tol: float | None = None
    start_rate: float | None = None

    @property
    def e_scale(self) -> float:
        """The guess of ``1 + eta_r`` that sets the stress: ``e_guess``, else
        :func:`e_ref`."""
        return e_ref(self.phi) if self.e_guess is None else float(self.e_guess)

    @property
    def sigma(self) -> float:
        """The imposed total shear stress ``eta GDOT E`` [force/length^2]."""
        return ETA * GDOT * self.e_scale

    @property
    def f_cl(self) -> float:
        """The critical load [force]: ``6 pi a^2 sigma / sigma*`` (0 for inf)."""
        return 0.0 if math.isinf(self.sigma_star) else 6.0 * math.pi * self.sigma / self.sigma_star

    @property
    def name(self) -> str:
        tail = "" if self.branch == "fresh" else f"_{self.branch}"
        return f"phi{self.phi:.3f}_S{self.sigma_star:g}_L{self.box:g}_s{self.seed}{tail}"

    def describe(self) -> str:
        return f"phi = {self.phi}, sigma* = {self.sigma_star:g} ({self.branch})"

    def scene(self) -> dict:
        if not (self.sigma_star > 0.0):
            raise ValueError(f"sigma* must be > 0 (inf: constant friction), got "
                             f"{self.sigma_star}")
        if self.e_guess is not None and not (math.isfinite(self.e_guess)
                                             and self.e_guess >= 1.0):
            raise ValueError(f"e_guess is a guess of 1 + eta_r and must be >= 1, got "
                             f"{self.e_guess}")
        if self.rate_tol is not None and not (self.rate_tol > 0.0):
            raise ValueError(f"rate_tol must be > 0, got {self.rate_tol}")
        if self.start_rate is not None and not (0.0 < self.start_rate <= self.e_scale):
            raise ValueError(f"start_rate (in units of GDOT) must be in (0, E = "
                             f"{self.e_scale:g}] (E GDOT is the solvent's rate), got "
                             f"{self.start_rate}")
        sc = case_scene(self.phi, 1.0, self.box, self.seed, self.kn, self.strain,
                        self.sample_strain, self.dt)
        if self.rate_tol is not None:
            sc["integrator"]["iteration_tolerance"] = float(self.rate_tol) / self.e_scale
        dt = sc["integrator"]["dt"]
        sc["title"] = f"stress_flow_phi{self.phi:.3f}_S{self.sigma_star:g}"
        sc["flow"] = {"shear_stress": self.sigma}
        sc["run"] = {"steps": int(math.ceil(self.strain / (GDOT * dt) - 1e-9))}
        sc["interactions"][2]["f_cl"] = self.f_cl
        return sc

    def key(self) -> str:
        """The scene key, and for a chained case that of the case it starts from."""
        sc = self.scene()
        if self.after is None:
            if self.start_rate is not None:
                return scene_key({**sc, "start_rate": float(self.start_rate) * GDOT})
            return scene_key(sc)
        return scene_key({**sc, "start_after": self.after.key()})


def _opts(phi, s, eref, dt, rate_tol, start_rate=None) -> dict:
    """The optional fields of a case at ``(phi, sigma*)``: ``eref`` maps ``sigma*``
    (or ``(phi, sigma*)``) to ``e_guess`` (None or missing: ``E_ref(phi)``)."""
    e = None
    if eref is not None:
        e = eref.get((float(phi), float(s)), eref.get(float(s)))
    return {"e_guess": None if e is None else float(e), "dt": dt, "rate_tol": rate_tol,
            "start_rate": start_rate}


def stress_cases(phis, stresses=STRESSES, box: float = 10.7, seed: int = 1,
                 strain: float = 1.5, kn: float = 1e6, eref: dict | None = None,
                 dt: float | None = None, rate_tol: float | None = None,
                 start_rate: float | None = None) -> list:
    """Fresh-packing cases of the given volume fractions and stresses (contact
    stiffness ``kn`` [F_v/a]; ``eref``, ``dt``, ``rate_tol``, ``start_rate``: see
    :func:`_opts` and :class:`StressCase`)."""
    return [StressCase(float(p), float(s), box, seed, strain, float(kn),
                       **_opts(p, s, eref, dt, rate_tol, start_rate))
            for p in phis for s in stresses]


def sweep_cases(phi: float, stresses=STRESSES, box: float = 10.7, seed: int = 1,
                strain: float = 1.5, chain_strain: float | None = None,
                eref: dict | None = None, dt: float | None = None,
                rate_tol: float | None = None, start_rate: float | None = None) -> list:
    """The fresh case at the lowest stress (from ``start_rate``), then one sweep up
    (each stress from the previous one's final state, and its rate) and back down
    to the lowest stress."""
    s = sorted(float(x) for x in stresses)
    cs = strain if chain_strain is None else chain_strain
    p = float(phi)
    out = [StressCase(p, s[0], box, seed, strain,
                      **_opts(p, s[0], eref, dt, rate_tol, start_rate))]
    for x in s[1:]:
        out.append(StressCase(p, x, box, seed, cs, after=out[-1], branch="up",
                              **_opts(p, x, eref, dt, rate_tol)))
    for x in reversed(s[:-1]):
        out.append(StressCase(p, x, box, seed, cs, after=out[-1], branch="down",
                              **_opts(p, x, eref, dt, rate_tol)))
    return out


def continued_cases(cases, strain: float) -> list:
    """For each case, one more at the same stress that continues its final state for
    ``strain`` (at ``E``) more, branch ``cont``: a later window of the same run, to
    see whether its mean still moves.

    >>> [(c.branch, c.after.name) for c in continued_cases([StressCase(0.57, 1.0)], 1.0)]
    [('cont', 'phi0.570_S1_L10.7_s1')]
    """
    from dataclasses import replace

    return [replace(c, strain=float(strain), after=c, branch="cont") for c in cases]


def eref_map(phis, stresses, values) -> dict | None:
    """The ``eref`` of :func:`stress_cases` from the command line: no values (None),
    one value for every case, one per stress, or one per (phi, stress) (phi-major).

    >>> eref_map([0.57], [1.0, 3.0], [50, 200])
    {1.0: 50.0, 3.0: 200.0}
    """
    if not values:
        return None
    vals = [float(v) for v in values]
    st = [float(s) for s in stresses]
    if len(vals) == 1:
        return dict.fromkeys(st, vals[0])
    if len(vals) == len(st):
        return dict(zip(st, vals, strict=True))
    if len(vals) == len(st) * len(phis):
        return {(float(p), s): vals[i * len(st) + j] for i, p in enumerate(phis)
                for j, s in enumerate(st)}
    raise ValueError(f"--eref takes 1, {len(st)} (one per stress) or {len(st) * len(phis)} "
                     f"(one per phi and stress) values, got {len(vals)}")


#: columns of a row (cases.csv)
STRESS_FIELDS = ("case", "phi", "branch", "after", "sigma_star", "sigma", "f_cl", "box",
                 "seed", "N", "dt", "steps", "strain", "status", "steady", "more_strain",
                 "gdot", "gdot_err", "gdot_star", "gdot_star_err", "one_plus_eta_r",
                 "one_plus_eta_r_err", "eta_r_samples", "stress_dev_mean", "stress_dev_max",
                 "stress_within_2pct", "z_contact", "z_friction", "z_sliding",
                 "contact_load_max", "min_gap", "cpu_s", "key", "error")


def _finished_folder(case: StressCase, out: Path) -> bool:
    mark, summ = out / "case.json", out / "summary.json"
    if not (mark.exists() and summ.exists()):
        return False
    return (json.loads(mark.read_text()).get("key") == case.key()
            and json.loads(summ.read_text()).get("status") in ("completed", "unstable"))


def run_stress_case(arg) -> dict:
    """Run one case (``arg = (case, runs_dir)``) unless its folder holds it finished,
    first the cases it starts from; return its row (:func:`collect_stress_row`)."""
    from ..errors import LubdynError
    from ..runner import run_scene
    from .stress_flow_rows import collect_stress_row

    case, runs = arg
    out = Path(runs) / case.name
    error = ""
    if not _finished_folder(case, out):
        try:
            sc = case.scene()
            if case.after is not None:
                prev = run_stress_case((case.after, runs))
                if prev["status"] != "completed":
                    raise LubdynError(f"the run it starts from, {case.after.name}, "
                                      f"ended {prev['status']}")
                for f in out.glob("*"):
                    if f.is_file():
                        f.unlink()
                seed_checkpoint(Path(runs) / case.after.name, sc, out, sc["run"]["steps"])
                run_scene(sc, out, progress=False, resume=True)
            elif case.start_rate is not None:
                start_at_rate(sc, out, case.start_rate * GDOT)
                run_scene(sc, out, progress=False, resume=True)
            else:
                run_scene(sc, out, progress=False, overwrite=True)
        except LubdynError as exc:  # a scene error, or an instability (samples on disk)
            error = f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
        out.mkdir(parents=True, exist_ok=True)
        (out / "case.json").write_text(json.dumps(
            {"key": case.key(), "after": case.after.name if case.after else None}))
    return collect_stress_row(case, out, error)


def run_study(cases, runs_dir, table, scheduler=None, workers: int = 1,
              force: bool = False, progress: bool = True) -> dict:
    """Run the cases not yet in ``table`` (by key) and append their rows."""
    table = Path(table)
    table.parent.mkdir(parents=True, exist_ok=True)
    by_key = {r["key"]: r for r in read_rows(table)
              if r.get("status") in ("completed", "unstable")}
    tasks = [BatchTask(id=c.name, fn=run_stress_case, arg=(c, str(runs_dir)), key=c.key(),
                       describe=c.describe()) for c in cases]
    return run_batch(tasks, on_record=lambda t, rec: append_row(table, rec, STRESS_FIELDS),
                     done=lambda t: by_key.get(t.key), force=force, scheduler=scheduler,
                     n_workers=workers, progress=progress, name="stress_flow",
                     prefix="lubdyn study stress_flow", unit="case",
                     summary=lambda r: ("completed" if r.get("status") == "completed"
                                        else str(r.get("status")), r.get("error") or None))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubdyn.studies.stress_flow",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--runs", required=True, help="folder for the run folders")
    ap.add_argument("--table", required=True, help="cases.csv to append to")
    ap.add_argument("--phis", type=float, nargs="+", default=[0.58])
    ap.add_argument("--stresses", type=float, nargs="+", default=list(STRESSES),
                    help="sigma* = sigma/sigma_CL, sigma_CL = F_CL/(6 pi a^2)")
    ap.add_argument("--sweep", type=float, nargs="*", default=[],
                    help="volume fractions of an up and down sweep (chained), run first")
    ap.add_argument("--box", type=float, default=10.7)
    ap.add_argument("--strain", type=float, default=1.5)
    ap.add_argument("--chain-strain", type=float, default=None)
    ap.add_argument("--continue-strain", type=float, default=None,
                    help="also continue each fresh case (of --phis) for this strain "
                         "(branch 'cont')")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--kn", type=float, default=1e6,
                    help="contact stiffness [F_v/a] of the fresh cases (not of sweeps)")
    ap.add_argument("--eref", type=float, nargs="+", default=None,
                    help="guesses of 1 + eta_r that set the stress (sigma = eta GDOT E): "
                         "one, one per stress, or one per phi and stress (default: "
                         "E_ref(phi))")
    ap.add_argument("--dt", type=float, default=None,
                    help="time step (default: the jamming study's)")
    ap.add_argument("--rate-tol", type=float, default=None,
                    help="iteration tolerance in units of GDOT a (default: the "
                         "integrator's 1e-3 of sigma/eta)")
    ap.add_argument("--start-rate", type=float, default=None,
                    help="the controller's first rate in a fresh case, in units of GDOT "
                         "(default: the solvent's sigma/eta)")
    ap.add_argument("--inline", action="store_true", help="run in this process")
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args(argv)
    try:
        eref = eref_map(list(dict.fromkeys(a.sweep + a.phis)), a.stresses, a.eref)
    except ValueError as exc:
        ap.error(str(exc))
    opts = {"eref": eref, "dt": a.dt, "rate_tol": a.rate_tol, "start_rate": a.start_rate}
    cases, seen = [], set()
    for p in a.sweep:  # each sweep starts from the fresh case at the lowest stress
        cases += stress_cases([p], a.stresses, a.box, a.seed, a.strain, **opts)
        cases += sweep_cases(p, a.stresses, a.box, a.seed, a.strain, a.chain_strain,
                             **opts)
    fresh = stress_cases(a.phis, a.stresses, a.box, a.seed, a.strain, a.kn, **opts)
    cases += fresh
    if a.continue_strain:
        cases += continued_cases(fresh, a.continue_strain)
    cases = [c for c in cases if not (c.name in seen or seen.add(c.name))]
    run_study(cases, a.runs, a.table, scheduler="inline" if a.inline else None,
              workers=1, force=a.force)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

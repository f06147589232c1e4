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

import copy
import json
import math
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InstabilityError
from ..io.atomic import atomic_write_text
from .common import clip_text

__all__ = ["INTEGRATORS", "LADDER", "Case", "cases", "case_by_name", "initial_state",
           "run_rung", "run_ladder", "stability_study", "summarise", "markdown_report"]

#: the paper's shear-test parameters (reduced units: a = 1, density 1)
ETA = 8.46
GDOT = 0.052875
F0 = 8.4318e-3
TAU = 1000.0

#: time steps tried, smallest first; a ladder stops at its first failure
LADDER = (1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3)

#: full study: semi-implicit ladders start here (their rungs below 1e-3 cost up to
#: max_steps steps each; a failure there shows as "< start" in the table)
FULL_START = {"si_iterated": 2e-4, "si_published": 2e-4}

#: the integrators compared: name -> integrator table (without dt)
INTEGRATORS: dict[str, dict] = {
    "si_iterated": {"type": "semi_implicit", "control": "fixed", "iterations": 30,
                    "tolerance": 1e-3, "relaxation": 1.4},
    "si_published": {"type": "semi_implicit", "control": "monitored", "iterations": 1,
                     "tolerance": 1e-3},
    "velocity_verlet": {"type": "velocity_verlet"},
    "euler": {"type": "euler"},
}

INTEGRATOR_LABELS = {
    "si_iterated": "semi-implicit, iterated (fixed, <= 30 it., omega 1.4)",
    "si_published": "semi-implicit, as published (monitored, 1 it.)",
    "velocity_verlet": "Velocity-Verlet",
    "euler": "forward Euler",
}

FAILURE_KINDS = {"particle overlap": "overlap", "non-finite velocity": "nan",
                 "runaway speed": "runaway", "particle crossed a wall": "wall_crossing"}


# ---------------------------------------------------------------------------- cases


@dataclass
class Case:
    """One hard case.

    ``scene`` is a scene dict without ``integrator`` (filled per rung); ``prepare``
    optionally edits the initial state built from it; the run length is ``strain``
    (sheared) or ``time`` (quiescent), capped at ``max_steps`` steps.
    """

    name: str
    description: str
    scene: dict
    strain: float | None = None
    time: float | None = None
    max_steps: int = 100_000
    speed_limit: float | None = None
    prepare: str | None = None
    #: analytic equilibrium gap of a pressed pair (reported), and whether the gap
    #: must approach it from above
    h_eq: float | None = None
    from_above: bool = False
    #: a run reaching this time must end within 1 % of h_eq (pressed pair)
    settle_time: float | None = None
    quick: bool = False
    tags: dict = field(default_factory=dict)

    def steps(self, dt: float) -> int:
        rate = abs(float(self.scene.get("flow", {}).get("shear_rate", 0.0)))
        if self.strain is not None:
            n = math.ceil(self.strain / (rate * dt) - 1e-9)
        else:
            n = math.ceil(self.time / dt - 1e-9)
        return int(max(1, min(n, self.max_steps)))


def _interactions(f0=F0, reg=1e-3, walls=True, eta=None):
    lub = {"type": "lubrication", "cutoff": 3.0, "regularisation": reg}
    if eta is not None:
        lub["viscosity"] = eta
    out = [lub, {"type": "repulsion", "f0": f0, "tau": TAU, "cutoff": 3.0}]
    if walls:
        out.append({"type": "wall_lubrication", "regularisation": reg})
    return out


def _suspension(L, phi=None, seed=0, f0=F0, reg=1e-3, radii=None) -> dict:
    part = {"seed": seed, "min_gap": 0.01, "rotation": True, "initial_velocity": "linear"}
    if radii is None:
        part["phi"] = phi
    else:
        part["n"] = len(radii)
        part["radius"] = [float(r) for r in radii]
    return {"box": {"lengths": [float(L)] * 3, "boundary": "walls"},
            "flow": {"shear_rate": GDOT}, "fluid": {"viscosity": ETA}, "particles": part,
            "interactions": _interactions(f0, reg), "observables": [],
            "output": {"checkpoint_every": 0, "plots": False}}


def _scaled_radii(base: np.ndarray, L: float, phi: float) -> np.ndarray:
    """``base`` times the common factor that makes them fill ``phi`` of an L^3 box."""
    vol = 4.0 / 3.0 * math.pi * float(np.sum(base ** 3))
    return base * (phi * L ** 3 / vol) ** (1.0 / 3.0)


def _bidisperse(L, phi, ratio=1.4) -> np.ndarray:
    per_pair = 4.0 / 3.0 * math.pi * (1.0 + ratio ** 3)
    half = max(1, int(round(phi * L ** 3 / per_pair)))
    base = np.array([1.0] * half + [ratio] * half)
    # interleave so that both sizes are spread over the packing's initial placement
    base = base.reshape(2, half).T.reshape(-1)
    return _scaled_radii(base, L, phi)


def _polydisperse(L, phi, lo=2.0 / 3.0, hi=4.0 / 3.0, seed=11) -> np.ndarray:
    mean_r3 = (hi ** 4 - lo ** 4) / (4.0 * (hi - lo))
    n = max(2, int(round(phi * L ** 3 / (4.0 / 3.0 * math.pi * mean_r3))))
    base = np.random.default_rng(seed).uniform(lo, hi, n)
    base[0], base[1] = lo, hi  # the full 1:2 range is present
    return _scaled_radii(base, L, phi)


def _pair_sheared(gap, L=10.0) -> dict:
    # compressional axis of u_x = gdot z: e = (1, 0, -1)/sqrt(2) (the pair approaches)
    e = np.array([1.0, 0.0, -1.0]) / math.sqrt(2.0)
    c = np.full(3, L / 2)
    d = 0.5 * (2.0 + gap) * e
    pos = [list(map(float, c - d)), list(map(float, c + d))]
    return {"box": {"lengths": [L] * 3, "boundary": "lees_edwards"},
            "flow": {"shear_rate": GDOT}, "fluid": {"viscosity": ETA},
            "particles": {"positions": pos, "rotation": True, "initial_velocity": "linear"},
            "interactions": _interactions(walls=False), "observables": [],
            "output": {"checkpoint_every": 0, "plots": False}}


def _pair_pressed(gap, force, eta=ETA, reg=1e-3, L=10.0) -> dict:
    c = L / 2
    pos = [[c, c, c - 1.0 - gap / 2], [c, c, c + 1.0 + gap / 2]]
    inter = [{"type": "lubrication", "cutoff": 3.0, "regularisation": reg},
             {"type": "repulsion", "f0": F0, "tau": TAU, "cutoff": 3.0},
             {"type": "constant_force", "particles": [0, 1],
              "forces": [[0.0, 0.0, force], [0.0, 0.0, -force]]}]
    return {"box": {"lengths": [L] * 3, "boundary": "none"}, "fluid": {"viscosity": eta},
            "particles": {"positions": pos, "rotation": False, "initial_velocity": "rest"},
            "interactions": inter, "observables": [],
            "output": {"checkpoint_every": 0, "plots": False}}


def repulsion_equilibrium(force: float, f0: float = F0, tau: float = TAU,
                          a_e: float = 1.0) -> float:
    """Gap at which the DLVO repulsion balances ``force``: ``f(h*) = force``."""
    return a_e * math.log1p(f0 * tau / force) / tau


def _speed(force, eta, a=1.0):
    return force / (6.0 * math.pi * eta * a)


def cases(quick: bool = False) -> list[Case]:
    """The hard cases; ``quick`` shrinks boxes and run lengths (CI and plumbing)."""
    out: list[Case] = []
    susp_steps = 300 if quick else 100_000
    pair_steps = 1000 if quick else 100_000
    box = {16: 8.0, 32: 10.0} if quick else {16: 16.0, 32: 32.0}
    for L in (16, 32):
        for phi in (0.45, 0.50):
            out.append(Case(f"susp_phi{phi:.2f}_L{L}",
                            f"phi = {phi:.2f} between walls, box {box[L]:g}",
                            _suspension(box[L], phi, seed=1), strain=5.0,
                            max_steps=susp_steps, tags={"box": box[L], "phi": phi}))
    for gap in (1e-3, 1e-4):
        out.append(Case(f"pair_gap{gap:.0e}_sheared",
                        f"two spheres at gap {gap:g} on the compressional axis, Lees-Edwards",
                        _pair_sheared(gap), strain=5.0, max_steps=pair_steps,
                        tags={"gap": gap}))
    force = 20.0
    for gap in (1e-3, 1e-4):
        out.append(Case(f"pair_gap{gap:.0e}_pressed",
                        f"two spheres at gap {gap:g} pressed by F = {force:g}",
                        _pair_pressed(gap, force), time=10.0, max_steps=pair_steps,
                        speed_limit=50.0 * _speed(force, ETA),
                        h_eq=repulsion_equilibrium(force), tags={"gap": gap}))
    Lw = 8.0 if quick else 16.0
    out.append(Case("wall_touch_phi0.45", f"phi = 0.45, box {Lw:g}, particles at wall gap 1e-6",
                    _suspension(Lw, 0.45, seed=2), strain=5.0, max_steps=susp_steps,
                    prepare="touch_walls", tags={"box": Lw, "phi": 0.45, "wall_gap": 1e-6}))
    out.append(Case("weak_repulsion_phi0.45",
                    f"phi = 0.45, box {Lw:g}, F0 / 40 (gdot* = 1e4), regularisation 1e-4",
                    _suspension(Lw, 0.45, seed=3, f0=F0 / 40.0, reg=1e-4), strain=5.0,
                    max_steps=susp_steps, tags={"box": Lw, "phi": 0.45}))
    Lp = 10.0 if quick else 16.0
    out.append(Case("bidisperse_1to1.4_phi0.50", f"phi = 0.50, box {Lp:g}, radii 1 : 1.4 (1:1)",
                    _suspension(Lp, radii=_bidisperse(Lp, 0.50), seed=4), strain=5.0,
                    max_steps=susp_steps, tags={"box": Lp, "phi": 0.50}))
    out.append(Case("polydisperse_1to2_phi0.50",
                    f"phi = 0.50, box {Lp:g}, radii uniform in [2/3, 4/3]",
                    _suspension(Lp, radii=_polydisperse(Lp, 0.50), seed=5), strain=5.0,
                    max_steps=susp_steps, tags={"box": Lp, "phi": 0.50}))
    fp = 5.0
    out.append(Case("pressed_pair_equilibrium",
                    f"gap 0.05, F = {fp:g}, eta = 1, regularisation 1e-4: settles at h*",
                    _pair_pressed(0.05, fp, eta=1.0, reg=1e-4), time=40.0,
                    max_steps=10_000 if quick else 400_000,
                    speed_limit=50.0 * _speed(fp, 1.0), h_eq=repulsion_equilibrium(fp),
                    from_above=True, settle_time=10.0))
    from .friction_cases import frictional_suspensions  # docs/friction.md

    for name, desc, scene, tags in frictional_suspensions(quick, GDOT, ETA, F0):
        out.append(Case(name, desc, scene, strain=5.0, max_steps=susp_steps, tags=tags))
    for c in out:
        c.quick = quick
    return out


def case_by_name(name: str, quick: bool = False) -> Case:
    for c in cases(quick):
        if c.name == name:
            return c
    raise KeyError(f"no stability case {name!r}; cases: {', '.join(c.name for c in cases())}")


# ---------------------------------------------------------------------------- states


def _touch_walls(state, gap: float = 1e-6, min_gap: float = 0.01, reach: float = 1.0):
    """Move every particle within ``reach`` of a wall that can go there without
    coming closer than ``min_gap`` to another to the wall gap ``gap``."""
    pos = state.positions
    a = state.radii
    box = state.box
    lz = box.lengths[2]
    lengths = box.array
    moved = 0
    for side in (0, 1):
        h = (pos[:, 2] - a) if side == 0 else (lz - pos[:, 2] - a)
        for p in np.argsort(h):
            if h[p] > reach:
                break
            new = pos[p].copy()
            new[2] = a[p] + gap if side == 0 else lz - a[p] - gap
            d = pos - new
            d[:, :2] -= lengths[:2] * np.rint(d[:, :2] / lengths[:2])
            s = np.sqrt(np.einsum("ij,ij->i", d, d)) - a - a[p]
            s[p] = np.inf
            if s.min() >= min_gap:
                pos[p] = new
                moved += 1
    return moved


def initial_state(case: Case):
    """The start state of a case (the packing is generated here)."""
    from ..scene import build_simulation, load_scene

    d = copy.deepcopy(case.scene)
    d["integrator"] = {"type": "euler", "dt": 1e-3}
    sim = build_simulation(load_scene(d))
    state = sim.state
    if case.prepare == "touch_walls":
        moved = _touch_walls(state)
        if moved == 0:  # pragma: no cover - the packings used always have some
            raise RuntimeError(f"{case.name}: no particle could be moved to a wall")
        rate = float(case.scene["flow"]["shear_rate"])
        state.velocities[:, 0] = rate * (state.positions[:, 2] - 0.5 * state.box.lengths[2])
    return state


# ---------------------------------------------------------------------------- one rung


class _GapMonitor:
    """Per-step minimum of the pair and wall gaps the health check sees."""

    every = 1

    def __init__(self):
        self.pair = math.inf
        self.wall = math.inf

    def __call__(self, sim) -> None:
        (g, _), (w, _) = sim.model.min_gaps()
        if g < self.pair:
            self.pair = g
        if w < self.wall:
            self.wall = w

    def close(self, sim) -> None:
        pass


def _finite_or_nan(x) -> float:
    x = float(x)
    return x if math.isfinite(x) else math.nan


def _failure_kind(reason: str) -> str:
    for prefix, kind in FAILURE_KINDS.items():
        if reason.startswith(prefix):
            return kind
    return "other"


def run_rung(case: Case, integrator: str, dt: float, state=None, steps: int | None = None,
             monitor: Callable | None = None) -> dict:
    """Run one case with one integrator at one time step; return the result row.

    ``state`` (copied) replaces the case's initial state; ``steps`` overrides its
    run length; ``monitor(sim)`` is called after every step. Never raises for an
    instability (``stable = False`` with the reason); other errors propagate.
    """
    from ..scene import build_simulation, load_scene

    spec = dict(INTEGRATORS[integrator], dt=float(dt))
    d = copy.deepcopy(case.scene)
    d["integrator"] = spec
    st = (state if state is not None else initial_state(case)).copy()
    kw = {} if case.speed_limit is None else {"speed_limit": case.speed_limit}
    sim = build_simulation(load_scene(d), state=st, **kw)
    n_steps = int(steps) if steps is not None else case.steps(dt)
    gaps = _GapMonitor()
    cbs: list = [gaps]
    if monitor is not None:
        cbs.append(monitor)
    row = {"case": case.name, "integrator": integrator, "dt": float(dt),
           "quick": bool(case.quick), "N": int(st.n), "steps_target": n_steps}
    row.update({f"case_{k}": v for k, v in case.tags.items()})
    failure: dict = {"stable": True, "failure_kind": "", "failure": "", "fail_step": math.nan,
                     "fail_time": math.nan, "fail_particles": "", "fail_gap": math.nan}
    try:
        sim.run(steps=n_steps, callbacks=cbs)
    except InstabilityError as exc:
        failure = {"stable": False, "failure_kind": _failure_kind(exc.reason),
                   "failure": str(exc), "fail_step": exc.step, "fail_time": exc.time,
                   "fail_particles": " ".join(map(str, exc.particles)),
                   "fail_gap": math.nan if exc.gap is None else exc.gap}
    # the health check sees the gaps at the start of a step: look at the final state
    finite = bool(np.all(np.isfinite(sim.state.positions)) and
                  np.all(np.isfinite(sim.state.velocities)))
    final_gap = final_wall = math.nan
    if finite and failure["stable"]:
        sim.model.prepare(sim.state)
        (g, pair), (w, wp) = sim.model.min_gaps()
        final_gap, final_wall = g, w
        gaps.pair, gaps.wall = min(gaps.pair, g), min(gaps.wall, w)
        if g <= 0.0 or (sim.model.has_wall_pairs and w <= 0.0):
            what = "particle overlap" if g <= 0.0 else "particle crossed a wall"
            who = pair if g <= 0.0 else (wp,)
            failure = {"stable": False, "failure_kind": _failure_kind(what),
                       "failure": f"{what} in the final state (step {sim.state.step})",
                       "fail_step": sim.state.step, "fail_time": sim.state.time,
                       "fail_particles": " ".join(map(str, who)),
                       "fail_gap": g if g <= 0.0 else w}
    elif not finite and failure["stable"]:  # pragma: no cover - the check catches NaN
        failure.update(stable=False, failure_kind="nan", failure="non-finite final state")
    integ = sim.integrator
    steps_run = max(sim.steps_run, 1)
    row.update(failure)
    row.update({
        "steps_run": int(sim.steps_run), "time_run": float(sim.state.time),
        "strain_run": float(sim.state.time * abs(sim.shear_rate)),
        "min_gap": _finite_or_nan(gaps.pair), "min_wall_gap": _finite_or_nan(gaps.wall),
        "final_min_gap": _finite_or_nan(final_gap),
        "final_min_wall_gap": _finite_or_nan(final_wall),
        "limited": int(getattr(integ, "limited", 0)),
        "gs_iterations_per_step": (getattr(integ, "iterations_done", 0) / steps_run
                                   if hasattr(integ, "iterations_done") else math.nan),
        "sweeps_per_step": sim.sweeps_spent / steps_run if hasattr(integ, "control")
        else math.nan,
        "wall_time": float(sim.wall_time), "ms_per_step": float(sim.ms_per_step),
    })
    if case.h_eq is not None:
        p = sim.state.positions
        final_sep = float(np.linalg.norm(p[1] - p[0]) - st.radii[0] - st.radii[1]) \
            if finite else math.nan
        row["h_eq"] = case.h_eq
        row["final_gap_over_h_eq"] = final_sep / case.h_eq
        row["min_gap_over_h_eq"] = row["min_gap"] / case.h_eq
        if case.from_above and row["stable"] and row["min_gap"] < 0.98 * case.h_eq:
            row.update(stable=False, failure_kind="overshoot",
                       failure=f"the gap undershot the equilibrium h* = {case.h_eq:.4g}: "
                               f"min gap {row['min_gap']:.4g}")
        settle = case.settle_time
        if settle is not None and row["stable"] and row["time_run"] >= settle - 1e-9 and \
                not abs(row["final_gap_over_h_eq"] - 1.0) < 1e-2:
            row.update(stable=False, failure_kind="not_settled",
                       failure=f"the gap did not settle at h* = {case.h_eq:.4g} by "
                               f"t = {row['time_run']:.4g}: final gap "
                               f"{row['final_gap_over_h_eq']:.4g} h*")
    return row


# ---------------------------------------------------------------------------- ladders


def _rung_file(out: Path, case: Case, integrator: str, dt: float) -> Path:
    mode = "quick" if case.quick else "full"
    return out / "rungs" / f"{mode}__{case.name}__{integrator}__dt{dt:.0e}.json"


def run_ladder(case: Case, integrator: str, ladder=LADDER, out: str | os.PathLike | None = None,
               log=None) -> list[dict]:
    """Climb ``ladder`` (sorted upwards) until the first unstable rung; rungs stored
    in ``out/rungs`` are reused."""
    rows = []
    state = None
    for dt in sorted(ladder):
        path = _rung_file(Path(out), case, integrator, dt) if out is not None else None
        row = None
        if path is not None and path.exists():
            try:
                row = json.loads(path.read_text())
            except (OSError, ValueError):
                row = None
        if row is None:
            t0 = time.perf_counter()
            try:
                if state is None:
                    state = initial_state(case)
                row = run_rung(case, integrator, dt, state=state)
            except Exception as exc:  # a study never dies of one run
                row = {"case": case.name, "integrator": integrator, "dt": float(dt),
                       "quick": bool(case.quick), "stable": False, "failure_kind": "error",
                       "failure": f"error: {exc!r}"}
            row["elapsed"] = time.perf_counter() - t0
            if path is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_text(path, json.dumps(row, indent=1, default=_json_default))
        rows.append(row)
        if log is not None:
            log(_line(row))
        if not row.get("stable"):
            break
    return rows


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o).__name__)


def _line(row: dict) -> str:
    ok = "stable" if row.get("stable") else \
        f"UNSTABLE {row.get('failure_kind')}: {clip_text(row.get('failure', ''))}"
    return (f"  {row['case']} / {row['integrator']} dt = {row['dt']:g}: {ok} "
            f"(min gap {row.get('min_gap', math.nan):.3g}, limited {row.get('limited', 0)}, "
            f"{row.get('wall_time', math.nan):.2f} s)")


def _ladder_job(args):
    case_name, quick, integrator, ladder, out = args
    case = case_by_name(case_name, quick)
    return run_ladder(case, integrator, ladder, out)


# ---------------------------------------------------------------------------- summary


def summarise(df: pd.DataFrame, ladder=LADDER, start=None) -> pd.DataFrame:
    """One row per case and integrator: the largest stable dt below the first
    failure, and what happened at both (``start`` is informational: a ladder whose
    first rung fails shows as "< first rung")."""
    rows = []
    hi = max(ladder)
    for (case, integ), g in df.groupby(["case", "integrator"], sort=False):
        g = g.sort_values("dt")
        lo = float(g["dt"].iloc[0])  # the first rung tried
        stable = g["stable"].astype(bool).to_numpy()
        first_bad = int(np.argmin(stable)) if not stable.all() else len(g)
        good = g.iloc[:first_bad]
        bad = g.iloc[first_bad] if first_bad < len(g) else None
        r = {"case": case, "integrator": integ,
             "largest_stable_dt": float(good["dt"].iloc[-1]) if len(good) else math.nan,
             "first_unstable_dt": float(bad["dt"]) if bad is not None else math.nan}
        if len(good):
            r["label"] = (f"{r['largest_stable_dt']:g}"
                          + (" (top)" if bad is None and r["largest_stable_dt"] >= hi else ""))
            best = good.iloc[-1]
            for k in ("min_gap", "min_wall_gap", "limited", "gs_iterations_per_step",
                      "sweeps_per_step", "ms_per_step", "steps_run", "strain_run",
                      "time_run", "final_gap_over_h_eq"):
                if k in best:
                    r[k] = best[k]
        else:
            r["label"] = f"< {lo:g}"
        if bad is not None:
            r["failure_kind"] = bad.get("failure_kind", "")
            r["fail_step"] = bad.get("fail_step", math.nan)
            r["failure"] = bad.get("failure", "")
        rows.append(r)
    return pd.DataFrame(rows)


def _fmt(x, spec=".3g") -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x) if x is not None else ""
    return "" if not math.isfinite(x) else format(x, spec)


def markdown_report(summary: pd.DataFrame, meta: dict) -> str:
    """The Markdown tables (docs/stability.md)."""
    integs = [i for i in INTEGRATORS if i in set(summary["integrator"])]
    case_order = list(dict.fromkeys(summary["case"]))
    desc = meta.get("descriptions", {})
    lines = [
        "# Stability: the largest stable time step",
        "",
        f"Mode: **{'quick' if meta.get('quick') else 'full'}** "
        f"({meta.get('note', '')}). Ladder: {', '.join(f'{d:g}' for d in meta['ladder'])}; "
        "each ladder stops at its first failure. A rung is stable when no health check "
        "fires (overlap, NaN, runaway speed, wall crossing), the final state has no "
        "overlap, and (pressed pair) the gap never undershoots the equilibrium and is "
        "within 1 % of it at t >= 10.",
        "",
        "Integrators: " + "; ".join(f"`{i}` = {INTEGRATOR_LABELS[i]}" for i in integs) + ".",
        "",
        "## Largest stable dt",
        "",
        "| case | " + " | ".join(f"`{i}`" for i in integs) + " |",
        "|---|" + "---|" * len(integs),
    ]
    by = {(r.case, r.integrator): r for r in summary.itertuples()}
    for c in case_order:
        cells = []
        for i in integs:
            r = by.get((c, i))
            if r is None:
                cells.append("")
                continue
            fail = getattr(r, "failure_kind", "")
            fail = fail if isinstance(fail, str) and fail else ""
            cells.append(r.label + (f" ({fail} at {_fmt(r.first_unstable_dt, 'g')})"
                                    if fail else ""))
        lines.append(f"| `{c}` | " + " | ".join(cells) + " |")
    lines += ["", "Cell: largest stable dt (failure kind at the first unstable dt); "
              "\"(top)\": stable on the whole ladder.", "",
              "## At the largest stable dt", "",
              "| case | integrator | steps | strain or time | min gap | min wall gap | "
              "limiter | GS it./step | sweeps/step | ms/step |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for c in case_order:
        for i in integs:
            r = by.get((c, i))
            if r is None or not math.isfinite(r.largest_stable_dt):
                continue
            sr = getattr(r, "strain_run", math.nan)
            length = (f"strain {_fmt(sr)}" if isinstance(sr, float) and sr > 0
                      else f"t {_fmt(getattr(r, 'time_run', math.nan))}")
            lines.append(f"| `{c}` | `{i}` | {_fmt(getattr(r, 'steps_run', math.nan), '.0f')} | "
                         f"{length} | {_fmt(getattr(r, 'min_gap', math.nan))} | "
                         f"{_fmt(getattr(r, 'min_wall_gap', math.nan))} | "
                         f"{_fmt(getattr(r, 'limited', math.nan), '.0f')} | "
                         f"{_fmt(getattr(r, 'gs_iterations_per_step', math.nan))} | "
                         f"{_fmt(getattr(r, 'sweeps_per_step', math.nan))} | "
                         f"{_fmt(getattr(r, 'ms_per_step', math.nan))} |")
    if desc:
        lines += ["", "## Cases", ""]
        lines += [f"- `{k}`: {v}" for k, v in desc.items()]
    lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------- the study


def stability_study(out_dir, quick: bool = False, workers: int = 1,
                    integrators=None, only_cases=None, ladder=LADDER, start=None,
                    log=print) -> pd.DataFrame:
    """Run (or continue) the stability study; returns the summary table.

    Parameters
    ----------
    out_dir : results folder (``rungs/``, ``results.csv``, ``summary.csv``,
        ``stability.md``, ``study.json``)
    quick : boxes of 8-10 radii and a few hundred steps per rung
    workers : processes running ladders in parallel (one core each)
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
    jobs = [(c.name, quick, i, ladders[i], str(out)) for c in all_cases for i in integs]
    rows: list[dict] = []
    t0 = time.perf_counter()
    if workers <= 1:
        for c in all_cases:
            for i in integs:
                rows += run_ladder(c, i, ladders[i], out, log=log)
                _write(out, rows, meta, ladder)
    else:
        with ProcessPoolExecutor(max_workers=int(workers)) as ex:
            futs = [ex.submit(_ladder_job, j) for j in jobs]
            for f in as_completed(futs):
                got = f.result()
                for r in got:
                    log(_line(r))
                rows += got
                _write(out, rows, meta, ladder)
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

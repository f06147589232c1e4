"""The hard cases of the stability study (:mod:`lubdyn.studies.stability`).

Each :class:`Case` is a scene dict without its integrator (filled per rung), a run
length (strain for sheared cases, time for quiescent ones) and the checks of a
pressed pair. Reduced units: radius a = 1, the paper's viscosity and shear rate.

Examples
--------
>>> from lubdyn.studies.stability_cases import case_by_name
>>> case = case_by_name("pressed_pair_equilibrium", quick=True)
>>> case.steps(1e-3)            # t = 40 at dt 1e-3, capped at max_steps
10000
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..batch.keys import steps_for_strain, steps_for_time

__all__ = ["ETA", "GDOT", "F0", "TAU", "LADDER", "FULL_START", "INTEGRATORS",
           "INTEGRATOR_LABELS", "FAILURE_KINDS", "Case", "cases", "case_by_name",
           "repulsion_equilibrium"]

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
    # iterations left to the default: 30, or 120 with frictional contacts
    "si_iterated": {"type": "semi_implicit", "control": "fixed",
                    "tolerance": 1e-3, "relaxation": 1.4, "warm_start": False},
    "si_published": {"type": "semi_implicit", "control": "monitored", "iterations": 1,
                     "tolerance": 1e-3},
    "velocity_verlet": {"type": "velocity_verlet"},
    "euler": {"type": "euler"},
}

INTEGRATOR_LABELS = {
    "si_iterated": "semi-implicit, iterated (fixed, <= 30 it., 120 with friction, omega 1.4)",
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
        """Steps of one rung at time step ``dt`` [time]: the case's strain or time,
        at least 1 and at most ``max_steps``."""
        rate = float(self.scene.get("flow", {}).get("shear_rate", 0.0))
        if self.strain is not None:
            n = steps_for_strain(self.strain, rate, dt)
        else:
            n = steps_for_time(self.time, dt)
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

"""The resolved solver settings of the semi-implicit step, and how a resumed run
keeps them.

:class:`~lubdyn.integrators.semi_implicit.SemiImplicit` chooses some of its settings
itself when a scene leaves them out (``None`` in Python): the acceleration of the
iteration (Anderson with contact laws, else none; chosen at ``setup`` when the laws
are known), the Anderson memory (3), the Gauss-Seidel cap (30; 120 with frictional
contacts, at ``setup``) and the iteration tolerance (the pass-control tolerance).
Together with the pass control and the start of the iteration (``warm_start``, as it
actually runs) these are its *resolved settings*, :func:`resolved`; ``describe()``
reports them and every checkpoint stores them (``state_dict()["solver"]``).

A run continues with the solver it started with, whatever the defaults of the
lubdyn version that resumes it (:func:`adopt`, called by ``load_state_dict``):

* a setting the scene leaves automatic takes the checkpoint's value;
* a setting the scene names must resolve to the checkpoint's value, or
  :class:`SolverMismatchError` says which setting differs and how to go on;
* a checkpoint that stores no settings was written before they were recorded. Where
  the scene leaves the acceleration automatic, the run continues with the plain
  iteration (:data:`LEGACY`), the default before Anderson acceleration became the
  default with contact laws; a setting the scene names is trusted (the checkpoint
  cannot contradict it: a run checkpointed by a version with Anderson as its
  default but without this record resumes with ``acceleration = "anderson"``
  named); the other settings are taken as this version resolves them.

This module computes no physics; it only decides which solver a step runs.
"""

from __future__ import annotations

import json

from ..errors import LubdynError
from .anderson import Anderson

__all__ = ["AUTOMATIC", "LEGACY", "RECORDED", "SolverMismatchError", "adopt", "apply",
           "choose_acceleration", "resolved"]

#: the settings a scene may leave automatic (its ``[integrator]`` keys)
AUTOMATIC = ("acceleration", "anderson_memory", "iterations", "iteration_tolerance")
#: every resolved setting a checkpoint records
RECORDED = AUTOMATIC + ("control", "warm_start")
#: what a checkpoint without recorded settings ran where its scene left them
#: automatic: the plain iteration (the default before Anderson acceleration)
LEGACY = {"acceleration": "none"}


class SolverMismatchError(LubdynError):
    """A resumed run's scene names a solver setting that differs from the one the
    checkpoint's run used (``lubdyn run --resume`` exits 2, nothing is run).

    Examples
    --------
    >>> e = SolverMismatchError("acceleration", "anderson", "none")
    >>> e.name, e.scene_value, e.stored
    ('acceleration', 'anderson', 'none')
    """

    def __init__(self, name: str, scene_value, stored, where: str = "the checkpoint"):
        self.name, self.scene_value, self.stored, self.where = name, scene_value, stored, where
        s, c = _toml(scene_value), _toml(stored)
        super().__init__(
            f"cannot resume from {where}: the scene sets [integrator] {name} = {s}, but "
            f"the run in the checkpoint used {name} = {c} (a resumed run continues with "
            f"the solver it started with). Remove {name} from [integrator] (the run then "
            f"continues with {c}) or set {name} = {c}; to run with {s}, start a new run "
            "(another --out, or --force).")


def _toml(value) -> str:
    """``value`` as it is written in a scene file (``"none"``, ``true``, ``120``)."""
    return json.dumps(value)


def resolved(si) -> dict:
    """The resolved settings of ``si``
    (a :class:`~lubdyn.integrators.semi_implicit.SemiImplicit`): what its step runs.

    Examples
    --------
    >>> from lubdyn.integrators import SemiImplicit
    >>> resolved(SemiImplicit(dt=1e-3))["acceleration"], resolved(SemiImplicit(dt=1e-3))[
    ...     "iterations"]
    ('none', 30)
    """
    return {"acceleration": si.acceleration, "anderson_memory": int(si.anderson_memory),
            "iterations": int(si.iterations),
            "iteration_tolerance": float(si.iteration_tolerance),
            "control": si.control.name, "warm_start": bool(si.warm_start)}


def choose_acceleration(si, want: str | None = None) -> None:
    """Set what the iteration of ``si`` runs. ``want``: the acceleration asked for
    (None: the scene's, else the automatic choice: Anderson with contact laws, with
    friction 1.5-2.3x fewer passes, the plain iteration otherwise; docs/performance.md,
    "Anderson acceleration"). Anderson mixing applies only when iterating (more than
    one iteration) and not with stress-controlled walls (their velocities are unknowns
    outside the mixed state); elsewhere the acceleration reads ``"none"``."""
    if want is None:
        want = si._acceleration
    if want is None:
        want = "anderson" if si._contacts else "none"
    if want == "anderson" and si.iterations > 1 and not si._wall_control:
        si.acceleration = "anderson"
        if si._anderson is None or si._anderson.memory != si.anderson_memory:
            si._anderson = Anderson(si.anderson_memory)
    else:
        si.acceleration = "none"
        si._anderson = None


def apply(si) -> None:
    """Put the settings ``si`` adopted from a checkpoint (``si._adopted``) into effect
    (after ``setup``, whose automatic choices they override, and again at every later
    ``setup``), then choose the acceleration."""
    a = si._adopted
    if "iterations" in a:
        si.iterations = int(a["iterations"])
    if "iteration_tolerance" in a:
        si.iteration_tolerance = float(a["iteration_tolerance"])
    if "anderson_memory" in a:
        si.anderson_memory = int(a["anderson_memory"])
    choose_acceleration(si, a.get("acceleration"))


def adopt(si, stored: dict | None) -> bool:
    """Continue ``si`` with the resolved settings ``stored`` of a checkpoint (None: the
    checkpoint records none, see the module docstring). Returns whether the settings
    were assumed (:data:`LEGACY`) rather than read.

    Raises
    ------
    SolverMismatchError
        A setting the scene names resolves to another value than the checkpoint's.
    LubdynError
        A checkpoint's setting does not take effect here (e.g. Anderson where this
        version cannot run it).
    """
    legacy = stored is None
    stored = dict(LEGACY) if legacy else {k: v for k, v in stored.items() if k in RECORDED}
    now = resolved(si)
    checked = {}
    for name, value in stored.items():
        if name in AUTOMATIC and name not in si._explicit:
            si._adopted[name] = value
            checked[name] = value
        elif not legacy:
            if now[name] != value:
                raise SolverMismatchError(name, now[name], value)
            checked[name] = value
    apply(si)
    after = resolved(si)
    for name, value in checked.items():
        if after[name] != value:
            raise LubdynError(
                f"cannot resume: the checkpoint's run used [integrator] {name} = "
                f"{_toml(value)}, which resolves to {_toml(after[name])} in this scene "
                "with this version of lubdyn; start a new run (another --out, or --force).")
    return legacy

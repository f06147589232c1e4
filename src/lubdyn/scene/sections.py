"""The fixed sections of a scene other than [particles]: box, flow, fluid, run, output.

Each ``_resolve_*`` function converts its section (:mod:`lubdyn.scene.convert`),
fills the defaults of :data:`lubdyn.scene.schema.SECTIONS` and checks the values
(positive lengths, a known boundary, sample intervals >= 1, ...).
"""

from __future__ import annotations

from ..errors import SceneError
from ..units import REDUCED, UnitSystem
from . import schema as S
from .convert import _check_count, _finite, _fixed_section


def _resolve_box(raw, system: UnitSystem = REDUCED) -> dict:
    box = _fixed_section(raw, "box", system=system)
    if "box" not in raw:
        raise SceneError("box", "the scene has no [box] section.",
                         "add [box] lengths = [Lx, Ly, Lz] (or size = L) and boundary.")
    if "lengths" in box and "size" in box:
        raise SceneError("box.size", "give either lengths or size, not both.")
    if "size" in box:
        lengths = [box.pop("size")] * 3
    elif "lengths" in box:
        lengths = box.pop("lengths")
    else:
        raise SceneError("box.lengths", "the box has no size.",
                         "add lengths = [Lx, Ly, Lz] or size = L.")
    for k, x in enumerate(lengths):
        _finite(x, f"box.lengths[{k}]", positive=True)
    if box["boundary"] not in S.BOUNDARIES:
        raise SceneError("box.boundary", f"unknown boundary {box['boundary']!r}."
                         f"{S.suggest(box['boundary'], S.BOUNDARIES)}",
                         f"use one of {', '.join(S.BOUNDARIES)}.")
    return {"lengths": [float(x) for x in lengths], "boundary": box["boundary"]}



def _resolve_run(raw, shear_rate: float) -> dict:
    run = _fixed_section(raw, "run")
    if "steps" in run and "strain" in run:
        raise SceneError("run", "give either steps or strain, not both.")
    if "steps" in run:
        if run["steps"] == 0:
            raise SceneError("run.steps", "must be >= 1, got 0 (a run of no steps).",
                             "give the number of steps to run, e.g. steps = 1000.")
        _check_count(run["steps"], "run.steps", 1)
    if "strain" in run:
        _finite(run["strain"], "run.strain", positive=True)
        if not shear_rate:
            raise SceneError("run.strain", "a run length in strain needs a shear rate.",
                             "set [flow] shear_rate, or give [run] steps instead.")
    if "threads" in run and run["threads"] < 1:
        raise SceneError("run.threads", f"must be >= 1, got {run['threads']}.",
                         "use 1 (the default) or the number of cores to use.")
    return run


def _resolve_output(raw) -> dict:
    out = _fixed_section(raw, "output")
    if out["sample_every"] < 1:
        raise SceneError("output.sample_every", "must be >= 1.")
    _check_count(out["sample_every"], "output.sample_every", 1)
    for key in ("trajectory_every", "checkpoint_every"):
        if out[key] < 0:
            raise SceneError(f"output.{key}", "must be >= 0 (0 = never).")
        _check_count(out[key], f"output.{key}", 0, " (0 = never)")
    f = out["steady_fraction"]
    if not (0.0 < f <= 1.0):
        raise SceneError("output.steady_fraction", f"must be in (0, 1], got {f}.")
    if "steady_strain" in out:
        _finite(out["steady_strain"], "output.steady_strain", non_negative=True)
    return out



def _resolve_flow(raw, boundary: str, system: UnitSystem = REDUCED) -> dict:
    """[flow]: the imposed shear rate gdot [1/time] (none without walls or
    Lees-Edwards)."""
    flow = _fixed_section(raw, "flow", system=system)
    _finite(flow["shear_rate"], "flow.shear_rate")
    if boundary == "none" and flow["shear_rate"] != 0.0:
        raise SceneError("flow.shear_rate", "boundary = 'none' imposes no flow, but a shear "
                         "rate is given.", "use boundary = 'walls' or 'lees_edwards', or drop "
                         "the shear rate.")
    return flow


def _resolve_fluid(raw, system: UnitSystem = REDUCED) -> dict:
    """[fluid]: the viscosity [viscosity] (positive when given)."""
    fluid = _fixed_section(raw, "fluid", system=system)
    if "viscosity" in fluid:
        _finite(fluid["viscosity"], "fluid.viscosity", positive=True)
    return fluid

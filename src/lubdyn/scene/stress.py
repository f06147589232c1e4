"""The scene side of stress-controlled shear: ``[flow] shear_stress = sigma``.

A scene imposes either a rate (``shear_rate``) or a total shear stress
(``shear_stress``, a stress [force/length^2]; SI scenes write e.g. ``"10 Pa"``), never
both. Stress control needs the solvent viscosity (``[fluid] viscosity``: the total
stress is ``sigma_p + eta gdot``) and a boundary that shears (walls or Lees-Edwards);
its run length is a number of steps (the strain is only known afterwards). The
resolved scene keeps ``shear_stress`` and drops ``shear_rate``. See
docs/stress-control.md and :mod:`lubdyn.stress_control`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from ..errors import SceneError


def _raw_flow(raw: Mapping) -> Mapping:
    flow = raw.get("flow", {})
    return flow if isinstance(flow, Mapping) else {}


def resolve_stress_flow(raw: Mapping, flow: dict, fluid: dict, boundary: str) -> None:
    """Check a scene's ``[flow] shear_stress`` and make ``flow`` (resolved, reduced
    units) hold it without a shear rate. Nothing happens without ``shear_stress``.

    >>> flow = {"shear_rate": 0.0, "shear_stress": 2.0}
    >>> resolve_stress_flow({"flow": {"shear_stress": 2.0}}, flow, {"viscosity": 1.0},
    ...                     "walls")
    >>> flow
    {'shear_stress': 2.0}
    """
    if flow.get("shear_stress") is None:
        flow.pop("shear_stress", None)
        return
    if "shear_rate" in _raw_flow(raw):
        raise SceneError("flow", "gives both shear_rate and shear_stress; a scene imposes "
                         "either the rate or the stress.",
                         "keep shear_rate (rate control) or shear_stress (stress "
                         "control), not both.")
    sigma = flow["shear_stress"]
    if not (math.isfinite(sigma) and sigma > 0):
        raise SceneError("flow.shear_stress", f"must be a positive finite stress, got "
                         f"{sigma!r}.", "give the total shear stress sigma > 0 "
                         "(reversing the flow: mirror the scene).")
    if boundary == "none":
        raise SceneError("flow.shear_stress", "boundary = 'none' imposes no flow, but a "
                         "shear stress is given.", "use boundary = 'walls' or "
                         "'lees_edwards', or drop the shear stress.")
    eta = fluid.get("viscosity")
    if eta is None:
        raise SceneError("flow.shear_stress", "stress control needs the solvent viscosity "
                         "(the total stress is sigma_p + eta gdot), and [fluid] gives none.",
                         "add [fluid] viscosity = ...")
    run = raw.get("run", {})
    if isinstance(run, Mapping) and "strain" in run:
        raise SceneError("run.strain", "a stress-controlled run has no rate known in "
                         "advance, so its length cannot be given as a strain.",
                         "give [run] steps = N (the strain reached is in the outputs).")
    flow.pop("shear_rate", None)


def stress_observables(flow: Mapping) -> list[dict]:
    """The default observables a stress-controlled scene adds (``stress_control``)."""
    return [{"type": "stress_control"}] if "shear_stress" in flow else []


def stress_boundary(scene):
    """The stress-controlled boundary of a scene, or None (rate control).

    >>> from types import SimpleNamespace as NS
    >>> sc = NS(boundary="walls", resolved={"flow": {"shear_stress": 2.0},
    ...                                     "fluid": {"viscosity": 4.0}})
    >>> stress_boundary(sc).shear_rate
    0.5
    """
    from ..boundaries import LeesEdwards, Walls

    flow = scene.resolved["flow"]
    if "shear_stress" not in flow:
        return None
    sigma, eta = flow["shear_stress"], scene.resolved["fluid"]["viscosity"]
    cls = {"walls": Walls, "lees_edwards": LeesEdwards}[scene.boundary]
    return cls.stress_controlled(sigma, eta)

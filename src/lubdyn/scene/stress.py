"""The scene side of stress-controlled shear: ``[flow] shear_stress = sigma``.

A scene imposes either a rate (``shear_rate``) or a total shear stress
(``shear_stress``, a stress [force/length^2]; SI scenes write e.g. ``"10 Pa"``), never
both. Stress control needs the solvent viscosity (``[fluid] viscosity``: the total
stress is ``sigma_p + eta gdot``) and a boundary that shears (walls or Lees-Edwards);
its run length is a number of steps (the strain is only known afterwards). The
resolved scene keeps ``shear_stress`` and drops ``shear_rate``. A Lees-Edwards scene
also records the feedback's ``stress_average`` (``"two_steps"``, default, or
``"last_step"``) and ``stress_filter_strain`` (a strain window, default 0), see
:mod:`lubdyn.stress_feedback`; walls refuse them. See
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
    feedback = [k for k in FEEDBACK_KEYS if flow.get(k) is not None]
    for k in FEEDBACK_KEYS:
        if flow.get(k) is None:
            flow.pop(k, None)
    if flow.get("shear_stress") is None:
        flow.pop("shear_stress", None)
        if feedback:
            raise SceneError(f"flow.{feedback[0]}", "sets the stress feedback, but the "
                             "scene imposes no shear stress.",
                             "add [flow] shear_stress = ... or drop the key.")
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
    _resolve_feedback(flow, feedback, boundary)


#: the [flow] keys of the Lees-Edwards stress feedback (lubdyn.stress_feedback)
FEEDBACK_KEYS = ("stress_average", "stress_filter_strain")


def _resolve_feedback(flow: dict, given: list, boundary: str) -> None:
    """Check the feedback keys; a Lees-Edwards scene records their values (defaults
    included), a walled one refuses them (its walls balance within each step)."""
    from ..stress_feedback import AVERAGES, DEFAULT_AVERAGE, check_filter_strain

    if boundary != "lees_edwards":
        if given:
            raise SceneError(f"flow.{given[0]}", "sets the Lees-Edwards stress feedback, "
                             "but stress-controlled walls balance the imposed stress within "
                             "each step and have no feedback.", "drop the key, or use "
                             "boundary = 'lees_edwards'.")
        return
    avg = flow.setdefault("stress_average", DEFAULT_AVERAGE)
    if avg not in AVERAGES:
        raise SceneError("flow.stress_average", f"must be one of {', '.join(AVERAGES)}, "
                         f"got {avg!r}.", "'two_steps' (default) averages the viscosity of "
                         "the last two steps; 'last_step' uses the last one alone.")
    try:
        flow["stress_filter_strain"] = check_filter_strain(
            flow.get("stress_filter_strain", 0.0))
    except ValueError as e:
        raise SceneError("flow.stress_filter_strain", f"{e}.",
                         "give a strain window >= 0 (0: no moving average).") from None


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
    if scene.boundary == "walls":
        return Walls.stress_controlled(sigma, eta)
    return LeesEdwards.stress_controlled(sigma, eta, average=flow.get("stress_average"),
                                         filter_strain=flow.get("stress_filter_strain"))

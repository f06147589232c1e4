"""The validated scene: :class:`Scene`, what :func:`lubdyn.scene.load_scene` returns.

A :class:`Scene` holds the complete, defaults-filled description in reduced units
(lengths in particle radii a, times in the scene's time unit) and the arrays read
for it; it is never changed after loading (the builder works on copies).
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Mapping
from pathlib import Path

import attrs
import numpy as np

from ..box import Box
from ..errors import SceneError
from .convert import MAX_STEPS


@attrs.define(eq=False)
class Scene:
    """A validated scene.

    Attributes
    ----------
    resolved : dict
        The complete scene in reduced units with every default filled in (the
        form written to ``summary.json``; ``load_scene(scene.resolved)`` gives the
        same scene back).
    base_dir : pathlib.Path
        Directory that relative file names in the scene refer to.
    source : pathlib.Path or None
        The scene file, if the scene was read from one.
    name : str
        Short name (the file stem, or ``title``, or ``"scene"``).

    All values in :attr:`resolved` are in reduced units: lengths in particle
    radii a, masses from the particle density, times in the scene's time unit.

    Examples
    --------
    >>> from lubdyn.scene import load_scene
    >>> scene = load_scene({"box": {"size": 20, "boundary": "none"},
    ...                     "particles": {"positions": [[10, 10, 10]], "radius": 1.0},
    ...                     "integrator": {"type": "euler", "dt": 0.01},
    ...                     "run": {"steps": 5}})
    >>> scene.box.lengths, scene.dt, scene.target_steps()
    ((20.0, 20.0, 20.0), 0.01, 5)
    """

    resolved: dict
    base_dir: Path
    source: Path | None = None
    name: str = "scene"
    #: arrays read from files or given inline (positions, velocities, omegas, radii)
    arrays: dict = attrs.field(factory=dict, repr=False)
    #: the components built (once) while the scene was validated, with the key of
    #: the resolved tables they were built from (see :func:`components_key`)
    _prototypes: tuple[str, dict] | None = attrs.field(default=None, repr=False,
                                                        alias="prototypes")

    # -- convenience -------------------------------------------------------------
    @property
    def boundary(self) -> str:
        """``"walls"``, ``"lees_edwards"`` or ``"none"``."""
        return self.resolved["box"]["boundary"]

    @property
    def shear_rate(self) -> float:
        """Imposed shear rate gdot [1/time] (0 without flow)."""
        return float(self.resolved["flow"].get("shear_rate", 0.0))

    @property
    def dt(self) -> float:
        """The integrator's time step [time]."""
        return float(self.resolved["integrator"]["dt"])

    @property
    def box(self) -> Box:
        """The simulation :class:`~lubdyn.box.Box` [length]: bounded in z for walls,
        periodic otherwise."""
        return Box(lengths=self.resolved["box"]["lengths"], periodic_z=self.boundary != "walls")

    def target_steps(self, steps: int | None = None) -> int:
        """Total number of steps of the run (from step 0): ``steps`` if given, else
        ``run.steps``, else ``run.strain`` divided by the strain per step."""
        if steps is not None:
            try:
                ok = not isinstance(steps, bool) and int(steps) == steps and \
                    1 <= steps <= MAX_STEPS
            except (TypeError, ValueError, OverflowError):
                ok = False
            if not ok:
                raise SceneError("run.steps", f"steps must be an integer from 1 to "
                                 f"{MAX_STEPS:.3g}, got {steps!r}.")
            return int(steps)
        run = self.resolved["run"]
        if "steps" in run:
            return int(run["steps"])
        if "strain" in run:
            rate = abs(self.shear_rate)
            from ..batch.keys import steps_for_strain

            n = steps_for_strain(run["strain"], rate, self.dt) if rate > 0 else math.inf
            if not 1 <= n <= MAX_STEPS:
                raise SceneError("run.strain", f"strain {run['strain']:g} at shear rate "
                                 f"{rate:g} and dt {self.dt:g} means {n:.3g} steps; it must "
                                 f"be from 1 to {MAX_STEPS:.3g}.",
                                 "give a smaller strain or a larger dt.")
            return int(n)
        raise SceneError("run", "the scene gives no run length.",
                         "add [run] steps = N or strain = X (or pass --steps).")

    def to_dict(self) -> dict:
        """A deep copy of :attr:`resolved`."""
        return copy.deepcopy(self.resolved)

    def to_toml(self) -> str:
        """The resolved scene as TOML text (loadable with :func:`load_scene`)."""
        import tomli_w

        return tomli_w.dumps(_tomlable(self.resolved))


#: the resolved sections that hold components
COMPONENT_KEYS = ("interactions", "integrator", "neighbours", "observables")


def components_key(resolved: Mapping) -> str:
    """A text key of the component tables of a resolved scene: the builder uses the
    components built during validation only while the tables still have this key
    (a resolved scene edited by hand gets fresh components)."""
    return json.dumps([resolved.get(k) for k in COMPONENT_KEYS], sort_keys=True, default=repr)


def _tomlable(obj):
    if isinstance(obj, Mapping):
        return {str(k): _tomlable(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_tomlable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _tomlable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


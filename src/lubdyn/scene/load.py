"""Reading and validating scenes: the stages put together.

:func:`load_scene` takes a TOML file (or a dict with the same structure) and passes
it through the stages of loading, each in its own module:

1. :mod:`~lubdyn.scene.parse`: the file to a dict (:func:`read_toml`);
2. :mod:`~lubdyn.scene.convert`: values to reduced units, checked against their
   kind (fixed sections: :mod:`lubdyn.scene.schema`; components: their attrs field
   metadata) with the scene's scales (:mod:`lubdyn.scene.scales`);
3. :mod:`~lubdyn.scene.arrays`: per-particle arrays, inline or from files;
4. :mod:`~lubdyn.scene.particles` and :mod:`~lubdyn.scene.sections`: the fixed
   sections (particles, box, flow, fluid, run, output);
5. :mod:`~lubdyn.scene.components`: interactions, integrator, neighbours and
   observables from the registries, each built once to let its own checks run.

It returns a :class:`Scene` whose ``resolved`` dict holds the complete,
defaults-filled description. Every problem is a :class:`~lubdyn.errors.SceneError`
naming the offending field (``integrator.dt``, ``interactions[0].cutoff``, ...),
raised before anything is simulated.
"""

from __future__ import annotations

import copy
import os
import re
from collections.abc import Mapping
from pathlib import Path

from ..box import Box
from ..errors import SceneError
from . import schema as S
from .arrays import read_array
from .components import (
    _default_observables,
    component_parameters,
    resolve_component,
    resolve_interactions,
    resolve_observables,
)
from .convert import MAX_STEPS, _section, convert
from .parse import read_toml
from .particles import MAX_CELLS, MAX_PARTICLES, _resolve_particles
from .resolved import Scene, components_key
from .scales import scene_units
from .sections import (
    _resolve_box,
    _resolve_flow,
    _resolve_fluid,
    _resolve_output,
    _resolve_run,
)

__all__ = ["MAX_CELLS", "MAX_PARTICLES", "MAX_STEPS", "Scene", "component_parameters",
           "convert", "load_scene", "read_array", "read_toml", "resolve",
           "resolve_with_components",
           "resolve_component", "_default_observables"]
from .stress import resolve_stress_flow, stress_observables


def resolve(raw: Mapping, base_dir: Path) -> tuple[dict, dict]:
    """Validate a raw scene dict; return ``(resolved, arrays)``.

    ``resolved`` is the complete scene in reduced units; ``arrays`` holds the
    per-particle arrays (``positions`` if given, ``radii``, ``velocities``,
    ``omegas``) and the particle count ``n``. ``raw`` is not changed.

    Examples
    --------
    >>> from pathlib import Path
    >>> from lubdyn.scene.load import resolve
    >>> resolved, arrays = resolve({"box": {"size": 20, "boundary": "none"},
    ...                             "particles": {"positions": [[10, 10, 10]]},
    ...                             "integrator": {"type": "euler", "dt": 0.01}}, Path("."))
    >>> resolved["box"]["lengths"], arrays["n"]
    ([20.0, 20.0, 20.0], 1)
    """
    resolved, arrays, _ = resolve_with_components(raw, base_dir)
    return resolved, arrays


def resolve_with_components(raw: Mapping, base_dir: Path) -> tuple[dict, dict, dict]:
    """:func:`resolve`, and the components built while checking:
    ``(resolved, arrays, {"interactions": [...], "integrator": ..., "neighbours": ...,
    "observables": [...]})``."""
    if not isinstance(raw, Mapping):
        raise SceneError("scene", f"expected a table of sections, got {type(raw).__name__}.")
    raw = dict(raw)
    for key in raw:
        if key not in S.ALL_TOP_LEVEL:
            raise S.unknown_key_error("", key, S.ALL_TOP_LEVEL)
    for key in S.TOP_LEVEL_TEXT:
        if key in raw and not isinstance(raw[key], str):
            raise SceneError(key, "expected a string.")
    arrays: dict = {}
    resolved: dict = {k: raw[k] for k in S.TOP_LEVEL_TEXT if k in raw}
    # the scene's scales: reduced numbers as written, or SI and the units it implies
    system = scene_units(raw)
    if system.si:
        resolved["units"] = system.record()

    box_d = _resolve_box(raw, system)
    boundary = box_d["boundary"]
    box = Box(lengths=box_d["lengths"], periodic_z=boundary != "walls")
    resolved["box"] = box_d
    resolved["flow"] = flow = _resolve_flow(raw, boundary, system)
    resolved["fluid"] = fluid = _resolve_fluid(raw, system)
    resolve_stress_flow(raw, flow, fluid, boundary)  # [flow] shear_stress (scene/stress.py)
    resolved["particles"] = _resolve_particles(raw, box, boundary, base_dir, arrays, system)
    resolved["interactions"], inter_objs = resolve_interactions(raw, boundary, fluid,
                                                                arrays["n"], system)

    # reach against the periodic lengths (minimum image)
    reach = max((it.pair_reach() for it in inter_objs), default=0.0) * float(arrays["radii"].max())
    for k, name in enumerate("xyz"):
        if (k < 2 or box.periodic_z) and reach and box.lengths[k] <= 2.0 * reach:
            raise SceneError("box.lengths", f"L{name} = {box.lengths[k]:g} is not larger than "
                             f"twice the interaction reach ({reach:g}); pairs would see two "
                             "images of each other.", f"make L{name} > {2 * reach:g}.")

    if "integrator" not in raw:
        raise SceneError("integrator", "the scene has no [integrator] section.",
                         "add [integrator] type = 'semi_implicit' and dt = ...")
    resolved["integrator"], integrator = resolve_component("integrator", "integrators",
                                                  _section(raw, "integrator"),
                                                  default_type=S.DEFAULT_TYPES["integrator"],
                                                  system=system)
    resolved["neighbours"], neighbours = resolve_component("neighbours", "neighbours",
                                                  _section(raw, "neighbours"),
                                                  default_type=S.DEFAULT_TYPES["neighbours"],
                                                  system=system)

    output = _resolve_output(raw)
    contacts = any("pair_kick" in it.roles for it in inter_objs)
    resolved["observables"], obs_objs = resolve_observables(raw, boundary,
                                                            output["sample_every"], system,
                                                            contacts=contacts,
                                                            extra=stress_observables(flow))
    resolved["run"] = _resolve_run(raw, flow.get("shear_rate", 0.0))
    resolved["output"] = output
    if system.deferred:  # a bare number an SI scene leaves ambiguous
        raise system.deferred[0]
    components = {"interactions": inter_objs, "integrator": integrator,
                  "neighbours": neighbours, "observables": obs_objs}
    return resolved, arrays, components


def load_scene(source, base_dir: str | os.PathLike | None = None) -> Scene:
    """Read and validate a scene.

    Values given with SI units (strings such as ``"1 um"``) are converted to
    reduced units with the scene's own scales; bare numbers are reduced already
    (lengths in particle radii a). Every default is filled in.

    Parameters
    ----------
    source : path to a TOML file, a dict with the same structure, or a Scene
        (returned unchanged)
    base_dir : directory that relative file names refer to (default: the scene
        file's directory, or the working directory for a dict)

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For anything wrong in the scene; ``FileNotFoundError`` for a missing file.

    Examples
    --------
    >>> from lubdyn.scene import load_scene
    >>> scene = load_scene({"box": {"lengths": [20, 20, 10], "boundary": "walls"},
    ...                     "flow": {"shear_rate": 0.1},
    ...                     "particles": {"positions": [[10, 10, 5]], "radius": 1.0},
    ...                     "integrator": {"type": "euler", "dt": 0.01},
    ...                     "run": {"steps": 5}})
    >>> scene.boundary, scene.shear_rate, scene.box.periodic_z
    ('walls', 0.1, False)
    >>> load_scene({"box": {"size": -1}})  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    lubdyn.errors.SceneError: ...
    """
    if isinstance(source, Scene):
        return source
    path = None
    if isinstance(source, Mapping):
        raw = copy.deepcopy(dict(source))
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        name = raw.get("title") if isinstance(raw.get("title"), str) else "scene"
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "scene"
    else:
        path = Path(source)
        raw = read_toml(path)
        base = Path(base_dir) if base_dir is not None else path.resolve().parent
        name = path.stem
    resolved, arrays, components = resolve_with_components(raw, base)
    return Scene(resolved=resolved, base_dir=base, source=path, name=name, arrays=arrays,
                 prototypes=(components_key(resolved), components))

"""Scenes: a TOML description of one simulation, checked before anything runs.

>>> from lubdyn.scene import load_scene, build_simulation   # doctest: +SKIP
>>> scene = load_scene("examples/quickstart.toml")          # doctest: +SKIP
>>> sim = build_simulation(scene)                           # doctest: +SKIP
>>> sim.run(steps=100)                                      # doctest: +SKIP

:func:`load_scene` reads and validates a scene (units, dimensions, parameter
names, consistency of the sections) and fills in every default;
:func:`build_simulation` turns it into a :class:`~lubdyn.simulation.Simulation`;
:func:`lubdyn.runner.run_scene` (also ``lubdyn.run_scene``) runs it with files,
checkpoints and a summary (the run layer sits above the scene layer: this package
never imports it);
:func:`parameter_table` lists a component's scene parameters (name, kind, default,
doc) as its class declares them.
"""

from .build import build_components, build_simulation, build_state
from .load import Scene, load_scene
from .schema import parameter_specs, parameter_table

__all__ = ["Scene", "load_scene", "build_simulation", "build_state", "build_components",
           "parameter_specs", "parameter_table"]


def __getattr__(name):
    if name == "run_scene":  # it lived here once; the scene layer does not import runs
        raise AttributeError("lubdyn.scene.run_scene moved: use lubdyn.run_scene or "
                             "lubdyn.runner.run_scene")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

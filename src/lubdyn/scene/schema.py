"""What a scene may contain: sections, keys, defaults and the physical kind of each value.

A scene is a TOML document (or the equivalent dict) with the fixed sections
``box, flow, fluid, particles, integrator, neighbours, run, output`` and the
arrays of tables ``interactions`` and ``observables``. This module only *describes*
them; :mod:`lubdyn.scene.load` checks a scene against the description and fills in
the defaults.

Quantities are converted to reduced units with :func:`lubdyn.units.to_reduced`
using the *kind* recorded here (``"length"``, ``"time"``, ...). Component
parameters (interactions, integrators, neighbour finders, observables) are looked
up by parameter name in :data:`PARAMETER_KINDS`; a plugin class may extend the
table for its own parameters with a class attribute ``scene_kinds = {"name":
"length", ...}``.
"""

from __future__ import annotations

import difflib

from ..errors import SceneError

#: kinds that are not physical quantities
INTEGER = "integer"
BOOLEAN = "boolean"
STRING = "string"
ANY = "any"
DATA = "data"  # a file name or an inline list, read by lubdyn.scene.load.read_array

BOUNDARIES = ("walls", "lees_edwards", "none")
INITIAL_VELOCITIES = ("linear", "rest")

#: Fixed sections: key -> (kind, default). A default of ``None`` means "absent
#: unless given" (resolved scenes omit it).
SECTIONS: dict[str, dict[str, tuple[str, object]]] = {
    "box": {
        "lengths": ("length-vector", None),
        "size": ("length", None),
        "boundary": (STRING, "walls"),
    },
    "flow": {
        "shear_rate": ("rate", 0.0),
    },
    "fluid": {
        "viscosity": ("viscosity", None),
    },
    "particles": {
        "phi": ("dimensionless", None),
        "n": (INTEGER, None),
        "positions": (DATA, None),
        "radius": ("length", 1.0),
        # a table {type = ..., ...} (lubdyn.polydisperse), checked by the particles loader
        "size_distribution": ("table", None),
        "density": ("density", 1.0),
        "min_gap": ("length", 0.01),
        "wall_gap": ("length", None),
        "seed": (INTEGER, 0),
        "max_iter": (INTEGER, None),
        "rotation": (BOOLEAN, True),
        "initial_velocity": (STRING, "linear"),
        "velocities": (DATA, None),
        "omegas": (DATA, None),
    },
    "run": {
        "steps": (INTEGER, None),
        "strain": ("dimensionless", None),
        "threads": (INTEGER, None),  # kernel threads; absent = 1
    },
    "output": {
        "sample_every": (INTEGER, 100),
        "trajectory_every": (INTEGER, 0),
        "checkpoint_every": (INTEGER, 10000),
        "plots": (BOOLEAN, True),
        "steady_fraction": ("dimensionless", 0.5),
        "steady_strain": ("dimensionless", None),
    },
}

#: Sections holding one component chosen by registry name (``type = ...``).
COMPONENT_SECTIONS = {"integrator": "integrators", "neighbours": "neighbours"}
#: Arrays of tables holding several components.
COMPONENT_ARRAYS = {"interactions": "interactions", "observables": "observables"}
#: Default registry name of the single-component sections.
DEFAULT_TYPES = {"integrator": "semi_implicit", "neighbours": "cell_list"}

#: Top-level keys that only document the scene.
TOP_LEVEL_TEXT = ("title", "description")

ALL_TOP_LEVEL = (*SECTIONS, *COMPONENT_SECTIONS, *COMPONENT_ARRAYS, *TOP_LEVEL_TEXT)

#: Physical kind of component parameters, by parameter name.
PARAMETER_KINDS: dict[str, str] = {
    # interactions
    "viscosity": "viscosity",
    "cutoff": "length",
    "gap_cutoff": "length",
    "regularisation": "dimensionless",
    "f0": "force",
    "tau": "dimensionless",
    "k": "dimensionless",
    "walls": BOOLEAN,
    "force": "force-vector",
    "forces": "force-vectors",
    "particles": "integer-list",
    # integrators
    "dt": "time",
    "tolerance": "dimensionless",
    "max_sweeps": INTEGER,
    "n_sweep": INTEGER,
    "implicit_repulsion": BOOLEAN,
    "picard_tolerance": "dimensionless",
    "max_picard": INTEGER,
    "max_interval": INTEGER,
    "lambda_": "dimensionless",
    "control": STRING,
    # neighbours
    "skin": "length",
    "domain_width": "dimensionless",
    # observables
    "every": INTEGER,
    "margin": "length",
    "bins": INTEGER,
}

#: TOML spellings of parameters whose Python name is a keyword or awkward.
PARAMETER_ALIASES = {"lambda": "lambda_"}


def suggest(name: str, choices) -> str:
    """`` Did you mean 'x'?`` for the closest of ``choices``, or an empty string."""
    close = difflib.get_close_matches(name, list(choices), n=2, cutoff=0.6)
    return f" Did you mean {' or '.join(map(repr, close))}?" if close else ""


def unknown_key_error(field: str, key: str, accepted) -> SceneError:
    accepted = list(accepted)
    return SceneError(f"{field}.{key}" if field else key,
                      f"unknown key {key!r}.{suggest(key, accepted)} "
                      f"Accepted keys: {', '.join(accepted)}.",
                      "remove or rename it.")

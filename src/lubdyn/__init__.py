"""lubdyn: semi-implicit lubrication dynamics of dense non-colloidal suspensions.

Public API: :class:`State`, :class:`Box`, :class:`Simulation`, the boundaries
:class:`Walls` and :class:`LeesEdwards`, the registries
``interaction_registry``, ``integrator_registry``, ``neighbour_registry`` and
``observable_registry`` (also under their older names ``interactions``,
``integrators``, ``neighbours`` and ``observables``; :mod:`lubdyn.registry`), and
(from :mod:`lubdyn.scene`) ``load_scene`` / ``build_simulation``.
"""

from ._version import __version__
from .boundaries import LeesEdwards, Walls
from .box import Box
from .builtins import REGISTRIES, integrators, interactions, neighbours, observables
from .errors import InstabilityError, LubdynError, RegistryError, SceneError
from .registry import (
    integrator_registry,
    interaction_registry,
    neighbour_registry,
    observable_registry,
)
from .simulation import Simulation
from .state import State
from .units import Q_, ureg

__all__ = [
    "__version__", "Box", "State", "Simulation", "Walls", "LeesEdwards",
    "interactions", "integrators", "neighbours", "observables", "REGISTRIES",
    "interaction_registry", "integrator_registry", "neighbour_registry",
    "observable_registry",
    "LubdynError", "SceneError", "RegistryError", "InstabilityError", "ureg", "Q_",
]


def __getattr__(name):
    # lazily expose the scene layer (it imports the whole package)
    if name in ("load_scene", "build_simulation", "Scene"):
        from . import scene

        return getattr(scene, name)
    if name == "run_scene":
        from .runner import run_scene

        return run_scene
    raise AttributeError(name)

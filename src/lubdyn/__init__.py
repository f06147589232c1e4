"""lubdyn: semi-implicit lubrication dynamics of dense non-colloidal suspensions.

Public API: :class:`State`, :class:`Box`, :class:`Simulation`, the boundaries
:class:`Walls` and :class:`LeesEdwards`, the registries ``interactions``,
``integrators``, ``neighbours`` and ``observables``, and (from :mod:`lubdyn.scene`)
``load_scene`` / ``build_simulation``.
"""

from ._version import __version__
from .boundaries import LeesEdwards, Walls
from .box import Box
from .builtins import REGISTRIES, integrators, interactions, neighbours, observables
from .errors import InstabilityError, LubdynError, RegistryError, SceneError
from .simulation import Simulation
from .state import State
from .units import Q_, ureg

__all__ = [
    "__version__", "Box", "State", "Simulation", "Walls", "LeesEdwards",
    "interactions", "integrators", "neighbours", "observables", "REGISTRIES",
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

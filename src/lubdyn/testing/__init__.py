"""Testing helpers: kernel references, example scenes and reusable contract tests.

``lubdyn.testing.reference`` holds plain NumPy restatements of the kernels;
``lubdyn.testing.contracts`` holds the checks any interaction (built-in or plugin)
can run on itself, ``lubdyn.testing.integrator_contracts`` and
``lubdyn.testing.observable_contracts`` those of integrators and observables;
``lubdyn.testing.scenes`` makes small valid scenes (:func:`example_scene`, written
as a TOML file by :func:`write_scene`) and the touching cluster of the contact
tests (:func:`contact_cluster`).
"""

from .integrator_contracts import (
    IntegratorContract,
    check_checkpoint_round_trip,
    check_momentum,
    check_threads_bit_identical,
    integrator_factory,
    run_integrator_contracts,
)
from .observable_contracts import ObservableContract, check_observable
from .scenes import contact_cluster, example_scene, write_scene

__all__ = ["example_scene", "write_scene", "contact_cluster", "check_momentum",
           "check_threads_bit_identical",
           "check_checkpoint_round_trip", "run_integrator_contracts", "integrator_factory",
           "IntegratorContract", "check_observable", "ObservableContract"]

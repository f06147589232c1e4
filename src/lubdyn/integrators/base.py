"""The integrator interface.

An integrator advances a :class:`~lubdyn.state.State` by one time step ``dt`` using
the arrays a :class:`~lubdyn.model.ForceModel` fills. It owns its algorithm and
its adaptive state (e.g. the current number of passes), which it exposes through
``state_dict`` for checkpoints.

Each step returns a :class:`StepInfo`, the one channel from the step to the
simulation and the observables: when asked (``want_pair_forces``) it carries the
pair forces of that step (``pair_force``, aligned with ``model.geometry``) and
the force on each wall (``wall_force``) for the stress observables. The
integrator keeps nothing else of the step for others to read (its read-only
``pair_force`` and ``wall_force`` properties only repeat the last StepInfo's, for
old callers).
"""

from __future__ import annotations

import abc

import attrs
import numpy as np

from ..units import Param


@attrs.define
class StepInfo:
    """What one integrator step reports to the simulation's health check and the
    diagnostics observable (``gap_bound`` and ``min_gaps`` [length] are described
    with their fields below).

    Attributes
    ----------
    n_sweep : sweeps of the semi-implicit solve in the retained solution (0 for
        explicit integrators) [dimensionless count]
    sweeps_spent : sweeps computed, including the sweep-control checks
    max_speed : largest particle speed after the step [length/time]
    error_v, error_w : last pass-control error estimates of the velocities and
        angular velocities [dimensionless, relative] (nan when not checked)
    pair_force, wall_force : the step's pair forces (n_pairs, 3) and wall forces
        (2, 3) [force] when asked for, else None
    passes : Gauss-Seidel passes over the pairs in this step (0 for explicit)

    Examples
    --------
    >>> from lubdyn.integrators import StepInfo
    >>> StepInfo(max_speed=0.3).n_sweep
    0
    """

    n_sweep: int = 0          # sweeps in the retained solution (0 for explicit)
    sweeps_spent: int = 0     # sweeps computed including checks
    max_speed: float = 0.0    # [length/time]
    error_v: float = np.nan   # last pass-control estimate, if checked this step
    error_w: float = np.nan
    #: a proven lower bound [length] on every gap (pair and wall) after the step, or
    #: -inf; lets the health check skip recomputing the gaps
    gap_bound: float = -np.inf
    #: the minimum gaps at the post-step positions, if the integrator computed them:
    #: ((gap, (i, j)), (wall gap, particle)), as :meth:`~lubdyn.model.gaps.GapQueries.gaps_now`
    min_gaps: tuple | None = None
    #: (n_pairs, 3) force on i from j [force] of every pair of ``model.geometry``
    #: over the step, when the step was asked for it (``want_pair_forces``)
    pair_force: np.ndarray | None = None
    #: (2, 3) force on the bottom and the top wall [force], when asked
    wall_force: np.ndarray | None = None
    # Gauss-Seidel passes over the pairs made in this step (semi-implicit only)
    passes: int = 0


class Integrator(abc.ABC):
    """Base class of integrators: advance the state by one time step ``dt``.

    Parameters are validated by the subclass constructor.

    A step integrates Newton's equations for every particle,

        m dV/dt = F(r, V, w) ,   I dw/dt = T(r, V, w) ,   dr/dt = V

    with the forces F [force] and torques T [torque] the model composes from the
    interactions; the subclass decides how (explicitly, or with the pair
    resistances treated implicitly).

    Parameters
    ----------
    dt : time step [time] (reduced units: the scene's time unit)

    Examples
    --------
    A minimal explicit (forward Euler) integrator of the body forces only:

    >>> import numpy as np
    >>> from lubdyn.integrators import Integrator, StepInfo
    >>> class Drift(Integrator):
    ...     def step(self, state, model, want_pair_forces=False):
    ...         f = model.body_force(state)   # (N, 3) [force] or None
    ...         f = np.zeros_like(state.velocities) if f is None else f
    ...         state.positions += self.dt * state.velocities
    ...         state.velocities += self.dt * f * state.inv_m[:, None]
    ...         state.time += self.dt
    ...         state.step += 1
    ...         return StepInfo(max_speed=float(np.abs(state.velocities).max()))
    >>> Drift(dt=0.01).dt
    0.01
    """

    registered_name = ""
    implicit = False
    #: scene parameters and their kinds (merged over subclasses; lubdyn.units.Param)
    parameters = {"dt": Param("time", "time step")}

    def __init__(self, dt: float):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number, got {dt!r}")
        self.dt = float(dt)
        self._last_step: StepInfo | None = None

    def _report(self, info: StepInfo) -> StepInfo:
        """Return ``info`` from :meth:`step` (kept only for the compatibility
        properties :attr:`pair_force` and :attr:`wall_force`)."""
        self._last_step = info
        return info

    @property
    def pair_force(self) -> np.ndarray | None:
        """The last step's ``StepInfo.pair_force`` [force] (read-only; read the
        StepInfo instead)."""
        return None if self._last_step is None else self._last_step.pair_force

    @property
    def wall_force(self) -> np.ndarray | None:
        """The last step's ``StepInfo.wall_force`` [force] (read-only)."""
        return None if self._last_step is None else self._last_step.wall_force

    def setup(self, model, state) -> None:
        """Called once before the first step."""

    def remedy(self) -> str:
        """What to change when a run with this integrator becomes unstable."""
        return (f"Reduce dt (now {self.dt:g}) or use the semi-implicit integrator "
                "(iterations > 1 for large dt).")

    @abc.abstractmethod
    def step(self, state, model, want_pair_forces: bool = False) -> StepInfo:
        """Advance ``state`` in place by ``dt``."""

    def state_dict(self) -> dict:
        """The integrator's adaptive state for a checkpoint (arrays in reduced
        units); empty when it keeps none."""
        return {}

    def load_state_dict(self, d: dict) -> None:
        """Restore what :meth:`state_dict` returned."""

    def describe(self) -> dict:
        """Resolved parameters for summaries: ``type`` and ``dt`` [time] plus the
        subclass's own."""
        return {"type": self.registered_name or type(self).__name__, "dt": self.dt}

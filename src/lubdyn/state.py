"""The dynamical state: a handful of float64 arrays that kernels update in place.

Units are reduced (length = particle radius scale, mass from the particle density,
time from the scene). Nothing here knows about interactions or integrators.
"""

from __future__ import annotations

import copy

import attrs
import numpy as np

from .box import Box


def _as_vec3(a) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"expected an (N, 3) array, got shape {arr.shape}")
    return arr


@attrs.define(eq=False)
class State:
    """Positions, velocities, angular velocities and the per-particle constants.

    Attributes
    ----------
    positions : (N, 3) [length], wrapped into the box in periodic directions
    velocities : (N, 3) [length/time]
    omegas : (N, 3) [1/time] or None when rotation is not simulated
    radii : (N,) [length]
    masses : (N,) [mass]
    inertia : (N,) [mass length^2] (solid spheres, 2/5 m a^2) or None
    box : Box
    time : float [time]
    step : int
    le_offset : float [length]; x-displacement of the z-image above (Lees-Edwards)

    All quantities are in reduced units: lengths in particle radii a, masses from
    the particle density (a solid sphere has m = 4/3 pi rho a^3), times in the
    scene's time unit. The arrays are float64 and contiguous so that the kernels
    can update them in place.

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> box = Box((10.0, 10.0, 10.0))
    >>> st = State.from_arrays([[2.0, 5.0, 5.0], [5.0, 5.0, 5.0]], radii=1.0, box=box)
    >>> st.n, st.rotation
    (2, True)
    >>> round(float(st.masses[0]), 4)  # 4/3 pi a^3 at density 1
    4.1888
    """

    positions: np.ndarray = attrs.field(converter=_as_vec3)
    velocities: np.ndarray = attrs.field(converter=_as_vec3)
    omegas: np.ndarray | None
    radii: np.ndarray = attrs.field(converter=lambda a: np.ascontiguousarray(a, np.float64))
    masses: np.ndarray = attrs.field(converter=lambda a: np.ascontiguousarray(a, np.float64))
    inertia: np.ndarray | None
    box: Box
    time: float = 0.0
    step: int = 0
    le_offset: float = 0.0
    inv_m: np.ndarray = attrs.field(init=False, repr=False)
    inv_i: np.ndarray = attrs.field(init=False, repr=False)

    def __attrs_post_init__(self):
        n = self.positions.shape[0]
        for name in ("velocities",):
            if getattr(self, name).shape != (n, 3):
                raise ValueError(f"{name} must have shape ({n}, 3)")
        for name in ("radii", "masses"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"{name} must have shape ({n},)")
        if self.omegas is not None:
            self.omegas = _as_vec3(self.omegas)
            if self.omegas.shape != (n, 3):
                raise ValueError(f"omegas must have shape ({n}, 3)")
            if self.inertia is None:
                self.inertia = 0.4 * self.masses * self.radii**2
            self.inertia = np.ascontiguousarray(self.inertia, np.float64)
        if np.any(~(self.masses > 0)) or np.any(~(self.radii > 0)):
            raise ValueError("masses and radii must be positive")
        self.inv_m = 1.0 / self.masses
        self.inv_i = (1.0 / self.inertia) if self.inertia is not None else np.zeros(1)

    @property
    def n(self) -> int:
        """Number of particles N."""
        return self.positions.shape[0]

    @property
    def rotation(self) -> bool:
        """Whether angular velocities (and torques) are simulated."""
        return self.omegas is not None

    @classmethod
    def from_arrays(cls, positions, radii, box: Box, density: float = 1.0,
                    velocities=None, omegas=None, rotation: bool = True) -> State:
        """Build a state of solid spheres of the given density [mass/length^3].

        Parameters
        ----------
        positions : (N, 3) centres [length]
        radii : (N,) or one radius for all [length]
        box : Box
        density : particle density rho [mass/length^3]; m = 4/3 pi rho a^3 [mass]
            and I = 2/5 m a^2 [mass length^2]
        velocities : (N, 3) [length/time] (default: at rest)
        omegas : (N, 3) [1/time] (default: not spinning)
        rotation : whether to simulate rotation (False: ``omegas`` is None)

        Examples
        --------
        >>> from lubdyn import Box, State
        >>> st = State.from_arrays([[1, 1, 1]], radii=0.5, box=Box((4, 4, 4)),
        ...                        rotation=False)
        >>> st.omegas is None
        True
        """
        positions = _as_vec3(positions)
        n = positions.shape[0]
        radii = np.broadcast_to(np.asarray(radii, np.float64), (n,)).copy()
        masses = density * 4.0 / 3.0 * np.pi * radii**3
        vel = np.zeros((n, 3)) if velocities is None else _as_vec3(velocities).copy()
        om = None
        if rotation:
            om = np.zeros((n, 3)) if omegas is None else _as_vec3(omegas).copy()
        return cls(positions=positions.copy(), velocities=vel, omegas=om, radii=radii,
                   masses=masses, inertia=None if not rotation else 0.4 * masses * radii**2,
                   box=box)

    def copy(self) -> State:
        """An independent copy (the arrays are copied, the :class:`Box` shared)."""
        return State(positions=self.positions.copy(), velocities=self.velocities.copy(),
                     omegas=None if self.omegas is None else self.omegas.copy(),
                     radii=self.radii.copy(), masses=self.masses.copy(),
                     inertia=None if self.inertia is None else self.inertia.copy(),
                     box=self.box, time=self.time, step=self.step, le_offset=self.le_offset)

    def with_velocities(self, velocities: np.ndarray, omegas: np.ndarray | None) -> State:
        """A view of this state at other velocities [length/time] and angular
        velocities [1/time]: every other array is shared, nothing is copied or
        validated, and this state is not changed. The semi-implicit step hands it
        to velocity-dependent laws at the trial velocities of its Picard iteration.

        Examples
        --------
        >>> import numpy as np
        >>> from lubdyn import Box, State
        >>> st = State.from_arrays([[1.0, 1, 1]], radii=1.0, box=Box((4, 4, 4)))
        >>> trial = st.with_velocities(np.ones((1, 3)), st.omegas)
        >>> trial.velocities.tolist(), st.velocities.tolist(), trial.positions is st.positions
        ([[1.0, 1.0, 1.0]], [[0.0, 0.0, 0.0]], True)
        """
        view = copy.copy(self)
        view.velocities = velocities
        view.omegas = omegas
        return view

    def linear_momentum(self) -> np.ndarray:
        """Total linear momentum ``P = sum_i m_i v_i`` [mass length/time], shape (3,).

        Examples
        --------
        >>> from lubdyn import Box, State
        >>> st = State.from_arrays([[1, 1, 1]], radii=1.0, box=Box((4, 4, 4)),
        ...                        velocities=[[1.0, 0, 0]])
        >>> st.linear_momentum().round(4).tolist()
        [4.1888, 0.0, 0.0]
        """
        return (self.masses[:, None] * self.velocities).sum(axis=0)

    def angular_momentum(self, origin=None) -> np.ndarray:
        """Orbital plus spin angular momentum about ``origin`` (unwrapped positions
        are not tracked, so use this without periodic wrapping in the directions of
        interest)."""
        o = np.zeros(3) if origin is None else np.asarray(origin, float)
        L = np.cross(self.positions - o, self.masses[:, None] * self.velocities).sum(axis=0)
        if self.omegas is not None:
            L = L + (self.inertia[:, None] * self.omegas).sum(axis=0)
        return L

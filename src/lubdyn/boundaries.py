"""Boundary conditions in the gradient direction z.

:class:`Walls`
    Flat walls at ``z = 0`` (bottom) and ``z = Lz`` (top) moving along x with
    velocities ``-V_w`` and ``+V_w``: input shear rate ``2 V_w / Lz``.
:class:`LeesEdwards`
    No walls: z is periodic and the image above moves with ``+gdot Lz`` along x
    (bulk simple shear without slip).

Both impose a rate; ``Walls.stress_controlled(sigma, eta)`` and
``LeesEdwards.stress_controlled(sigma, eta)`` impose the shear stress instead
(:mod:`lubdyn.stress_control`).
"""

from __future__ import annotations

import attrs
import numpy as np


@attrs.frozen
class Walls:
    """Two flat walls sliding in opposite directions along x.

    Parameters
    ----------
    shear_rate : input shear rate gdot_in = 2 V_w / Lz [1/time]

    Examples
    --------
    >>> from lubdyn import Walls
    >>> w = Walls(shear_rate=0.1)
    >>> w.wall_speed(10.0), w.wall_velocities(10.0)[:, 0].tolist()
    (0.5, [-0.5, 0.5])
    """

    shear_rate: float = attrs.field(converter=float)
    kind = "walls"

    def wall_speed(self, lz: float) -> float:
        """Wall speed ``V_w = gdot_in Lz / 2`` [length/time] for a gap ``lz`` [length]."""
        return 0.5 * self.shear_rate * lz

    def wall_velocities(self, lz: float) -> np.ndarray:
        """Velocities [length/time] of the bottom and top wall, shape (2, 3):
        ``(-V_w, 0, 0)`` and ``(+V_w, 0, 0)``."""
        vw = self.wall_speed(lz)
        return np.array([[-vw, 0.0, 0.0], [vw, 0.0, 0.0]])

    def input_shear_rate(self, lz: float) -> float:
        """The imposed shear rate gdot_in [1/time] (independent of ``lz``)."""
        return self.shear_rate

    @property
    def periodic_z(self) -> bool:
        """Always False (the walls bound the box in z)."""
        return False

    @staticmethod
    def stress_controlled(shear_stress: float, viscosity: float, shear_rate=None):
        """Massless walls driven by the total shear stress ``shear_stress``
        [force/length^2] in a solvent of viscosity ``viscosity`` [mass/(length time)];
        ``shear_rate`` [1/time] is the reference rate (default ``sigma / eta``). See
        :class:`lubdyn.stress_control.StressWalls`.

        >>> from lubdyn import Walls
        >>> Walls.stress_controlled(1.0, 4.0).shear_rate
        0.25
        """
        from .stress_control import StressWalls

        return StressWalls(shear_stress=shear_stress, viscosity=viscosity,
                           shear_rate=shear_rate)


@attrs.frozen
class LeesEdwards:
    """Periodic sliding images in z (Lees-Edwards), shear rate gdot [1/time].

    The image above (``z + Lz``) moves with ``+gdot Lz`` [length/time] along x and
    is displaced by the offset ``gdot Lz t`` [length] (wrapped into ``[0, Lx)``).

    Parameters
    ----------
    shear_rate : imposed shear rate gdot [1/time]

    Examples
    --------
    >>> from lubdyn import LeesEdwards
    >>> le = LeesEdwards(shear_rate=0.05)
    >>> le.input_shear_rate(20.0), le.periodic_z
    (0.05, True)
    """

    shear_rate: float = attrs.field(converter=float)
    kind = "lees_edwards"

    def input_shear_rate(self, lz: float) -> float:
        """The imposed shear rate gdot [1/time] (independent of ``lz``)."""
        return self.shear_rate

    @property
    def periodic_z(self) -> bool:
        """Always True (the box is periodic in z)."""
        return True

    def current_shear_rate(self) -> float:
        """The rate gdot [1/time] of the coming step (constant here; stress control
        changes it)."""
        return self.shear_rate

    @staticmethod
    def stress_controlled(shear_stress: float, viscosity: float, shear_rate=None,
                          gain: float = 0.5, every: int = 1, average=None,
                          filter_strain=None):
        """Lees-Edwards images whose rate follows the total shear stress
        ``shear_stress`` [force/length^2] (viscosity ``viscosity`` [mass/(length
        time)]; ``shear_rate`` [1/time] is the initial rate, default ``sigma / eta``;
        ``gain``, ``every``, ``average`` (``"two_steps"``, the default, or
        ``"last_step"``) and ``filter_strain`` (a strain window, default 0) set the
        feedback). See
        :class:`lubdyn.stress_control.StressLeesEdwards`.

        >>> from lubdyn import LeesEdwards
        >>> LeesEdwards.stress_controlled(1.0, 4.0).current_shear_rate()
        0.25
        """
        from .stress_control import StressLeesEdwards

        extra = {k: v for k, v in (("average", average), ("filter_strain", filter_strain))
                 if v is not None}
        return StressLeesEdwards(shear_stress=shear_stress, viscosity=viscosity,
                                 shear_rate=shear_rate, gain=gain, every=every, **extra)

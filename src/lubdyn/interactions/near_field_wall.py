"""Sphere-wall near-field lubrication with the O(1) constants (Brenner; Goldman, Cox & Brenner).

For a sphere of radius ``a`` at surface gap ``h`` from a plane wall, ``L = ln(a/h)``:

    normal      kn = 6 pi eta a ( a/h + 1/5 L + K_N )     K_N = 0.97128
    tangential  kt = 6 pi eta a ( 8/15 L + K_T )          K_T = 0.9588

Sources of the constants (checked in ``tests/test_near_field_constants.py``):

* ``1/5 L`` and ``K_N``: the inner expansion of Brenner's (1961) exact bispherical
  series for a sphere approaching a plane (Cox & Brenner 1967, Chem. Eng. Sci. 22,
  1753). ``K_N = 0.97128`` is the limit of Brenner's series, summed and extrapolated
  in the test (its next term, ``(1/21) h/a L``, comes out of the same fit). The paper
  prints ``0.971264`` (kept by :class:`~lubdyn.interactions.wall.WallLubrication`,
  which reproduces the paper); the two differ by 1.6e-5 absolute, 2e-9 of ``kn`` at
  ``h = 1e-3 a``.
* ``8/15 L + K_T``: Goldman, Cox & Brenner (1967, Chem. Eng. Sci. 22, 637), the
  force on a sphere translating parallel to the wall. ``K_T = 0.9588`` reproduces
  O'Neill's (1964) exact bispherical value at ``h = 0.003202 a`` (4.0223, GCB's
  Table 1) to 1e-5.

``kn`` and ``kt`` act on the velocity relative to the wall (the ``wall_resistance``
role). Goldman, Cox & Brenner's full near-wall result also couples translation and
rotation (:data:`GCB_COUPLING`: torque ``8 pi eta a^2 U (1/10 L - 0.1895)`` on a
translating sphere, force ``6 pi eta a^2 W (2/15 L - 0.2526)`` and torque
``8 pi eta a^3 W (2/5 L + 0.3817)`` on a rotating one, each also checked against
O'Neill's exact values); the wall role has no torque or spin, so these are not
applied (as in the paper's wall law). The difference to
:class:`~lubdyn.interactions.wall.WallLubrication` is the tangential constant ``K_T``,
which the paper's law drops: at ``h = 1e-3 a`` the paper's ``kt`` is 20 % below this one.

Regularisation holds the coefficients at ``h = r_delta a`` below it. The reach is
``h < gap_cutoff a`` with ``gap_cutoff <= 1``.
"""

from __future__ import annotations

from typing import ClassVar

import attrs
import numba as nb
import numpy as np

from ..errors import SceneError
from ..units import param
from ._validators import positive
from .base import WALL_RESISTANCE, Interaction, WallResistances

#: O(1) constant of the normal resistance: limit of Brenner's (1961) exact series
#: (Cox & Brenner 1967); the paper's 0.971264 is 1.6e-5 below it
BRENNER_K_NORMAL = 0.97128
#: O(1) constant of the tangential translation resistance (Goldman, Cox & Brenner
#: 1967); O'Neill's (1964) exact value at h = 0.003202 a confirms it to 1e-5
GCB_K_TANGENTIAL = 0.9588
#: Goldman, Cox & Brenner's (1967) coupling constants, not applied by the wall role
#: (it has no torque or spin): name -> (coefficient of L, constant, normalisation).
#: ``torque_translation``: T / (8 pi eta a^2 U) = 1/10 L - 0.1895;
#: ``force_rotation``: F / (6 pi eta a^2 W) = 2/15 L - 0.2526;
#: ``torque_rotation``: T / (8 pi eta a^3 W) = 2/5 L + 0.3817.
GCB_COUPLING = {"torque_translation": (0.1, -0.1895), "force_rotation": (2 / 15, -0.2526),
                "torque_rotation": (0.4, 0.3817)}


@nb.njit(cache=True)
def near_field_wall_kernel(h, a, n, eta, gap_cutoff, r_delta, k_n, k_t, kn, kt):
    """Add the near-wall resistances of the first ``n`` particle-wall pairs."""
    for k in range(n):
        ak = a[k]
        if h[k] >= gap_cutoff * ak:
            continue
        g = h[k] if h[k] > r_delta * ak else r_delta * ak
        lg = np.log(ak / g)
        c = 6.0 * np.pi * eta * ak
        kn[k] += c * (ak / g + 0.2 * lg + k_n)
        kt[k] += c * (8.0 / 15.0 * lg + k_t)


def near_field_wall_reference(h, a, eta, gap_cutoff, r_delta, k_n=BRENNER_K_NORMAL,
                              k_t=GCB_K_TANGENTIAL):
    """Pure-NumPy reference of :func:`near_field_wall_kernel` (for tests)."""
    h = np.asarray(h, float)
    g = np.maximum(h, r_delta * a)
    lg = np.log(a / g)
    on = h < gap_cutoff * a
    c = 6 * np.pi * eta * a
    return (np.where(on, c * (a / g + lg / 5 + k_n), 0.0),
            np.where(on, c * (8 / 15 * lg + k_t), 0.0))


@attrs.frozen
class NearFieldWallLubrication(Interaction):
    """Sphere-wall lubrication with the Brenner and Goldman-Cox-Brenner constants.

    Parameters
    ----------
    viscosity : eta [mass/(length time)]
    gap_cutoff : reach as a surface gap in units of the radius (default 1; at most 1)
    regularisation : inner gap in units of the radius (default 0.001)

    The coefficients are the normal and tangential resistances [force/velocity] to
    the sphere's velocity relative to the wall.

    Examples
    --------
    At ``h = 1e-3 a``, per ``6 pi eta a``: normal ``a/h + L/5 + 0.97128``, tangential
    ``8/15 L + 0.9588``:

    >>> import math
    >>> from lubdyn.interactions.near_field_wall import NearFieldWallLubrication
    >>> kn, kt = NearFieldWallLubrication(viscosity=1.0).coefficients(1e-3)
    >>> round(float(kn) / (6 * math.pi), 3), round(float(kt) / (6 * math.pi), 3)
    (1002.353, 4.643)
    """

    roles: ClassVar[frozenset[str]] = frozenset({WALL_RESISTANCE})

    viscosity: float = param("viscosity", converter=float, validator=positive,
                             doc="fluid viscosity eta (default: [fluid] viscosity)")
    gap_cutoff: float = param("length", default=1.0, converter=float, validator=positive,
                              doc="largest sphere-wall gap that interacts (at most 1 a)")
    regularisation: float = param("dimensionless", default=1e-3, converter=float,
                                  validator=positive,
                                  doc="inner regularisation gap, in units of the radius")

    def check(self, field: str) -> None:
        if self.gap_cutoff > 1.0 + 1e-12:
            raise SceneError(f"{field}.gap_cutoff", f"a wall reach of {self.gap_cutoff} a is "
                             "beyond the range where the near-wall forms are asymptotic.",
                             "use gap_cutoff <= 1.")
        if self.regularisation >= self.gap_cutoff:
            raise SceneError(f"{field}.regularisation", "the regularisation gap must be smaller "
                             "than the wall reach.", "use e.g. 0.001.")

    def wall_reach(self) -> float:
        return self.gap_cutoff

    def add_wall_resistance(self, walls, state, out: WallResistances) -> None:
        near_field_wall_kernel(walls.h, walls.a, walls.n, self.viscosity, self.gap_cutoff,
                               self.regularisation, BRENNER_K_NORMAL, GCB_K_TANGENTIAL,
                               out.normal, out.tangential)

    def coefficients(self, gap, a=1.0):
        """(normal, tangential) resistances at the given wall gap(s)."""
        return near_field_wall_reference(gap, a, self.viscosity, self.gap_cutoff,
                                         self.regularisation)

"""Short-range DLVO-type repulsion (paper Eq. 5), between particles and at walls.

    f(h) = F0 tau exp(-tau h) / (1 - exp(-tau h)),   h = s / a_e

a central force [force] along ``e`` (pushing the pair apart), with ``s`` the
surface gap and ``a_e = 2 a_i a_j/(a_i + a_j)`` (the radius for equal spheres).
Against a wall the same law acts with ``s`` the sphere-wall gap and ``a_e = a``
(as the authors' public code does; the paper prints no wall repulsion).

Its stiffness ``k = -df/ds = F0 tau^2 exp(tau h) / (a_e (exp(tau h) - 1)^2)``
[force/length] lets the semi-implicit integrator treat it linearly implicitly.
``tau = 1000`` models hard spheres, ``100`` soft ones. The force has no cut-off of
its own; it is evaluated for every pair inside the reach ``cutoff`` where
``tau h <= 40``, and dropped beyond (below 4.25e-18 F0 tau [force]; see
:func:`dlvo_kernel`).
"""

from __future__ import annotations

from typing import ClassVar

import attrs
import numba as nb
import numpy as np

from ..errors import SceneError
from ..units import param
from ._validators import non_negative, positive
from .base import PAIR_FORCE, WALL_FORCE, Interaction, PairForces, PairKernel

#: the cut of :func:`dlvo_kernel`: pairs with ``tau h`` above it get no force
TAU_H_CUT = 40.0


@nb.njit(cache=True, nogil=True)
def dlvo_kernel(s, ai, aj, n, f0, tau, reach, force, stiffness):
    """Add the repulsion magnitude and stiffness of the first n pairs.

    Eq. (5) of the paper: ``f = F0 tau exp(-tau h) / (1 - exp(-tau h))`` [force]
    (positive: repulsive) with ``h = s / a_e``, and its stiffness ``k = -df/ds``
    [force/length], for gaps ``s`` and radii ``ai``, ``aj`` [length]; ``f0`` [force],
    ``tau`` dimensionless, ``reach`` the centre-distance cut-off in units of
    ``(a_i + a_j)/2``. Gaps at or below zero (overlap) get the force of a tiny
    positive gap (``h = 1e-12``) so that the integrator's overlap check, not a NaN,
    reports them.

    Evaluation. With ``E = exp(tau h) - 1`` [dimensionless] the force is
    ``f = F0 tau / E`` and the stiffness ``k = f (tau/a_e) (1 + 1/E)``: one
    exponential and one reciprocal per pair. ``E`` is ``exp(tau h) - 1`` for
    ``tau h > 1`` (the subtraction then loses at most a factor ``e/(e - 1)`` of
    the exponential's rounding) and ``expm1(tau h)`` below. ``f`` and ``k`` are
    within a relative ``8 (1 + tau h) u`` (``u = 2^-53``: at most 3.6e-14 at the
    cut) of Eq. (5) and its stiffness at the given ``s, a_i, a_j``, as the
    quotients of earlier releases were: the factor ``tau h``, the condition number
    of ``exp(-tau h)``, carries the rounding of ``tau h`` itself.

    Cut. Pairs with ``tau h > 40`` (``TAU_H_CUT``) get nothing: the dropped
    force is below ``F0 tau exp(-40) / (1 - exp(-40)) = 4.25e-18 F0 tau`` [force],
    under 1/26 of the double rounding unit (2^-53 = 1.1e-16) of a force of the
    law's scale ``F0 tau`` (in the paper's scenes ``F0 tau`` is the viscous force
    ``6 pi eta a^2 gdot``), and the dropped stiffness ``(tau/a_e)(1 + e^-40)`` times
    that [force/length]. The exponential is then evaluated for about one pair in
    eight of the paper scene.

    Examples
    --------
    >>> import numpy as np
    >>> f, k = np.zeros(2), np.zeros(2)
    >>> dlvo_kernel(np.array([0.001, 0.01]), np.ones(2), np.ones(2), 2, 8.4318e-3, 1000.0,
    ...             3.0, f, k)
    >>> f.round(5).tolist(), k.round(2).tolist()
    ([4.90711, 0.00038], [7762.94, 0.38])
    """
    f0tau = f0 * tau
    th_min = tau * 1e-12
    for k in range(n):
        a_i = ai[k]
        a_j = aj[k]
        asum = a_i + a_j
        if s[k] + asum >= 0.5 * reach * asum:
            continue
        # tau h > 40 (h = s/a_e): the cut (see the docstring)
        if tau * s[k] * asum > 2.0 * TAU_H_CUT * a_i * a_j:
            continue
        t_ae = tau * asum / (2.0 * a_i * a_j)  # tau / a_e [1/length]
        th = s[k] * t_ae
        if th < th_min:
            th = th_min
        if th > 1.0:
            em = np.exp(th) - 1.0
        else:
            em = np.expm1(th)  # exp(tau h) - 1, accurate for small tau h
        rem = 1.0 / em
        fk = f0tau * rem
        force[k] += fk
        stiffness[k] += fk * t_ae * (1.0 + rem)


@nb.njit(cache=True, nogil=True)
def dlvo_piece(a, b, pairs, vel, omg, params, out):
    """:func:`dlvo_kernel` on the pairs ``a:b`` of the active list: the compiled
    per-piece kernel the model's threads call (calling convention of
    :class:`~lubdyn.interactions.base.PairKernel`; ``params`` = ``(f0, tau,
    reach)``, ``out`` = ``(force, stiffness)``)."""
    f0, tau, reach = params
    dlvo_kernel(pairs[7][a:b], pairs[4][a:b], pairs[5][a:b], b - a, f0, tau, reach,
                out[0][a:b], out[1][a:b])


def dlvo_reference(s, a_e, f0, tau):
    """Plain NumPy restatement of Eq. (5) and its stiffness (for tests): the force
    [force] and stiffness [force/length] at gaps ``s`` [length] for the pair radius
    ``a_e`` [length], ``f0`` [force] and ``tau`` (dimensionless).

    Examples
    --------
    >>> f, k = dlvo_reference([0.001, 0.01], 1.0, 8.4318e-3, 1000.0)
    >>> f.round(5).tolist(), k.round(2).tolist()
    ([4.90711, 0.00038], [7762.94, 0.38])
    """
    h = np.asarray(s, float) / a_e
    x = np.exp(-tau * h)
    f = f0 * tau * x / (1 - x)
    k = f0 * tau**2 * x / (1 - x) ** 2 / a_e
    return f, k


@attrs.frozen
class DLVORepulsion(Interaction):
    """DLVO-type repulsion between particles (and, with ``walls = true``, at walls).

    Parameters
    ----------
    f0 : peak magnitude F0 [force] (shear test: 8.4318e-3)
    tau : inverse range in units of 1/a (1000 hard, 100 soft)
    cutoff : centre-distance reach rc [length] for radius-1 spheres (default 3)
    walls : also repel from the walls

    Examples
    --------
    The force ``F(h) = F0 tau exp(-tau h) / (1 - exp(-tau h))`` [force] at the
    surface gap ``h = s / a_e`` (``a_e = 2 a_i a_j/(a_i + a_j)``):

    >>> from lubdyn.interactions import DLVORepulsion
    >>> from lubdyn.interactions.repulsion import dlvo_reference
    >>> law = DLVORepulsion(f0=1e-2, tau=100.0)
    >>> f, k = dlvo_reference(0.01, 1.0, law.f0, law.tau)
    >>> round(float(f), 6)   # 1e-2 * 100 * e^-1 / (1 - e^-1)
    0.581977
    """

    roles: ClassVar[frozenset[str]] = frozenset({PAIR_FORCE, WALL_FORCE})

    f0: float = param("force", converter=float, validator=non_negative,
                      doc="peak magnitude F0 of the repulsion")
    tau: float = param("dimensionless", default=1000.0, converter=float, validator=positive,
                       doc="inverse range, in units of 1/a_e (1000 hard, 100 soft)")
    cutoff: float = param("length", default=3.0, converter=float, validator=positive,
                          doc="centre-distance reach rc for radius-1 spheres")
    walls: bool = param("boolean", default=True, converter=bool,
                        doc="also repel from the walls")

    def check(self, field: str) -> None:
        if self.cutoff <= 2.0:
            raise SceneError(f"{field}.cutoff", "the reach must exceed the contact distance 2.",
                             "use 3.")

    def pair_reach(self) -> float:
        return self.cutoff

    def wall_reach(self) -> float:
        return (self.cutoff - 2.0) if self.walls else 0.0

    def add_pair_force(self, pairs, state, out: PairForces) -> None:
        dlvo_kernel(pairs.s, pairs.ai, pairs.aj, pairs.n, self.f0, self.tau, self.cutoff,
                    out.force, out.stiffness)

    def pair_force_kernel(self) -> PairKernel:
        return PairKernel(dlvo_piece, (self.f0, self.tau, self.cutoff))

    def add_wall_force(self, walls, state, out: PairForces) -> None:
        if not self.walls:
            return
        # wall pair: radius a against a flat wall; a_e = a via a_i = a_j = a
        dlvo_kernel(walls.h, walls.a, walls.a, walls.n, self.f0, self.tau,
                    2.0 + self.wall_reach(), out.force, out.stiffness)

    @property
    def _np(self):  # pragma: no cover - convenience for notebooks
        return np

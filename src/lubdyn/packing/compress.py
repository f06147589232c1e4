"""Packings above phi = 0.60: compression in small, adaptive steps with backtracking.

Growth with overlap removal (:mod:`lubdyn.packing.generate`) grows the radii by 2 %
whenever the overlaps are below 10 % of a radius; near jamming that leaves
overlaps it cannot remove, and it stalls below phi ~ 0.55. Above
:data:`~lubdyn.packing.radii.PHI_GROWTH` the generator therefore grows that way
only up to ``phi = 0.55`` (radii scaled by a common factor ``s < 1``) and then
*compresses*:

1. From an overlap-free configuration at scale ``s_ok`` the radii grow by the
   relative step ``ds`` (1 % at first): ``s = min(1, s_ok (1 + ds))``.
2. Overlap-removal passes (the same Jacobi step as the growth) relax the
   configuration until no pair violates the gap criterion at scale ``s``, at most
   ``relax_passes`` passes.
3. If they succeed, the configuration is kept (``s_ok = s``) and the step grows
   back by half (never above its start). If not, the last overlap-free
   configuration is restored and the step is halved; below ``ds_min`` the
   configuration is taken as jammed and the generator gives up, reporting the
   fraction ``phi s_ok^3`` it reached.

This is a deterministic, athermal compression: each step is a small, quasi-static
increase of the fraction followed by relaxation, so the packing approaches random
close packing (about 0.64 for equal spheres and somewhat above for 1:1.4
bidisperse spheres with Lees-Edwards/periodic boxes; walls lower the reachable
fraction of a thin box, see docs/friction.md "Above phi 0.60"). Every step is
float64 and single-threaded, so the same input gives bitwise-identical positions.
Lengths in the reduced unit [length].
"""

from __future__ import annotations

import numpy as np

from .overlap import _apply, _overlap_pass

#: fraction the plain growth reaches before the compression takes over
PHI_PRECOMPRESS = 0.55
#: first (and largest) relative growth of the radii per compression step
STEP_START = 1.0e-2
#: smallest relative step tried before the packing counts as jammed
STEP_MIN = 1.0e-4
#: overlap-removal passes allowed per compression step
RELAX_PASSES = 2000


def relax(pos, disp, a, scale, half, margin, geom, omega, passes) -> bool:
    """Overlap-removal passes at the radii ``scale * a`` until no pair violates the
    gap criterion (returns True), at most ``passes`` of them (returns False; ``pos``
    is then left where the passes brought it).

    ``geom = (min_gap, lengths, periodic_z, zlo, zhi)``; ``half`` is added to the
    radii that define a violation, ``margin`` on top of them to the radii that are
    pushed apart (as in :func:`lubdyn.packing.generate_packing`).
    """
    min_gap, lengths, periodic_z, zlo, zhi = geom
    strict = scale * a + half
    push = strict + margin
    for _ in range(int(passes)):
        _, nviol, _ = _overlap_pass(pos, push, strict, a, min_gap, lengths, periodic_z, disp)
        if nviol == 0:
            return True
        _apply(pos, disp, omega, lengths, periodic_z, zlo, zhi)
    return False


def compress(pos, a, scale, half, margin, geom, omega, relax_passes: int = RELAX_PASSES,
             step: float = STEP_START, step_min: float = STEP_MIN) -> tuple[np.ndarray, float]:
    """Compress an overlap-free configuration at scale ``scale`` towards ``s = 1``.

    Returns ``(positions, s_ok)``: the last overlap-free positions and their scale
    (``s_ok = 1.0`` when the full radii were reached). ``pos`` is used as work
    space. See the module docstring for the protocol.
    """
    disp = np.zeros_like(pos)
    s_ok = float(scale)
    pos_ok = pos.copy()
    ds = float(step)
    while s_ok < 1.0:
        s = min(1.0, s_ok * (1.0 + ds))
        if relax(pos, disp, a, s, half, margin, geom, omega, relax_passes):
            s_ok = s
            pos_ok[:] = pos
            ds = min(float(step), 1.5 * ds)
        else:
            pos[:] = pos_ok
            ds *= 0.5
            if ds < step_min:
                break
    return pos_ok, s_ok

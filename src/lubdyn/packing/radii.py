"""How many spheres of which radii a packing holds, from ``phi``, ``n`` or ``radii``.

Radii are in the reduced unit [length] (radius 1 by default); ``phi`` is the volume
fraction of the whole box (dimensionless).
"""

from __future__ import annotations

import math

import numpy as np

from ..box import Box
from ..errors import SceneError

#: Largest volume fraction the plain growth with overlap removal is used for; above it
#: :func:`~lubdyn.packing.generate_packing` compresses (:mod:`lubdyn.packing.compress`).
PHI_GROWTH = 0.60
#: Largest volume fraction :func:`~lubdyn.packing.generate_packing` attempts: just above
#: random close packing of its densest random packings (1:1.4 bidisperse spheres in a
#: periodic box reach about 0.645); a target it cannot reach below this fails with the
#: fraction it reached.
PHI_MAX = 0.65

#: the advice of the errors for a fraction above PHI_MAX
PHI_MAX_FIX = (f"choose 0 < phi <= {PHI_MAX}: random packings of spheres jam near 0.64 "
               "(equal spheres, periodic box; bidisperse ones a little above, walls and "
               "small boxes lower); denser states need positions from a file.")

_SPHERE = 4.0 / 3.0 * math.pi


def _resolve_radii(box: Box, phi, n, radii) -> np.ndarray:
    volume = box.volume
    if phi is not None:
        try:
            phi = float(phi)
        except (TypeError, ValueError):
            raise SceneError("particles.phi", f"phi must be a number, got {phi!r}.") from None
        if not (math.isfinite(phi) and 0.0 < phi <= PHI_MAX):
            raise SceneError(
                "particles.phi",
                f"volume fraction {phi!r} is outside (0, {PHI_MAX}], the fractions the "
                "packing generator attempts.", fix=PHI_MAX_FIX)
    if n is not None:
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise SceneError("particles.n", f"number of particles must be an integer >= 1, "
                             f"got {n!r}.", fix="set n >= 1 or give phi instead.")
        n = int(n)

    if radii is not None:
        a = np.array(radii, dtype=np.float64, copy=True).reshape(-1)
        if a.size < 1:
            raise SceneError("particles.radii", "no radii given (N < 1).",
                             fix="give at least one radius.")
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise SceneError("particles.radii", "radii must be finite and positive.")
        if n is not None and n != a.size:
            raise SceneError("particles.n", f"n = {n} but {a.size} radii were given.",
                             fix="drop n or make it equal to len(radii).")
    elif n is not None:
        a = np.ones(n)
    elif phi is not None:
        count = int(round(phi * volume / _SPHERE))
        if count < 1:
            raise SceneError(
                "particles.phi",
                f"phi = {phi} in a box of volume {volume:.4g} holds no radius-1 sphere "
                "(N < 1).", fix="increase phi or the box size.")
        return np.ones(count)
    else:
        raise SceneError("particles.phi", "no particle content given.",
                         fix="give phi, n or radii.")

    if phi is not None:  # rescale the given sizes by a common factor to reach phi
        a *= (phi * volume / (_SPHERE * float(np.sum(a ** 3)))) ** (1.0 / 3.0)
    else:
        implied = _SPHERE * float(np.sum(a ** 3)) / volume
        if implied > PHI_MAX:
            raise SceneError(
                "particles.phi",
                f"the given particles fill phi = {implied:.4f} of the box, above {PHI_MAX} "
                "(the largest fraction the packing generator attempts).",
                fix="use fewer or smaller particles, or a larger box; " + PHI_MAX_FIX)
    return a

"""Initial configurations: dense, non-overlapping sphere packings.

One module per idea:

* ``lubdyn.packing.generate``: :func:`generate_packing`, growth with overlap
  removal (its docstring states the algorithm);
* ``lubdyn.packing.compress``: above :data:`PHI_GROWTH` (0.60), the compression in
  small adaptive steps that takes the packing on towards random close packing;
* ``lubdyn.packing.overlap``: the numba overlap-removal pass it repeats;
* ``lubdyn.packing.radii``: the radii from ``phi``, ``n`` or ``radii``,
  :data:`PHI_GROWTH` and :data:`PHI_MAX`;
* ``lubdyn.packing.gaps``: the closest pair, the smallest sphere and wall gaps;
* ``lubdyn.packing.order``: the slab-by-slab particle order and the initial
  velocities on the shear profile.

All lengths are in the reduced unit [length] of the box (particle radius 1 by
default). The names below are the public API (``lubdyn.packing.generate_packing``
and so on).
"""

from __future__ import annotations

from .gaps import closest_pair, min_surface_gap, min_surface_gap_reference, min_wall_gap
from .generate import generate_packing
from .order import random_velocities_linear_profile, spatial_order
from .radii import PHI_GROWTH, PHI_MAX, PHI_MAX_FIX

__all__ = [
    "PHI_GROWTH",
    "PHI_MAX",
    "PHI_MAX_FIX",
    "generate_packing",
    "closest_pair",
    "min_surface_gap",
    "min_surface_gap_reference",
    "min_wall_gap",
    "random_velocities_linear_profile",
    "spatial_order",
]

"""Stage 4 of loading a scene: the [particles] section (count, radii, polydispersity,
positions and initial velocities) checked against the box.

Radii are in the scene's length unit (reduced: particle radii a); a packing lubdyn
generates is only described here (count and radii); the positions are drawn when
the simulation is built (:func:`lubdyn.scene.build.build_state`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..box import Box
from ..errors import SceneError
from ..packing import PHI_MAX, PHI_MAX_FIX, closest_pair
from ..units import REDUCED, UnitSystem, to_reduced
from . import schema as S
from .arrays import read_array
from .convert import _finite, _fixed_section

#: more particles than this is taken for a mistake (a box or radius in the wrong unit)
MAX_PARTICLES = 10_000_000
#: cells of one particle diameter the box may span (the cell lists allocate one slot each)
MAX_CELLS = 100_000_000


def _check_positions(pos: np.ndarray, radii: np.ndarray, box: Box, field: str) -> None:
    if pos.shape[0] < 1:
        raise SceneError(field, "no particles given.")
    bad = np.where(~np.all(np.isfinite(pos), axis=1))[0]
    if bad.size:
        raise SceneError(field, f"particle {bad[0]} has a non-finite position {pos[bad[0]]}.")
    lengths = box.array
    for k, name in enumerate("xyz"):
        x = pos[:, k]
        if k < 2 or box.periodic_z:
            out = np.where((x < 0) | (x >= lengths[k]))[0]
            if out.size:
                p = int(out[0])
                raise SceneError(field, f"particle {p} lies outside the box: {name} = {x[p]:g} "
                                 f"not in [0, {lengths[k]:g}).",
                                 "wrap the coordinates into the box or enlarge it.")
        else:
            lo = x - radii
            hi = lengths[2] - x - radii
            out = np.where((lo <= 0) | (hi <= 0))[0]
            if out.size:
                p = int(out[0])
                raise SceneError(field, f"particle {p} at z = {x[p]:g} (radius {radii[p]:g}) "
                                 f"crosses a wall (walls at z = 0 and z = {lengths[2]:g}).",
                                 "move it inside, at least one radius from each wall.")
    i, j, g = closest_pair(pos, radii, box)
    if g <= 0:
        raise SceneError(field, f"particles {i} and {j} overlap (surface gap {g:.4g}).",
                         "separate them (surface gaps must be positive; 0.01 is usual).")



def _resolve_particles(raw, box: Box, boundary: str, base_dir: Path, arrays: dict,
                       system: UnitSystem = REDUCED) -> dict:
    if "particles" not in raw:
        raise SceneError("particles", "the scene has no [particles] section.",
                         "add [particles] phi = 0.4 (or n = ..., or positions = 'file').")
    p = _fixed_section(raw, "particles", skip=("radius", "size_distribution"), system=system)
    given = [k for k in ("phi", "n", "positions") if k in p]
    if len(given) != 1:
        raise SceneError("particles", "give exactly one of phi, n or positions"
                         + (f" (got {', '.join(given)})." if given else "."),
                         "phi = 0.4 packs spheres randomly; positions = 'file.csv' reads them.")
    _finite(p["density"], "particles.density", positive=True)
    _finite(p["min_gap"], "particles.min_gap", non_negative=True)
    if "wall_gap" in p:
        _finite(p["wall_gap"], "particles.wall_gap", non_negative=True)
    if "max_iter" in p and p["max_iter"] < 1:
        raise SceneError("particles.max_iter", "must be >= 1.")
    if p["seed"] < 0:
        raise SceneError("particles.seed", f"must be >= 0, got {p['seed']}.")
    # radius: one value for all particles, or a list with one per particle
    rad = raw["particles"].get("radius", 1.0)
    if isinstance(rad, (list, tuple)):
        radii = np.array([to_reduced(r, "length", f"particles.radius[{k}]", system)
                          for k, r in enumerate(rad)])
        p["radius"] = radii.tolist()
    else:
        p["radius"] = to_reduced(rad, "length", "particles.radius", system)
        radii = np.array([p["radius"]], float)
    if radii.size == 0 or not np.all(np.isfinite(radii) & (radii > 0)):
        raise SceneError("particles.radius", "radii must be positive numbers.")
    # size distribution: radii drawn from the seed (lubdyn.polydisperse); ``radius`` is
    # its reference length (small radius, unit of min/max, or mean radius)
    dist = None
    if "size_distribution" in raw["particles"]:
        from ..polydisperse import mean_cubed_factor, radius_range, resolve_size_distribution

        if radii.size > 1:
            raise SceneError("particles.size_distribution", "give either a list of radii or "
                             "a size distribution, not both.",
                             "drop the list and keep radius = one value (the reference "
                             "radius of the distribution).")
        if "positions" in p:
            raise SceneError("particles.size_distribution", "a size distribution draws the "
                             "radii of a packing lubdyn generates; given positions need their "
                             "radii given too.", "use radius = [a_1, ..., a_N] with positions, "
                             "or phi / n with size_distribution.")
        dist = resolve_size_distribution(raw["particles"]["size_distribution"])
        p["size_distribution"] = dist
        _, a_hi = radius_range(dist, float(radii[0]))
        radii = np.array([a_hi], float)  # the largest possible radius, for the checks below
    diameter = 2.0 * float(radii.max())
    with np.errstate(all="ignore"):
        cells = math.prod(max(1.0, float(np.floor(L / diameter))) for L in box.lengths)
    if not cells <= MAX_CELLS:
        raise SceneError("box.lengths", f"the box {list(box.lengths)} spans {cells:.3g} cells "
                         f"of one particle diameter ({diameter:g}), more than lubdyn's cell "
                         f"lists handle ({MAX_CELLS:.0e}).",
                         "check the box lengths and the radius (and their units).")
    if "phi" in p:
        phi = p["phi"]
        if not (math.isfinite(phi) and 0.0 < phi <= PHI_MAX):
            raise SceneError("particles.phi", f"volume fraction {phi!r} is outside (0, {PHI_MAX}], "
                             "the fractions the packing generator attempts.", PHI_MAX_FIX)
        if radii.size > 1:
            raise SceneError("particles.radius", "a list of radii needs n or positions, not phi.")
        with np.errstate(all="ignore"):  # float64 powers overflow to inf, not raise
            a3 = float(np.float64(radii[0]) ** 3 if dist is None else
                       np.float64(p["radius"]) ** 3 * mean_cubed_factor(dist))
            count = float(phi) * float(box.volume) / (4.0 / 3.0 * math.pi * a3) \
                if a3 > 0 else math.inf
        if not (math.isfinite(count) and count <= MAX_PARTICLES):
            raise SceneError("particles.phi", f"phi = {phi} in a box of {box.volume:.3g} a^3 "
                             f"with radius {radii[0]:g} means {count:.3g} particles, more "
                             f"than lubdyn handles ({MAX_PARTICLES:.0e}).",
                             "check the box lengths and the radius (and their units).")
        n = int(round(count))
        if n < 1:
            raise SceneError("particles.phi", f"phi = {phi} leaves no particle in this box.",
                             "increase phi or the box size.")
        if dist is not None:
            from ..polydisperse import sample_radii

            radii = sample_radii(dist, float(p["radius"]), p["seed"],
                                 volume=float(phi) * float(box.volume))
            n = radii.size
        if n < 1:
            raise SceneError("particles.phi", f"phi = {phi} leaves no particle in this box.",
                             "increase phi or the box size.")
    elif "n" in p:
        n = p["n"]
        if n < 1:
            raise SceneError("particles.n", f"need at least one particle, got {n}.")
        if n > MAX_PARTICLES:
            raise SceneError("particles.n", f"{n} particles are more than lubdyn handles "
                             f"({MAX_PARTICLES:.0e}).", "use fewer particles.")
        if dist is not None:
            from ..polydisperse import sample_radii

            radii = sample_radii(dist, float(p["radius"]), p["seed"], n=n)
    else:
        pos, rec = read_array(p["positions"], "positions", "particles.positions", base_dir,
                              system)
        p["positions"] = rec
        n = pos.shape[0]
        arrays["positions"] = pos
    if radii.size not in (1, n):
        raise SceneError("particles.radius", f"{radii.size} radii for {n} particles.")
    radii = np.broadcast_to(radii, (n,)).astype(float)
    arrays["radii"] = radii
    if "positions" in arrays:
        _check_positions(arrays["positions"], radii, box, "particles.positions")
    else:
        implied = 4.0 / 3.0 * math.pi * float(np.sum(radii ** 3)) / box.volume
        if implied > PHI_MAX:
            raise SceneError("particles.n", f"{n} particles fill phi = {implied:.3f} of the box, "
                             f"above {PHI_MAX} (the largest fraction the packing generator "
                             "attempts).", "use fewer particles or a larger box; " + PHI_MAX_FIX)
    if p["initial_velocity"] not in S.INITIAL_VELOCITIES:
        raise SceneError("particles.initial_velocity",
                         f"unknown initial velocity {p['initial_velocity']!r}.",
                         f"use one of {', '.join(S.INITIAL_VELOCITIES)} or a velocities file.")
    if "velocities" in p:
        if "initial_velocity" in raw["particles"]:
            raise SceneError("particles.velocities", "give either velocities (a file) or "
                             "initial_velocity, not both.")
        del p["initial_velocity"]
    for what in ("velocities", "omegas"):
        if what not in p:
            continue
        arr, rec = read_array(p[what], what, f"particles.{what}", base_dir, system)
        if arr.shape != (n, 3):
            raise SceneError(f"particles.{what}", f"expected {n} rows of 3 values, got "
                             f"{arr.shape[0]}.")
        if not np.all(np.isfinite(arr)):
            raise SceneError(f"particles.{what}", "contains non-finite values.")
        p[what] = rec
        arrays[what] = arr
    if not p["rotation"] and "omegas" in p:
        raise SceneError("particles.omegas", "angular velocities given but rotation = false.",
                         "drop omegas or set rotation = true.")
    arrays["n"] = n
    return p


"""Dense, non-overlapping sphere packings by growth with overlap removal.

The generator reaches volume fractions well beyond the random-sequential-addition
limit (about 0.38) by *growth with overlap removal*:

1. Sphere centres are drawn uniformly at random in the box (for walled boxes, in
   the slab of heights each sphere may occupy) with the radii shrunk by a common
   factor ``s < 1``, so that the starting volume fraction is low.
2. Every pass finds all overlapping pairs with a cell list and moves the two
   spheres of each pair apart along their line of centres, sharing the overlap
   in inverse proportion to their volumes (an over-relaxed Jacobi step: all
   displacements are computed first, then applied multiplied by 1.9, which
   converges several times faster than plain separation). Positions are wrapped
   in periodic directions and clamped between the walls otherwise.
3. Whenever the largest remaining overlap is below 10 % of the (scaled) smallest
   radius, ``s`` grows by 2 %, until ``s = 1`` (starting fraction 0.4 or the
   target if lower); passes then continue until no pair violates the gap
   criterion.

Above ``PHI_GROWTH = 0.60`` that schedule stalls (it leaves overlaps it cannot
remove near jamming), so the growth stops at ``phi = 0.55`` and
:func:`lubdyn.packing.compress.compress` takes over: small adaptive growth steps,
each relaxed until overlap-free, with backtracking; it reaches about 0.644 for
1:1.4 bidisperse and 0.626 for equal spheres in periodic boxes (``min_gap =
0.01``; walls lower it in thin boxes). Targets at or below 0.60 take exactly the
old path (bitwise-identical packings).

The spheres pushed apart are slightly larger than the real ones (by
``min_gap / 2`` plus a small margin), so the final real surface gaps are at
least ``min_gap``. Everything is done in float64 with a fixed random generator
and a deterministic, single-threaded kernel, so the same arguments always give
bitwise-identical positions.

All lengths are in the reduced unit [length] of the box (particle radius 1 by
default).
"""

from __future__ import annotations

import math

import numpy as np

from ..box import Box
from ..errors import SceneError
from .compress import PHI_PRECOMPRESS, RELAX_PASSES, compress, relax
from .gaps import min_surface_gap, min_wall_gap
from .overlap import _apply, _overlap_pass
from .radii import _SPHERE, PHI_GROWTH, _resolve_radii

# Growth schedule (per pass) and the overlap tolerance below which growth goes on.
_GROWTH = 2.0e-2
_GROW_TOL = 0.1
_PHI_START = 0.4
# Over-relaxation of the Jacobi step (stable below 2; 1.9 converges fastest in tests).
_OMEGA = 1.9


def generate_packing(box: Box, phi: float | None = None, n: int | None = None,
                     radii: np.ndarray | None = None, min_gap: float = 0.01,
                     seed: int = 0, max_iter: int = 20000,
                     wall_gap: float | None = None) -> np.ndarray:
    """Return (N,3) float64 positions of non-overlapping spheres.

    Random initial placement at reduced size followed by growth with iterated
    pairwise overlap removal (see the module docstring). Reaches phi = 0.50
    (and somewhat beyond) with or without walls; above phi = 0.60 it compresses in
    small steps (:mod:`lubdyn.packing.compress`) and reaches about 0.64.

    Parameters
    ----------
    box : Box
        x and y are periodic; z is periodic when ``box.periodic_z`` and otherwise
        bounded by walls at z = 0 and z = Lz.
    phi : float, optional
        Target volume fraction of the whole box, in (0, PHI_MAX = 0.65]. Alone, it sets
        radius-1 spheres with ``N = round(phi * V / (4/3 pi))`` (so the achieved
        fraction differs from ``phi`` only by that rounding). Together with
        ``radii`` (or ``n``), the given radii (or unit radii) are multiplied by
        one common factor so that they fill exactly ``phi``.
    n : int, optional
        Number of radius-1 spheres (when neither ``radii`` nor ``phi`` fixes it).
    radii : (N,) array_like, optional
        Explicit radii [length], polydisperse allowed; the returned positions are
        in the same order. Without ``phi`` the volume fraction is implied.
    min_gap : float
        Smallest allowed surface gap between any two spheres [length], >= 0.
    seed : int
        Seed of the random generator; the same arguments and seed give a
        bitwise-identical result.
    max_iter : int
        Largest number of overlap-removal passes of the growth (above phi = 0.60:
        of the growth to 0.55 and of each compression step, at most 2000 there).
    wall_gap : float, optional
        Smallest allowed sphere-wall gap [length] (walled boxes only); defaults
        to ``min_gap``.

    Returns
    -------
    numpy.ndarray
        (N, 3) float64 positions [length], wrapped into ``[0, L)`` in periodic
        directions. Guarantees, checked exhaustively before returning:
        ``min_surface_gap(positions, radii, box) >= min_gap`` and, with walls,
        ``z - a >= wall_gap`` and ``Lz - z - a >= wall_gap`` for every sphere.

    Raises
    ------
    SceneError
        ``particles.phi`` for phi outside (0, PHI_MAX], N < 1, a fraction not
        reached within ``max_iter`` passes or, above 0.60, one the compression
        cannot reach (the message names the fraction it reached); ``particles.n`` /
        ``particles.radii`` for invalid counts or radii; ``box.lengths`` for a box too thin for the
        spheres (Lz < 2a + 2 wall_gap) or with a periodic length below
        ``2 (2 a_max + min_gap)`` (minimum image would be ambiguous).
    """
    if not isinstance(box, Box):
        raise SceneError("box", f"expected a lubdyn Box, got {type(box).__name__}.")
    min_gap = float(min_gap)
    if not (math.isfinite(min_gap) and min_gap >= 0.0):
        raise SceneError("particles.min_gap", f"min_gap must be >= 0, got {min_gap}.")
    wall_gap = min_gap if wall_gap is None else float(wall_gap)
    if not (math.isfinite(wall_gap) and wall_gap >= 0.0):
        raise SceneError("particles.wall_gap", f"wall_gap must be >= 0, got {wall_gap}.")
    if int(max_iter) < 1:
        raise SceneError("particles.max_iter", f"max_iter must be >= 1, got {max_iter}.")
    max_iter = int(max_iter)

    a = _resolve_radii(box, phi, n, radii)
    count = a.size
    lengths = box.array
    periodic_z = bool(box.periodic_z)
    amax = float(a.max())
    tiny = 1e-10 * max(1.0, float(lengths.max()))

    need = 2.0 * (2.0 * amax + min_gap)
    for k, name in enumerate("xyz"):
        if (k < 2 or periodic_z) and lengths[k] < need:
            raise SceneError(
                "box.lengths",
                f"periodic length L{name} = {lengths[k]:g} is below 2 (2 a_max + min_gap) "
                f"= {need:g}; a sphere would touch two images of a neighbour.",
                fix=f"make L{name} >= {need:g}.")
    if not periodic_z and lengths[2] < 2.0 * amax + 2.0 * wall_gap + 4.0 * tiny:
        raise SceneError(
            "box.lengths",
            f"Lz = {lengths[2]:g} is too thin for spheres of radius {amax:g} with wall_gap "
            f"{wall_gap:g} (need Lz >= 2 a + 2 wall_gap = {2 * amax + 2 * wall_gap:g}).",
            fix="increase Lz, reduce the radii or particles.wall_gap, or use a box "
                "without walls (box.boundary = 'lees_edwards' or 'none').")

    phi_real = _SPHERE * float(np.sum(a ** 3)) / box.volume

    # z range of each centre (walls); the tiny margin absorbs rounding in the checks
    if periodic_z:
        zlo = np.zeros(count)
        zhi = np.full(count, lengths[2])
    else:
        zlo = a + wall_gap + tiny
        zhi = lengths[2] - a - wall_gap - tiny

    rng = np.random.default_rng(seed)
    pos = np.empty((count, 3))
    pos[:, 0] = rng.uniform(0.0, lengths[0], count)
    pos[:, 1] = rng.uniform(0.0, lengths[1], count)
    if periodic_z:
        pos[:, 2] = rng.uniform(0.0, lengths[2], count)
    else:
        pos[:, 2] = zlo + (zhi - zlo) * rng.random(count)

    # strict radii: no violation <=> real gap >= min_gap; push radii a bit larger
    half = 0.5 * min_gap + tiny
    margin = 0.5 * (0.05 * min_gap + 1e-4 * float(a.min()))
    scale = min(1.0, (_PHI_START / phi_real) ** (1.0 / 3.0))
    geom = (min_gap, lengths, periodic_z, zlo, zhi)
    checks = (box, min_gap, wall_gap, tiny)
    # what was accepted before the compression existed takes the same path: phi given
    # up to PHI_GROWTH (radius-1 spheres may round a little above it), or radii that
    # fill at most PHI_GROWTH
    requested = phi_real if phi is None else float(phi)
    if requested <= PHI_GROWTH * (1.0 + 1e-9):
        done, best_scale = _grow(pos, a, scale, 1.0, half, margin, geom, checks, max_iter)
        if done:
            return pos
        # best overlap-free fraction seen (walls hold at any s <= 1: z is clamped for
        # the full radii)
        reached = phi_real * max(0.0, best_scale) ** 3
        raise SceneError(
            "particles.phi",
            f"packing did not converge in {max_iter} passes: reached phi = {reached:.4f} of "
            f"the target {phi_real:.4f} (N = {count}, min_gap = {min_gap:g}).",
            fix="use a smaller phi or min_gap, a larger box, or raise max_iter.")
    return _dense(pos, a, phi_real, half, margin, geom, checks, max_iter, scale)


def _dense(pos, a, phi_real, half, margin, geom, checks, max_iter, scale) -> np.ndarray:
    """Above :data:`PHI_GROWTH`: growth to ``PHI_PRECOMPRESS``, then the compression
    of :mod:`lubdyn.packing.compress`; raises with the fraction reached."""
    box, min_gap, _, tiny = checks
    count = a.size
    s_pre = (PHI_PRECOMPRESS / phi_real) ** (1.0 / 3.0)
    done, best_scale = _grow(pos, a, scale, s_pre, half, margin, geom, checks, max_iter)
    s_ok = s_pre if done else max(0.0, best_scale)
    if done:
        passes = min(max_iter, RELAX_PASSES)
        pos_ok, s_ok = compress(pos, a, s_pre, half, margin, geom, _OMEGA, passes)
        for _ in range(4):  # rounding disagreement with the exact check: widen, relax
            if s_ok < 1.0:
                break
            if _valid(pos_ok, a, box, min_gap, checks[2]):
                return pos_ok
            half += 1e3 * tiny
            disp = np.zeros_like(pos_ok)
            if not relax(pos_ok, disp, a, 1.0, half, margin, geom, _OMEGA, passes):
                break
    reached = phi_real * s_ok ** 3
    raise SceneError(
        "particles.phi",
        f"the compression reached phi = {reached:.4f}, not the target {phi_real:.4f} "
        f"(N = {count}, min_gap = {min_gap:g}, "
        f"{'walls' if not box.periodic_z else 'periodic'}): above about {reached:.3f} "
        "these spheres jam in this box (random close packing is near 0.64; walls and "
        "small boxes lower it).",
        fix=f"use phi <= {math.floor(reached * 1000) / 1000:.3f}, a smaller min_gap, a "
            "larger box (or Lees-Edwards instead of walls), or give the positions in a file.")


def _grow(pos, a, scale, s_target, half, margin, geom, checks, max_iter):
    """Growth with overlap removal from ``scale`` to ``s_target`` (module docstring).

    Returns ``(done, best_scale)``: ``done`` when no pair violates the gap criterion
    at ``s_target`` (at ``s_target = 1`` also by the exact check of the gaps; ``pos``
    then holds the packing), else the largest scale at which the pairs seen were
    overlap-free.
    """
    min_gap, lengths, periodic_z, zlo, zhi = geom
    box, _, wall_gap, tiny = checks
    best_scale = 0.0
    disp = np.zeros_like(pos)
    amin = float(a.min())

    for _ in range(max_iter):
        strict = scale * a + half
        push = strict + margin
        maxov, nviol, spair = _overlap_pass(pos, push, strict, a, min_gap, lengths, periodic_z,
                                            disp)
        # pairs not overlapping at the push radii allow at least the current scale
        best_scale = max(best_scale, min(scale, spair))
        if nviol == 0 and scale >= s_target:
            if s_target < 1.0 or _valid(pos, a, box, min_gap, wall_gap):
                return True, best_scale
            half += 1e3 * tiny  # rounding disagreement with the exact check: widen
        if scale < s_target and maxov < _GROW_TOL * scale * amin:
            scale = min(s_target, scale * (1.0 + _GROWTH))
        _apply(pos, disp, _OMEGA, lengths, periodic_z, zlo, zhi)
    return False, best_scale


def _valid(pos, a, box, min_gap, wall_gap) -> bool:
    if min_surface_gap(pos, a, box) < min_gap:
        return False
    return box.periodic_z or min_wall_gap(pos, a, box) >= wall_gap

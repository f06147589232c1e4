"""Contract of any pair law: a small random cluster run for a few semi-implicit
steps conserves linear and angular momentum (see :mod:`lubdyn.testing.contracts`)."""

from __future__ import annotations

import numpy as np

from ..box import Box
from ..interactions.base import (
    PAIR_FORCE,
    PAIR_RESISTANCE,
)
from ..state import State
from .law_samples import (
    _fail,
    check_roles,
)

# ----------------------------------------------------------------------------- conservation


def _cluster(law=None, n_side=(2, 2, 3), seed=0, velocity_scale=0.1, gap=0.02):
    """Jittered lattice of spheres (radii 0.8-1.0), neighbours ``gap`` apart (at most a
    quarter of the law's reach), random velocities and angular velocities."""
    rng = np.random.default_rng(seed)
    nx, ny, nz = n_side
    n = nx * ny * nz
    radii = rng.uniform(0.8, 1.0, n)
    gap0 = gap
    if law is not None and law.pair_reach() > 0:
        reach_gap = 0.5 * law.pair_reach() * 1.6 - 1.6  # smallest pair (0.8, 0.8)
        if np.isfinite(law.max_gap()):
            reach_gap = min(reach_gap, law.max_gap() * 0.8)
        if reach_gap > 0:
            gap0 = min(gap, 0.25 * reach_gap)
    d = 2.0 + gap0
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz),
                                indexing="ij"), -1).reshape(-1, 3).astype(float)
    length = 60.0
    pos = length / 2 + d * (grid - grid.mean(0)) + rng.uniform(-0.15, 0.15, (n, 3)) * gap0
    vel = velocity_scale * rng.normal(size=(n, 3))
    om = velocity_scale * rng.normal(size=(n, 3))
    box = Box((length,) * 3, periodic_z=True)
    return State.from_arrays(pos, radii, box, velocities=vel, omegas=om, rotation=True)


def check_conservation(law, steps: int = 5, dt: float = 1e-3, seed: int = 0,
                       rtol: float = 1e-11, gap: float = 0.02) -> None:
    """A free cluster run with the law (and only the law) for a few semi-implicit steps
    conserves total linear momentum and angular momentum (orbital + spin) about the
    cluster centre, relative to their scale, to ``rtol``.

    The cluster is a jittered 2 x 2 x 3 lattice of spheres (radii 0.8-1) whose
    neighbours are ``gap`` apart (capped at a quarter of the law's reach), with
    random velocities and angular velocities."""
    from ..integrators.semi_implicit import SemiImplicit
    from ..model import ForceModel
    from ..neighbours import BruteForce

    check_roles(law)
    if not ({PAIR_RESISTANCE, PAIR_FORCE} & set(law.roles)):
        _fail(law, "conservation", "only pair laws conserve momentum on their own; the law "
              f"has roles {sorted(law.roles)}.")
    state = _cluster(law, seed=seed, gap=gap)
    centre = state.positions.mean(0)
    model = ForceModel([law], BruteForce(skin=0.5), None)
    model.setup(state)
    integ = SemiImplicit(dt, control="fixed", n_sweep=2)
    integ.setup(model, state)

    def totals(st):
        m = st.masses[:, None]
        p = (m * st.velocities).sum(0)
        rel = st.positions - centre
        L = np.cross(rel, m * st.velocities).sum(0) + (st.inertia[:, None] * st.omegas).sum(0)
        ps = float(np.abs(m * st.velocities).sum())
        ls = float((np.linalg.norm(rel, axis=1) * np.linalg.norm(m * st.velocities, axis=1)
                    ).sum() + (st.inertia * np.linalg.norm(st.omegas, axis=1)).sum())
        return p, L, ps, ls

    p0, L0, ps0, ls0 = totals(state)
    v_start = state.velocities.copy()
    acted = False
    for k in range(steps):
        integ.step(state, model)
        acted = acted or model.geometry.n > 0
        if np.any(np.abs(state.positions - centre) > 0.4 * state.box.lengths[0]):
            _fail(law, "conservation", "the cluster left the middle of the box.")
        p1, L1, ps1, ls1 = totals(state)
        ptol = rtol * (1.0 + ps0 + ps1)
        ltol = rtol * (1.0 + ls0 + ls1)
        if np.abs(p1 - p0).max() > ptol:
            _fail(law, "conservation", f"total linear momentum {p0} -> {p1} after {k + 1} "
                  f"steps (tolerance {ptol:.3g}).")
        if np.abs(L1 - L0).max() > ltol:
            _fail(law, "conservation", f"total angular momentum {L0} -> {L1} after {k + 1} "
                  f"steps (tolerance {ltol:.3g}).")
    if not acted:
        _fail(law, "conservation", "no pair of the test cluster came within the reach.")
    if np.array_equal(v_start, state.velocities) and PAIR_RESISTANCE in law.roles:
        _fail(law, "conservation", "the law left every velocity unchanged.")



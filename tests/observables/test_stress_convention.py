"""The index convention of the Irving-Kirkwood stress, pinned on hand-made pairs.

``sigma_ab`` is the a-component of the force per area that the material on the +b
side of a plane normal to b exerts on the material on its -b side, so that
``sigma_xz`` (the shear stress of eta_r) is the x-force across planes normal to z:
the component the walls balance. Each expectation below is worked out from that
definition (a pair of particles straddling planes), not from the formula.
"""

from __future__ import annotations

import numpy as np
import pytest

from lubdyn.observables.base import SampleContext
from lubdyn.observables.stress import (
    IrvingKirkwoodStress,
    irving_kirkwood,
    irving_kirkwood_reference,
)

AREA = 5.0 * 4.0   # Lx * Ly
LO, HI = 2.0, 8.0  # the slab


def _pair(upper, lower, force_on_upper):
    """Two particles at rest on a zero profile, one pair (i = upper, j = lower)."""
    pos = np.array([upper, lower], float)
    d = pos[0] - pos[1]
    r = float(np.linalg.norm(d))
    return (pos, np.zeros((2, 3)), np.ones(2), np.array([0]), np.array([1]), np.array([r]),
            (d / r)[None, :], np.asarray(force_on_upper, float)[None, :])


def _mean_traction_across_planes(upper, lower, force_on_upper, normal_axis, lo, hi, n=200001):
    """Force per area on the material below planes normal to ``normal_axis``, from the
    material above, averaged over plane positions in [lo, hi]: each plane cut by the
    segment between the centres carries the force on the lower particle."""
    planes = np.linspace(lo, hi, n)
    up, dn = upper[normal_axis], lower[normal_axis]
    f_on_below = -np.asarray(force_on_upper, float) if up > dn else np.asarray(force_on_upper,
                                                                                float)
    cut = (planes > min(up, dn)) & (planes < max(up, dn))
    return f_on_below * cut.mean() / AREA


def test_shear_pair_gives_positive_sigma_xz_and_zero_sigma_zx():
    """The upper sphere, moving ahead in +x, is held back by the lower one (force
    -x on it): the lower material is dragged along +x, a positive shear stress
    sigma_xz, and no z-force acts across planes normal to x (sigma_zx = 0)."""
    upper, lower, f = [2.0, 2.0, 6.0], [2.0, 2.0, 4.0], [-0.3, 0.0, 0.0]
    args = (*_pair(upper, lower, f), LO, HI, AREA, 0.0, 5.0, False)
    sig = irving_kirkwood(*args)
    vol = AREA * (HI - LO)
    assert sig[0, 2] == pytest.approx(0.3 * 2.0 / vol, rel=1e-14)
    assert sig[0, 2] > 0
    assert sig[2, 0] == 0.0
    # the same number from the definition: the mean traction across z-planes
    t = _mean_traction_across_planes(upper, lower, f, 2, LO, HI)
    assert sig[0, 2] == pytest.approx(t[0], rel=1e-4)
    np.testing.assert_allclose(irving_kirkwood_reference(*args), sig, rtol=1e-14, atol=0)


def test_every_component_from_the_plane_definition():
    """A slanted pair with a general force, well inside the slab: column b of sigma
    is the mean traction across planes normal to b (in z the slab's planes; in x
    and y the segment lies inside, so the same formula holds along those axes)."""
    upper, lower, f = [2.3, 1.1, 5.6], [1.2, 1.9, 4.1], [0.7, -0.4, 1.3]
    args = (*_pair(upper, lower, f), LO, HI, AREA, 0.0, 5.0, False)
    sig = irving_kirkwood(*args)
    vol = AREA * (HI - LO)
    d = np.subtract(upper, lower)
    for b in range(3):
        # planes normal to b over a slab of the same volume: thickness (HI - LO) when
        # the "area" is AREA; the pair's cut fraction is |d_b| / (HI - LO)
        expect = (-np.sign(d[b]) * np.asarray(f)) * abs(d[b]) / vol
        np.testing.assert_allclose(sig[:, b], expect, rtol=1e-13, atol=1e-16)
    t = _mean_traction_across_planes(upper, lower, f, 2, LO, HI)
    np.testing.assert_allclose(sig[:, 2], t, rtol=1e-4)
    # not symmetric for a non-central force: the antisymmetric part is the moment
    asym = 0.5 * (sig[0, 2] - sig[2, 0])
    moment_y = np.cross(d, f)[1]
    assert asym == pytest.approx(-moment_y / (2.0 * vol), rel=1e-13)


def test_a_central_force_gives_a_symmetric_stress():
    upper, lower = [2.3, 1.1, 5.6], [1.2, 1.9, 4.1]
    d = np.subtract(upper, lower)
    f = 0.8 * d / np.linalg.norm(d)   # repulsive: along r_i - r_j on i
    sig = irving_kirkwood(*_pair(upper, lower, f), LO, HI, AREA, 0.0, 5.0, False)
    np.testing.assert_allclose(sig, sig.T, rtol=0, atol=1e-16)
    assert np.all(np.diag(sig) < 0)   # repulsion: a negative (compressive) particle stress


class _Model:
    has_pairs = True

    def __init__(self, geometry):
        self.geometry = geometry


class _Geometry:
    def __init__(self, i, j, r, e):
        self.i, self.j, self.r, self.e, self.n = i, j, r, e, len(i)


class _Box:
    lengths = (5.0, 4.0, 10.0)
    periodic_z = False


class _State:
    def __init__(self, pos, vel, mass):
        self.positions, self.velocities, self.masses = pos, vel, mass
        self.box = _Box()


def test_observable_takes_eta_r_from_sigma_xz_and_reports_the_antisymmetric_part():
    upper, lower, f = [2.0, 2.0, 6.0], [2.0, 2.0, 4.0], [-0.3, 0.0, 0.0]
    pos, vel, mass, i, j, r, e, pf = _pair(upper, lower, f)
    ctx = SampleContext(state=_State(pos, vel, mass), model=_Model(_Geometry(i, j, r, e)),
                        integrator=None, info=None, viscosity=2.0, shear_rate=0.5,
                        pair_force=pf)
    ob = IrvingKirkwoodStress(every=1, margin=2.5)   # slab [2.5, 7.5]
    out = ob.sample(ctx, {"shear_rate_eff": 0.25})
    vol = AREA * 5.0
    sxz = 0.3 * 2.0 / vol
    assert out["sigma_xz"] == pytest.approx(sxz, rel=1e-14)
    assert out["sigma_zx"] == 0.0
    assert out["sigma_asym_xz"] == pytest.approx(0.5 * sxz, rel=1e-14)
    assert out["eta_r"] == pytest.approx(sxz / (2.0 * 0.25), rel=1e-14)
    assert out["eta_r_in"] == pytest.approx(sxz / (2.0 * 0.5), rel=1e-14)
    assert set(ob.columns()) == set(out)

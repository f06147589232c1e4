"""The bulk stress balances the wall traction, with rotation on and off.

In steady shear between walls the x-momentum flux across every plane normal to z
is the same, in the mean, as the x-force per area the walls exert: the bulk
``sigma_xz`` (Irving-Kirkwood over the central slab) and ``wall_sigma_xz`` must
agree within their errors, and so must eta_r and eta_r_wall over the same rate.
With rotation off the particle stress is not symmetric (the particles carry
torques) and the transposed component ``sigma_zx`` is about half the wall value:
the test checks that it is not the one used.
"""

from __future__ import annotations

import numpy as np
import pytest

from lubdyn.analysis.statistics import block_standard_error
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene

GDOT = 0.5   # ten times the paper's rate, F0 scaled with it (the paper's gdot* = 250)


def _scene(rotation: bool, size: float, phi: float, seed: int = 1) -> dict:
    return example_scene(
        "walls", size=[size] * 3, phi=phi, seed=seed, rotation=rotation, shear_rate=GDOT,
        particles={"initial_velocity": "linear"},
        repulsion={"f0": 8.4318e-3 * GDOT / 0.052875},
        integrator={"type": "semi_implicit", "dt": 5e-3},
        observables=[{"type": "shear_rate", "every": 2}, {"type": "stress", "every": 2},
                     {"type": "wall_stress", "every": 2}],
        steps=1, output=None)


def _balance(rotation: bool, size: float, phi: float, strain: float, start: float):
    sim = build_simulation(load_scene(_scene(rotation, size, phi)))
    sim.run(strain=strain)
    w = sim.samples
    w = w[w["strain"] > start]

    def mean_err(col):
        x = w[col].to_numpy(float)
        return float(np.mean(x)), float(block_standard_error(x))

    return {c: mean_err(c) for c in ("sigma_xz", "sigma_zx", "wall_sigma_xz", "sigma_asym_xz",
                                     "eta_r_in", "eta_r_wall")}


def _check(m, rotation: bool):
    (b, eb), (wl, ew) = m["sigma_xz"], m["wall_sigma_xz"]
    assert b > 0 and wl > 0
    # within their errors (2 sigma of the combined error), and within 1 % outright
    assert abs(b - wl) < 2.0 * np.hypot(eb, ew), m
    assert abs(b - wl) < 0.01 * wl, m
    (ei, eei), (ew_, eew) = m["eta_r_in"], m["eta_r_wall"]   # both over the input rate
    assert abs(ei - ew_) < 2.0 * np.hypot(eei, eew), m
    (t, et) = m["sigma_zx"]
    (a, ea) = m["sigma_asym_xz"]
    if rotation:
        # free rotation: torque-free particles, a symmetric stress in the mean
        assert abs(t - wl) < 3.0 * np.hypot(et, ew), m
        assert abs(a) < 3.0 * ea + 0.01 * wl, m
    else:
        # the transposed component misses about half of the wall traction
        assert t < 0.7 * wl and abs(t - wl) > 10.0 * np.hypot(et, ew), m
        assert a > 10.0 * ea, m


@pytest.mark.parametrize("rotation", [True, False], ids=["rotation", "no_rotation"])
def test_bulk_stress_balances_the_walls(rotation):
    """43 spheres, box 8, phi 0.35, to strain 2 (averaged from strain 1)."""
    _check(_balance(rotation, 8.0, 0.35, 2.0, 1.0), rotation)


@pytest.mark.slow
@pytest.mark.parametrize("rotation", [True, False], ids=["rotation", "no_rotation"])
def test_bulk_stress_balances_the_walls_box16(rotation):
    """391 spheres, box 16, phi 0.40, to strain 4 (averaged from strain 1.5)."""
    _check(_balance(rotation, 16.0, 0.40, 4.0, 1.5), rotation)

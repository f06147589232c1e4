"""Packings above phi = 0.60: the compression of lubdyn.packing.compress, its limit
and error, the scene layer's new bound, and the packings at or below 0.60
unchanged bit for bit."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from lubdyn.box import Box
from lubdyn.errors import SceneError
from lubdyn.packing import PHI_GROWTH, PHI_MAX, generate_packing, min_surface_gap, min_wall_gap
from lubdyn.packing.compress import compress
from lubdyn.scene import load_scene
from lubdyn.scene.build import initial_particles
from lubdyn.testing import example_scene

SPHERE = 4.0 / 3.0 * math.pi


def _bidisperse(n):
    return np.where(np.arange(n) % 4 == 0, 1.4, 1.0)


def _scaled(radii, phi, box):
    return radii * (phi * box.volume / (SPHERE * float(np.sum(radii ** 3)))) ** (1.0 / 3.0)


def _check(pos, radii, box, min_gap=0.01):
    assert pos.dtype == np.float64 and np.all(np.isfinite(pos))
    for k in range(3 if box.periodic_z else 2):
        assert np.all(pos[:, k] >= 0.0) and np.all(pos[:, k] < box.array[k])
    assert min_surface_gap(pos, radii, box) >= min_gap
    if not box.periodic_z:
        assert min_wall_gap(pos, radii, box) >= min_gap


@pytest.mark.parametrize("kind", ["bidisperse", "mono"])
def test_phi_062_periodic_gaps_and_bitwise_determinism(kind):
    box = Box((8.0, 8.0, 8.0), periodic_z=True)
    n = 52 if kind == "bidisperse" else 76
    radii = _bidisperse(n) if kind == "bidisperse" else np.ones(n)
    phi = 0.62
    a = generate_packing(box, phi=phi, radii=radii, seed=1)
    b = generate_packing(box, phi=phi, radii=radii, seed=1)
    assert a.tobytes() == b.tobytes()
    r = _scaled(radii, phi, box)
    assert SPHERE * np.sum(r ** 3) / box.volume == pytest.approx(phi, rel=1e-12)
    _check(a, r, box)
    c = generate_packing(box, phi=phi, radii=radii, seed=2)
    assert not np.array_equal(a, c)
    _check(c, r, box)


def test_phi_062_walls_mono_and_a_larger_min_gap():
    box = Box((10.0, 10.0, 10.0))
    pos = generate_packing(box, phi=0.62, seed=1)
    assert len(pos) == round(0.62 * 1000 / SPHERE)
    _check(pos, 1.0, box)
    # a wider gap is honoured too (the effective fraction is then (1.0125)^3 * 0.61)
    box = Box((8.0, 8.0, 8.0), periodic_z=True)
    radii = _bidisperse(51)
    pos = generate_packing(box, phi=0.61, radii=radii, seed=4, min_gap=0.025)
    _check(pos, _scaled(radii, 0.61, box), box, min_gap=0.025)


def test_above_the_reachable_fraction_names_it():
    box = Box((8.0, 8.0, 8.0), periodic_z=True)
    with pytest.raises(SceneError, match="particles.phi") as info:
        generate_packing(box, phi=PHI_MAX, radii=_bidisperse(54), seed=1)
    msg = str(info.value)
    reached = float(msg.split("reached phi = ")[1].split(",")[0])
    assert 0.62 < reached < PHI_MAX  # it got well past 0.60, and says where it stopped
    assert f"use phi <= {math.floor(reached * 1000) / 1000:.3f}" in info.value.fix


@pytest.mark.parametrize("phi", [PHI_MAX + 0.01, 0.7])
def test_above_phi_max_refused_with_the_reason(phi):
    with pytest.raises(SceneError, match="particles.phi") as info:
        generate_packing(Box((8.0, 8.0, 8.0)), phi=phi)
    assert f"(0, {PHI_MAX}]" in str(info.value)
    assert "jam near 0.64" in info.value.fix


def test_compression_backtracks_to_the_last_overlap_free_state():
    # two spheres of radius 1 on a line along a periodic x of length L: the full radii
    # need a centre distance >= 2.01 (gap 0.01); L = 4.3 allows it, L = 4.0 (distance at
    # most 2) does not, and the compression stops below 1 at an overlap-free state
    def geom_of(L):
        return (0.01, np.array([L, 8.0, 8.0]), True, np.zeros(2), np.full(2, 8.0))

    a = np.ones(2)
    for L, full in [(4.3, True), (4.0, False)]:
        pos = np.array([[0.5, 4.0, 4.0], [2.5, 4.0, 4.0]])
        out, s = compress(pos, a, 0.5, 0.005, 0.0, geom_of(L), 1.0, relax_passes=200)
        if full:
            assert s == 1.0
        else:
            assert s < 1.0
        d = abs(out[1, 0] - out[0, 0])
        d = min(d, L - d)
        assert d - 2.0 * s >= 0.01 - 1e-9  # the returned state is the overlap-free one


def test_packings_up_to_060_are_unchanged_bit_for_bit():
    # sha256 of the positions from the generator before the compression existed
    # (main 0e26d95); the growth path below PHI_GROWTH must stay identical
    assert PHI_GROWTH == 0.60
    r = _bidisperse(60)
    cases = [(Box((8.0, 8.0, 8.0), periodic_z=True), dict(phi=0.58, radii=r, seed=1),
              "fd74baf8015dc78f0f72eab890d859d3fc7e3d3b7b5ef31668a001a14ab52572"),
             (Box((10.0, 10.0, 10.0)), dict(phi=0.55, seed=3),
              "b7ba57c6888f9dc981740bdc8e18f11f6bf59401863c1204cd6acefa8b4088ba"),
             (Box((10.0, 10.0, 10.0)), dict(phi=0.60, seed=2),
              "b06b15f656bcda7ca1c775d069b4e61aaded190ca9e755f96c932fb446c70fca")]
    for box, kw, digest in cases:
        assert hashlib.sha256(generate_packing(box, **kw).tobytes()).hexdigest() == digest


def test_scene_at_phi_062_builds_and_above_phi_max_is_refused():
    sc = example_scene("lees_edwards", size=9.0, phi=0.62, seed=1,
                       particles={"phi": 0.62, "seed": 1, "min_gap": 0.01,
                                  "size_distribution": {"type": "bidisperse", "ratio": 1.4,
                                                        "number_fraction": 0.267}})
    pos, radii = initial_particles(load_scene(sc))
    box = Box((9.0, 9.0, 9.0), periodic_z=True)
    assert SPHERE * np.sum(radii ** 3) / box.volume > PHI_GROWTH
    _check(pos, radii, box)
    sc["particles"]["phi"] = 0.66
    with pytest.raises(SceneError, match="particles.phi") as info:
        load_scene(sc)
    assert "jam near 0.64" in str(info.value)

"""The cell list finds exactly the brute-force pairs, in the same order."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from lubdyn import Box, State
from lubdyn.neighbours import BruteForce, CellList


@given(n=st.integers(2, 300), lx=st.floats(4, 20), ly=st.floats(4, 20), lz=st.floats(4, 20),
       periodic_z=st.booleans(), offset=st.floats(0, 20), reach=st.floats(2.0, 3.0),
       seed=st.integers(0, 2**31))
def test_cell_list_equals_brute_force(n, lx, ly, lz, periodic_z, offset, reach, seed):
    rng = np.random.default_rng(seed)
    box = Box((lx, ly, lz), periodic_z=periodic_z)
    pos = rng.uniform(0, 1, (n, 3)) * box.array
    # particles exactly on the boundaries too
    pos[0, 0] = 0.0
    if n > 2:
        pos[1, 2] = lz * (1 - 1e-12)
    st_ = State.from_arrays(pos, 1.0, box)
    st_.le_offset = offset % lx if periodic_z else 0.0
    a = CellList(skin=0.3)
    b = BruteForce(skin=0.3)
    a.setup(reach)
    b.setup(reach)
    a.build(st_)
    b.build(st_)
    ia, ja = a.pairs
    ib, jb = b.pairs
    assert np.array_equal(ia, ib) and np.array_equal(ja, jb)
    assert np.all(ia < ja)


def test_rebuild_on_displacement():
    box = Box((10, 10, 10))
    pos = np.array([[1.0, 1, 5], [4.0, 1, 5]])
    st_ = State.from_arrays(pos, 1.0, box)
    cl = CellList(skin=0.4)
    cl.setup(3.0)
    assert cl.update(st_)          # first build
    assert not cl.update(st_)
    st_.positions[0, 0] += 0.19
    assert not cl.update(st_)
    st_.positions[0, 0] += 0.02    # now moved 0.21 > skin/2
    assert cl.update(st_)
    assert cl.n_builds == 2


def test_adaptive_skin_adapts_and_never_misses_a_pair():
    """Default (adaptive) skin: it moves within [reach/30, reach/6] as the list is
    rebuilt, and at every step the candidates hold every pair within the reach."""
    from lubdyn.scene import build_simulation
    from lubdyn.testing import example_scene

    scene = example_scene("lees_edwards", size=[10.0] * 3, phi=0.3, seed=3, rotation=None,
                          shear_rate=0.5, viscosity=1.0, lubrication={"viscosity": 1.0},
                          repulsion=None, integrator={"type": "semi_implicit", "dt": 2e-3,
                                                      "control": "fixed", "iterations": 5},
                          observables=None, run=None, output=None)
    sim = build_simulation(scene)
    nb = sim.model.neighbours
    assert nb.adaptive
    skins = set()
    reach = 3.0
    for _ in range(150):
        sim.run(steps=1)
        skins.add(round(nb.skin, 12))
        st = sim.state
        cand = set(zip(*[a.tolist() for a in nb.pairs], strict=True))
        i, j = np.triu_indices(st.n, 1)
        d = st.positions[i] - st.positions[j]
        L = st.box.lengths
        # minimum image with the Lees-Edwards offset across z
        kz = np.round(d[:, 2] / L[2])
        d[:, 2] -= kz * L[2]
        d[:, 0] -= kz * st.le_offset
        d[:, 0] -= L[0] * np.round(d[:, 0] / L[0])
        d[:, 1] -= L[1] * np.round(d[:, 1] / L[1])
        close = np.sqrt((d ** 2).sum(1)) < reach
        assert all((a, b) in cand for a, b in zip(i[close], j[close], strict=True))
    assert nb.n_builds >= 3 and len(skins) >= 2
    assert all(reach / 30 - 1e-12 <= s <= reach / 6 + 1e-12 for s in skins)

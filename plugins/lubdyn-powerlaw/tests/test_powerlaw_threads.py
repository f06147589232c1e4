"""The plugin law gets threads from lubdyn's executor, with no threads code of its own:
two threads give bit for bit the one-thread trajectory."""

import copy

import numpy as np
import pytest
from lubdyn.kernels.schedule import max_threads
from lubdyn.scene import build_simulation, load_scene

from test_powerlaw_scene import SCENE

pytestmark = pytest.mark.skipif(max_threads() < 2, reason="numba may use one thread only")


def _run(threads):
    sim = build_simulation(load_scene(copy.deepcopy(SCENE)), threads=threads)
    sim.model.parallel_min_block = 4  # split even this small pair list among threads
    pieces = []
    law = sim.model.pair_resistances[0]
    real = type(law).add_pair_resistance

    def spy(self, pairs, state, out):
        pieces.append(pairs.n)
        real(self, pairs, state, out)

    type(law).add_pair_resistance = spy
    try:
        df = sim.run(steps=30)
    finally:
        type(law).add_pair_resistance = real
    st = sim.state
    return pieces, (st.positions.copy(), st.velocities.copy(), st.omegas.copy(),
                    df.to_numpy(), sim.integrator.picard_iterations)


def test_powerlaw_on_two_threads_is_bit_identical_to_one():
    calls1, ref = _run(1)
    calls2, par = _run(2)
    # one thread: the law sees the whole list; two: pieces (several per evaluation)
    assert len(calls2) > len(calls1) and max(calls2) < max(calls1)
    for a, b in zip(ref[:4], par[:4], strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    assert ref[4] == par[4]

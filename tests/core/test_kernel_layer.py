"""The kernel layer: a leaf package; the executor; values instead of side channels."""

import ast
from pathlib import Path

import numpy as np
import pytest

import lubdyn.kernels
from lubdyn.integrators import SemiImplicit
from lubdyn.kernels.schedule import PieceExecutor
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene

KERNELS = Path(lubdyn.kernels.__file__).parent
ALLOWED = {"numpy", "numba", "os", "threading", "warnings", "concurrent", "collections",
           "__future__",
           "math"}


@pytest.mark.parametrize("path", sorted(KERNELS.glob("*.py")), ids=lambda p: p.name)
def test_kernel_modules_import_nothing_of_lubdyn_above_them(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:  # relative: only within lubdyn.kernels
                assert node.level == 1, f"{path.name}: from {'.' * node.level}{node.module}"
            else:
                assert node.module.split(".")[0] in ALLOWED, f"{path.name}: {node.module}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                assert a.name.split(".")[0] in ALLOWED, f"{path.name}: import {a.name}"


@pytest.mark.parametrize("nt,n", [(1, 10), (2, 10), (3, 1000), (4, 3)])
def test_executor_pieces_cover_the_range_in_order(nt, n):
    ex = PieceExecutor(nt, min_piece=1)
    pieces = ex.pieces(n)
    assert pieces[0][0] == 0 and pieces[-1][1] == n
    assert all(a[1] == b[0] for a, b in zip(pieces, pieces[1:], strict=False))
    assert len(pieces) == min(nt, n)
    seen = np.zeros(n, int)

    def mark(a, b):
        seen[a:b] += 1

    ex.run(n, mark)
    assert (seen == 1).all()


def test_executor_reraises_an_error_of_any_piece():
    def fail_late(a, b):
        if b == 10:
            raise ValueError("piece 2")

    with pytest.raises(ValueError, match="piece 2"):
        PieceExecutor(2, min_piece=1).run(10, fail_late)


def _sim(threads=1, integrator=None):
    d = example_scene("lees_edwards", integrator=integrator or {"type": "semi_implicit",
                                                                "dt": 1e-3})
    return build_simulation(load_scene(d), threads=threads)


@pytest.mark.parametrize("integrator", [{"type": "semi_implicit", "dt": 1e-3},
                                        {"type": "euler", "dt": 1e-4}], ids=["si", "euler"])
def test_step_returns_the_pair_forces(integrator):
    sim = _sim(integrator=integrator)
    sim.setup()
    info = sim.integrator.step(sim.state, sim.model, want_pair_forces=True)
    assert info.pair_force is not None and info.pair_force.shape == (sim.model.geometry.n, 3)
    assert sim.integrator.pair_force is info.pair_force  # read-only compatibility view
    with pytest.raises(AttributeError):
        sim.integrator.pair_force = None
    info = sim.integrator.step(sim.state, sim.model, want_pair_forces=False)
    assert info.pair_force is None and info.wall_force is None
    if integrator["type"] == "semi_implicit":
        assert info.passes >= 1


def test_picard_never_writes_trial_velocities_into_the_state():
    """Velocity-dependent laws see a view with the trial velocities; the state's own
    arrays are neither replaced nor changed until the step applies the result."""
    sim = _sim()
    sim.setup()
    st = sim.state
    v_arr, w_arr = st.velocities, st.omegas
    v0 = st.velocities.copy()
    seen = []
    model = sim.model
    model.velocity_dependent = True  # iterate the (Newtonian) laws as Picard would
    real = model.refresh_resistances

    def spy(state):
        seen.append((state is not st, st.velocities is v_arr, st.omegas is w_arr,
                     np.array_equal(st.velocities, v0)))
        real(state)

    model.refresh_resistances = spy
    integ = SemiImplicit(1e-3)
    integ.setup(model, st)
    integ.step(st, model)
    assert seen and all(all(s) for s in seen)
    assert st.velocities is v_arr and not np.array_equal(st.velocities, v0)


def test_the_gap_cache_has_one_owner():
    sim = _sim()
    sim.run(steps=2)
    model = sim.model
    model.gaps_now(sim.state)
    assert model.last_gaps is not None
    with pytest.raises(AttributeError):
        model.last_gaps = None
    model.forget_gaps()
    assert model.last_gaps is None

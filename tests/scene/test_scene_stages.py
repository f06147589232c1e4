"""The scene loader split by stage, the scene layer below the run layer, and a builder
that neither changes the validated scene nor builds a component twice."""

import copy
import subprocess
import sys

import numpy as np
import pytest

import lubdyn
from lubdyn.interactions import ConstantForce
from lubdyn.scene import build_components, build_simulation, load_scene
from lubdyn.scene.build import initial_particles
from lubdyn.testing import example_scene


def _poly_scene():
    d = example_scene("periodic", size=10.0, phi=0.2, steps=2, sample_every=1)
    d["particles"]["size_distribution"] = {"type": "bidisperse", "ratio": 1.4,
                                           "number_fraction": 0.5}
    return d


# ---------------------------------------------------------------------------- stages


def test_every_stage_is_its_own_small_module():
    from pathlib import Path

    import lubdyn.scene as pkg

    folder = Path(pkg.__file__).parent
    for name in ("parse", "convert", "arrays", "particles", "sections", "components",
                 "resolved", "load", "build"):
        path = folder / f"{name}.py"
        assert path.exists(), name
        assert len(path.read_text().splitlines()) <= 400, name


def test_old_names_of_the_loader_still_import():
    from lubdyn.scene import load

    for name in ("Scene", "load_scene", "read_toml", "read_array", "convert", "resolve",
                 "resolve_component", "component_parameters", "MAX_STEPS", "MAX_PARTICLES",
                 "MAX_CELLS", "_default_observables", "Path"):
        assert hasattr(load, name), name
    assert load.Scene is lubdyn.scene.Scene


# ---------------------------------------------------------------------------- layers


def test_the_scene_layer_imports_no_run_layer():
    """Importing lubdyn.scene (and building a simulation) loads no module of the run
    layer: the cycle runner <-> scene is gone."""
    code = ("import sys, lubdyn.scene as s\n"
            "s.build_simulation(s.load_scene({'box': {'size': 20, 'boundary': 'none'},"
            "'particles': {'positions': [[10, 10, 10]]},"
            "'integrator': {'type': 'euler', 'dt': 0.01}}))\n"
            "bad = [m for m in sys.modules if m.split('.')[1:2] and m.split('.')[1] in "
            "('runner', 'run_support', 'rundir', 'cli', 'sweep', 'studies', 'bench')"
            " and m.startswith('lubdyn.')]\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_any_import_order_works():
    for first in ("lubdyn.runner", "lubdyn.scene", "lubdyn.cli"):
        code = (f"import {first}; import lubdyn.runner, lubdyn.scene; "
                "print(lubdyn.run_scene.__module__)")
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout.strip()
        assert out == "lubdyn.runner", first


def test_run_scene_moved_out_of_the_scene_package():
    with pytest.raises(AttributeError, match="lubdyn.runner.run_scene"):
        lubdyn.scene.run_scene  # noqa: B018


# ---------------------------------------------------------------------------- builder


@pytest.mark.parametrize("make", [lambda: example_scene("walls", steps=2),
                                  _poly_scene])
def test_building_does_not_change_the_validated_scene(make):
    scene = load_scene(make())
    resolved = copy.deepcopy(scene.resolved)
    arrays = {k: np.array(v, copy=True) for k, v in scene.arrays.items()}
    sim = build_simulation(scene)
    assert scene.resolved == resolved
    assert set(scene.arrays) == set(arrays)
    for k, v in arrays.items():
        assert np.array_equal(scene.arrays[k], v), k
    # and a second build gives the same initial state
    again = build_simulation(scene)
    assert np.array_equal(again.state.positions, sim.state.positions)
    assert np.array_equal(again.state.radii, sim.state.radii)


def test_packed_particles_are_numbered_in_space_with_their_radii():
    scene = load_scene(_poly_scene())
    pos, radii = initial_particles(scene)
    assert radii is not scene.arrays["radii"]
    # the same multiset of radii, reordered with the positions
    assert np.array_equal(np.sort(radii), np.sort(scene.arrays["radii"]))
    st = build_simulation(scene).state
    assert np.array_equal(st.radii, radii) and np.array_equal(st.positions, pos)


class _Counted(ConstantForce):
    built = 0

    def __init__(self, *args, **kwargs):
        type(self).built += 1
        super().__init__(*args, **kwargs)


@pytest.fixture
def counted():
    lubdyn.interactions.add("counted_force_test", _Counted)
    _Counted.built = 0
    yield _Counted
    lubdyn.interactions.unregister("counted_force_test")


def _counted_scene():
    d = example_scene("periodic", size=12.0, steps=2, sample_every=1)
    d["particles"] = {"n": 4, "seed": 1}
    d["interactions"] = [{"type": "counted_force_test", "force": [0.0, 0.0, 1e-3]}]
    d["integrator"] = {"type": "euler", "dt": 1e-3}
    return d


def test_each_component_is_built_once(counted):
    scene = load_scene(_counted_scene())
    assert counted.built == 1  # validation builds it
    sim = build_simulation(scene)
    assert counted.built == 1  # the builder hands out a copy of that one
    other = build_simulation(scene)
    assert counted.built == 1
    # independent objects (state of one run does not leak into the next)
    assert sim.model.interactions[0] is not other.model.interactions[0]
    assert sim.integrator is not other.integrator
    assert sim.observables[0] is not other.observables[0]


def test_edited_component_tables_are_built_afresh(counted):
    scene = load_scene(_counted_scene())
    scene.resolved["interactions"][0]["force"] = [0.0, 0.0, 2e-3]
    comps = build_components(scene)
    assert counted.built == 2
    assert list(comps["interactions"][0].force) == [0.0, 0.0, 2e-3]

"""Scene files: loading, defaults, units and the errors a newcomer will meet."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from lubdyn.errors import SceneError
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def small_scene(**changes) -> dict:
    """A small walled suspension as a dict (changes: {"section": {key: value}})."""
    d = example_scene("walls", size=[10, 10, 10], phi=0.3, seed=1, rotation=None, steps=100,
                      observables=None)
    for sec, kv in changes.items():
        if kv is None:
            d.pop(sec, None)
        elif isinstance(kv, dict) and isinstance(d.get(sec), dict):
            d[sec].update(kv)
        else:
            d[sec] = kv
    return d


def field_of(exc_info) -> str:
    return exc_info.value.field


@pytest.mark.parametrize("name", ["quickstart", "shear_phi040", "two_spheres"])
def test_examples_load_and_build(name):
    scene = load_scene(EXAMPLES / f"{name}.toml")
    sim = build_simulation(scene)
    assert sim.scene is scene
    assert scene.name == name
    assert scene.target_steps() > 0
    # the resolved scene is complete and loads back to itself
    again = load_scene(scene.resolved, base_dir=scene.base_dir)
    assert again.resolved == scene.resolved
    import tomllib

    assert tomllib.loads(scene.to_toml())["box"] == scene.resolved["box"]


def test_example_sizes():
    assert build_simulation(EXAMPLES / "quickstart.toml").state.n == 165
    s = load_scene(EXAMPLES / "shear_phi040.toml")
    assert s.arrays["n"] == 3129
    assert s.dt == pytest.approx(1e-4)
    assert s.target_steps() == pytest.approx(10.56 / (0.052875 * 1e-4), abs=2)
    two = build_simulation(EXAMPLES / "two_spheres.toml")
    assert two.state.n == 2 and two.boundary is None and two.state.omegas is None
    # no walls: the repulsion does not act at walls, and no wall pairs are searched
    rep = [it for it in two.model.interactions if it.name == "repulsion"][0]
    assert rep.walls is False and not two.model.has_walls


def test_defaults_filled():
    s = load_scene(small_scene())
    r = s.resolved
    assert r["interactions"][0]["viscosity"] == 8.46  # from [fluid]
    assert r["interactions"][0]["regularisation"] == 1e-3
    # the skin adapts unless given (no default value is written into the scene)
    assert r["neighbours"]["type"] == "cell_list" and "skin" not in r["neighbours"]
    assert r["neighbours"]["rebuild_target"] == 100
    assert [o["type"] for o in r["observables"]] == [
        "shear_rate", "stress", "wall_stress", "diagnostics", "velocity_profile"]
    assert all(o["every"] == 10 for o in r["observables"])
    assert r["output"]["checkpoint_every"] == 10000
    assert r["particles"]["rotation"] is True


def test_lees_edwards_default_observables_have_no_wall_stress():
    s = load_scene(small_scene(box={"boundary": "lees_edwards"},
                               interactions=[{"type": "lubrication"}]))
    assert "wall_stress" not in [o["type"] for o in s.resolved["observables"]]
    sim = build_simulation(s)
    assert sim.state.box.periodic_z


def test_units_strings():
    s = load_scene(small_scene(integrator={"dt": "1e-3"},
                               interactions=[{"type": "lubrication", "cutoff": "2.5 a",
                                              "viscosity": "8.46"}]))
    assert s.resolved["interactions"][0]["cutoff"] == 2.5
    assert s.dt == 1e-3


def test_wrong_dimension_names_field():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(integrator={"dt": "3 m"}))
    assert field_of(e) == "integrator.dt"
    assert "time" in str(e.value)


def test_negative_dt():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(integrator={"dt": -1e-3}))
    assert field_of(e) == "integrator.dt"


def test_unknown_interaction_suggests_nearest():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(interactions=[{"type": "lubricaton"}]))
    assert field_of(e) == "interactions[0].type"
    assert "Did you mean 'lubrication'" in str(e.value)


def test_unknown_parameter_lists_accepted():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(interactions=[{"type": "lubrication", "cuttoff": 3}]))
    msg = str(e.value)
    assert field_of(e) == "interactions[0].cuttoff"
    assert "viscosity, cutoff, regularisation" in msg
    assert "Did you mean 'cutoff'" in msg


def test_unknown_section_key():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(output={"sample_evry": 5}))
    assert field_of(e) == "output.sample_evry"
    assert "sample_every" in str(e.value)
    with pytest.raises(SceneError) as e:
        load_scene({**small_scene(), "partciles": {}})
    assert "particles" in str(e.value)


def test_phi_too_large():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(particles={"phi": 0.9}))
    assert field_of(e) == "particles.phi"


def test_cutoff_above_three():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(interactions=[{"type": "lubrication", "cutoff": 3.5}]))
    assert field_of(e) == "interactions[0].cutoff"


def test_missing_required_parameter():
    d = small_scene(interactions=[{"type": "repulsion"}])
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert field_of(e) == "interactions[0].f0"
    d = small_scene(fluid=None, interactions=[{"type": "lubrication"}])
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert "viscosity" in field_of(e)


def test_wall_law_needs_walls():
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(box={"boundary": "lees_edwards"}))
    assert field_of(e) == "interactions[2].type"


def test_strain_needs_shear():
    d = small_scene(flow={"shear_rate": 0.0})
    d["run"] = {"strain": 1.0}
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert field_of(e) == "run.strain"
    d["run"]["steps"] = 10
    with pytest.raises(SceneError, match="either steps or strain"):
        load_scene(d)


def two_sphere_scene(positions, **particles):
    return {
        "box": {"size": 10, "boundary": "none"},
        "fluid": {"viscosity": 1.0},
        "particles": {"positions": positions, **particles},
        "interactions": [{"type": "lubrication"}],
        "integrator": {"dt": 1e-3},
        "run": {"steps": 10},
    }


def test_overlapping_positions_rejected():
    with pytest.raises(SceneError) as e:
        load_scene(two_sphere_scene([[5, 5, 4.5], [5, 5, 5.5]]))
    assert field_of(e) == "particles.positions"
    assert "overlap" in str(e.value)


def test_positions_outside_or_nan_rejected():
    with pytest.raises(SceneError, match="outside"):
        load_scene(two_sphere_scene([[5, 5, 2], [5, 5, 12]]))
    with pytest.raises(SceneError, match="non-finite"):
        load_scene(two_sphere_scene([[5, 5, 2], [5, float("nan"), 5]]))
    d = small_scene(particles={"phi": None})
    d["particles"] = {"positions": [[5, 5, 0.5], [5, 5, 5]]}
    with pytest.raises(SceneError, match="wall"):
        load_scene(d)


def test_positions_from_files(tmp_path):
    pos = np.array([[5.0, 5.0, 3.0], [5.0, 5.0, 6.0]])
    np.savetxt(tmp_path / "p.csv", pos, delimiter=",", header="x,y,z", comments="")
    np.save(tmp_path / "p.npy", pos)
    (tmp_path / "p.xyz").write_text("2\ncomment\nA 5 5 3\nA 5 5 6\n")
    np.savetxt(tmp_path / "2p.txt", pos)
    for name in ("p.csv", "p.npy", "p.xyz", "2p.txt"):
        import tomli_w

        (tmp_path / "s.toml").write_text(tomli_w.dumps(two_sphere_scene(name)))
        sim = build_simulation(tmp_path / "s.toml")
        assert np.array_equal(sim.state.positions, pos), name


def test_rotation_false_gives_no_omegas():
    sim = build_simulation(small_scene(particles={"rotation": False}))
    assert sim.state.omegas is None and not sim.state.rotation
    sim = build_simulation(small_scene())
    assert sim.state.omegas is not None


def test_initial_velocity():
    sim = build_simulation(small_scene())
    z = sim.state.positions[:, 2]
    assert np.allclose(sim.state.velocities[:, 0], 0.05 * (z - 5.0))
    sim = build_simulation(small_scene(particles={"initial_velocity": "rest"}))
    assert not sim.state.velocities.any()


def test_only_listed_interactions_built():
    sim = build_simulation(small_scene(interactions=[{"type": "lubrication"}]))
    assert [it.name for it in sim.model.interactions] == ["lubrication"]
    assert not sim.model.has_wall_pairs


def test_packing_is_deterministic_and_cached():
    s = load_scene(small_scene())
    a = build_simulation(s).state.positions
    b = build_simulation(copy.deepcopy(small_scene())).state.positions
    assert np.array_equal(a, b)


@pytest.mark.parametrize("radius", [1e300, 1e155])
def test_a_huge_radius_with_phi_is_a_scene_error(radius):
    """Found by the scene fuzzer: radius**3 overflowed into an OverflowError."""
    with pytest.raises(SceneError) as e:
        load_scene(small_scene(particles={"phi": 0.3, "seed": 1, "radius": radius}))
    assert field_of(e) == "particles.phi"

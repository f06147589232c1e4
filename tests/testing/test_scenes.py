"""lubdyn.testing.scenes: the keywords of example_scene, write_scene and the contact
cluster."""

from __future__ import annotations

import numpy as np
import pytest
import tomllib

from lubdyn.packing import min_surface_gap
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import contact_cluster, example_scene, write_scene


def test_box_given_as_one_edge_three_edges_or_a_count():
    assert example_scene(size=9)["box"] == {"size": 9, "boundary": "walls"}
    assert example_scene("lees_edwards", size=[8, 9, 10])["box"] == \
        {"lengths": [8, 9, 10], "boundary": "lees_edwards"}
    edge = example_scene("periodic", n=100, phi=0.25)["box"]["size"]
    assert edge ** 3 * 0.25 == pytest.approx(100 * 4 / 3 * np.pi, rel=1e-12)


def test_section_keywords_merge_and_none_removes():
    d = example_scene("walls", rotation=None, particles={"min_gap": 0.01, "seed": None},
                      output={"plots": False, "sample_every": 4}, steps=7)
    assert d["particles"] == {"phi": 0.4, "min_gap": 0.01}
    assert d["output"] == {"sample_every": 4, "plots": False}
    assert d["run"] == {"steps": 7}
    bare = example_scene("walls", observables=None, output=None, run=None, title="t")
    assert "observables" not in bare and "output" not in bare and "run" not in bare
    assert bare["title"] == "t"
    assert example_scene(shear_rate=0.5, viscosity=1.0)["flow"] == {"shear_rate": 0.5}
    assert example_scene(viscosity=1.0)["fluid"] == {"viscosity": 1.0}
    assert "flow" not in example_scene("periodic")


def test_law_keywords():
    types = [t["type"] for t in example_scene("walls")["interactions"]]
    assert types == ["lubrication", "repulsion", "wall_lubrication"]
    d = example_scene("walls", lubrication={"regularisation": 1e-3}, repulsion=None,
                      wall_lubrication=False)
    assert d["interactions"] == [{"type": "lubrication", "cutoff": 3.0, "regularisation": 1e-3}]
    d = example_scene("lees_edwards", wall_lubrication=True, repulsion={"f0": 0.01},
                      contact={"kn": 1e5, "mu": 0.5},
                      laws=[{"type": "constant_force", "force": [0.0, 0.0, -1.0]}])
    assert d["interactions"][1] == {"type": "repulsion", "f0": 0.01, "tau": 1000}
    assert [t["type"] for t in d["interactions"]] == \
        ["lubrication", "repulsion", "wall_lubrication", "contact", "constant_force"]
    assert d["interactions"][3] == {"type": "contact", "kn": 1e5, "mu": 0.5}
    two = example_scene("walls", contact=[{"kn": 1e4}, {"type": "wall_contact", "kn": 1e4}])
    assert [t["type"] for t in two["interactions"]][-2:] == ["contact", "wall_contact"]


def test_contact_scenes_load_and_the_result_is_a_fresh_dict():
    law = {"kn": 1e4, "mu": 0.5}
    d = example_scene("walls", size=8, phi=0.3, contact=law,
                      laws=[{"type": "constant_force", "force": [0.0, 0.0, -2.0]}])
    law["mu"] = 9.0                      # the caller's table is copied
    assert d["interactions"][3]["mu"] == 0.5
    sim = build_simulation(load_scene(d))
    assert [k.name for k in sim.model.kick_laws] == ["contact"]
    assert example_scene()["interactions"] is not example_scene()["interactions"]


def test_write_scene_round_trips(tmp_path):
    d = example_scene("lees_edwards", size=[8, 8, 8], contact={"kn": 1e4}, title="rt",
                      output={"plots": False})
    path = write_scene(tmp_path / "rt.toml", d)
    assert path == tmp_path / "rt.toml"
    assert tomllib.loads(path.read_text()) == d
    assert load_scene(path).resolved["title"] == "rt"


def test_contact_cluster_touches_inside_the_roughness_layer():
    delta = 1e-2
    st = contact_cluster(seed=7, n=12, delta=delta)
    assert st.n == 12 and st.box.periodic == (True, True, True)
    assert np.all((st.radii >= 0.8) & (st.radii <= 1.2))
    assert min_surface_gap(st.positions, st.radii, st.box) > 0.0       # no overlaps
    # every sphere after the first is within (0.1, 0.8) delta a_e of some sphere
    for k in range(1, st.n):
        ai, aj = st.radii[:k], st.radii[k]
        gap = np.linalg.norm(st.positions[:k] - st.positions[k], axis=1) - ai - aj
        ae = 2 * ai * aj / (ai + aj)
        assert np.any((gap >= 0.1 * delta * ae * (1 - 1e-12))
                      & (gap <= 0.8 * delta * ae * (1 + 1e-12))), k
    assert st.omegas is not None and np.std(st.velocities) > 0
    flat = contact_cluster(seed=7, n=12, delta=delta, rotation=False)
    assert flat.omegas is None
    np.testing.assert_array_equal(flat.positions, st.positions)
    np.testing.assert_array_equal(flat.velocities, st.velocities)

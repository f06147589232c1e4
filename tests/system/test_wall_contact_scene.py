"""Frictional wall contacts in a scene: the history through a checkpointed resume
(bit-identical), in the checkpoint, and the scene key."""

from __future__ import annotations

import numpy as np

from lubdyn.io import load_state, read_table
from lubdyn.runner import run_scene
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene, write_scene


def wall_scene(steps=60) -> dict:
    """Spheres pressed onto the lower wall (a body force) with frictional wall contacts."""
    return example_scene(
        "walls", size=[8, 8, 8], phi=0.3, seed=3, rotation=True, shear_rate=0.5,
        viscosity=1.0, particles={"min_gap": 0.005}, lubrication={"regularisation": 1e-3},
        repulsion=None, contact={"type": "wall_contact", "kn": 1e4, "mu": 0.5, "delta_c": 0.05},
        laws=[{"type": "constant_force", "force": [0.0, 0.0, -2.0]}],
        integrator={"type": "semi_implicit", "dt": 2e-3}, steps=steps, observables=None,
        title="wall_contact", output={"checkpoint_every": 20, "trajectory_every": 0,
                                      "plots": False})


def test_wall_contacts_have_history_in_a_scene():
    sim = build_simulation(load_scene(wall_scene()))
    law = sim.model.kick_laws[0]
    assert law.name == "wall_contact"
    sim.run(steps=60)
    rec = law.wall_record
    assert len(law.history) > 0 and rec["fric"].any()
    assert set(np.unique(rec["wall"])) <= {0, 1}
    assert "wall_sigma_xz" in sim.buffer.columns


def test_resume_with_wall_contacts_is_bit_identical(tmp_path):
    path = write_scene(tmp_path / "walls.toml", wall_scene())
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    assert run_scene(path, ref, progress=False)["status"] == "completed"
    run_scene(path, cut, progress=False, until_step=30)
    assert run_scene(path, cut, progress=False, resume=True)["status"] == "completed"
    a, b = read_table(ref / "observables.csv"), read_table(cut / "observables.csv")
    assert a.equals(b)
    sa, sb = load_state(ref / "final_state.npz")[0], load_state(cut / "final_state.npz")[0]
    np.testing.assert_array_equal(sa.positions, sb.positions)
    np.testing.assert_array_equal(sa.velocities, sb.velocities)
    np.testing.assert_array_equal(sa.omegas, sb.omegas)


def test_wall_contact_needs_walls():
    import pytest

    from lubdyn.errors import SceneError
    sc = wall_scene()
    sc["box"] = {"size": 8, "boundary": "lees_edwards"}
    sc["interactions"] = [t for t in sc["interactions"] if t["type"] != "wall_lubrication"]
    with pytest.raises(SceneError, match="wall_contact"):
        build_simulation(load_scene(sc))

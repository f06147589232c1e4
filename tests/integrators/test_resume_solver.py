"""A resumed run continues with the solver it started with.

The semi-implicit step chooses some settings itself (the acceleration: Anderson with
contact laws; the iteration cap: 120 with friction; ...). Checkpoints record them, so
that a resumed run keeps them whatever the defaults of the version that resumes it;
a checkpoint of an earlier version (no record) continues with that version's plain
iteration; a scene that names another value is refused with a message saying what
differs (lubdyn.integrators.solver_settings).
"""

from __future__ import annotations

import numpy as np
import pytest

from lubdyn.batch.keys import scene_key
from lubdyn.errors import LubdynError
from lubdyn.integrators import SemiImplicit
from lubdyn.integrators.solver_settings import SolverMismatchError
from lubdyn.io import (
    load_checkpoint,
    read_table,
    restore_simulation,
    save_checkpoint,
    state_from_arrays,
)
from lubdyn.io.sim_checkpoint import SolverSettingsWarning
from lubdyn.runner import run_scene
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene, write_scene

STEPS, CUT = 24, 12


def small_frictional(**integrator) -> dict:
    """A dense (phi 0.5) Lees-Edwards cube of 6.5 a (33 spheres) with frictional
    contacts (mu 1): the automatic choices are Anderson and 120 iterations."""
    return example_scene(
        "lees_edwards", size=6.5, phi=0.5, seed=2, rotation=None, shear_rate=1.0,
        viscosity=1.0, particles={"min_gap": 0.005, "initial_velocity": "linear"},
        lubrication={"regularisation": 1e-3, "cutoff": 2.5},
        repulsion={"f0": 0.01, "cutoff": 2.5}, contact={"kn": 1e5, "mu": 1.0, "delta_c": 1e-2},
        integrator={"type": "semi_implicit", "dt": 2e-3, **integrator}, steps=STEPS,
        observables=None, title="friction",
        output={"sample_every": 4, "checkpoint_every": CUT, "trajectory_every": 0,
                "plots": False})


def _run(tmp_path, name, scene, **kw):
    path = write_scene(tmp_path / f"{name}.toml", scene)
    out = tmp_path / name
    return path, out, run_scene(path, out, progress=False, **kw)


def _final(out):
    with np.load(out / "final_state.npz") as z:
        return {k: z[k].copy() for k in z.files if k.startswith("state_")}


def _same_run(a, b) -> bool:
    fa, fb = _final(a), _final(b)
    return (read_table(a / "observables.csv").equals(read_table(b / "observables.csv"))
            and fa.keys() == fb.keys() and all(np.array_equal(fa[k], fb[k]) for k in fa))


def _make_old(out, scene_of_old_version: dict) -> None:
    """Make ``out/checkpoint.npz`` look like an earlier version's: no solver settings,
    no solver-free key, and the scene key of the scene that version was given."""
    ck = out / "checkpoint.npz"
    arrays, meta = load_checkpoint(ck)
    meta["values"] = {k: v for k, v in meta["values"].items()
                      if not k.startswith("integrator.solver.")}
    meta["dicts"] = [k for k in meta["dicts"] if k != "integrator.solver"]
    meta.pop("solver_free_key")
    meta["scene_key"] = scene_key(load_scene(scene_of_old_version).resolved)
    save_checkpoint(ck, arrays, meta)
    ck.with_name(ck.name + ".prev").unlink(missing_ok=True)


@pytest.fixture(scope="module")
def plain_reference(tmp_path_factory):
    """An uninterrupted run with the plain iteration named."""
    tmp = tmp_path_factory.mktemp("plain")
    _, out, summary = _run(tmp, "plain", small_frictional(acceleration="none"))
    assert summary["status"] == "completed"
    assert (read_table(out / "observables.csv")["z_friction"] > 0).all()
    return out


def _old_checkpoint(tmp_path, name):
    """A run stopped at CUT with the plain iteration, its checkpoint made an earlier
    version's (whose scene named no acceleration: the plain one was its default)."""
    _, out, _ = _run(tmp_path, name, small_frictional(acceleration="none"), until_step=CUT)
    _make_old(out, small_frictional())
    return out


def test_checkpoint_records_the_resolved_settings(tmp_path):
    _, out, _ = _run(tmp_path, "auto", small_frictional(), until_step=CUT)
    arrays, meta = load_checkpoint(out / "checkpoint.npz")
    values = meta["values"]
    assert values["integrator.solver.acceleration"] == "anderson"
    assert values["integrator.solver.iterations"] == 120
    assert values["integrator.solver.anderson_memory"] == 3
    assert values["integrator.solver.iteration_tolerance"] == 1e-3
    assert values["integrator.solver.control"] == "fixed"
    assert values["integrator.solver.warm_start"] is True
    # naming the automatic choices does not change the solver-free key
    named = load_scene(small_frictional(acceleration="anderson", iterations=120)).resolved
    from lubdyn.run_support import _solver_free_key

    assert meta["solver_free_key"] == _solver_free_key(named)
    assert meta["scene_key"] != scene_key(named)


def test_old_checkpoint_resumes_with_the_plain_iteration(tmp_path, plain_reference, capsys):
    """Without the record, the automatic choice of this version (Anderson) would
    continue the run: not the trajectory it had."""
    out = _old_checkpoint(tmp_path, "old")
    capsys.readouterr()
    path = write_scene(tmp_path / "auto.toml", small_frictional())
    assert run_scene(path, out, progress=False, resume=True)["status"] == "completed"
    err = capsys.readouterr().err
    assert "records no solver settings" in err and 'acceleration = "none"' in err
    assert 'name it in [integrator]' in err and 'acceleration = "anderson"' in err
    assert _same_run(out, plain_reference)


def test_old_checkpoint_resumes_with_its_value_named(tmp_path, plain_reference):
    """Naming the checkpoint's own value (acceleration = "none") changes the scene key
    but resumes cleanly, bit for bit."""
    out = _old_checkpoint(tmp_path, "old_named")
    path = write_scene(tmp_path / "named.toml", small_frictional(acceleration="none"))
    assert run_scene(path, out, progress=False, resume=True)["status"] == "completed"
    assert _same_run(out, plain_reference)


def test_old_anderson_checkpoint_resumes_with_anderson_named(tmp_path):
    """A run checkpointed by a version with Anderson as its default but without the
    record (the scene key is that of the automatic scene) resumes bit for bit with
    acceleration = "anderson" named: a named setting is trusted."""
    path, ref, _ = _run(tmp_path, "ref", small_frictional())
    _, out, _ = _run(tmp_path, "cut", small_frictional(), until_step=CUT)
    _make_old(out, small_frictional())
    named = write_scene(tmp_path / "anderson.toml", small_frictional(acceleration="anderson"))
    assert run_scene(named, out, progress=False, resume=True)["status"] == "completed"
    assert _same_run(out, ref)


def test_current_checkpoint_resumes_bit_for_bit(tmp_path):
    """A checkpoint of this version resumes as before (automatic scene), and also
    under a scene that names the values it recorded."""
    path, ref, summary = _run(tmp_path, "ref", small_frictional())
    assert summary["status"] == "completed"
    _, cut, _ = _run(tmp_path, "cut", small_frictional(), until_step=CUT)
    assert run_scene(path, cut, progress=False, resume=True)["status"] == "completed"
    assert _same_run(ref, cut)
    _, named, _ = _run(tmp_path, "named", small_frictional(), until_step=CUT)
    path2 = write_scene(tmp_path / "named2.toml",
                        small_frictional(acceleration="anderson", iterations=120))
    assert run_scene(path2, named, progress=False, resume=True)["status"] == "completed"
    assert _same_run(ref, named)


def test_named_setting_kept_when_the_scene_leaves_it_automatic(tmp_path, plain_reference):
    """A run started with acceleration = "none" named continues with it under a scene
    that leaves it automatic (whose automatic choice would be Anderson)."""
    _, out, _ = _run(tmp_path, "named", small_frictional(acceleration="none"), until_step=CUT)
    path = write_scene(tmp_path / "auto.toml", small_frictional())
    assert run_scene(path, out, progress=False, resume=True)["status"] == "completed"
    assert _same_run(out, plain_reference)


@pytest.mark.parametrize("named", [{"acceleration": "none"}, {"iterations": 60},
                                   {"anderson_memory": 5}])
def test_conflicting_named_setting_is_refused(tmp_path, named):
    _, out, _ = _run(tmp_path, "auto", small_frictional(), until_step=CUT)
    (name, value), = named.items()
    path = write_scene(tmp_path / "other.toml", small_frictional(**named))
    with pytest.raises(SolverMismatchError) as exc:
        run_scene(path, out, progress=False, resume=True)
    assert exc.value.name == name and exc.value.scene_value == value
    assert f"{name} = " in str(exc.value) and "--force" in str(exc.value)
    # nothing was written: the run still resumes under its own scene
    auto = write_scene(tmp_path / "auto2.toml", small_frictional())
    assert run_scene(auto, out, progress=False, resume=True)["status"] == "completed"


def test_loaded_settings_take_effect_before_the_first_step(tmp_path):
    """restore_simulation sets the simulation up first, then loads: the checkpoint's
    settings override setup's automatic choices, and a later setup keeps them."""
    _, out, _ = _run(tmp_path, "named", small_frictional(acceleration="none", iterations=80),
                     until_step=CUT)
    arrays, meta = load_checkpoint(out / "checkpoint.npz")
    sim = build_simulation(load_scene(small_frictional()), state=state_from_arrays(arrays))
    restore_simulation(sim, arrays, meta)
    integ = sim.integrator
    assert (integ.acceleration, integ.iterations, integ._anderson) == ("none", 80, None)
    integ.setup(sim.model, sim.state)  # a later setup keeps them
    assert (integ.acceleration, integ.iterations) == ("none", 80)
    assert integ.describe()["acceleration"] == "none"


def test_integrator_legacy_rule_and_explicit_trust():
    """load_state_dict without a record: the automatic acceleration becomes the plain
    iteration; a named one is trusted (the scene key says the checkpoint's scene named
    it too)."""
    class Model:  # what setup reads: a frictional contact law, no boundary
        kick_laws = (type("Contact", (), {"mu": 1.0})(),)
        boundary = None

    from lubdyn.testing import contact_cluster

    state = contact_cluster(n=4)
    auto, named = SemiImplicit(dt=1e-3), SemiImplicit(dt=1e-3, acceleration="anderson")
    for si in (auto, named):
        si.setup(Model(), state)
        assert si.acceleration == "anderson"
    auto.load_state_dict({"control": auto.control.state_dict()})
    named.load_state_dict({"control": named.control.state_dict()})
    assert auto.acceleration == "none" and named.acceleration == "anderson"
    assert auto.iterations == named.iterations == 120
    with pytest.raises(SolverMismatchError):
        SemiImplicit(dt=1e-3, iterations=60).load_state_dict(
            {"solver": {"iterations": 120}})
    with pytest.raises(LubdynError, match="resolves to"):  # Anderson cannot run here
        SemiImplicit(dt=1e-3, iterations=1, control="published").load_state_dict(
            {"solver": {"acceleration": "anderson"}})


def test_direct_restore_of_an_old_checkpoint_warns(tmp_path):
    _, out, _ = _run(tmp_path, "old", small_frictional(acceleration="none"), until_step=CUT)
    _make_old(out, small_frictional())
    arrays, meta = load_checkpoint(out / "checkpoint.npz")
    sim = build_simulation(load_scene(small_frictional()), state=state_from_arrays(arrays))
    with pytest.warns(SolverSettingsWarning, match="records no solver settings"):
        restore_simulation(sim, arrays, meta)
    assert sim.integrator.acceleration == "none"


def test_old_checkpoint_without_contacts_resumes_silently(tmp_path, recwarn):
    """Without contact laws the plain iteration is also this version's choice: an old
    checkpoint resumes as before, without a warning."""
    scene = example_scene("periodic", size=10.0, steps=4, sample_every=2,
                          output={"sample_every": 2, "checkpoint_every": 2, "plots": False})
    _, out, _ = _run(tmp_path, "plain", scene, until_step=2)
    _make_old(out, scene)
    arrays, meta = load_checkpoint(out / "checkpoint.npz")
    sim = build_simulation(load_scene(scene), state=state_from_arrays(arrays))
    restore_simulation(sim, arrays, meta)
    assert sim.integrator.acceleration == "none"
    assert not [w for w in recwarn if issubclass(w.category, SolverSettingsWarning)]


def test_which_checkpoint_keys_match_the_scene():
    """The solver-free key decides for a checkpoint of this version, the scene key
    itself always matches (a seeded checkpoint, as the stress-flow study's chains
    write, carries the new scene's key beside the solver-free key of the run it
    came from), and a checkpoint of an earlier version matches this scene without
    the solver settings it names."""
    from lubdyn.run_support import _checkpoint_matches, _solver_free_key

    named = load_scene(small_frictional(acceleration="none"))
    r = named.resolved
    full, free = scene_key(r), _solver_free_key(r)
    auto_key = scene_key(load_scene(small_frictional()).resolved)
    other = scene_key(load_scene(small_frictional(dt=1e-3)).resolved)
    assert _checkpoint_matches({"scene_key": full, "solver_free_key": "0" * 16}, r)
    assert _checkpoint_matches({"scene_key": auto_key, "solver_free_key": free}, r)
    assert not _checkpoint_matches({"scene_key": auto_key, "solver_free_key": "0" * 16}, r)
    assert _checkpoint_matches({"scene_key": auto_key}, r)  # an earlier version's
    assert not _checkpoint_matches({"scene_key": other}, r)

"""The integrator and observable contracts and the example scene: every built-in
passes, deliberately broken ones are caught."""

import numpy as np
import pytest

import lubdyn
from lubdyn.integrators import Euler, SemiImplicit
from lubdyn.observables.base import Observable
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import (
    IntegratorContract,
    ObservableContract,
    check_checkpoint_round_trip,
    check_momentum,
    check_observable,
    check_threads_bit_identical,
    example_scene,
    integrator_factory,
    run_integrator_contracts,
)
from lubdyn.testing.integrator_contracts import _numba_threads

BUILTIN_INTEGRATORS = sorted(e.name for e in lubdyn.integrators.entries()
                             if e.origin == "built-in")
BUILTIN_OBSERVABLES = sorted(e.name for e in lubdyn.observables.entries()
                             if e.origin == "built-in")
needs_threads = pytest.mark.skipif(_numba_threads() < 2, reason="numba allows one thread")


# --------------------------------------------------------------------------- example scene


def test_builtin_lists_are_the_known_ones():
    assert BUILTIN_INTEGRATORS == ["euler", "semi_implicit", "semi_implicit_paper",
                                   "velocity_verlet"]
    assert BUILTIN_OBSERVABLES == ["contacts", "diagnostics", "momentum", "shear_rate", "stress",
                                   "stress_control", "velocity_profile", "wall_stress"]


@pytest.mark.parametrize("kind, boundary, laws", [
    ("walls", "walls", ["lubrication", "repulsion", "wall_lubrication"]),
    ("lees_edwards", "lees_edwards", ["lubrication", "repulsion"]),
    ("periodic", "none", ["lubrication", "repulsion"]),
])
def test_example_scene_kinds_load_and_build(kind, boundary, laws):
    d = example_scene(kind, n=40, phi=0.3, seed=5, rotation=False)
    sc = load_scene(d)
    assert sc.resolved["box"]["boundary"] == boundary
    assert [t["type"] for t in d["interactions"]] == laws
    sim = build_simulation(sc)
    assert sim.state.n == 40 and sim.state.omegas is None
    assert sim.shear_rate == (0.0 if kind == "periodic" else 0.05)
    sim.run(steps=3)
    assert len(sim.samples) == 0 and sim.state.step == 3  # sample_every = 10


def test_example_scene_overrides_and_errors():
    d = example_scene("walls", integrator={"type": "euler", "dt": 1e-5}, size=10,
                      observables=[{"type": "diagnostics"}], steps=7)
    assert d["box"]["size"] == 10 and d["run"] == {"steps": 7}
    assert d["integrator"] == {"type": "euler", "dt": 1e-5}
    assert d["observables"] == [{"type": "diagnostics"}]
    assert example_scene()["box"]["size"] == 12   # the default cube holds 165 spheres
    assert example_scene() is not example_scene()
    with pytest.raises(ValueError, match="unknown scene kind"):
        example_scene("slab")
    with pytest.raises(ValueError, match="n or size"):
        example_scene(n=10, size=10)


# --------------------------------------------------------------------------- built-ins


@pytest.mark.parametrize("name", BUILTIN_INTEGRATORS)
def test_builtin_integrators_pass_their_contracts(name):
    done = run_integrator_contracts(name)
    assert {"momentum", "checkpoint"} <= set(done)
    assert ("threads" in done) == (_numba_threads() >= 2)


def test_adaptive_sweep_control_survives_a_checkpoint():
    # the published control adapts n_sweep during the run: its state dict matters
    f = integrator_factory({"type": "semi_implicit", "dt": 1e-3, "control": "published"})
    check_checkpoint_round_trip(f, steps=5, more=5)


@pytest.mark.parametrize("name", BUILTIN_OBSERVABLES)
def test_builtin_observables_pass_their_contract(name):
    # stress_control reads the stress controller: a stress-controlled scene
    stress = {"flow": {"shear_stress": 1.0}} if name == "stress_control" else {}
    sc = example_scene("walls", **stress)
    sc.pop("observables")   # the walled default set: shear rate before the stress
    check_observable(lubdyn.observables.get(name)(every=1), build_simulation(sc))


@pytest.mark.parametrize("kind", ["lees_edwards", "periodic"])
def test_default_observables_without_walls_pass(kind):
    sc = example_scene(kind)
    sc.pop("observables")
    for k in range(len(build_simulation(sc).observables)):
        sim = build_simulation(sc)
        check_observable(sim.observables[k], sim, allow_nan=("min_wall_gap",))


class TestSemiImplicitContract(IntegratorContract):
    """The pytest base class, as a plugin would use it."""

    def make_integrator(self):
        return SemiImplicit(1e-3, iterations=3)


class TestEulerContract(IntegratorContract):
    angular = "first_order"

    def make_integrator(self):
        return Euler(1e-4)


class TestMomentumObservableContract(ObservableContract):
    def make_observable(self):
        return lubdyn.observables.get("momentum")(every=1)


# --------------------------------------------------------------------------- broken ones


class _NetForce(Euler):
    """Adds a momentum kick to one sphere every step (a net external force)."""

    def step(self, state, model, want_pair_forces=False):
        info = super().step(state, model, want_pair_forces)
        state.velocities[0, 0] += 1e-6
        return info


class _SpinKick(Euler):
    """Adds a torque impulse proportional to dt: linear momentum kept, angular not,
    and the error does not shrink with dt."""

    def step(self, state, model, want_pair_forces=False):
        info = super().step(state, model, want_pair_forces)
        state.omegas[0, 2] += 1.0 * self.dt
        return info


class _ThreadDependent(Euler):
    def step(self, state, model, want_pair_forces=False):
        info = super().step(state, model, want_pair_forces)
        if model.threads > 1:
            state.velocities[0, 0] = np.nextafter(state.velocities[0, 0], np.inf)
        return info


class _Counter(Euler):
    """Damps the velocities every third step of its own count; ``saves`` decides
    whether the count is in the state dict."""

    saves = False

    def __init__(self, dt):
        super().__init__(dt)
        self.count = 0

    def step(self, state, model, want_pair_forces=False):
        info = super().step(state, model, want_pair_forces)
        self.count += 1
        if self.count % 3 == 0:
            state.velocities *= 0.999
        return info

    def state_dict(self):
        return {"count": self.count} if self.saves else {}

    def load_state_dict(self, d):
        self.count = int(d.get("count", 0))


class _SavingCounter(_Counter):
    saves = True


def test_net_force_is_caught():
    with pytest.raises(AssertionError, match="momentum: total linear momentum"):
        check_momentum(lambda: _NetForce(1e-4), angular="first_order")


def test_spin_kick_is_caught_in_both_angular_modes():
    with pytest.raises(AssertionError, match="total angular momentum"):
        check_momentum(lambda: _SpinKick(1e-4))
    with pytest.raises(AssertionError, match="shrinks only"):
        check_momentum(lambda: _SpinKick(1e-4), angular="first_order")
    # forward Euler itself keeps angular momentum only to first order in dt
    with pytest.raises(AssertionError, match="total angular momentum"):
        check_momentum(lambda: Euler(1e-4))


@needs_threads
def test_thread_dependent_integrator_is_caught():
    with pytest.raises(AssertionError, match="threads: velocities differ"):
        check_threads_bit_identical(lambda: _ThreadDependent(1e-4), steps=2)


def test_state_left_out_of_the_state_dict_is_caught():
    with pytest.raises(AssertionError, match="checkpoint: positions differ"):
        check_checkpoint_round_trip(lambda: _Counter(1e-4), steps=4, more=4)
    check_checkpoint_round_trip(lambda: _SavingCounter(1e-4), steps=4, more=4)


class _Broken(Observable):
    """An observable with one fault, chosen by ``fault``."""

    def __init__(self, fault, every=1):
        super().__init__(every)
        self.fault = fault
        self.total = 0.0

    def columns(self):
        return ["a", "b"] if self.fault == "columns" else ["a"]

    def sample(self, ctx, row):
        v = ctx.state.velocities
        if self.fault == "writes":
            v[0, 0] += 1e-12
        if self.fault == "nan":
            return {"a": float("nan")}
        self.total += float(np.abs(v).sum())
        return {"a": self.total}

    def state_dict(self):
        return {} if self.fault == "forgets" else {"total": self.total}

    def load_state_dict(self, d):
        self.total = float(d.get("total", 0.0))


@pytest.mark.parametrize("fault, match", [
    ("columns", "columns: sample\\(\\) returned"),
    ("writes", "read-only: sampling changed the state's velocities"),
    ("nan", "columns: column 'a' is nan"),
    ("forgets", "state dict: column 'a'"),
])
def test_broken_observables_are_caught(fault, match):
    sim = build_simulation(example_scene("periodic", n=30))
    with pytest.raises(AssertionError, match=match):
        check_observable(_Broken(fault), sim)


def test_sound_observable_passes():
    check_observable(_Broken("none"), build_simulation(example_scene("periodic", n=30)))

"""Registries: entry-point discovery (with faked entry points), the decorator,
duplicate names and the nearest-name suggestion."""

from typing import ClassVar

import attrs
import numpy as np
import pytest

import lubdyn
import lubdyn.registry
from lubdyn.cli import main
from lubdyn.errors import RegistryError, SceneError
from lubdyn.interactions import BallMelroseLubrication, DLVORepulsion, Interaction
from lubdyn.interactions.base import PAIR_RESISTANCE
from lubdyn.registry import PluginWarning, Registry
from lubdyn.scene import load_scene


@attrs.frozen
class PluginLaw(Interaction):
    """What a well-behaved plugin hands over."""

    roles: ClassVar[frozenset[str]] = frozenset({PAIR_RESISTANCE})
    viscosity: float = 1.0

    def pair_reach(self):
        return 3.0

    def add_pair_resistance(self, pairs, state, out):
        on = pairs.r < 1.5 * (pairs.ai + pairs.aj)
        out.squeeze += np.where(on, 1.0 / np.maximum(pairs.s, 1e-3), 0.0)


class FakeDist:
    def __init__(self, name):
        self.name = name


class FakeEntryPoint:
    """The three things the registry uses: ``name``, ``load()``, ``dist.name``."""

    def __init__(self, name, target, dist="fake-dist"):
        self.name = name
        self._target = target
        self.dist = FakeDist(dist) if dist is not None else None

    def load(self):
        if isinstance(self._target, BaseException):
            raise self._target
        return self._target


@pytest.fixture
def fake_entry_points(monkeypatch):
    """Install fake entry points for the group ``lubdyn.interactions`` and give the
    global interaction registry a fresh (restored afterwards) discovery."""
    class EntryPoints(list):
        calls: list

    eps = EntryPoints()
    eps.calls = []

    def entry_points(group=None):
        eps.calls.append(group)
        return list(eps) if group == "lubdyn.interactions" else []

    monkeypatch.setattr(lubdyn.registry, "entry_points", entry_points)
    reg = lubdyn.interactions
    monkeypatch.setattr(reg, "_entries", dict(reg._entries))
    monkeypatch.setattr(reg, "_discovered", False)
    return eps


def test_broken_plugin_warns_with_its_distribution_and_others_still_work(fake_entry_points):
    fake_entry_points += [
        FakeEntryPoint("broken_law", ImportError("No module named 'missing_dep'"),
                       dist="lubdyn-broken"),
        FakeEntryPoint("good_law", PluginLaw, dist="lubdyn-good"),
    ]
    with pytest.warns(PluginWarning) as rec:
        assert lubdyn.interactions.get("lubrication") is BallMelroseLubrication
    msgs = [str(w.message) for w in rec]
    assert len(msgs) == 1
    assert "lubdyn-broken" in msgs[0] and "'broken_law'" in msgs[0]
    assert "failed to import" in msgs[0] and "missing_dep" in msgs[0]
    # the rest of the registry is intact and the good plugin is in it, with its origin
    assert lubdyn.interactions.get("repulsion") is DLVORepulsion
    assert lubdyn.interactions.get("good_law") is PluginLaw
    origins = {e.name: e.origin for e in lubdyn.interactions.entries()}
    assert origins["good_law"] == "lubdyn-good" and origins["lubrication"] == "built-in"
    assert "broken_law" not in lubdyn.interactions


@pytest.mark.parametrize("target, why", [
    (lambda **kw: None, "must be a subclass of Interaction"),
    (42, "must be a subclass of Interaction"),
    (Registry, "must be a subclass of Interaction"),
])
def test_plugin_of_the_wrong_type_is_rejected(fake_entry_points, target, why):
    fake_entry_points.append(FakeEntryPoint("odd_law", target, dist="lubdyn-odd"))
    with pytest.warns(PluginWarning, match="lubdyn-odd") as rec:
        names = lubdyn.interactions.names()
    assert why in str(rec[0].message) and "rejected" in str(rec[0].message)
    assert "odd_law" not in names and "lubrication" in names


def test_plugin_cannot_take_a_built_in_name(fake_entry_points):
    fake_entry_points.append(FakeEntryPoint("lubrication", PluginLaw, dist="lubdyn-squatter"))
    with pytest.warns(PluginWarning, match="lubdyn-squatter.*already registered"):
        cls = lubdyn.interactions.get("lubrication")
    assert cls is BallMelroseLubrication


def test_any_exception_in_plugin_import_is_contained(fake_entry_points):
    fake_entry_points += [FakeEntryPoint("crashes", RuntimeError("boom"), dist=None)]
    with pytest.warns(PluginWarning, match="unknown distribution.*boom"):
        assert "lubrication" in lubdyn.interactions


def test_discovery_is_lazy_and_runs_once(fake_entry_points):
    fake_entry_points.append(FakeEntryPoint("good_law", PluginLaw, dist="lubdyn-good"))
    assert fake_entry_points.calls == []  # nothing imported at start-up
    lubdyn.interactions.get("good_law")
    lubdyn.interactions.get("lubrication")
    lubdyn.interactions.names()
    assert fake_entry_points.calls == ["lubdyn.interactions"]


def test_lubdyn_plugins_shows_the_origin(fake_entry_points, capsys):
    fake_entry_points.append(FakeEntryPoint("good_law", PluginLaw, dist="lubdyn-good"))
    assert main(["plugins"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "good_law" in ln)
    assert "PluginLaw" in line and line.rstrip().endswith("lubdyn-good")


# --------------------------------------------------------------------------- decorator


@pytest.fixture
def clean_names():
    added = []
    yield added
    for name in added:
        lubdyn.interactions.unregister(name)


def test_register_decorator_for_notebook_classes(clean_names):
    clean_names.append("notebook_squeeze")

    @lubdyn.interactions.register("notebook_squeeze")
    @attrs.frozen
    class NotebookSqueeze(Interaction):
        roles: ClassVar[frozenset[str]] = frozenset({PAIR_RESISTANCE})
        viscosity: float = 1.0
        cutoff: float = 2.5

        def pair_reach(self):
            return self.cutoff

        def add_pair_resistance(self, pairs, state, out):
            on = pairs.r < 0.5 * self.cutoff * (pairs.ai + pairs.aj)
            out.squeeze += np.where(on, self.viscosity / np.maximum(pairs.s, 1e-3), 0.0)

    assert lubdyn.interactions.get("notebook_squeeze") is NotebookSqueeze
    assert NotebookSqueeze.registered_name == "notebook_squeeze"
    assert NotebookSqueeze().name == "notebook_squeeze"
    entry = {e.name: e for e in lubdyn.interactions.entries()}["notebook_squeeze"]
    assert entry.origin == "user"
    # registering the same class again is harmless (re-running a cell that only
    # re-registers); a scene can use it by name and gets the fluid viscosity
    lubdyn.interactions.add("notebook_squeeze", NotebookSqueeze)
    scene = load_scene({
        "box": {"size": 8, "boundary": "none"},
        "fluid": {"viscosity": 3.0},
        "particles": {"positions": [[2, 2, 2], [4.1, 2, 2]]},
        "interactions": [{"type": "notebook_squeeze"}],
        "integrator": {"type": "semi_implicit", "dt": 1e-3},
        "run": {"steps": 1},
    })
    assert scene.resolved["interactions"][0] == {"type": "notebook_squeeze",
                                                 "viscosity": 3.0, "cutoff": 2.5}


def test_register_uses_the_class_name_without_argument(monkeypatch):
    reg = lubdyn.interactions
    monkeypatch.setattr(reg, "_entries", dict(reg._entries))  # keep the global one clean

    @reg.register()
    class Unnamed(PluginLaw):
        pass

    assert reg.get("Unnamed") is Unnamed


def test_duplicate_names_are_rejected(clean_names):
    with pytest.raises(RegistryError, match=r"'lubrication' is already registered "
                                            r"\(by built-in\)"):
        @lubdyn.interactions.register("lubrication")
        class Impostor(PluginLaw):
            pass

    assert lubdyn.interactions.get("lubrication") is BallMelroseLubrication
    clean_names.append("twice")
    lubdyn.interactions.add("twice", PluginLaw)
    with pytest.raises(RegistryError, match="pick another name or pass replace=True"):
        lubdyn.interactions.add("twice", BallMelroseLubrication)
    # replace=True is the explicit way to redefine (a notebook cell run twice)

    class PluginLaw2(PluginLaw):
        pass

    lubdyn.interactions.add("twice", PluginLaw2, replace=True)
    assert lubdyn.interactions.get("twice") is PluginLaw2


def test_only_interactions_are_accepted():
    reg = Registry("interactions", Interaction)
    with pytest.raises(TypeError, match="must be a subclass of Interaction"):
        reg.add("not_a_law", dict)
    with pytest.raises(TypeError):
        reg.register("instance")(PluginLaw())


# --------------------------------------------------------------------------- suggestions


def test_nearest_name_is_suggested():
    with pytest.raises(RegistryError, match=r"unknown interaction 'lubricaton'\. "
                                            r"Did you mean 'lubrication'"):
        lubdyn.interactions.get("lubricaton")
    with pytest.raises(RegistryError, match="Did you mean 'wall_lubrication'"):
        lubdyn.interactions.get("wall_lubricaton")
    with pytest.raises(RegistryError) as info:
        lubdyn.interactions.get("zzzz")
    assert "Did you mean" not in str(info.value) and "lubrication" in str(info.value)
    with pytest.raises(RegistryError, match="Did you mean 'semi_implicit'"):
        lubdyn.integrators.get("semi-implicit")


def test_scene_reports_the_suggestion_with_the_field():
    with pytest.raises(SceneError, match=r"interactions\[0\]\.type.*Did you mean 'repulsion'"):
        load_scene({
            "box": {"size": 8, "boundary": "none"},
            "particles": {"positions": [[2, 2, 2], [4.1, 2, 2]]},
            "interactions": [{"type": "repulsio", "f0": 1e-3}],
            "integrator": {"type": "semi_implicit", "dt": 1e-3},
        })


def test_registry_repr_and_contains():
    reg = Registry("observables", object)
    assert "observables" in repr(reg) and "x" not in reg

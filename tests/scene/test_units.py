"""Units without surprises: reduced and SI scenes, and parameter kinds declared on
the component classes (lubdyn.units, lubdyn.scene.scales, lubdyn.scene.schema)."""

from __future__ import annotations

import copy
import math

import attrs
import numpy as np
import pytest

import lubdyn
from lubdyn.errors import SceneError
from lubdyn.interactions import PAIR_FORCE, Interaction
from lubdyn.scene import build_simulation, load_scene, parameter_specs, parameter_table
from lubdyn.units import KINDS, Param, UnitSystem, param, to_reduced

# One physical scene: spheres of radius 1 um, density 1050 kg/m^3, in a fluid of
# 1 mPa s sheared at 10 1/s; repulsion F0 = 1e-3 * 6 pi eta a^2 gdot; time step
# gdot dt = 1e-3.
A, RHO, ETA, GDOT = 1e-6, 1050.0, 1e-3, 10.0
F0 = 1e-3 * 6 * math.pi * ETA * A**2 * GDOT
DT = 1e-3 / GDOT


def si_scene() -> dict:
    return {
        "box": {"lengths": ["8 um", "8 um", 8], "boundary": "walls"},
        "flow": {"shear_rate": f"{GDOT} 1/s"},
        "fluid": {"viscosity": "1 mPa*s"},
        "particles": {"phi": 0.3, "seed": 1, "radius": "1 um", "density": "1050 kg/m^3",
                      "min_gap": "0.01 um"},
        "interactions": [
            {"type": "lubrication", "cutoff": "2.5 a"},
            {"type": "repulsion", "f0": f"{F0!r} N", "tau": 1000, "cutoff": 2.5},
            {"type": "wall_lubrication", "gap_cutoff": "1 um"},
        ],
        "integrator": {"type": "semi_implicit", "dt": f"{DT * 1e6!r} us", "control": "fixed",
                       "iterations": 10},
        "run": {"steps": 5},
        "output": {"sample_every": 5},
    }


def reduced_scene() -> dict:
    """The same scene in reduced numbers, worked out by hand: lengths in a, density
    1, times in 1/gdot, so eta* = eta/(rho a^2 gdot) and F0* = F0/(rho a^4 gdot^2)."""
    return {
        "box": {"lengths": [8, 8, 8], "boundary": "walls"},
        "flow": {"shear_rate": 1.0},
        "fluid": {"viscosity": ETA / (RHO * A**2 * GDOT)},
        "particles": {"phi": 0.3, "seed": 1, "radius": 1.0, "min_gap": 0.01},
        "interactions": [
            {"type": "lubrication", "cutoff": 2.5},
            {"type": "repulsion", "f0": F0 / (RHO * A**4 * GDOT**2), "tau": 1000,
             "cutoff": 2.5},
            {"type": "wall_lubrication", "gap_cutoff": 1.0},
        ],
        "integrator": {"type": "semi_implicit", "dt": GDOT * DT, "control": "fixed",
                       "iterations": 10},
        "run": {"steps": 5},
        "output": {"sample_every": 5},
    }


def test_si_and_reduced_scenes_give_the_same_trajectory():
    d = reduced_scene()
    d["description"] = "3 m of text that is not a quantity"
    si, red = load_scene(si_scene()), load_scene(d)
    assert "units" not in red.resolved
    a, b = build_simulation(si), build_simulation(red)
    assert a.state.n == b.state.n > 20
    np.testing.assert_array_equal(a.state.positions, b.state.positions)
    a.run(steps=5)
    b.run(steps=5)
    assert a.state.step == b.state.step == 5
    assert np.max(np.abs(a.state.velocities)) > 0.1  # something moved
    np.testing.assert_allclose(a.state.positions, b.state.positions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.state.velocities, b.state.velocities, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.state.omegas, b.state.omegas, rtol=0, atol=1e-12)


def test_si_scene_records_its_scales_and_reduced_values():
    s = load_scene(si_scene())
    r = s.resolved
    u = {k: float(v.split()[0]) for k, v in r["units"].items()}
    assert [v.split()[1] for v in r["units"].values()] == ["m", "kg", "s"]
    assert u["length"] == pytest.approx(A, rel=1e-15)
    assert u["mass"] == pytest.approx(RHO * A**3, rel=1e-15)
    assert u["time"] == pytest.approx(1 / GDOT, rel=1e-15)
    # the values that set the scales become exactly 1
    assert r["particles"]["radius"] == 1.0 and r["particles"]["density"] == 1.0
    assert r["flow"]["shear_rate"] == 1.0
    assert r["fluid"]["viscosity"] == pytest.approx(ETA / (RHO * A**2 * GDOT), rel=1e-14)
    assert r["interactions"][0]["viscosity"] == r["fluid"]["viscosity"]
    assert r["interactions"][1]["f0"] == pytest.approx(F0 / (RHO * A**4 * GDOT**2), rel=1e-14)
    assert r["integrator"]["dt"] == pytest.approx(1e-3, rel=1e-14)
    assert r["box"]["lengths"] == [8.0, 8.0, 8.0]
    assert r["particles"]["min_gap"] == pytest.approx(0.01, rel=1e-14)
    assert r["interactions"][2]["gap_cutoff"] == 1.0
    assert s.target_steps() == 5
    # the resolved scene (reduced numbers + stated scales) loads back to itself
    again = load_scene(copy.deepcopy(r))
    assert again.resolved == r


def test_summary_json_records_the_units_block(tmp_path):
    import json

    from lubdyn.runner import run_scene

    d = si_scene()
    d["run"] = {"steps": 2}
    d["output"] = {"sample_every": 1, "plots": False, "checkpoint_every": 0}
    run_scene(load_scene(d), tmp_path / "run", progress=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["scene"]["units"]["time"] == "0.1 s"
    assert summary["scene"]["fluid"]["viscosity"] == pytest.approx(ETA / (RHO * A**2 * GDOT))


@pytest.mark.parametrize("section,key,value", [
    ("fluid", "viscosity", 8.46),
    ("flow", "shear_rate", 0.05),
    ("integrator", "dt", 1e-3),
])
def test_bare_numbers_in_an_si_scene_are_refused(section, key, value):
    d = si_scene()
    d[section][key] = value
    with pytest.raises(SceneError) as e:
        load_scene(d)
    assert e.value.field == f"{section}.{key}"
    msg = str(e.value)
    assert "bare number" in msg and "particles.radius" not in e.value.field
    assert "[units]" in msg and "with a unit" in msg


def test_bare_force_in_an_si_scene_names_the_component_field():
    d = si_scene()
    d["interactions"][1]["f0"] = 8.4318e-3
    with pytest.raises(SceneError, match="bare number") as e:
        load_scene(d)
    assert e.value.field == "interactions[1].f0"


@pytest.mark.parametrize("section,key,value", [
    ("fluid", "viscosity", "1 mPa*s"),   # was read as eta = 0.001
    ("integrator", "dt", "1 ms"),        # was read as dt = 0.001
])
def test_one_si_value_in_a_reduced_scene_is_refused(section, key, value):
    d = reduced_scene()
    d[section][key] = value
    with pytest.raises(SceneError, match="scale") as e:
        load_scene(d)
    # the SI value is named; the fix says what would fix its scale
    assert e.value.field == f"{section}.{key}"
    assert "in SI" in e.value.fix and "[units]" in e.value.fix
    assert "reduced numbers throughout" in e.value.fix
    # with the radius in SI (the length scale) the rest is still ambiguous
    d["particles"]["radius"] = "1 um"
    d["particles"]["density"] = "1050 kg/m^3"
    d["flow"]["shear_rate"] = "10 1/s"
    with pytest.raises(SceneError, match="bare number") as e:
        load_scene(d)
    # the first of the bare numbers left (the viscosity or, given in SI, f0) is named
    assert e.value.field == ("interactions[1].f0" if key == "viscosity" else "fluid.viscosity")
    assert "(flow.shear_rate = '10 1/s')" in str(e.value)


def test_a_wrong_dimension_is_reported_before_an_ambiguity():
    d = reduced_scene()
    d["integrator"]["dt"] = "3 m"
    with pytest.raises(SceneError, match="expected a time") as e:
        load_scene(d)
    assert e.value.field == "integrator.dt"


def test_bare_zero_and_bare_lengths_are_fine_in_si_scenes():
    d = si_scene()
    d["particles"]["wall_gap"] = 0.5              # a length: 0.5 a
    d["interactions"][1]["cutoff"] = "2.5 um"     # an SI length: 2.5 a
    s = load_scene(d)
    assert s.resolved["particles"]["wall_gap"] == 0.5
    assert s.resolved["interactions"][1]["cutoff"] == pytest.approx(2.5, rel=1e-15)
    d = si_scene()
    d["box"]["boundary"] = "none"
    d["flow"] = {"shear_rate": 0}
    d["interactions"] = [{"type": "lubrication"}]
    d["observables"] = [{"type": "diagnostics"}]
    s = load_scene(d)
    # no shear: the time scale is the viscous one, rho a^2 / eta (reduced viscosity 1)
    assert float(s.resolved["units"]["time"].split()[0]) == pytest.approx(RHO * A**2 / ETA)
    assert s.resolved["fluid"]["viscosity"] == pytest.approx(1.0, rel=1e-14)
    assert s.dt == pytest.approx(DT * ETA / (RHO * A**2), rel=1e-14)


def test_si_scene_needs_the_scales_it_uses():
    d = si_scene()
    del d["particles"]["density"]
    with pytest.raises(SceneError, match="mass scale") as e:
        load_scene(d)
    assert e.value.field == "fluid.viscosity"
    assert "density" in (e.value.fix or str(e.value))
    d = si_scene()
    d["particles"]["radius"] = 1.0
    with pytest.raises(SceneError, match="length scale") as e:
        load_scene(d)
    assert e.value.field == "box.lengths[0]"


def test_units_section_states_the_scales_and_allows_bare_numbers():
    d = reduced_scene()
    d["units"] = {"length": "2 um", "time": "0.5 s", "mass": "1e-12 kg"}
    d["fluid"]["viscosity"] = "1 mPa*s"   # 1e-3 * L T / M
    d["integrator"]["dt"] = "1 ms"
    s = load_scene(d)
    assert s.resolved["fluid"]["viscosity"] == pytest.approx(1e-3 * 2e-6 * 0.5 / 1e-12)
    assert s.dt == pytest.approx(2e-3)
    assert s.resolved["flow"]["shear_rate"] == 1.0   # bare: reduced, as stated
    assert s.resolved["units"] == {"length": "2e-06 m", "mass": "1e-12 kg", "time": "0.5 s"}
    assert load_scene(s.resolved).resolved == s.resolved
    with pytest.raises(SceneError) as e:
        load_scene({**d, "units": {"time": 0.5}})
    assert e.value.field == "units.time"
    with pytest.raises(SceneError, match="Did you mean 'length'") as e:
        load_scene({**d, "units": {"lenght": "1 um"}})


def test_velocity_files_in_si_scenes_need_the_time_scale_stated(tmp_path):
    d = si_scene()
    d["particles"] = {"positions": [["4 um", "4 um", "3 um"], [4, 4, 5.5]], "radius": "1 um",
                      "density": "1050 kg/m^3", "rotation": False}
    np.savetxt(tmp_path / "v.csv", [[0.1, 0, 0], [-0.1, 0, 0]], delimiter=",")
    d["particles"]["velocities"] = "v.csv"
    with pytest.raises(SceneError, match="bare number") as e:
        load_scene(d, base_dir=tmp_path)
    assert e.value.field.startswith("particles.velocities")
    d["particles"]["velocities"] = [["1 um/s", 0, 0], ["-1e-6 m/s", 0, 0]]
    s = load_scene(d, base_dir=tmp_path)
    np.testing.assert_allclose(s.arrays["velocities"][:, 0], [0.1, -0.1], rtol=1e-14)
    np.testing.assert_allclose(s.arrays["positions"], [[4, 4, 3], [4, 4, 5.5]], rtol=1e-15)


# ---------------------------------------------------------------------------- kinds


def test_integer_parameters_reject_non_integers():
    d = reduced_scene()
    for bad in (2.5, "2.5", "3 a", True):
        d["integrator"]["iterations"] = bad
        with pytest.raises(SceneError, match="integer") as e:
            load_scene(d)
        assert e.value.field == "integrator.iterations"
    d["integrator"]["iterations"] = 3.0
    assert load_scene(d).resolved["integrator"]["iterations"] == 3
    d["integrator"]["iterations"] = 0
    with pytest.raises(SceneError, match="outside") as e:
        load_scene(d)


@pytest.mark.parametrize("where,key", [
    ("integrator", "relaxation"), ("integrator", "tolerance"), ("integrator", "gap_limit"),
    ("interactions", "regularisation"), ("interactions", "tau"),
])
def test_dimensionless_parameters_reject_lengths(where, key):
    d = reduced_scene()
    table = d["interactions"][1 if key == "tau" else 0] if where == "interactions" \
        else d["integrator"]
    table[key] = "0.5 a"
    with pytest.raises(SceneError, match="plain number") as e:
        load_scene(d)
    assert e.value.field.endswith(f".{key}")


def test_lengths_accept_a_and_bare_numbers():
    d = reduced_scene()
    d["interactions"][0]["cutoff"] = "2.5 a"
    d["interactions"][1]["cutoff"] = 2.5
    r = load_scene(d).resolved
    assert r["interactions"][0]["cutoff"] == r["interactions"][1]["cutoff"] == 2.5
    d["interactions"][0]["cutoff"] = "2.5 s"
    with pytest.raises(SceneError, match="expected a length"):
        load_scene(d)


def test_choice_parameters_list_their_choices():
    d = reduced_scene()
    d["integrator"]["control"] = "fixd"
    with pytest.raises(SceneError, match="Did you mean 'fixed'") as e:
        load_scene(d)
    assert e.value.field == "integrator.control" and "'monitored'" in e.value.fix


def test_every_builtin_parameter_declares_its_kind():
    from lubdyn.builtins import REGISTRIES

    for kind, reg in REGISTRIES.items():
        for entry in reg.entries():
            if entry.origin != "built-in":
                continue
            cls = reg.get(entry.name)
            for name, spec in parameter_specs(cls).items():
                assert spec.kind in KINDS and spec.kind != "any", (kind, entry.name, name)
            for row in parameter_table(cls):
                assert row["doc"], (entry.name, row["name"])


def test_parameter_table_rows():
    rows = {r["name"]: r for r in parameter_table(lubdyn.integrators.get("semi_implicit"))}
    assert rows["dt"]["kind"] == "time" and rows["dt"]["required"]
    # iterations: an automatic default (30 with the fixed control, 1 with an adaptive one)
    assert rows["iterations"]["kind"] == "integer" and rows["iterations"]["default"] is None
    assert "30" in rows["iterations"]["doc"]
    assert rows["control"]["kind"] == "choice"
    assert set(rows["control"]["choices"]) == {"monitored", "published", "fixed"}
    vv = {r["name"] for r in parameter_table(lubdyn.integrators.get("velocity_verlet"))}
    assert vv == {"dt", "lambda"}   # the TOML spelling


# ---------------------------------------------------------------------------- plugins


@attrs.frozen
class _DeclaredLaw(Interaction):
    roles = frozenset({PAIR_FORCE})
    strength: float = param("force", default=1.0, converter=float, doc="a force")
    reach: float = param("length", default=2.5, converter=float, doc="a reach")
    count: int = param("integer", default=2, doc="a count")

    def pair_reach(self):
        return self.reach

    def add_pair_force(self, pairs, state, out):
        pass


@attrs.frozen
class _UndeclaredLaw(Interaction):
    roles = frozenset({PAIR_FORCE})
    strength: float = attrs.field(default=1.0, converter=float)
    count: int = attrs.field(default=2)
    flag: bool = attrs.field(default=True)

    def pair_reach(self):
        return 2.5

    def add_pair_force(self, pairs, state, out):
        pass


@pytest.fixture
def plugin_laws():
    lubdyn.interactions.add("test_declared", _DeclaredLaw, replace=True)
    lubdyn.interactions.add("test_undeclared", _UndeclaredLaw, replace=True)
    yield
    lubdyn.interactions.unregister("test_declared")
    lubdyn.interactions.unregister("test_undeclared")


def test_plugin_parameters_are_checked_like_builtins(plugin_laws):
    d = si_scene()
    d["interactions"].append({"type": "test_declared", "strength": "1e-15 N", "reach": "2 um",
                              "count": 3})
    r = load_scene(d).resolved["interactions"][3]
    assert r["strength"] == pytest.approx(1e-15 / (RHO * A**4 * GDOT**2))
    assert r["reach"] == pytest.approx(2.0) and r["count"] == 3
    for key, bad, msg in [("count", 2.5, "integer"), ("reach", "2 s", "expected a length"),
                          ("strength", 1.0, "bare number")]:
        dd = copy.deepcopy(d)
        dd["interactions"][3][key] = bad
        with pytest.raises(SceneError, match=msg) as e:
            load_scene(dd)
        assert e.value.field == f"interactions[3].{key}"


def test_undeclared_plugin_parameters_fall_back_by_annotation(plugin_laws):
    specs = parameter_specs(_UndeclaredLaw)
    assert {k: v.kind for k, v in specs.items()} == {"strength": "any", "count": "integer",
                                                     "flag": "boolean"}
    d = reduced_scene()
    d["interactions"].append({"type": "test_undeclared", "strength": "2 a", "count": 4})
    assert load_scene(d).resolved["interactions"][3]["strength"] == 2.0
    d["interactions"][3]["count"] = 2.5
    with pytest.raises(SceneError, match="integer"):
        load_scene(d)


def test_powerlaw_plugin_declares_its_parameters():
    pytest.importorskip("lubdyn_powerlaw")
    kinds = {k: v.kind for k, v in
             parameter_specs(lubdyn.interactions.get("powerlaw_lubrication")).items()}
    assert kinds == {"viscosity": "viscosity", "flow_index": "dimensionless",
                     "crossover_rate": "rate", "cutoff": "length",
                     "regularisation": "dimensionless", "tangential": "boolean"}


def test_param_declarations_are_checked():
    with pytest.raises(ValueError, match="unknown parameter kind"):
        Param("lenght")
    with pytest.raises(ValueError, match="choices"):
        Param("choice")


# ---------------------------------------------------------------------------- to_reduced


def test_to_reduced_with_a_unit_system():
    system = UnitSystem(basis=((1e-6, (1, 0, 0)), (1050.0, (-3, 1, 0)), (10.0, (0, 0, -1))),
                        si=True, si_field="x")
    assert to_reduced("1 um", "length", "f", system) == 1.0
    assert to_reduced("3 a", "length", "f", system) == 3.0
    assert to_reduced("1 a/s", "velocity", "f", system) == pytest.approx(0.1)
    assert to_reduced("0.1 s", "time", "f", system) == pytest.approx(1.0)
    assert to_reduced("2 tau_r", "time", "f", system) == 2.0
    assert to_reduced("1 um", "any", "f", system) == 1.0
    with pytest.raises(SceneError, match="bare number"):
        to_reduced(2.0, "time", "f", system)
    # a purely reduced scene has no scale for SI quantities
    with pytest.raises(SceneError, match="SI quantity"):
        to_reduced("1 um", "length", "f")
    assert to_reduced("2.5 a", "length", "f") == 2.5 and to_reduced(8.46, "viscosity", "f") == 8.46

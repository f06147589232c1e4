"""The documentation site's generated reference and docstring adapters (docs/_ext).

The scene-file and component pages are generated from the code through
``docs/_ext/lubdyn_params.py``; these tests pin that the adapter reports exactly what
the scene loader accepts (today's schema), that it reads a future
``parameter_table(cls)`` of several plausible shapes, and that the docstring and link
rewriting the site applies leaves the meaning intact. They need no Sphinx.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import lubdyn_docstrings as D  # noqa: E402
import lubdyn_links as L  # noqa: E402
import lubdyn_params as P  # noqa: E402

from lubdyn import REGISTRIES  # noqa: E402
from lubdyn.scene import load, schema  # noqa: E402

#: today's source of parameter kinds; once kinds move into the components' own field
#: metadata (``parameter_table``) these fallback tests have nothing to check
_HAS_SCHEMA_TABLE = hasattr(schema, "PARAMETER_KINDS") and hasattr(load, "component_parameters")


@pytest.fixture
def no_parameter_table(monkeypatch):
    if not _HAS_SCHEMA_TABLE:
        pytest.skip("parameter kinds no longer live in lubdyn.scene.schema")
    monkeypatch.setattr(P, "parameter_table_function", lambda: None)


def test_every_builtin_component_is_listed_with_the_loaders_parameters(no_parameter_table):
    comps = {(c.registry, c.name): c for c in P.components()}
    for kind, reg in REGISTRIES.items():
        for e in reg.entries():
            c = comps[(kind, e.name)]
            params, any_kw = load.component_parameters(e.cls)
            aliases = {py: toml for toml, py in schema.PARAMETER_ALIASES.items()}
            assert [p.name for p in c.parameters] == [aliases.get(n, n) for n in params]
            kinds = {**schema.PARAMETER_KINDS, **getattr(e.cls, "scene_kinds", {})}
            for p, (py_name, default) in zip(c.parameters, params.items(), strict=True):
                assert p.kind == kinds.get(py_name, schema.ANY)
                assert p.required == (default is getattr(load, "_REQUIRED", P.REQUIRED))
            assert c.accepts_any == any_kw


def test_the_reference_knows_every_kind_in_use(no_parameter_table):
    used = {p.kind for c in P.components() for p in c.parameters}
    used |= {p.kind for rows in P.scene_sections().values() for p in rows}
    assert used <= set(P.KIND_UNITS), used - set(P.KIND_UNITS)


def test_lambda_is_listed_under_its_toml_spelling(no_parameter_table):
    vv = next(c for c in P.components("integrators") if c.name == "velocity_verlet")
    assert "lambda" in [p.name for p in vv.parameters]
    assert "lambda_" not in [p.name for p in vv.parameters]


def test_the_scene_sections_are_the_schemas():
    sections = P.scene_sections()
    assert list(sections) == list(schema.SECTIONS)
    box = {p.name: p for p in sections["box"]}
    assert box["boundary"].default == "walls" and box["size"].kind == "length"


@pytest.mark.parametrize("shape", ["mapping-tuples", "mapping-dicts", "records", "tuples"])
def test_a_future_parameter_table_is_read_in_any_plausible_shape(monkeypatch, shape):
    rows = [("viscosity", "viscosity", P.REQUIRED, "eta"), ("cutoff", "length", 3.0, ""),
            ("lambda_", "dimensionless", 0.5, "weight")]
    if shape == "mapping-tuples":
        table = {n: (k, d, doc) for n, k, d, doc in rows}
    elif shape == "mapping-dicts":
        table = {n: {"kind": k, "default": d, "doc": doc} for n, k, d, doc in rows}
    elif shape == "records":
        table = [{"name": n, "kind": k, "default": d, "description": doc}
                 for n, k, d, doc in rows]
    else:
        table = rows
    monkeypatch.setattr(P, "parameter_table_function", lambda: (lambda cls: table))

    class Law:
        """A law.

        Parameters
        ----------
        cutoff : centre-distance cut-off [length]
        """

    params, _ = P.parameters(Law)
    assert [(p.name, p.kind, p.required) for p in params] == [
        ("viscosity", "viscosity", True), ("cutoff", "length", False),
        ("lambda", "dimensionless", False)]
    assert params[0].doc == "eta"
    assert params[1].doc == "centre-distance cut-off [length]"  # from the docstring
    assert params[1].default == 3.0


def test_a_parameter_table_in_lubdyn_is_preferred(monkeypatch):
    import lubdyn.scene

    monkeypatch.setattr(lubdyn.scene, "parameter_table",
                        lambda cls: {"dt": ("time", P.REQUIRED)}, raising=False)
    assert P.parameter_table_function() is lubdyn.scene.parameter_table
    params, _ = P.parameters(REGISTRIES["integrators"].get("euler"))
    assert [(p.name, p.kind) for p in params] == [("dt", "time")]


def test_docstring_parameters_reads_both_styles():
    class C:
        """Summary.

        Parameters
        ----------
        margin : distance [length] excluded next to each
            wall (default Lz/4)
        bins : int
            Number of slabs.
        mode : {"w", "a"}
            Write or append.
        """

    docs = P.docstring_parameters(C)
    assert docs == {"margin": "distance [length] excluded next to each wall (default Lz/4)",
                    "bins": "Number of slabs.", "mode": "Write or append."}


def test_short_entries_become_descriptions_and_types_stay_types():
    lines = ["Summary.", "", "Parameters", "----------",
             "margin : distance [length] excluded", "    next to each wall",
             "every : int", "    Sampling interval.", "", "Returns", "-------",
             "dict : the values"]
    out = D._short_entries(lines)
    assert out[4:6] == ["margin", "    distance [length] excluded"]
    assert out[6] == "    next to each wall"
    assert out[7] == "every : int"
    assert out[-1] == "dict : the values"  # not a parameter section: left alone


def test_formula_blocks_become_literal_and_bars_are_escaped():
    lines = ["The pair form:", "", "    F_i = -squeeze (e.e) v_ij", "", "with |d| < L."]
    out = D._literal_blocks(lines)
    assert out == ["The pair form:", "", "::", "", "    F_i = -squeeze (e.e) v_ij", "",
                   "with \\|d\\| < L."]
    # an explicit literal block and inline literals are left as they are
    lines = ["Order::", "", "    a |x| b", "", "``|v|`` stays"]
    assert D._literal_blocks(lines) == lines


def test_reexported_names_map_to_their_documented_homes():
    found = D._lookup("lubdyn.State")
    assert found is not None
    names = D._documented_names(*found)
    assert "lubdyn.state.State" in names
    found = D._lookup("lubdyn.interactions.base.Interaction.max_gap")
    assert "lubdyn.interactions.Interaction.max_gap" in D._documented_names(*found)


def test_links_outside_docs_are_rewritten_for_the_site():
    text = ("See [`examples/custom_law.ipynb`](../examples/custom_law.ipynb) and "
            "[`plugins/lubdyn-powerlaw/`](../plugins/lubdyn-powerlaw/), "
            "[method](method.md).")
    assert L.rewrite_links(text) == (
        "See [`examples/custom_law.ipynb`](project:/tutorials/custom_law.ipynb) and "
        "`plugins/lubdyn-powerlaw/`, [method](method.md).")


def test_tutorial_notebooks_are_stored_without_outputs():
    notebooks = [*sorted((ROOT / "docs" / "tutorials").glob("*.ipynb")),
                 ROOT / "examples" / "custom_law.ipynb"]
    notebooks = [p for p in notebooks if not (p.parent.name == "tutorials"
                                              and p.name == "custom_law.ipynb")]
    assert len(notebooks) >= 4
    for p in notebooks:
        nb = json.loads(p.read_text())
        for cell in nb["cells"]:
            if cell["cell_type"] == "code":
                assert not cell["outputs"] and cell["execution_count"] is None, p.name


def test_the_reference_describes_every_kind_lubdyn_declares():
    """A kind a component may declare (lubdyn.units.KINDS) has a description, so a
    new parameter of any kind cannot break the site build."""
    from lubdyn.units import KINDS

    assert set(KINDS) <= set(P.KIND_UNITS), set(KINDS) - set(P.KIND_UNITS)

"""docs/getting-started.md names files, columns and commands that exist.

The page is a newcomer's first reading of a run's outputs; these checks keep its
tables from drifting away from what the runner writes and the command line accepts.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PAGE = REPO / "docs" / "getting-started.md"

pytestmark = pytest.mark.skipif(not PAGE.exists(), reason="needs the repository's docs/")


def _text() -> str:
    return PAGE.read_text()


def _section(title: str) -> str:
    text = _text()
    start = text.index(f"## {title}")
    nxt = text.find("\n## ", start + 1)
    return text[start:nxt if nxt >= 0 else None]


def _first_column(table_section: str) -> list[str]:
    names = []
    for line in table_section.splitlines():
        if line.startswith("| `"):
            names += re.findall(r"`([^`]+)`", line.split("|")[1])
    return names


def test_every_output_file_is_described_and_every_described_file_is_written():
    from lubdyn.runner import OUTPUT_FILES

    listed = set(_first_column(_section("What a run writes")))
    # the table's second column may name a further file in brackets (gap.png)
    listed |= set(re.findall(r"`([a-z_]+\.(?:png|csv|npz|gsd|json|toml|parquet))`",
                             _section("What a run writes")))
    assert set(OUTPUT_FILES) <= listed, set(OUTPUT_FILES) - listed
    assert listed <= set(OUTPUT_FILES), listed - set(OUTPUT_FILES)


def test_the_viscosity_table_matches_the_definitions_the_summary_records():
    from lubdyn.analysis.viscosity import DEFINITIONS

    section = _section("Which viscosity is which")
    rows = [line.split("|")[1:5] for line in section.splitlines() if line.startswith("| `")]
    assert [r[0].strip(" `") for r in rows] == ["eta_r", "eta_r_in", "eta_r_wall",
                                                 "eta_r_wall_eff"]
    for name, stress, rate, _ in rows:
        definition = DEFINITIONS[name.strip(" `")]
        assert ("wall" in stress) == definition.startswith("wall"), name
        want = "shear_rate_eff" if "gdot_eff" in rate else "shear_rate_in"
        assert definition.endswith(f"(eta * {want})"), name


def test_every_column_the_page_explains_is_a_column_of_a_run():
    from lubdyn.analysis.viscosity import DEFINITIONS
    from lubdyn.scene import build_components, load_scene

    section = _section("Which viscosity is which").splitlines()
    explained = set()
    for line, nxt in zip(section, section[1:], strict=False):
        if line.startswith("`") and nxt.startswith(": "):  # a definition-list term
            explained |= set(re.findall(r"`([A-Za-z_0-9]+)`", line))
    scene = load_scene(REPO / "examples" / "quickstart.toml")
    columns = {"step", "time", "strain", *DEFINITIONS}
    for observable in build_components(scene)["observables"]:
        columns |= set(observable.columns())
    assert len(explained) > 20
    assert explained <= columns, explained - columns


def test_the_commands_on_the_page_parse():
    from lubdyn import cli

    cli._load_optional_commands()  # replicas, sweep, ... as the lubdyn command does
    parser = cli.build_parser()
    commands = re.findall(r"^\s*(lubdyn (?:run|replicas) [^\n`]*)$", _text(), re.M)
    commands += re.findall(r"`(lubdyn (?:run|replicas) [^`]*)`", _text())
    assert len(commands) >= 3
    for command in commands:
        argv = [a if a != "SCENE" else "examples/quickstart.toml"
                for a in shlex.split(command)[1:]]
        parser.parse_args(argv)  # SystemExit (a test error) for an unknown option
    for path in re.findall(r"(examples/[\w.]+\.toml|docs/build\.sh)", _text()):
        assert (REPO / path).exists(), path

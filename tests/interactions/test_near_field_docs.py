"""The rheology table of docs/near_field.md and the files it is built from.

Not a physics claim: the CSV the page quotes exists with the quoted columns, the
page's table is what ``make_tables.rheology_markdown`` renders from it, and the
renderer turns a small fake results file into the expected table.
"""

import csv
from pathlib import Path

import pytest

from script_loader import load_script

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs" / "near_field"


def _make_tables():
    return load_script(DOCS / "make_tables.py", "nf_make_tables")


@pytest.fixture(scope="module")
def mt():
    return _make_tables()


def test_rheology_csv_has_the_quoted_columns(mt):
    with open(DOCS / "rheology.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows, "rheology.csv is empty"
    assert set(mt.RHEOLOGY_COLUMNS) <= set(rows[0])
    assert {float(r["phi"]) for r in rows} <= {0.30, 0.35, 0.40, 0.45, 0.48}
    assert (DOCS / "rheology.png").exists()


def test_page_tables_are_rendered_from_the_csvs(mt):
    page = (ROOT / "docs" / "near_field.md").read_text()
    assert mt.rheology_markdown(DOCS / "rheology.csv") in page
    assert mt.pump_markdown(DOCS / "phi045_pump.csv") in page
    with open(DOCS / "phi045_pump.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert set(mt.PUMP_COLUMNS) <= set(rows[0])
    assert {r["law"] for r in rows} == set(mt.PUMP_NAMES)


def test_renderer_on_a_fake_results_file(mt, tmp_path):
    values = {"phi": 0.3, "strain": 2.0, "bm_steady": "False", "nf_steady": "True",
              "bm_window_from": 1.0, "nf_window_from": 1.25, "diff_window_from": 1.25,
              "ratio_1_eta_r": 1.5, "ratio_1_eta_r_err": 0.0123}
    for k, sign in (("bm", 1), ("nf", 2), ("diff", 1)):
        for c, v in (("eta_r", 2.0), ("N1", -0.5), ("N2", -0.25)):
            values[f"{k}_{c}"] = sign * v
            values[f"{k}_{c}_err"] = 0.05
    path = tmp_path / "fake.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(values))
        w.writeheader()
        w.writerow(values)
    lines = mt.rheology_markdown(path).splitlines()
    assert len(lines) == 3 and lines[0].count("|") == lines[1].count("|") == 15
    assert lines[2] == ("| 0.30 | 2.00 | 1.00 / 1.25 | no / yes | 2.000 ± 0.050 | "
                        "4.000 ± 0.050 | 2.000 ± 0.050 | −0.500 ± 0.050 | −1.000 ± 0.050 | "
                        "−0.500 ± 0.050 | −0.250 ± 0.050 | −0.500 ± 0.050 | "
                        "−0.250 ± 0.050 | 1.500 ± 0.012 |")
    del values["diff_N2_err"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(values))
        w.writeheader()
        w.writerow(values)
    with pytest.raises(KeyError, match="diff_N2_err"):
        mt.rheology_markdown(path)


def test_pump_renderer_on_a_fake_results_file(mt, tmp_path):
    path = tmp_path / "pump.csv"
    rows = [("lubrication_paper_pump", 10.0, 1.0), ("lubrication_near_field", 17.0, 1.6364)]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(mt.PUMP_COLUMNS))
        w.writeheader()
        for law, eta, ratio in rows:
            w.writerow({"law": law, "strain": 3.0, "window_from": 1.5, "steady": "False",
                        "eta_r": eta, "eta_r_err": 0.25, "ratio_1_eta_r_vs_paper_pump": ratio,
                        "ratio_1_eta_r_vs_paper_pump_err": 0.031})
    lines = mt.pump_markdown(path).splitlines()
    assert lines[2].endswith("| 11.00 ± 0.25 | 1 (reference) |")
    assert lines[3] == "| near field (`lubrication_near_field`) | 18.00 ± 0.25 | 1.636 ± 0.031 |"

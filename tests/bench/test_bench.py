"""The benchmark runner: ``--quick`` writes the JSON with the right keys (no timing
assertions), and the report and plot are made from it."""

import json

import pytest

from lubdyn import bench
from lubdyn.cli import main as cli_main


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    d = tmp_path_factory.mktemp("bench")
    out = d / "bench.json"
    assert bench.main(["--quick", "--out", str(out), "--cache-dir", str(d / "cache")]) == 0
    return d, json.loads(out.read_text())


def test_quick_json_has_the_keys(quick):
    _, data = quick
    for key in ("format", "created", "command", "quick", "machine", "records"):
        assert key in data
    assert data["quick"] is True
    for key in bench.MACHINE_KEYS:
        assert key in data["machine"]
    assert data["machine"]["cpu_model"]
    cases = {r["case"] for r in data["records"]}
    assert cases == set(bench.CASES)
    for r in data["records"]:
        keys = bench.STARTUP_KEYS if r["case"] == "startup" else bench.RECORD_KEYS
        assert set(keys) <= set(r), (r["case"], set(keys) - set(r))
        assert r["status"] == "ok", r["status"]
        if r["case"] != "startup":
            assert r["N"] > 0 and r["ms_per_step"] > 0
            assert r["ms_per_step_min"] <= r["ms_per_step"] <= r["ms_per_step_max"]
            assert len(r["ms_per_step_segments"]) == r["repeats"] >= 3
            assert r["traced_peak_bytes"] > 0
    integrators = {r["integrator"] for r in data["records"] if r["case"] == "paper"}
    assert integrators == {"semi_implicit", "velocity_verlet", "euler"}
    assert {r["threads"] for r in data["records"] if r["case"] == "scaling"} == {1, 2}
    assert {r["label"] for r in data["records"] if r["case"] == "effects"} >= {
        "full", "no_rotation", "no_walls", "no_repulsion", "lubrication_only"}
    assert {r["control"] for r in data["records"] if r["case"] == "pass_control"} == {
        "monitored", "published"}
    st = next(r for r in data["records"] if r["case"] == "startup")
    assert st["cold_s"] > 0 and st["warm_s"] > 0


def test_report_and_plot(quick):
    d, data = quick
    md = bench.report_markdown(data)
    for title in ("Paper scene", "Scaling", "costs nothing", "Start-up", "Pass control"):
        assert title in md
    png = bench.plot_scaling(data, d / "scaling.png")
    assert png.stat().st_size > 1000


def test_cli_registers_bench(capsys):
    assert cli_main(["bench", "--help"]) == 0
    assert "--quick" in capsys.readouterr().out


def test_scaling_boxes():
    for n in (1000, 100000):
        box = bench.lateral_box(n)
        assert box[2] == 32.0 and box[0] == box[1]
        assert abs(bench.n_for(box, 0.40) - n) <= 1
    d = bench.make_scene(laws=("lubrication",), boundary="none")
    assert [t["type"] for t in d["interactions"]] == ["lubrication"]
    assert d["flow"]["shear_rate"] == 0.0


def test_failed_records_exit_3_and_keep_the_json(tmp_path, capsys):
    """A record that fails (here: every isolated record times out at once) makes
    ``lubdyn bench`` exit 3 with one error paragraph naming it; the JSON is written
    with the failed records' errors as their status."""
    out = tmp_path / "bench.json"
    code = cli_main(["bench", "--quick", "--cases", "paper", "--isolate", "--timeout", "0.01",
                     "--out", str(out), "--cache-dir", str(tmp_path / "cache")])
    assert code == 3
    err = capsys.readouterr().err
    assert err.count("lubdyn: error:") == 1
    data = json.loads(out.read_text())
    assert data["records"] and all(r["status"].startswith("error") for r in data["records"])
    assert f"{len(data['records'])} of {len(data['records'])} benchmark records failed" in \
        " ".join(err.split())

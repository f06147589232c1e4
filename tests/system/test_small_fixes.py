"""Small things found while making runs robust: standard JSON, Parquet as a real
dependency, the benchmark's output file, study messages, the corrupt-checkpoint
message, the thin-box hint and the two-sphere plot."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import tomllib

from lubdyn.cli import main
from lubdyn.errors import SceneError
from lubdyn.io import atomic_write_json, read_table
from lubdyn.runner import run_scene
from test_cli import tiny_scene, write_scene

ROOT = Path(__file__).resolve().parents[2]


def _strict(text: str):
    def bad(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=bad)


def test_json_has_null_not_nan(tmp_path):
    p = tmp_path / "x.json"
    atomic_write_json(p, {"a": math.nan, "b": [math.inf, 1.5], "c": {"d": -math.inf},
                          "e": np.float64("nan")})
    assert _strict(p.read_text()) == {"a": None, "b": [None, 1.5], "c": {"d": None},
                                      "e": None}


def test_summary_is_strict_json_after_a_resume_without_steps(tmp_path):
    scene = write_scene(tmp_path / "s.toml", tiny_scene(run={"steps": 30},
                                                        output={"plots": False}))
    run_scene(scene, tmp_path / "o", progress=False)
    s = run_scene(scene, tmp_path / "o", progress=False, resume=True)  # 0 steps: NaN times
    assert math.isnan(s["ms_per_step"])
    assert _strict((tmp_path / "o" / "summary.json").read_text())["ms_per_step"] is None


def test_pyarrow_is_a_default_dependency():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert any(d.replace(" ", "").startswith("pyarrow") for d in meta["dependencies"])


def test_parquet_not_claimed_when_not_written(tmp_path, monkeypatch):
    from lubdyn.io import writers

    # the runner writes the Parquet copy with the public TableWriter
    monkeypatch.setattr(writers, "export_parquet", lambda *a: False)  # as without pyarrow
    scene = write_scene(tmp_path / "s.toml", tiny_scene(run={"steps": 20},
                                                        output={"plots": False}))
    s = run_scene(scene, tmp_path / "o", progress=False)
    assert s["status"] == "completed" and "observables.parquet" not in s["outputs"]


def test_bench_json_not_in_the_working_folder_by_default():
    import argparse

    from lubdyn import bench

    p = argparse.ArgumentParser()
    bench.add_arguments(p)
    assert p.parse_args(["--quick"]).out is None
    out = bench.default_out()
    assert Path(tempfile.gettempdir()) in out.parents and out.suffix == ".json"
    assert Path.cwd() not in out.parents or Path.cwd() == Path(tempfile.gettempdir())


def test_quick_study_says_what_it_changed():
    import copy

    from lubdyn.studies.accuracy_cost import quick_changes

    before = {"box": {"lengths": [16.0, 16.0, 16.0]}, "particles": {"phi": 0.40}}
    after = copy.deepcopy(before)
    after["box"]["lengths"] = [8.0, 8.0, 8.0]
    after["particles"]["phi"] = 0.35
    text = quick_changes(before, after, 391, 43)
    assert "box 8 x 8 x 8 (was 16 x 16 x 16)" in text
    assert "phi 0.35 (was 0.4)" in text and "N 43 (was 391)" in text


def test_failure_text_is_not_cut_mid_word():
    from lubdyn.studies.common import _line, clip_text

    msg = ("overlap at step 12 (t = 0.012); particles 3, 7; gap -1.2e-03. Reduce dt "
           "(now 0.005) or iterate the coupled step (iterations = 30) with "
           "implicit_repulsion = true. Reduce it further if that is not enough.")
    short = clip_text(msg, 80)
    assert len(short) <= 80 and short.endswith(" ...")
    assert msg.startswith(short[:-4])
    assert msg[len(short) - 4] == " "                 # it ends where a word ends
    line = _line({"key": "k", "stable": False, "failure": msg})
    assert "Reduc)" not in line and "(" + clip_text(msg) + ")" in line


def test_corrupt_checkpoint_gives_a_clear_message(tmp_path, capsys):
    scene = write_scene(tmp_path / "s.toml", tiny_scene(output={"plots": False}))
    full, part = tmp_path / "full", tmp_path / "part"
    run_scene(scene, full, progress=False)
    run_scene(scene, part, progress=False, until_step=120)   # checkpoints 100 and 120
    (part / "checkpoint.npz").write_bytes(b"garbage")
    capsys.readouterr()
    with _no_warnings():
        rc = main(["run", str(scene), "--out", str(part), "--resume", "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "lubdyn: warning: the checkpoint" in err and "damaged" in err
    assert "checkpoint.npz.prev" in err and "(step 100)" in err
    assert "RuntimeWarning" not in err and "Traceback" not in err
    assert (full / "observables.csv").read_bytes() == (part / "observables.csv").read_bytes()


class _no_warnings:
    def __enter__(self):
        import warnings

        self._cm = warnings.catch_warnings(record=True)
        self.caught = self._cm.__enter__()
        warnings.simplefilter("always")
        return self

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)
        assert not [w for w in self.caught if "checkpoint" in str(w.message)], \
            [str(w.message) for w in self.caught]


def test_thin_box_hint_names_real_options():
    from lubdyn.box import Box
    from lubdyn.packing import generate_packing

    with pytest.raises(SceneError) as info:
        generate_packing(Box((8.0, 8.0, 2.0)), n=1)
    text = str(info.value)
    assert "too thin" in text and "periodic_z" not in text
    assert "lees_edwards" in text and "wall_gap" in text


def test_two_spheres_example_plots_the_gap_with_the_squeeze_law(tmp_path):
    from lubdyn.io.plots_gap import pair_squeeze_law
    from lubdyn.scene import load_scene

    example = ROOT / "examples" / "two_spheres.toml"
    law = pair_squeeze_law(load_scene(example))
    # the numbers the example's header derives by hand
    assert law["s0"] == pytest.approx(0.1)
    assert law["T"] == pytest.approx(3 * math.pi * 8.46 / 4, rel=1e-12)
    assert law["T"] == pytest.approx(19.9, abs=0.05)
    assert law["h_eq"] == pytest.approx(1.65e-3, rel=0.01)
    s = run_scene(example, tmp_path / "o", steps=500, progress=False)
    assert s["status"] == "completed"
    out = tmp_path / "o"
    assert (out / "gap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "observables.png").exists()     # no empty stress panels
    df = read_table(out / "observables.csv")
    t, gap = df["time"].to_numpy(), df["min_gap"].to_numpy()
    law_gap = law["s0"] * np.exp(-t / law["T"])
    # the log terms of the resistance make the approach a little slower than the law
    assert np.all(gap < law["s0"]) and np.all(gap >= law_gap * 0.999)
    assert np.all(gap <= law_gap * 1.15)

"""Fuzzing ``lubdyn run`` with broken scenes and position files.

Every case must end in one of two ways: the scene is valid and the run completes
(exit 0, summary.json says completed), or ``lubdyn run`` exits non-zero with a
single ``lubdyn: error:`` paragraph on stderr, no traceback, and no output folder
that looks like a finished run. An escaping exception, a hang (guarded by an
alarm on the case's own CPU time, with a wall-clock backstop) or any other exit
fails the test. The number of cases tried is printed and
written to ``tests/.fuzz_count``.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import tomli_w
import tomllib
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lubdyn.cli import main
from lubdyn.scene import load_scene
from lubdyn.testing import example_scene

#: a case using more CPU time than this counts as a hang. CPU time of this process,
#: not wall time: other jobs on a loaded machine must not turn a case into a hang.
CASE_SECONDS = 30
#: a case running longer than this on the wall clock counts as a hang too (one that
#: waits instead of computing)
CASE_WALL_SECONDS = 300
COUNTS: dict[str, int] = {}
OUTCOMES: dict[str, int] = {}


def base_scene() -> dict:
    d = example_scene("walls", size=[8, 8, 8], phi=0.3, seed=1, rotation=True,
                      particles={"radius": 1.0, "min_gap": 0.01},
                      integrator={"type": "semi_implicit", "dt": 1e-3, "tolerance": 1e-3,
                                  "max_passes": 64},
                      neighbours={"type": "cell_list", "skin": 0.5}, steps=5, sample_every=1,
                      observables=None, title="fuzz",
                      output={"checkpoint_every": 2, "trajectory_every": 0, "plots": False,
                              "steady_fraction": 0.5})
    d["interactions"][2]["gap_cutoff"] = 1.0   # the wall lubrication's
    return d


# ---------------------------------------------------------------------------- values

NUMBERS = [0, 1, -1, 2, 3, 7, 0.0, -0.0, 0.5, -0.5, 1e-300, 1e-12, 1e-3, 0.3, 0.59, 0.61,
           0.7, 2.5, 3.5, 100, 1e6, 1e30, 1e300, 10**30, 2**63 - 1, -(2**63),
           math.nan, math.inf, -math.inf]
STRINGS = ["3 m", "2 s", "1 kg", "1e-3 s", "5 a", "2.5 a", "0.3", "1e-3", "-1", "nan",
           "inf", "-inf", "3 m/s", "1 Pa*s", "1/s", "abc", "", " ", "3 furlongs", "1e999",
           "0x10", "3 a**2", "1 a/s", "walls", "lees_edwards", "none", "euler",
           "semi_implicit", "velocity_verlet", "cell_list", "brute_force", "lubrication",
           "repulsion", "wall_lubrication", "constant_force", "rest", "linear",
           "stress", "diagnostics", "nope.csv", "../x.npy"]
OTHERS = [True, False, [], [1], [1, 2], [1, 2, 3], [8, 8, 8], [0.3, "a", True], {},
          {"a": 1}, [[1, 2, 3]], [{}], [{"type": "stress"}], {"type": "euler"}]

values = st.one_of(st.sampled_from(NUMBERS), st.sampled_from(STRINGS),
                   st.sampled_from(OTHERS),
                   st.floats(allow_nan=True, allow_infinity=True),
                   st.integers(-(2**70), 2**70),
                   st.text(max_size=8))

PATHS = [
    ("box",), ("box", "lengths"), ("box", "lengths", 0), ("box", "lengths", 2), ("box", "size"),
    ("box", "boundary"), ("flow",), ("flow", "shear_rate"), ("fluid",), ("fluid", "viscosity"),
    ("particles",), ("particles", "phi"), ("particles", "n"), ("particles", "seed"),
    ("particles", "radius"), ("particles", "min_gap"), ("particles", "wall_gap"),
    ("particles", "density"), ("particles", "rotation"), ("particles", "initial_velocity"),
    ("particles", "max_iter"), ("particles", "positions"), ("particles", "velocities"),
    ("particles", "omegas"),
    ("interactions",), ("interactions", 0), ("interactions", 0, "type"),
    ("interactions", 0, "cutoff"), ("interactions", 0, "regularisation"),
    ("interactions", 0, "viscosity"), ("interactions", 1, "f0"), ("interactions", 1, "tau"),
    ("interactions", 1, "cutoff"), ("interactions", 2, "gap_cutoff"),
    ("interactions", 2, "type"),
    ("integrator",), ("integrator", "type"), ("integrator", "dt"),
    ("integrator", "tolerance"), ("integrator", "max_passes"), ("integrator", "control"),
    ("integrator", "implicit_repulsion"),
    ("neighbours",), ("neighbours", "type"), ("neighbours", "skin"),
    ("observables",), ("observables", 0), ("observables", 0, "type"),
    ("observables", 0, "every"),
    ("run",), ("run", "steps"), ("run", "strain"),
    ("output",), ("output", "sample_every"), ("output", "checkpoint_every"),
    ("output", "trajectory_every"), ("output", "steady_fraction"),
    ("output", "steady_strain"), ("output", "plots"),
    ("title",), ("description",),
]
UNKNOWN = ["frobnicate", "particle", "interaction", "integrater", "Box", "extra", "steps"]


def _parent(d, path):
    node = d
    for part in path[:-1]:
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                return None
            node = node[part]
        else:
            if not isinstance(node, dict):
                return None
            node = node.setdefault(part, {})
    return node


def _set(d, path, value) -> None:
    node = _parent(d, path)
    last = path[-1]
    if isinstance(last, int):
        if isinstance(node, list) and last < len(node):
            node[last] = value
    elif isinstance(node, dict):
        node[last] = value


def _delete(d, path) -> None:
    node = _parent(d, path)
    last = path[-1]
    if isinstance(last, int):
        if isinstance(node, list) and last < len(node):
            del node[last]
    elif isinstance(node, dict):
        node.pop(last, None)


@st.composite
def mutation(draw):
    kind = draw(st.sampled_from(["set", "set", "set", "delete", "unknown_section",
                                 "unknown_key", "empty_list", "duplicate", "body_force",
                                 "observables"]))
    if kind == "body_force":
        table = {"type": "constant_force"}
        index = st.one_of(st.integers(-2, 40), st.sampled_from([10**20, 2**63]))
        vector = st.one_of(st.lists(st.sampled_from(NUMBERS + ["1 N", "2 a", "x"]),
                                    min_size=0, max_size=4), values)
        if draw(st.booleans()):
            table["particles"] = draw(st.one_of(st.lists(index, max_size=4), values))
        if draw(st.booleans()):
            table["forces"] = draw(st.one_of(st.lists(vector, max_size=4), values))
        if draw(st.booleans()):
            table["force"] = draw(vector)
        return ("append", ("interactions",), table)
    if kind == "observables":
        names = st.sampled_from(["stress", "shear_rate", "wall_stress", "diagnostics",
                                 "velocity_profile", "momentum", "bogus"])
        params = st.dictionaries(st.sampled_from(["every", "bins", "margin", "type"]),
                                 values, max_size=2)
        tables = st.lists(st.builds(lambda n, p: {"type": n, **p}, names, params),
                          min_size=0, max_size=3)
        return ("set", ("observables",), draw(tables))
    if kind == "set":
        return ("set", draw(st.sampled_from(PATHS)), draw(values))
    if kind == "delete":
        return ("delete", draw(st.sampled_from(PATHS)), None)
    if kind == "unknown_section":
        return ("set", (draw(st.sampled_from(UNKNOWN)),), draw(values))
    if kind == "unknown_key":
        sec = draw(st.sampled_from(["box", "flow", "particles", "integrator", "neighbours",
                                    "run", "output", ("interactions", 0)]))
        path = (*sec, draw(st.sampled_from(UNKNOWN))) if isinstance(sec, tuple) else \
            (sec, draw(st.sampled_from(UNKNOWN)))
        return ("set", path, draw(values))
    if kind == "empty_list":
        return ("set", draw(st.sampled_from([("interactions",), ("observables",),
                                             ("box", "lengths"), ("particles", "radius")])),
                [])
    return ("duplicate", ("interactions",), None)


def apply(scene: dict, mutations) -> dict:
    d = copy.deepcopy(scene)
    for kind, path, value in mutations:
        if kind == "set":
            _set(d, path, copy.deepcopy(value))
        elif kind == "delete":
            _delete(d, path)
        elif kind == "append":
            if isinstance(d.get(path[0]), list):
                d[path[0]].append(copy.deepcopy(value))
        elif kind == "duplicate" and isinstance(d.get("interactions"), list) and \
                d["interactions"]:
            d["interactions"].append(copy.deepcopy(d["interactions"][0]))
    return d


# ---------------------------------------------------------------------------- checks


class Hang(BaseException):
    pass


def _alarm(signum, frame):
    which = "CPU" if signum == signal.SIGPROF else "wall-clock"
    limit = CASE_SECONDS if signum == signal.SIGPROF else CASE_WALL_SECONDS
    raise Hang(f"a case ran longer than {limit} s of {which} time")


def run_case(scene_text: str | None, files: dict[str, bytes], label: str) -> str:
    """Write the scene (and files), run ``lubdyn run`` and check its outcome."""
    COUNTS[label] = COUNTS.get(label, 0) + 1
    with tempfile.TemporaryDirectory(prefix="lubdyn-fuzz-") as tmp:
        tmp = Path(tmp)
        scene = tmp / "scene.toml"
        if scene_text is not None:
            scene.write_text(scene_text)
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        if scene_text is not None and too_expensive(scene_text, tmp):
            COUNTS["skipped (valid but too costly to run here)"] = \
                COUNTS.get("skipped (valid but too costly to run here)", 0) + 1
            return "skipped"
        out = tmp / "out"
        err, std = io.StringIO(), io.StringIO()
        old_alrm = signal.signal(signal.SIGALRM, _alarm)
        old_prof = signal.signal(signal.SIGPROF, _alarm)
        signal.setitimer(signal.ITIMER_REAL, CASE_WALL_SECONDS)
        signal.setitimer(signal.ITIMER_PROF, CASE_SECONDS)
        t0 = time.process_time()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
                rc = main(["run", str(scene), "--out", str(out), "--steps", "5",
                           "--no-progress"])
        except Hang as exc:
            raise AssertionError(f"hang: {exc}:\n{scene_text}") from None
        finally:
            signal.setitimer(signal.ITIMER_PROF, 0)
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGPROF, old_prof)
            signal.signal(signal.SIGALRM, old_alrm)
        elapsed = time.process_time() - t0
        stderr = err.getvalue()
        summary = None
        if (out / "summary.json").exists():
            summary = json.loads((out / "summary.json").read_text())
        context = f"\n--- scene ---\n{scene_text}\n--- stderr ---\n{stderr}"
        assert "Traceback" not in stderr, context
        if rc == 0:
            assert summary is not None and summary["status"] == "completed", context
            assert summary["steps"] == 5, context
            outcome = "completed"
        else:
            # 5: refused as larger than this machine's memory (a valid answer to a
            # mutated scene, e.g. a skin of hundreds of radii)
            assert rc in (2, 3) or (rc == 5 and "would not fit" in stderr), \
                f"exit code {rc}{context}"
            lines = stderr.rstrip("\n").splitlines()
            starts = [k for k, ln in enumerate(lines) if ln.startswith("lubdyn: error:")]
            assert len(starts) == 1, f"expected one error message{context}"
            # one paragraph: the error line and its indented continuation, at the end
            assert all(ln.startswith("    ") for ln in lines[starts[0] + 1:]), context
            assert not (summary is not None and summary.get("status") == "completed"), \
                context
            outcome = {3: "unstable", 5: "too large"}.get(rc, "invalid")
        assert elapsed < CASE_SECONDS, context
    OUTCOMES[outcome] = OUTCOMES.get(outcome, 0) + 1
    return outcome


def too_expensive(text: str, base_dir: Path) -> bool:
    """A valid scene that would take long (many particles, unbounded passes): such
    cases are not run, to keep every case cheap."""
    try:
        scene = load_scene(tomllib.loads(text), base_dir=base_dir)
    except Exception:  # invalid: lubdyn run must say so
        return False
    r = scene.resolved
    return (scene.arrays["n"] > 400
            or r["integrator"].get("max_passes", 0) > 4096
            or r["particles"].get("max_iter", 0) > 100_000)


def toml_text(scene: dict) -> str | None:
    try:
        return tomli_w.dumps(scene)
    except (TypeError, ValueError):  # not representable in TOML
        return None


@pytest.fixture(scope="module", autouse=True)
def report_count():
    yield
    total = sum(v for k, v in COUNTS.items() if not k.startswith("skipped"))
    text = json.dumps({"total": total, "by_test": COUNTS, "outcomes": OUTCOMES}, indent=1)
    print(f"\nfuzz cases tried: {total} {COUNTS} outcomes {OUTCOMES}")
    with contextlib.suppress(OSError):
        (Path(__file__).parent / ".fuzz_count").write_text(text + "\n")


@pytest.fixture(scope="module", autouse=True)
def compiled_kernels():
    """Run the base scene once, untimed, so that compiling the kernels (or loading
    them from numba's cache: tens of CPU seconds when the cache is cold) is not
    counted against the first case's budget."""
    with tempfile.TemporaryDirectory(prefix="lubdyn-fuzz-warm-") as tmp:
        scene = Path(tmp) / "scene.toml"
        scene.write_text(tomli_w.dumps(base_scene()))
        with contextlib.redirect_stderr(io.StringIO()), \
                contextlib.redirect_stdout(io.StringIO()):
            main(["run", str(scene), "--out", str(Path(tmp) / "out"), "--steps", "1",
                  "--no-progress"])


FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                  HealthCheck.data_too_large,
                                                  HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------- scenes


def test_base_scene_runs():
    assert run_case(tomli_w.dumps(base_scene()), {}, "base") == "completed"


def _mutated(mutations):
    text = toml_text(apply(base_scene(), mutations))
    if text is None:
        return
    run_case(text, {}, "mutated")


@settings(max_examples=500, **FUZZ)
@given(st.lists(mutation(), min_size=1, max_size=3))
def test_mutated_scenes(mutations):
    _mutated(mutations)


@pytest.mark.slow
@settings(max_examples=3000, **FUZZ)
@given(st.lists(mutation(), min_size=1, max_size=5))
def test_mutated_scenes_slow(mutations):
    _mutated(mutations)


toml_leaf = st.one_of(st.sampled_from(NUMBERS), st.sampled_from(STRINGS),
                      st.booleans(), st.integers(-5, 5))
toml_value = st.recursive(toml_leaf, lambda inner: st.one_of(
    st.lists(inner, max_size=3),
    st.dictionaries(st.sampled_from(["type", "dt", "phi", "lengths", "steps", "x"]), inner,
                    max_size=3)), max_leaves=6)
random_scene = st.dictionaries(
    st.sampled_from(["box", "flow", "fluid", "particles", "interactions", "integrator",
                     "neighbours", "observables", "run", "output", "title", "junk"]),
    toml_value, max_size=6)


@settings(max_examples=100, **FUZZ)
@given(random_scene)
def test_random_scenes(scene):
    text = toml_text(scene)
    if text is not None:
        run_case(text, {}, "random")


@settings(max_examples=50, **FUZZ)
@given(st.one_of(st.text(max_size=200),
                 st.sampled_from(["[box\nsize = 3", "box = 3", "[[box]]\n", "= 1", "\x00",
                                  "[particles]\nphi = 0.3\n[particles]\nphi = 0.4"])))
def test_garbage_scene_files(text):
    run_case(text, {}, "garbage")


def test_missing_scene_file():
    run_case(None, {}, "missing")


# ---------------------------------------------------------------------------- positions


def lattice(n_side=2, spacing=3.0, offset=2.0) -> np.ndarray:
    g = offset + spacing * np.arange(n_side)
    return np.array([[x, y, z] for x in g for y in g for z in g], dtype=float)


def _csv(arr, header=True) -> bytes:
    lines = (["x,y,z"] if header else []) + [",".join(repr(float(v)) for v in row)
                                             for row in np.atleast_2d(arr)]
    return ("\n".join(lines) + "\n").encode()


def _npy(arr) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(arr))
    return buf.getvalue()


def _xyz(arr, n=None) -> bytes:
    arr = np.atleast_2d(arr)
    n = len(arr) if n is None else n
    body = "\n".join("A " + " ".join(repr(float(v)) for v in row) for row in arr)
    return f"{n}\ncomment\n{body}\n".encode()


def _npz(arr, key="positions") -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **{key: np.asarray(arr)})
    return buf.getvalue()


CORRUPTIONS = ["valid", "nan", "inf", "overlap", "duplicate", "outside_x", "outside_neg",
               "wall", "two_columns", "four_columns", "one_row_short", "empty", "header_only",
               "garbage", "binary", "single", "1d", "3d", "huge", "text_numbers"]


@st.composite
def positions_case(draw):
    pos = lattice()
    kind = draw(st.sampled_from(CORRUPTIONS))
    fmt = draw(st.sampled_from(["csv", "txt", "npy", "xyz", "npz"]))
    i = draw(st.integers(0, len(pos) - 1))
    arr = pos.copy()
    raw = None
    if kind == "nan":
        arr[i, draw(st.integers(0, 2))] = math.nan
    elif kind == "inf":
        arr[i, draw(st.integers(0, 2))] = draw(st.sampled_from([math.inf, -math.inf]))
    elif kind == "overlap":
        arr[i] = arr[(i + 1) % len(arr)] + np.array([draw(st.floats(0.0, 1.99)), 0.0, 0.0])
    elif kind == "duplicate":
        arr = np.vstack([arr, arr[i]])
    elif kind == "outside_x":
        arr[i, 0] = draw(st.sampled_from([8.0, 8.5, 100.0, 1e300]))
    elif kind == "outside_neg":
        arr[i, draw(st.integers(0, 1))] = draw(st.sampled_from([-1e-9, -1.0, -1e300]))
    elif kind == "wall":
        arr[i, 2] = draw(st.sampled_from([0.0, 0.5, 1.0, 7.0, 7.5, 8.0, 9.0, -3.0]))
    elif kind == "two_columns":
        arr = arr[:, :2]
    elif kind == "four_columns":
        arr = np.hstack([arr, np.ones((len(arr), 1))])
    elif kind == "one_row_short":
        raw = _csv(arr, header=False).decode().splitlines()
        raw[i] = ",".join(raw[i].split(",")[:2])
        raw = ("\n".join(raw) + "\n").encode()
    elif kind == "empty":
        raw = b""
    elif kind == "header_only":
        raw = b"x,y,z\n"
    elif kind == "garbage":
        raw = draw(st.text(max_size=100)).encode("utf-8", "surrogatepass")
    elif kind == "binary":
        raw = draw(st.binary(max_size=100))
    elif kind == "single":
        arr = arr[:1]
    elif kind == "1d":
        arr = arr[:, 0]
    elif kind == "3d":
        arr = arr[None]
    elif kind == "huge":
        arr = arr * 1e300
    elif kind == "text_numbers":
        raw = b"x,y,z\n2,2,two\n"
    if raw is None:
        try:
            raw = {"csv": _csv, "txt": lambda a: _csv(a, header=False), "npy": _npy,
                   "xyz": _xyz, "npz": _npz}[fmt](arr)
        except (ValueError, TypeError):
            raw = _npy(arr)
            fmt = "npy"
    if draw(st.booleans()) and kind == "valid" and fmt == "xyz":
        raw = _xyz(arr, n=len(arr) + 3)          # the count does not match the rows
        kind = "xyz_count"
    others = ["dat", "CSV", "foo"] if fmt in ("csv", "txt") else ["foo"]
    ext = draw(st.sampled_from([fmt] * 6 + others))
    return kind, ext, raw


def _positions_scene(name: str) -> str:
    scene = base_scene()
    del scene["particles"]["phi"]
    scene["particles"]["positions"] = name
    return tomli_w.dumps(scene)


def _positions(case):
    kind, ext, raw = case
    name = f"pos.{ext}"
    outcome = run_case(_positions_scene(name), {name: raw}, "positions")
    if ext == "foo":
        assert outcome == "invalid", case
    elif kind == "valid":
        assert outcome == "completed", case
    if kind in ("nan", "inf", "duplicate", "outside_x", "outside_neg", "empty",
                "header_only", "two_columns", "text_numbers", "xyz_count"):
        assert outcome == "invalid", case
    if kind in ("1d", "3d") and ext != "xyz":   # an xyz line may carry extra columns
        assert outcome == "invalid", case


@settings(max_examples=200, **FUZZ)
@given(positions_case())
def test_position_files(case):
    _positions(case)


@pytest.mark.slow
@settings(max_examples=1500, **FUZZ)
@given(positions_case())
def test_position_files_slow(case):
    _positions(case)


def test_positions_file_missing():
    assert run_case(_positions_scene("nowhere.csv"), {}, "positions") == "invalid"

"""Fuzzing the command line and the system errors (hypothesis).

1. Random argument lists for ``lubdyn`` (sub-commands, options, values, and paths
   that are missing, folders, binary files, files where a folder is expected, ...).
2. A random system error (disk full, read-only, permission denied, I/O error, quota,
   file too large) injected into a random writer after a random number of calls,
   during ``lubdyn run``; after it, ``--resume`` without the fault must finish the run
   bit for bit.

Every case must end with a documented exit code and, when it is not 0, with exactly
one ``lubdyn: error:`` paragraph (or argparse's usage error) and no traceback. The
number of cases is printed and written to ``tests/.fuzz_cli_count``; the slow
variants (``-m slow``) try many more.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lubdyn.cli import main
from lubdyn.testing import example_scene, write_scene

COUNTS: dict[str, int] = {}
CODES: dict[int, int] = {}
DOCUMENTED = {0, 2, 3, 4, 5, 129, 130, 141, 143}
FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                  HealthCheck.function_scoped_fixture])
STEPS = 12


def small_scene(**output) -> dict:
    return example_scene("walls", size=[8, 8, 8], phi=0.25, seed=2, rotation=None,
                         steps=STEPS, sample_every=2, observables=None, title="fuzzcli",
                         output={"checkpoint_every": 3, "trajectory_every": 4, "plots": True,
                                 **output})


@pytest.fixture(scope="module", autouse=True)
def report_count():
    yield
    total = sum(COUNTS.values())
    text = json.dumps({"total": total, "by_test": COUNTS, "exit_codes": CODES}, indent=1)
    print(f"\nCLI / system-error fuzz cases: {total} {COUNTS} exit codes {CODES}")
    with contextlib.suppress(OSError):
        (Path(__file__).parent / ".fuzz_cli_count").write_text(text + "\n")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The paths the argument fuzzer picks from."""
    d = tmp_path_factory.mktemp("fuzzcli")
    write_scene(d / "scene.toml", small_scene(plots=False))
    (d / "binary.toml").write_bytes(b"\x00\x01\x02\xff\xfe" * 20)
    (d / "utf16.toml").write_bytes(tomli_w.dumps(small_scene()).encode("utf-16"))
    (d / "bad.toml").write_text("[box\nlengths = ")
    (d / "folder").mkdir()
    (d / "afile").write_text("x")
    (d / "sweep.toml").write_text(tomli_w.dumps({"base": small_scene(plots=False),
                                                 "sweep": {"out": str(d / "sw")},
                                                 "grid": {"particles.seed": [1, 2]}}))
    return d


def check_outcome(rc: int, out: str, err: str, context: str) -> None:
    CODES[rc] = CODES.get(rc, 0) + 1
    assert "Traceback" not in err and "Traceback" not in out, context + err
    assert rc in DOCUMENTED, f"undocumented exit code {rc}{context}\n{err}"
    if rc not in (0, 141):
        lines = err.rstrip("\n").splitlines()
        starts = [k for k, ln in enumerate(lines) if ln.startswith("lubdyn: error:")
                  or (": error: " in ln and ln.startswith("lubdyn"))]
        assert len(starts) == 1, f"expected one error message{context}\n{err}"


def run_main(argv, cwd: Path) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main([str(a) for a in argv])
    finally:
        os.chdir(old)
    return rc, out.getvalue(), err.getvalue()


# ---------------------------------------------------------------------------- arguments


PATHS = ["scene.toml", "missing.toml", "binary.toml", "utf16.toml", "bad.toml", "folder",
         "afile", "afile/below", "", "-", "sweep.toml", "/dev/null", "x" * 300]
VALUES = ["0", "-1", "1", "3", "1e20", "nan", "abc", "", "2.5", "99999999999999999999999",
          "--", "-x"]
RUN_OPTS = ["--out", "-o", "--steps", "--resume", "--force", "--no-progress", "--help",
            "--bogus", "-h"]
SWEEP_OPTS = ["--workers", "--out", "--scheduler", "--resume", "--no-progress", "--bogus"]


@st.composite
def argv(draw):
    cmd = draw(st.sampled_from(["run", "run", "run", "plugins", "sweep", "bench", "study",
                                "nonsense", "--version", "--help", "", "-x"]))
    args = [cmd] if cmd else []
    if cmd == "run":
        if draw(st.booleans()):
            args.append(draw(st.sampled_from(PATHS)))
        for _ in range(draw(st.integers(0, 4))):
            opt = draw(st.sampled_from(RUN_OPTS))
            args.append(opt)
            if opt in ("--out", "-o"):
                args.append(draw(st.sampled_from(["o1", "o2", "afile", "afile/below",
                                                  "folder", "", "scene.toml"])))
            elif opt == "--steps":
                args.append(draw(st.sampled_from(VALUES)))
        if "--steps" not in args and not any(a in args for a in ("--help", "-h")):
            args += ["--steps", "4"]  # keep every run that can start short
        args.append("--no-progress")
    elif cmd == "sweep":
        args.append(draw(st.sampled_from(PATHS)))
        args.append("--dry-run")  # never start a cluster here
        for _ in range(draw(st.integers(0, 2))):
            opt = draw(st.sampled_from(SWEEP_OPTS))
            args.append(opt)
            if opt in ("--workers", "--out", "--scheduler"):
                args.append(draw(st.sampled_from(VALUES + ["o3"])))
    elif cmd in ("bench", "study"):
        # only ways that stop before any benchmark or study runs
        args += draw(st.sampled_from([["--help"], ["--bogus"], ["--repeats", "x"],
                                      ["nonsense"], ["--cases", "nope"]]))
    else:
        args += draw(st.lists(st.sampled_from(VALUES + RUN_OPTS), max_size=2))
    return args


def _argv_case(files, args):
    COUNTS["arguments"] = COUNTS.get("arguments", 0) + 1
    work = Path(tempfile.mkdtemp(prefix="lubdyn-fuzzcli-"))
    try:
        for p in files.iterdir():
            target = work / p.name
            if p.is_dir():
                target.mkdir()
            else:
                shutil.copy(p, target)
        rc, out, err = run_main(args, work)
        check_outcome(rc, out, err, f"\nargv: {args}")
        if rc == 0 and args[:1] == ["run"] and "--help" not in args and "-h" not in args:
            summaries = list(work.rglob("summary.json"))
            assert summaries and all(json.loads(s.read_text())["status"] == "completed"
                                     for s in summaries), args
    finally:
        shutil.rmtree(work, ignore_errors=True)


@settings(max_examples=60, **FUZZ)
@given(argv())
def test_fuzz_arguments(files, args):
    _argv_case(files, args)


@pytest.mark.slow
@settings(max_examples=600, **FUZZ)
@given(argv())
def test_fuzz_arguments_slow(files, args):
    _argv_case(files, args)


# ---------------------------------------------------------------------------- system errors


ERRNOS = [errno.ENOSPC, errno.EROFS, errno.EACCES, errno.EIO, errno.EDQUOT, errno.EFBIG,
          errno.EPERM]


def _writers():
    from lubdyn import runner
    from lubdyn.io import atomic, plots, sim_checkpoint, summary, table, trajectory

    return {
        "samples": (table.SampleTable, "append"),
        "table_create": (table, "atomic_write_text"),
        "checkpoint": (sim_checkpoint, "save_checkpoint"),
        "trajectory": (trajectory.TrajectoryWriter, "write"),
        "plots": (plots, "_save"),
        "final_state": (runner, "save_state"),
        "summary": (summary, "atomic_write_json"),
        "atomic_any": (atomic, "_commit"),   # every atomic replacement of a file
        "parquet": (table, "atomic_path"),
    }


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzzref")
    scene = d / "scene.toml"
    write_scene(scene, small_scene())
    rc, out, err = run_main(["run", scene, "--out", d / "ref", "--no-progress"], d)
    assert rc == 0, err
    return scene, d / "ref"


def _fault_case(reference, writer, after, code):
    COUNTS["system errors"] = COUNTS.get("system errors", 0) + 1
    scene, ref = reference
    owner, name = _writers()[writer]
    orig = getattr(owner, name)
    calls = {"n": 0}

    def faulty(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > after:
            raise OSError(code, os.strerror(code), "injected")
        return orig(*args, **kwargs)

    work = Path(tempfile.mkdtemp(prefix="lubdyn-fuzzsys-"))
    out = work / "o"
    try:
        setattr(owner, name, faulty)
        try:
            rc, so, se = run_main(["run", scene, "--out", out, "--no-progress"], work)
        finally:
            setattr(owner, name, orig)
        context = f"\nfault {writer} after {after} calls, {errno.errorcode[code]}"
        check_outcome(rc, so, se, context)
        assert rc in (0, 4), context + se
        if rc == 4:
            assert "completed" not in so, context
            s = out / "summary.json"
            if s.exists():
                summary = json.loads(s.read_text())
                assert summary["status"] == "incomplete" and summary["missing_outputs"]
            # the cause is gone: --resume (or --force, when no checkpoint survived)
            resumable = (out / "checkpoint.npz").exists() or \
                (out / "checkpoint.npz.prev").exists()
            how = "--resume" if resumable else "--force"
            rc2, so2, se2 = run_main(["run", scene, "--out", out, "--no-progress", how],
                                     work)
            assert rc2 == 0, context + se2
        assert (out / "observables.csv").read_bytes() == \
            (ref / "observables.csv").read_bytes(), context
        assert json.loads((out / "summary.json").read_text())["status"] == "completed"
    finally:
        shutil.rmtree(work, ignore_errors=True)


faults = st.tuples(st.sampled_from(sorted(_writers())), st.integers(0, 6),
                   st.sampled_from(ERRNOS))


@settings(max_examples=15, **FUZZ)
@given(faults)
def test_fuzz_system_errors(reference, fault):
    _fault_case(reference, *fault)


@pytest.mark.slow
@settings(max_examples=120, **FUZZ)
@given(faults)
def test_fuzz_system_errors_slow(reference, fault):
    _fault_case(reference, *fault)


def test_foreign_base_exceptions_propagate(monkeypatch):
    """main() ends every error of its own with a message, but an exception that is not
    an Exception (a caller's time limit, say) is the caller's business."""
    import lubdyn.cli as cli

    class Alarm(BaseException):
        pass

    def boom(args):
        raise Alarm()

    cli.register_command("_alarm_test", "test only", lambda p: None, boom, replace=True)
    try:
        with pytest.raises(Alarm):
            main(["_alarm_test"])
    finally:
        cli._COMMANDS.pop("_alarm_test", None)

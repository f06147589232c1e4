"""Start-up cost: a fresh interpreter to the first step, cold and warm numba cache.

Examples
--------
>>> from lubdyn.bench.startup import startup_scene
>>> startup_scene(quick=True)["particles"]["n"]
12
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .machine import _versions
from .scenes import make_scene
from .timing import _clean

__all__ = ["STARTUP_KEYS", "startup_scene", "run_startup"]

#: keys of the start-up record
STARTUP_KEYS = (
    "case", "label", "status", "jit", "cold_s", "warm_s", "cold_phases", "warm_phases",
    "cache_bytes", "N", "lubdyn_version", "numba_version",
)

# ---------------------------------------------------------------------------- start-up


_STARTUP_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from lubdyn.scene import build_simulation, load_scene
t1 = time.perf_counter()
sim = build_simulation(load_scene(json.loads(sys.argv[1])))
sim.setup()
t2 = time.perf_counter()
sim.run(steps=1)
t3 = time.perf_counter()
print("LUBDYN_STARTUP " + json.dumps({"wall_done": time.time(), "import_s": t1 - t0,
      "build_s": t2 - t1, "first_step_s": t3 - t2, "N": sim.state.n}), flush=True)
"""


def startup_scene(quick: bool = False) -> dict:
    """A tiny scene with the paper's physics (walls, rotation, all three laws)."""
    return make_scene(lengths=(10.0, 10.0, 10.0), n=12 if quick else 40, sample_every=1,
                      observables=[{"type": "diagnostics"}])


def run_startup(quick: bool = False, timeout: float | None = None) -> dict:
    """Cold (empty numba cache) and warm start of a fresh interpreter to the first
    step of :func:`startup_scene`."""
    rec = {k: None for k in STARTUP_KEYS}
    rec.update(case="startup", label="tiny scene", **_versions())
    rec["jit"] = not quick
    scene = json.dumps(startup_scene(quick))
    cache = Path(tempfile.mkdtemp(prefix="lubdyn-bench-cache-"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    if quick:
        env["NUMBA_DISABLE_JIT"] = "1"
    status = "ok"
    try:
        for which in ("cold", "warm"):
            start = time.time()
            out = subprocess.run([sys.executable, "-c", _STARTUP_CHILD, scene], env=env,
                                 capture_output=True, text=True, timeout=timeout)
            line = next((ln for ln in out.stdout.splitlines()
                         if ln.startswith("LUBDYN_STARTUP ")), None)
            if line is None:
                tail = " | ".join(out.stderr.strip().splitlines()[-3:])
                raise RuntimeError(f"{which} start failed (exit {out.returncode}): {tail}")
            d = json.loads(line.split(" ", 1)[1])
            rec[f"{which}_s"] = d.pop("wall_done") - start
            rec["N"] = d.pop("N")
            rec[f"{which}_phases"] = d
            if which == "cold":
                rec["cache_bytes"] = sum(f.stat().st_size for f in cache.rglob("*")
                                         if f.is_file())
    except Exception as exc:
        status = f"error: {exc}"
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    rec["status"] = status
    return _clean(rec)

"""Performance benchmarks: ``lubdyn bench`` / ``python -m lubdyn.bench``.

Cases (``--cases``, default all):

``paper``
    The paper's shear test (box 32 a between walls, phi 0.40, N = 3129, rc 3 a,
    rotation, repulsion, wall lubrication, observables every 100 steps): the
    semi-implicit integrator at dt 1e-4 with the monitored and the published
    sweep control, Velocity-Verlet and forward Euler at ``--explicit-dt``.
``scaling``
    N from 1,000 to 100,000 at phi 0.40; the box grows in x and y
    (``Lx = Ly = sqrt(N v / (phi Lz))``, Lz = 32 a, walls kept); semi-implicit and
    Velocity-Verlet at each thread count of ``--threads``.
``effects``
    One system (box 16 a, phi 0.40) with parts of the physics left out: full;
    no rotation; no walls (periodic z, boundary none, at rest); Lees-Edwards
    (periodic z, same shear, no walls); no repulsion; lubrication only.
``startup``
    Wall time from starting a fresh interpreter to the first step of a tiny
    scene, with an empty numba cache (a new ``NUMBA_CACHE_DIR``: everything is
    compiled) and again with that cache filled.
``sweep_control``
    Monitored against published sweep control on the paper scene (ms/step and
    sweeps per step; taken over from ``paper`` when both run).

Every timing record runs ``warmup`` steps (the first one alone gives the
first-call time: compilation or cache loading), then ``steps`` timed steps in
``repeats`` consecutive segments; ``ms_per_step`` is the median over the
segments, with their min and max. Each record runs in a fresh subprocess
(``--no-isolate``: in this process), so that memory and first-call figures do not
depend on the records before it. Memory: ``rss_delta_bytes`` is the growth of
the resident set from just before the simulation was built to the end of the
timed steps (it includes loading the compiled kernels); ``traced_peak_bytes`` is
the tracemalloc peak while building a second copy of the simulation and running
a few steps (NumPy arrays made from Python; arrays allocated inside numba kernels
are not traced).

``--quick`` runs tiny versions of every case in this process (the start-up case
with ``NUMBA_DISABLE_JIT=1`` in its subprocesses) in seconds; it only checks the
machinery, its times mean nothing.

The output is one JSON file: ``{"format", "created", "command", "quick",
"machine", "records": [...]}``; :func:`report_markdown` turns it into tables and
:func:`plot_scaling` into ``docs/performance_scaling.png``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FORMAT = 1
CASES = ("paper", "scaling", "effects", "startup", "sweep_control")

#: keys of every timing record (paper, scaling, effects, sweep_control)
RECORD_KEYS = (
    "case", "label", "status", "N", "phi", "box", "boundary", "rotation", "laws",
    "integrator", "control", "dt", "threads", "warmup", "steps", "repeats",
    "ms_per_step", "ms_per_step_min", "ms_per_step_max", "ms_per_step_segments",
    "us_per_particle_step", "s_per_unit_strain", "mean_n_sweep", "sweeps_per_step",
    "neighbour_builds", "active_pairs", "candidate_pairs", "build_s", "first_step_s",
    "rss_delta_bytes", "peak_rss_bytes", "traced_peak_bytes", "bytes_per_particle",
    "traced_bytes_per_particle", "isolated", "threading_layer", "lubdyn_version",
    "numba_version",
)
#: keys of the start-up record
STARTUP_KEYS = (
    "case", "label", "status", "jit", "cold_s", "warm_s", "cold_phases", "warm_phases",
    "cache_bytes", "N", "lubdyn_version", "numba_version",
)
MACHINE_KEYS = ("cpu_model", "cores_logical", "cores_physical", "cores_usable", "python",
                "platform", "lubdyn_version", "numba_version", "numpy_version",
                "numba_num_threads", "threading_layer", "loadavg_start", "loadavg_end",
                "memory_bytes", "env")

#: the paper's shear test (examples/shear_phi040.toml)
PAPER = {
    "size": 32.0, "phi": 0.40, "shear_rate": 0.052875, "viscosity": 8.46, "cutoff": 3.0,
    "regularisation": 1e-3, "f0": 8.4318e-3, "tau": 1000.0, "wall_gap_cutoff": 1.0,
    "dt": 1e-4, "tolerance": 1e-3, "max_sweeps": 1024, "skin": None, "min_gap": 0.01,
    "sample_every": 100,
}
SPHERE = 4.0 / 3.0 * math.pi
ALL_LAWS = ("lubrication", "repulsion", "wall_lubrication")
_RECORD_TAG = "LUBDYN_BENCH_RECORD "


# ---------------------------------------------------------------------------- scenes


def lateral_box(n: int, phi: float = 0.40, lz: float = 32.0) -> list[float]:
    """Box lengths for ``n`` unit spheres at ``phi`` with height ``lz``: x = y grown."""
    lx = math.sqrt(n * SPHERE / (phi * lz))
    return [lx, lx, float(lz)]


def n_for(lengths, phi: float) -> int:
    """Unit spheres filling ``phi`` of the box (the scene layer's rounding)."""
    return int(round(phi * float(np.prod(lengths)) / SPHERE))


def make_scene(lengths=(32.0, 32.0, 32.0), n: int | None = None, phi: float = 0.40,
               integrator: str = "semi_implicit", dt: float | None = None,
               control: str = "monitored", boundary: str = "walls", rotation: bool = True,
               laws=ALL_LAWS, sample_every: int = 100, positions: str | None = None,
               observables=None, seed: int = 0) -> dict:
    """A scene dict of the paper's physics with the given parts.

    ``n`` (default: from ``phi``) unit spheres; ``positions``: a packing file. The
    shear rate is the paper's for walls and Lees-Edwards, zero for ``"none"``.
    """
    p = PAPER
    lengths = [float(x) for x in lengths]
    n = n_for(lengths, phi) if n is None else int(n)
    rate = 0.0 if boundary == "none" else p["shear_rate"]
    inter = []
    if "lubrication" in laws:
        inter.append({"type": "lubrication", "cutoff": p["cutoff"],
                      "regularisation": p["regularisation"]})
    if "repulsion" in laws:
        inter.append({"type": "repulsion", "f0": p["f0"], "tau": p["tau"],
                      "cutoff": p["cutoff"]})
    if "wall_lubrication" in laws and boundary == "walls":
        inter.append({"type": "wall_lubrication", "gap_cutoff": p["wall_gap_cutoff"]})
    if integrator == "semi_implicit":
        integ = {"type": integrator, "dt": dt or p["dt"], "tolerance": p["tolerance"],
                 "max_sweeps": p["max_sweeps"], "control": control}
        if not rate:
            # no imposed flow: give the sweep control the velocity scale (and so the
            # absolute error floor) of the sheared scenes
            integ["velocity_scale"] = p["shear_rate"] * lengths[2] / 2
    else:
        integ = {"type": integrator, "dt": dt or p["dt"]}
    particles = {"radius": 1.0, "min_gap": p["min_gap"], "seed": seed, "rotation": rotation,
                 "initial_velocity": "linear" if rate else "rest"}
    if positions is not None:
        particles["positions"] = str(positions)
    else:
        particles["n"] = n
    d = {
        "title": "bench",
        "box": {"lengths": lengths, "boundary": boundary},
        "flow": {"shear_rate": rate},
        "fluid": {"viscosity": p["viscosity"]},
        "particles": particles,
        "interactions": inter,
        "integrator": integ,
        # skin None: the adaptive default (rebuilds included in the timings)
        "neighbours": ({"type": "cell_list"} if p["skin"] is None else
                       {"type": "cell_list", "skin": p["skin"]}),
        "run": {"steps": 1},
        "output": {"sample_every": sample_every},
    }
    if observables is not None:
        d["observables"] = observables
    return d


def packing_file(cache_dir: Path, lengths, n: int, boundary: str, seed: int = 0) -> Path:
    """A cached packing (.npy) of ``n`` unit spheres, identical to the scene's own."""
    from .box import Box
    from .packing import generate_packing, spatial_order

    cache_dir = Path(cache_dir)
    cache_dir.mkdir(parents=True, exist_ok=True)
    tag = "x".join(f"{x:.6g}" for x in lengths)
    path = cache_dir / f"packing_{tag}_n{n}_{boundary}_s{seed}_ordered.npy"
    if not path.exists():
        box = Box(lengths=lengths, periodic_z=boundary != "walls")
        pos = generate_packing(box, radii=np.ones(n), min_gap=PAPER["min_gap"], seed=seed)
        pos = pos[spatial_order(pos, lengths, 2.0)]  # as the scenes number them
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
        np.save(tmp, pos)
        os.replace(tmp, path)
    return path


# ---------------------------------------------------------------------------- machine


def _threading_layer() -> str:
    import numba

    try:
        return numba.threading_layer()
    except ValueError:  # no parallel region run yet in this process
        return f"not started (configured: {numba.config.THREADING_LAYER})"


def _versions() -> dict:
    import numba

    from . import __version__

    return {"lubdyn_version": __version__, "numba_version": numba.__version__}


def machine_info() -> dict:
    """CPU, cores, Python, library versions, numba threading, load and memory."""
    import numba
    import psutil

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    layer = _threading_layer()
    env = {k: os.environ.get(k) for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT",
                                          "OMP_NUM_THREADS", "NUMBA_NUM_THREADS",
                                          "NUMBA_THREADING_LAYER", "NUMBA_CACHE_DIR",
                                          "NUMBA_DISABLE_JIT")}
    return {
        "cpu_model": cpu,
        "cores_logical": os.cpu_count(),
        "cores_physical": psutil.cpu_count(logical=False),
        "cores_usable": usable,
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "platform": platform.platform(),
        **_versions(),
        "numpy_version": np.__version__,
        "numba_num_threads": int(numba.config.NUMBA_NUM_THREADS),
        "threading_layer": layer,
        "loadavg_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "loadavg_end": None,
        "memory_bytes": int(psutil.virtual_memory().total),
        "env": env,
    }


# ---------------------------------------------------------------------------- one record


class _Tally:
    """Callback summing the retained sweep count of every step."""

    every = 1
    reads_gaps = False

    def __init__(self):
        self.steps = 0
        self.n_sweep = 0

    def __call__(self, sim) -> None:
        self.steps += 1
        info = sim.last_info
        self.n_sweep += getattr(info, "n_sweep", 0) if info is not None else 0


def _clean(x):
    """JSON-safe: NaN/inf -> None, numpy scalars -> Python."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _empty_record(spec: dict) -> dict:
    rec = {k: None for k in RECORD_KEYS}
    rec.update({k: spec.get(k) for k in ("case", "label", "phi", "boundary", "rotation",
                                         "integrator", "control", "dt", "threads",
                                         "warmup", "steps", "repeats")})
    rec["box"] = spec["scene"]["box"]["lengths"]
    rec["laws"] = [t["type"] for t in spec["scene"]["interactions"]]
    rec.update(_versions())
    rec["isolated"] = bool(spec.get("isolated", False))
    return rec


def run_timing(spec: dict) -> dict:
    """Time one configuration (see the module docstring); returns the record."""
    import resource

    import psutil

    from .errors import InstabilityError
    from .scene import build_simulation, load_scene

    rec = _empty_record(spec)
    proc = psutil.Process()
    gc.collect()
    rss0 = proc.memory_info().rss
    status = "ok"
    sim = None
    try:
        t0 = time.perf_counter()
        scene = load_scene(spec["scene"])
        sim = build_simulation(scene, threads=spec.get("threads", 1))
        sim.setup()
        rec["build_s"] = time.perf_counter() - t0
        n = sim.state.n
        rec["N"] = n
        tally = _Tally()
        t0 = time.perf_counter()
        sim.run(steps=1, callbacks=[tally])
        rec["first_step_s"] = time.perf_counter() - t0
        if spec["warmup"] > 1:
            sim.run(steps=spec["warmup"] - 1, callbacks=[tally])
        repeats = max(1, int(spec["repeats"]))
        seg = max(1, int(spec["steps"]) // repeats)
        rss_peak = proc.memory_info().rss
        builds0 = sim.model.neighbours.n_builds
        sweeps0 = sim.sweeps_spent
        tally = _Tally()
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            sim.run(steps=seg, callbacks=[tally])
            times.append(1e3 * (time.perf_counter() - t0) / seg)
            rss_peak = max(rss_peak, proc.memory_info().rss)
        steps_done = seg * repeats
        ms = float(np.median(times))
        rec.update(steps=steps_done, repeats=repeats, ms_per_step=ms,
                   ms_per_step_min=float(min(times)), ms_per_step_max=float(max(times)),
                   ms_per_step_segments=times, us_per_particle_step=1e3 * ms / n)
        rate = abs(sim.shear_rate)
        rec["s_per_unit_strain"] = (1e-3 * ms / (rate * sim.integrator.dt)) if rate else None
        if getattr(sim.integrator, "implicit", False):
            rec["mean_n_sweep"] = tally.n_sweep / max(tally.steps, 1)
            rec["sweeps_per_step"] = (sim.sweeps_spent - sweeps0) / steps_done
        rec["neighbour_builds"] = sim.model.neighbours.n_builds - builds0
        rec["active_pairs"] = int(sim.model.geometry.n)
        rec["candidate_pairs"] = int(sim.model.neighbours.n_pairs)
        rec["rss_delta_bytes"] = int(rss_peak - rss0)
        rec["bytes_per_particle"] = (rss_peak - rss0) / n
        # traced memory of a second copy of the simulation
        if spec.get("trace_steps", 0) > 0:
            import tracemalloc

            state = sim.state.copy()
            gc.collect()
            tracemalloc.start()
            try:
                sim2 = build_simulation(scene, state=state, threads=spec.get("threads", 1))
                sim2.run(steps=int(spec["trace_steps"]))
                _, peak = tracemalloc.get_traced_memory()
            finally:
                tracemalloc.stop()
            del sim2
            rec["traced_peak_bytes"] = int(peak)
            rec["traced_bytes_per_particle"] = peak / n
    except InstabilityError as exc:
        status = f"unstable: {exc}"
    except Exception as exc:  # a record must not stop the whole benchmark
        status = f"error: {type(exc).__name__}: {exc}"
    rec["status"] = status
    rec["threading_layer"] = _threading_layer()
    rec["peak_rss_bytes"] = int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024
    del sim
    gc.collect()
    return _clean(rec)


def _run_isolated(spec: dict, timeout: float | None) -> dict:
    spec = {**spec, "isolated": True}
    cmd = [sys.executable, "-m", "lubdyn.bench", "--worker", json.dumps(spec)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        rec = _empty_record(spec)
        rec["status"] = f"error: timed out after {timeout} s"
        return _clean(rec)
    for line in reversed(out.stdout.splitlines()):
        if line.startswith(_RECORD_TAG):
            return json.loads(line[len(_RECORD_TAG):])
    rec = _empty_record(spec)
    tail = (out.stderr or out.stdout).strip().splitlines()[-3:]
    rec["status"] = f"error: worker exit {out.returncode}: {' | '.join(tail)}"
    return _clean(rec)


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


# ---------------------------------------------------------------------------- plans


def _spec(case, label, scene, integrator, control, dt, threads, warmup, steps, repeats,
          phi, boundary, rotation, trace_steps):
    return {"case": case, "label": label, "scene": scene, "integrator": integrator,
            "control": control if integrator == "semi_implicit" else None, "dt": dt,
            "threads": threads, "warmup": warmup, "steps": steps, "repeats": repeats,
            "phi": phi, "boundary": boundary, "rotation": rotation,
            "trace_steps": trace_steps}


def plan(cases, args) -> list[dict]:
    """The timing specs of the cases (start-up excluded)."""
    quick = args.quick
    cache = Path(args.cache_dir)
    rep = args.repeats
    trace = 2 if quick else 5
    phi = PAPER["phi"]
    si_dt, ex_dt = PAPER["dt"], args.explicit_dt
    specs = []

    # paper scene
    size = 10.0 if quick else PAPER["size"]
    box = [size] * 3
    n_paper = n_for(box, phi)
    paper_steps = args.steps or (6 if quick else 2000)
    paper_warm = 3 if quick else args.warmup
    paper_runs = [("semi_implicit", "monitored", si_dt), ("semi_implicit", "published", si_dt),
                  ("velocity_verlet", None, ex_dt), ("euler", None, ex_dt)]

    def paper_specs(case, runs, threads_list):
        pos = packing_file(cache, box, n_paper, "walls")
        out = []
        for threads in threads_list:
            for integ, control, dt in runs:
                sc = make_scene(box, n_paper, phi, integ, dt, control or "monitored",
                                positions=str(pos))
                label = f"{integ}" + (f"/{control}" if control else "") + f"/t{threads}"
                out.append(_spec(case, label, sc, integ, control, dt, threads, paper_warm,
                                 paper_steps, rep, phi, "walls", True, trace))
        return out

    if "paper" in cases:
        specs += paper_specs("paper", paper_runs, [1])
        if any(t > 1 for t in args.threads):
            specs += paper_specs("paper", paper_runs[:1], [t for t in args.threads if t > 1])
    if "sweep_control" in cases:
        specs += paper_specs("sweep_control", paper_runs[:2], [1])

    # scaling
    if "scaling" in cases:
        sizes = args.sizes or ([150, 400] if quick else [1000, 3000, 10000, 30000, 100000])
        lz = 12.0 if quick else PAPER["size"]
        for n in sizes:
            box_n = lateral_box(n, phi, lz)
            pos = packing_file(cache, box_n, n, "walls")
            if quick:
                steps = 4
            else:
                steps = 2000 if n <= 3000 else 1000 if n <= 10000 else 400 if n <= 30000 else 200
            warm = 3 if quick else min(args.warmup, max(20, steps // 10))
            for threads in args.threads:
                for integ, dt in (("semi_implicit", si_dt), ("velocity_verlet", ex_dt)):
                    sc = make_scene(box_n, n, phi, integ, dt, positions=str(pos))
                    specs.append(_spec("scaling", f"{integ}/t{threads}/N{n}", sc, integ,
                                       "monitored", dt, threads, warm, steps, rep, phi,
                                       "walls", True, trace))

    # effects
    if "effects" in cases:
        esize = 10.0 if quick else 16.0
        ebox = [esize] * 3
        ne = n_for(ebox, phi)
        esteps = args.steps or (4 if quick else 2000)
        ewarm = 3 if quick else args.warmup
        variants = [
            ("full", "walls", True, ALL_LAWS),
            ("no_rotation", "walls", False, ALL_LAWS),
            ("no_walls", "none", True, ("lubrication", "repulsion")),
            ("lees_edwards", "lees_edwards", True, ("lubrication", "repulsion")),
            ("no_repulsion", "walls", True, ("lubrication", "wall_lubrication")),
            ("lubrication_only", "lees_edwards", True, ("lubrication",)),
        ]
        for label, boundary, rot, laws in variants:
            pos = packing_file(cache, ebox, ne, boundary)
            sc = make_scene(ebox, ne, phi, "semi_implicit", si_dt, boundary=boundary,
                            rotation=rot, laws=laws, positions=str(pos))
            specs.append(_spec("effects", label, sc, "semi_implicit", "monitored", si_dt, 1,
                               ewarm, esteps, rep, phi, boundary, rot, trace))
    return specs


def _spec_key(spec: dict) -> str:
    core = {k: v for k, v in spec.items() if k not in ("case", "label")}
    return json.dumps(core, sort_keys=True)


def default_out() -> Path:
    """Where the JSON goes without ``--out``: a new file in the temporary folder."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path(tempfile.gettempdir()) / "lubdyn-bench" / f"bench_{stamp}_{os.getpid()}.json"


def run_benchmark(args, log=None) -> dict:
    """Run the selected cases; returns the output dict (also written to ``args.out``)."""
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    cases = [c for c in CASES if c in (args.cases or CASES)]
    isolate = args.isolate if args.isolate is not None else not args.quick
    machine = machine_info()
    data = {"format": FORMAT, "created": _dt.datetime.now().astimezone().isoformat(),
            "command": " ".join(sys.argv), "quick": bool(args.quick), "machine": machine,
            "records": []}
    t_start = time.perf_counter()
    log(f"lubdyn bench: cases {', '.join(cases)}; preparing packings ...")
    specs = plan(cases, args)
    done: dict[str, dict] = {}
    for k, spec in enumerate(specs):
        key = _spec_key(spec)
        if key in done:  # the same configuration in two cases: time it once
            rec = {**done[key], "case": spec["case"], "label": spec["label"]}
            log(f"  [{k + 1}/{len(specs)}] {spec['case']:>13} {spec['label']:<36} "
                "(same configuration as above, not timed again)")
        else:
            t0 = time.perf_counter()
            rec = _run_isolated(spec, args.timeout) if isolate else run_timing(spec)
            done[key] = rec
            ms = rec.get("ms_per_step")
            ms_txt = f"{ms:.3g} ms/step" if ms is not None else "-"
            log(f"  [{k + 1}/{len(specs)}] {spec['case']:>13} {spec['label']:<36} N={rec['N']}"
                f"  {ms_txt}  {rec['status'][:60]}  ({time.perf_counter() - t0:.0f} s)")
        data["records"].append(rec)
    if "startup" in cases:
        log("  start-up: cold and warm interpreter ...")
        rec = run_startup(args.quick, args.timeout)
        log(f"  start-up: cold {rec['cold_s']} s, warm {rec['warm_s']} s  {rec['status']}")
        data["records"].append(rec)
    machine["loadavg_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    layers = {r.get("threading_layer") for r in data["records"]
              if (r.get("threads") or 1) > 1 and r.get("threading_layer")}
    if layers:
        machine["threading_layer"] = ", ".join(sorted(layers))
    data["total_s"] = time.perf_counter() - t_start
    out = Path(args.out) if args.out else default_out()
    from .errors import OutputError
    from .io import atomic_write_text

    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, json.dumps(_clean(data), indent=1))
    except OSError as exc:
        raise OutputError.from_os_error(exc, out, "benchmark results") from None
    data["out"] = str(out)
    log(f"lubdyn bench: {len(data['records'])} records in {data['total_s']:.0f} s -> {out}")
    return data


# ---------------------------------------------------------------------------- report


def _fmt(x, spec="{:.3g}"):
    if x is None:
        return "–"
    if isinstance(x, float) and not math.isfinite(x):
        return "–"
    return spec.format(x)


def _ms(r) -> str:
    if r.get("ms_per_step") is None:
        return "–"
    return (f"{r['ms_per_step']:.3g} ({_fmt(r.get('ms_per_step_min'))}–"
            f"{_fmt(r.get('ms_per_step_max'))})")


def _mib(b) -> str:
    return "–" if b is None else f"{b / 2**20:.1f}"


def _box(r) -> str:
    return "×".join(f"{x:.4g}" for x in r["box"])


def _table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def report_markdown(data: dict) -> str:
    """Markdown tables of a benchmark JSON (paper, scaling, effects, start-up,
    sweep control), plus the machine."""
    recs = data.get("records", [])
    m = data.get("machine", {})
    out = ["### Machine", "",
           f"{m.get('cpu_model')}, {m.get('cores_physical')} physical / "
           f"{m.get('cores_logical')} logical cores ({m.get('cores_usable')} usable), "
           f"{m.get('python')}, numba {m.get('numba_version')} "
           f"(threading layer {m.get('threading_layer')}), lubdyn {m.get('lubdyn_version')}; "
           f"load average at start {m.get('loadavg_start')}, at end {m.get('loadavg_end')}."
           + (" **Quick run: the times mean nothing.**" if data.get("quick") else ""), ""]

    def by(case):
        return [r for r in recs if r.get("case") == case]

    paper = by("paper")
    if paper:
        rows = [[r["label"], r["N"], _fmt(r["dt"]), r["threads"], _ms(r),
                 _fmt(r["us_per_particle_step"]), _fmt(r["s_per_unit_strain"], "{:.4g}"),
                 _fmt(r["mean_n_sweep"]), _fmt(r["sweeps_per_step"]), r["neighbour_builds"],
                 _fmt(r["first_step_s"], "{:.2f}"), _mib(r["rss_delta_bytes"]),
                 _fmt(r["traced_bytes_per_particle"], "{:.0f}"), r["status"]] for r in paper]
        out += [f"### Paper scene (box {_box(paper[0])}, walls, phi {paper[0]['phi']}, rc 3, "
                f"observables every {PAPER['sample_every']} steps)", "", _table(
            ["run", "N", "dt", "threads", "ms/step median (min–max)", "µs/particle-step",
             "s per unit strain", "mean n_sweep", "sweeps/step", "rebuilds",
             "first step [s]", "RSS Δ [MiB]", "traced B/particle", "status"], rows), ""]
    scal = by("scaling")
    if scal:
        rows = [[r["integrator"], r["threads"], r["N"], _box(r),
                 r["steps"], _ms(r), _fmt(r["us_per_particle_step"]),
                 _fmt(r["sweeps_per_step"]), _mib(r["rss_delta_bytes"]),
                 _fmt(r["bytes_per_particle"], "{:.0f}"), r["status"]]
                for r in sorted(scal, key=lambda r: (r["integrator"], r["threads"], r["N"] or 0))]
        out += [f"### Scaling (phi {scal[0]['phi']}, walls, Lz = {scal[0]['box'][2]:g}, "
                "box grown in x and y)", "", _table(
            ["integrator", "threads", "N", "box", "timed steps", "ms/step median (min–max)",
             "µs/particle-step", "sweeps/step", "RSS Δ [MiB]", "RSS B/particle", "status"],
            rows), ""]
        speed = []
        for r in scal:
            if r["threads"] > 1 and r.get("ms_per_step"):
                base = next((s for s in scal if s["integrator"] == r["integrator"]
                             and s["N"] == r["N"] and s["threads"] == 1
                             and s.get("ms_per_step")), None)
                if base:
                    speed.append([r["integrator"], r["N"], r["threads"],
                                  f"{base['ms_per_step'] / r['ms_per_step']:.2f}"])
        if speed:
            out += ["Parallel speed-up (ms/step at 1 thread over ms/step at n threads):", "",
                    _table(["integrator", "N", "threads", "speed-up"], speed), ""]
    eff = by("effects")
    if eff:
        full = next((r for r in eff if r["label"] == "full" and r.get("ms_per_step")), None)
        rows = []
        for r in eff:
            rel = (f"{r['ms_per_step'] / full['ms_per_step']:.2f}"
                   if full and r.get("ms_per_step") else "–")
            rows.append([r["label"], r["boundary"], "yes" if r["rotation"] else "no",
                         ", ".join(r["laws"]), r["N"], _ms(r), rel,
                         _fmt(r["sweeps_per_step"]), r["status"]])
        out += [f"### What a scene does not name costs nothing (box {_box(eff[0])}, "
                f"phi {eff[0]['phi']}, semi-implicit)", "", _table(
                    ["variant", "boundary", "rotation", "laws", "N",
                     "ms/step median (min–max)", "relative to full", "sweeps/step", "status"],
                    rows), ""]
    st = by("startup")
    if st:
        rows = []
        for r in st:
            for which in ("cold", "warm"):
                ph = r.get(f"{which}_phases") or {}
                rows.append([which + ("" if r.get("jit", True) else " (JIT disabled)"),
                             _fmt(r.get(f"{which}_s"), "{:.2f}"),
                             _fmt(ph.get("import_s"), "{:.2f}"), _fmt(ph.get("build_s"),
                                                                      "{:.2f}"),
                             _fmt(ph.get("first_step_s"), "{:.2f}"), r["status"]])
            cb = r.get("cache_bytes")
        out += ["### Start-up (fresh interpreter to the first step of a tiny scene)", "",
                _table(["numba cache", "wall time to first step [s]", "import [s]",
                        "build [s]", "first step [s]", "status"], rows), "",
                f"Compiled cache size: {_mib(cb)} MiB.", ""]
    sc = by("sweep_control")
    if sc:
        rows = [[r["control"], r["threads"], _ms(r), _fmt(r["mean_n_sweep"]),
                 _fmt(r["sweeps_per_step"]), r["status"]] for r in sc]
        out += ["### Sweep control on the paper scene", "", _table(
            ["control", "threads", "ms/step median (min–max)", "mean n_sweep (retained)",
             "sweeps spent/step", "status"], rows), ""]
    return "\n".join(out)


def plot_scaling(data: dict, path) -> Path:
    """``us per particle-step`` against N, one line per integrator x threads."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    recs = [r for r in data.get("records", []) if r.get("case") == "scaling"
            and r.get("us_per_particle_step") is not None]
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    groups = sorted({(r["integrator"], r["threads"]) for r in recs})
    for integ, threads in groups:
        rs = sorted((r for r in recs if r["integrator"] == integ and r["threads"] == threads),
                    key=lambda r: r["N"])
        n = np.array([r["N"] for r in rs], float)
        y = np.array([r["us_per_particle_step"] for r in rs])
        lo = np.array([1e3 * r["ms_per_step_min"] / r["N"] for r in rs])
        hi = np.array([1e3 * r["ms_per_step_max"] / r["N"] for r in rs])
        ax.errorbar(n, y, yerr=[y - lo, hi - y], marker="o", ms=4, capsize=2,
                    ls="-" if threads == 1 else "--",
                    label=f"{integ.replace('_', '-')}, {threads} thread{'s' * (threads > 1)}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N (particles)")
    ax.set_ylabel("µs per particle-step")
    m = data.get("machine", {})
    ax.set_title(f"lubdyn {m.get('lubdyn_version', '')}: phi 0.40, walls, Lz = 32"
                 + (" (quick run)" if data.get("quick") else ""), fontsize=9)
    if groups:
        ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------- CLI


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="tiny versions of every case, in seconds (checks the machinery only)")
    p.add_argument("--out", "-o", default=None, metavar="FILE",
                   help="JSON output file (default: a new file in the temporary folder, "
                        "named at the end; never the working folder)")
    p.add_argument("--cases", nargs="+", choices=CASES, metavar="CASE",
                   help=f"cases to run (default: all of {', '.join(CASES)})")
    p.add_argument("--threads", nargs="+", type=int, default=[1, 2], metavar="T",
                   help="thread counts of the scaling case (and extra paper runs; default 1 2)")
    p.add_argument("--sizes", nargs="+", type=int, metavar="N",
                   help="particle numbers of the scaling case (default 1000 3000 10000 "
                        "30000 100000)")
    p.add_argument("--steps", type=int, metavar="S",
                   help="timed steps of the paper, sweep-control and effects cases "
                        "(default 2000)")
    p.add_argument("--warmup", type=int, default=200, metavar="W",
                   help="untimed steps before timing (default 200; scaling: fewer at large N)")
    p.add_argument("--repeats", type=int, default=4, metavar="R",
                   help="timed segments per record (>= 3; default 4)")
    p.add_argument("--explicit-dt", type=float, default=1e-5, metavar="DT",
                   help="time step of Velocity-Verlet and Euler (default 1e-5)")
    p.add_argument("--cache-dir", default=str(Path(tempfile.gettempdir()) /
                                              "lubdyn-bench-packings"),
                   metavar="DIR", help="where packings are cached (default: a temp dir)")
    iso = p.add_mutually_exclusive_group()
    iso.add_argument("--isolate", dest="isolate", action="store_true", default=None,
                     help="run each record in a fresh subprocess (default unless --quick)")
    iso.add_argument("--no-isolate", dest="isolate", action="store_false",
                     help="run every record in this process")
    p.add_argument("--wait-policy", choices=["passive", "active"], default=None,
                   help="OMP_WAIT_POLICY of the runs (default: lubdyn's, passive unless "
                        "the environment sets it)")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="time limit of each subprocess [s]")
    p.add_argument("--report", metavar="MD", help="also write the Markdown tables here")
    p.add_argument("--plot", metavar="PNG", help="also write the scaling plot here")


def handle(args) -> int:
    from .errors import LubdynError

    if args.repeats < 1:
        raise LubdynError(f"--repeats must be >= 1, got {args.repeats}.")
    if getattr(args, "wait_policy", None):
        # inherited by the record subprocesses (in this process: only if numba's
        # OpenMP threads have not started yet)
        os.environ["OMP_WAIT_POLICY"] = args.wait_policy.upper()
    data = run_benchmark(args)
    if args.report:
        Path(args.report).write_text(report_markdown(data) + "\n")
    if args.plot:
        plot_scaling(data, args.plot)
    bad = [r for r in data["records"] if r.get("status") != "ok"]
    for r in bad:
        print(f"lubdyn bench: {r['case']} {r['label']}: {r['status']}", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--worker"]:
        rec = run_timing(json.loads(argv[1]))
        print(_RECORD_TAG + json.dumps(rec), flush=True)
        return 0
    p = argparse.ArgumentParser(prog="python -m lubdyn.bench",
                                description="Time lubdyn on the benchmark cases.")
    add_arguments(p)
    return handle(p.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

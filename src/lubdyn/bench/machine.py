"""What a benchmark ran on: CPU, cores, versions, numba threading, load, memory.

Examples
--------
>>> from lubdyn.bench.machine import MACHINE_KEYS, machine_info   # doctest: +SKIP
>>> set(MACHINE_KEYS) <= set(machine_info())                   # doctest: +SKIP
True
"""

from __future__ import annotations

import os
import platform

import numpy as np

__all__ = ["MACHINE_KEYS", "machine_info"]

MACHINE_KEYS = ("cpu_model", "cores_logical", "cores_physical", "cores_usable", "python",
                "platform", "lubdyn_version", "numba_version", "numpy_version",
                "numba_num_threads", "threading_layer", "loadavg_start", "loadavg_end",
                "memory_bytes", "env")


# ---------------------------------------------------------------------------- machine


def _threading_layer() -> str:
    import numba

    try:
        return numba.threading_layer()
    except ValueError:  # no parallel region run yet in this process
        return f"not started (configured: {numba.config.THREADING_LAYER})"


def _versions() -> dict:
    import numba

    from .. import __version__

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

"""Memory and time a scene will need, estimated before anything is built.

The model is deliberately simple, calibrated on the benchmarks of
docs/performance.md (one 2-core Xeon, semi-implicit integrator, phi 0.4, lubrication
cutoff 3 a; about 0.4 µs and 2.5 kB per particle and step at 7 pairs per particle):

* pairs per particle ``p = n_density * 4/3 pi (r_list^3 - (2 a)^3) / 2`` with the
  neighbour-list distance ``r_list = (interaction reach + skin) a``;
* memory ``= BASE + N (B_PARTICLE + B_PAIR p) + samples``, where the sample buffer
  keeps every sample in memory (``steps / sample_every`` rows of about
  ``SAMPLE_COLUMNS`` floats, up to three copies while it grows and is saved);
* time per step ``= N (T_PARTICLE + T_PAIR p)``, divided by the threads' speed-up.

Estimates are within a factor of about two on the machines tried; they are there
to catch the scene that would run for months or cannot fit in memory, not to plan
a cluster allocation to the minute.
"""

from __future__ import annotations

import math
import sys

import attrs

from ..errors import TooLargeError

__all__ = ["Estimate", "check_resources", "estimate"]

BASE_BYTES = 150e6        #: interpreter, numba, NumPy, pandas, matplotlib
B_PARTICLE = 800.0        #: bytes per particle (state, forces, work arrays)
B_PAIR = 240.0            #: bytes per neighbour pair (lists, geometry, pair algebra)
SAMPLE_COLUMNS = 32       #: floats per sample row (rough)
SAMPLE_COPIES = 3         #: buffer doubling + the copy saved in a checkpoint
T_PARTICLE = 0.10e-6      #: seconds per particle-step
T_PAIR = 0.043e-6         #: seconds per pair-step (per particle-pair share)
DEFAULT_SKIN = 0.5        #: neighbour skin in radii when the scene gives none
#: print the estimate before starting from these sizes on
LARGE_N = 20_000
LARGE_BYTES = 2 * 1024**3
LONG_SECONDS = 3600.0


@attrs.frozen
class Estimate:
    n: int
    pairs_per_particle: float
    memory_bytes: float
    sample_bytes: float
    seconds_per_step: float
    steps: int
    steps_per_strain: float | None

    @property
    def seconds_total(self) -> float:
        return self.seconds_per_step * self.steps

    @property
    def seconds_per_strain(self) -> float | None:
        return None if self.steps_per_strain is None else \
            self.seconds_per_step * self.steps_per_strain

    def describe(self) -> str:
        parts = [f"N = {self.n}, about {self.pairs_per_particle:.3g} pairs per particle: "
                 f"memory ~{_bytes(self.memory_bytes)}"]
        if self.sample_bytes > 0.1 * self.memory_bytes:
            parts[-1] += f" (of which {_bytes(self.sample_bytes)} for the samples kept in " \
                         "memory; raise [output] sample_every to need less)"
        t = f"~{self.seconds_per_step * 1e3:.3g} ms per step"
        if self.seconds_per_strain is not None:
            t += f", ~{_seconds(self.seconds_per_strain)} per unit strain"
        t += f", ~{_seconds(self.seconds_total)} for the {self.steps:.4g} steps of the run"
        parts.append(t)
        return "; ".join(parts) + " (rough estimates, within a factor of about 2)"


def _bytes(b: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b / 1e3:.3g} kB"


def _seconds(s: float) -> str:
    for unit, size in (("years", 3.156e7), ("days", 86400.0), ("h", 3600.0),
                       ("min", 60.0)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{s:.3g} s"


def estimate(scene, steps: int) -> Estimate:
    """Estimate the memory and time of ``steps`` steps of ``scene`` (a resolved
    :class:`~lubdyn.scene.Scene`)."""
    import numpy as np

    from ..registry import REGISTRIES

    r = scene.resolved
    radii = np.asarray(scene.arrays["radii"], dtype=float)
    n = int(scene.arrays["n"])
    a = float(radii.mean()) if n else 1.0
    lengths = r["box"]["lengths"]
    volume = float(lengths[0]) * float(lengths[1]) * float(lengths[2])
    reach = 0.0
    for table in r.get("interactions", []):
        try:
            cls = REGISTRIES["interactions"].get(table["type"])
            params = {k: v for k, v in table.items() if k != "type"}
            reach = max(reach, float(cls(**params).pair_reach()))
        except Exception:  # an estimate: a component that cannot be built here counts 0
            continue
    skin = r.get("neighbours", {}).get("skin")
    r_list = (reach + (DEFAULT_SKIN if skin is None else float(skin) / a)) * a if reach else 0
    density = n / volume if volume > 0 else 0.0
    shell = 4.0 / 3.0 * math.pi * max(r_list ** 3 - (2 * a) ** 3, 0.0)
    pairs = 0.5 * density * shell
    every = max(1, int(r["output"].get("sample_every", 100)))
    sample_bytes = SAMPLE_COPIES * 8.0 * SAMPLE_COLUMNS * (steps / every)
    memory = BASE_BYTES + n * (B_PARTICLE + B_PAIR * pairs) + sample_bytes
    threads = max(1, int(r.get("run", {}).get("threads", 1)))
    speedup = threads ** 0.7
    per_step = n * (T_PARTICLE + T_PAIR * pairs) / speedup
    rate = abs(float(r["flow"].get("shear_rate", 0.0)))
    dt = float(r["integrator"]["dt"])
    per_strain = 1.0 / (rate * dt) if rate > 0 and dt > 0 else None
    return Estimate(n=n, pairs_per_particle=pairs, memory_bytes=memory,
                    sample_bytes=sample_bytes, seconds_per_step=per_step, steps=int(steps),
                    steps_per_strain=per_strain)


def _machine_memory() -> tuple[float, float]:
    import psutil

    vm = psutil.virtual_memory()
    return float(vm.total), float(vm.available)


def check_resources(scene, steps: int, stream=None, memory=None) -> Estimate:
    """Refuse a scene that cannot fit in memory (:class:`TooLargeError`, with the
    estimate); print the estimate on ``stream`` (stderr) for a large or long run.
    ``memory`` = ``(total, available)`` bytes overrides the machine's (for tests)."""
    est = estimate(scene, steps)
    total, available = memory if memory is not None else _machine_memory()
    if est.memory_bytes > total:
        raise TooLargeError(
            f"the scene would not fit in this machine's memory: {est.describe()}, but the "
            f"machine has {_bytes(total)}. Use fewer particles, a larger [output] "
            "sample_every or fewer steps, or a machine with more memory.")
    large = (est.n >= LARGE_N or est.memory_bytes >= LARGE_BYTES
             or est.seconds_total >= LONG_SECONDS)
    if large:
        stream = stream or sys.stderr
        note = ""
        if est.memory_bytes > available:
            note = (f" Only {_bytes(available)} of memory are free now: the run may swap "
                    "or be stopped by the system.")
        print(f"lubdyn: estimate: {est.describe()}.{note}", file=stream)
    return est

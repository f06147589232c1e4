"""How a stress-controlled flow-curve case starts (:mod:`lubdyn.studies.stress_flow`).

Two starting states, each written as the run folder's ``checkpoint.npz`` so that
resuming the case's scene there runs it:

* :func:`seed_checkpoint`: the final state of another run (a chained case of a
  sweep);
* :func:`start_at_rate`: the scene's own fresh state at step 0 (particles at rest)
  with the Lees-Edwards controller's rate [1/time] set to a given value instead of
  the solvent's ``sigma/eta``. The controller then adjusts the rate from there as
  from any other state (docs/stress-control.md).
"""

from __future__ import annotations

from pathlib import Path

from ..batch import scene_key

__all__ = ["seed_checkpoint", "start_at_rate"]


def seed_checkpoint(prev_out, scene: dict, out, steps: int) -> None:
    """Write ``out/checkpoint.npz`` so that resuming ``scene`` there continues the
    final state of the run in ``prev_out`` for ``steps`` more steps: the whole
    simulation state of its final checkpoint (particles, Lees-Edwards offset,
    contact history, controller rate, warm start, neighbour list), with no samples,
    the strain counter at 0, zero times, and the new scene's key."""
    import numpy as np

    from ..io import load_checkpoint, save_checkpoint
    from ..scene import load_scene

    arrays, meta = load_checkpoint(Path(prev_out) / "checkpoint.npz")
    arrays = dict(arrays)
    arrays["samples"] = np.zeros((len(meta["sample_columns"]), 0))
    vals = dict(meta["values"])
    key = "stress_control.scalars"
    if key not in arrays:
        raise ValueError(f"{prev_out} is not a stress-controlled run")
    sc = np.array(arrays[key], float)
    sc[2] = 0.0   # rate, step_rate, strain, measured
    arrays[key] = sc
    meta = dict(meta, values=vals, samples_flushed=0, wall_time_s=0.0, cpu_time_s=0.0,
                steps_run=0, target_step=int(meta["step"]) + int(steps),
                scene_key=scene_key(load_scene(scene).resolved))
    Path(out).mkdir(parents=True, exist_ok=True)
    save_checkpoint(Path(out) / "checkpoint.npz", arrays, meta)


def start_at_rate(scene: dict, out, rate: float) -> None:
    """Write ``out/checkpoint.npz``, the state of ``scene`` at step 0 (particles at
    rest) with the controller's rate set to ``rate`` [1/time] instead of the
    solvent's ``sigma/eta``, so that resuming ``scene`` there runs it from that rate."""
    import numpy as np

    from ..io import load_checkpoint, save_checkpoint
    from ..runner import run_scene

    run_scene(scene, out, progress=False, overwrite=True, until_step=0)
    path = Path(out) / "checkpoint.npz"
    arrays, meta = load_checkpoint(path)
    arrays = dict(arrays)
    sc = np.array(arrays["stress_control.scalars"], float)
    sc[0] = float(rate)   # rate, step_rate, strain, measured, ...
    arrays["stress_control.scalars"] = sc
    save_checkpoint(path, arrays, meta)

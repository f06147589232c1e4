"""Sweep files: a base scene and the variations of it to run.

A sweep is a TOML document (or the equivalent dict)::

    base = "quickstart.toml"          # a scene file, relative to the sweep file
    # or an inline scene:  [base] box = {...}, particles = {...}, ...

    [sweep]
    out = "sweeps/phi"                # output folder, relative to the sweep file
    steps = 2000                      # optional: total steps of every run

    [grid]                            # every combination of these values
    "particles.phi" = [0.3, 0.4]
    "particles.seed" = [0, 1, 2]
    "interactions[0].cutoff" = [2.5, 3.0]

    [[runs]]                          # and/or an explicit list of overrides
    "integrator.dt" = 1e-3

Each key names one value of the scene by its dotted path (``section.key``,
``array[index].key``); tables given as values are merged key by key. With both a
grid and runs, every run is combined with every grid point. Each variation gets
a run id, the hash of its overrides, so the same variation always lands in the
same folder ``out/runs/<id>/``.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

import attrs

from ..batch.keys import scene_key
from ..errors import SceneError
from ..scene import Scene, load_scene
from ..scene.load import read_toml
from .overrides import _flatten, apply_override, describe_overrides, parse_key, run_id

__all__ = ["SweepError", "SweepSpec", "Variation", "load_sweep", "plan_sweep", "run_id",
           "apply_override", "parse_key", "scene_key"]

TOP_LEVEL = ("base", "grid", "runs", "sweep", "title", "description")
SWEEP_KEYS = ("out", "steps", "name")



class SweepError(SceneError):
    """A sweep file, or one of the scenes it describes, is invalid.

    ``field`` names the offending entry (``grid."particles.phi"``, or for a
    variation's scene ``variation 3 of 8 [...]: particles.phi``).

    Examples
    --------
    >>> from lubdyn.sweep import SweepError, load_sweep
    >>> try:
    ...     load_sweep({"grid": {"particles.phi": [0.3]}})
    ... except SweepError as exc:
    ...     print(exc.field)
    base
    """



# ---------------------------------------------------------------------------- spec


@attrs.define
class Variation:
    """One run of a sweep: its position, id (:func:`run_id` of the overrides), the
    overrides, the raw scene with them applied, and after :func:`plan_sweep` the
    loaded scene and the run's total number of steps.

    Examples
    --------
    >>> from lubdyn.sweep import load_sweep
    >>> spec = load_sweep({"base": {"particles": {"phi": 0.3}},
    ...                    "grid": {"particles.phi": [0.3, 0.4]}})
    >>> v = spec.variations()[1]
    >>> v.index, v.scene["particles"]["phi"], v.describe()
    (1, 0.4, 'particles.phi = 0.4')
    """

    index: int
    id: str
    overrides: dict
    scene: dict          # the raw scene with the overrides applied
    resolved: Scene | None = attrs.field(default=None, repr=False)
    target_steps: int | None = None

    def describe(self) -> str:
        """The overrides in one line (``"the base scene"`` without any)."""
        return describe_overrides(self.overrides)


@attrs.define
class SweepSpec:
    """A parsed sweep file.

    Attributes
    ----------
    base : dict
        The raw base scene.
    base_dir : Path
        Directory that relative file names in the base scene refer to.
    grid : dict
        Dotted key -> list of values (cartesian product).
    runs : list of dict
        Explicit variations (dotted key -> value).
    out : Path
        Output folder.
    steps : int or None
        Total steps of every run (overrides the scene's ``[run]``).
    name : str
    source : Path or None
        The sweep file.
    base_file : Path or None
        The base scene file (None for an inline ``[base]``).

    Examples
    --------
    >>> from lubdyn.sweep import load_sweep
    >>> spec = load_sweep({"base": {"particles": {"phi": 0.3}},
    ...                    "grid": {"particles.seed": [0, 1, 2]},
    ...                    "sweep": {"steps": 100, "name": "seeds"}})
    >>> spec.name, spec.steps, len(spec.variations())
    ('seeds', 100, 3)
    """

    base: dict
    base_dir: Path
    grid: dict = attrs.field(factory=dict)
    runs: list = attrs.field(factory=list)
    out: Path = Path("sweeps/sweep")
    steps: int | None = None
    name: str = "sweep"
    source: Path | None = None
    base_file: Path | None = None

    def variations(self) -> list[Variation]:
        """Every variation, in a stable order (grid in the order written, the last key
        varying fastest; each explicit run combined with each grid point)."""
        keys = list(self.grid)
        points = [dict(zip(keys, combo, strict=True))
                  for combo in itertools.product(*(self.grid[k] for k in keys))]
        runs = self.runs or [{}]
        out, seen = [], {}
        for run in runs:
            for point in points:
                clash = sorted(set(run) & set(point))
                if clash:
                    raise SweepError("runs", f"{clash[0]!r} is set both in [grid] and in a "
                                     "[[runs]] entry.", "set each key in one place only.")
                ov = {**point, **run}
                vid = run_id(ov)
                if vid in seen:
                    raise SweepError("grid" if not self.runs else "runs",
                                     f"two variations are identical ({describe_overrides(ov)}).",
                                     "remove the duplicate value or run.")
                seen[vid] = True
                scene = copy.deepcopy(self.base)
                for key, value in ov.items():
                    try:
                        apply_override(scene, key, value)
                    except ValueError as exc:
                        raise SweepError(_variation_field(len(out), None, ov, vid, key),
                                         f"cannot set {key!r}: {exc}.",
                                         "check the key against the base scene.") from None
                out.append(Variation(index=len(out), id=vid, overrides=ov, scene=scene))
        return out


def _variation_field(index: int, total: int | None, overrides, vid: str, field: str) -> str:
    of = f" of {total}" if total else ""
    return f"sweep variation {index + 1}{of} [{describe_overrides(overrides)}] (run {vid}): {field}"


def _message_of(exc: SceneError) -> str:
    text = str(exc)
    prefix = f"{exc.field}: "
    if text.startswith(prefix):
        text = text[len(prefix):]
    if exc.fix and text.endswith(f" Fix: {exc.fix}"):
        text = text[: -len(f" Fix: {exc.fix}")]
    return text


def _positive_int(value, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or value != int(value) or value < 1:
        raise SweepError(field, f"expected an integer >= 1, got {value!r}.")
    return int(value)


def load_sweep(source, base_dir: str | os.PathLike | None = None) -> SweepSpec:
    """Read a sweep file (or dict) into a :class:`SweepSpec` (not yet validated
    against the scene: see :func:`plan_sweep`).

    ``base_dir`` is the directory relative names (``base``, ``[sweep] out``) refer
    to: the sweep file's directory by default, else the working directory. Raises
    :class:`SweepError` for an unknown key or a malformed entry, and
    ``FileNotFoundError`` for a missing sweep file.

    Examples
    --------
    >>> from lubdyn.sweep import load_sweep
    >>> spec = load_sweep({"base": {"particles": {"phi": 0.3}},
    ...                    "grid": {"particles": {"phi": [0.3, 0.4]}}})
    >>> spec.grid                      # nested tables become dotted keys
    {'particles.phi': [0.3, 0.4]}
    >>> load_sweep("examples/sweep_phi.toml").name                  # doctest: +SKIP
    'sweep_phi'
    """
    if isinstance(source, SweepSpec):
        return source
    path = None
    if isinstance(source, Mapping):
        raw = copy.deepcopy(dict(source))
        here = Path(base_dir) if base_dir is not None else Path.cwd()
        name = "sweep"
    else:
        path = Path(source)
        if not path.is_file():
            raise FileNotFoundError(f"sweep file {path} does not exist")
        raw = read_toml(path)
        here = Path(base_dir) if base_dir is not None else path.resolve().parent
        name = path.stem
    for key in raw:
        if key not in TOP_LEVEL:
            from ..scene.schema import suggest

            raise SweepError(key, f"unknown key {key!r} in the sweep file.{suggest(key, TOP_LEVEL)}"
                             f" Accepted keys: {', '.join(TOP_LEVEL)}.",
                             "scene sections go into [base] or into the base scene file.")
    # base scene
    if "base" not in raw:
        raise SweepError("base", "the sweep names no base scene.",
                         "add base = \"scene.toml\" (relative to the sweep file) or a "
                         "[base] table holding the scene.")
    base = raw["base"]
    base_file = None
    if isinstance(base, (str, os.PathLike)):
        base_file = Path(base)
        if not base_file.is_absolute():
            base_file = (here / base_file).resolve()
        if not base_file.is_file():
            raise SweepError("base", f"the base scene {base_file} does not exist.",
                             "base is relative to the sweep file's directory.")
        base_scene = read_toml(base_file)
        scene_dir = base_file.parent
    elif isinstance(base, Mapping):
        base_scene = dict(base)
        scene_dir = here
    else:
        raise SweepError("base", f"expected a file name or a table, got {base!r}.")
    # [sweep]
    sec = raw.get("sweep", {})
    if not isinstance(sec, Mapping):
        raise SweepError("sweep", f"expected a table [sweep], got {sec!r}.")
    for key in sec:
        if key not in SWEEP_KEYS:
            raise SweepError(f"sweep.{key}", f"unknown key {key!r}. Accepted keys: "
                             f"{', '.join(SWEEP_KEYS)}.", "remove or rename it.")
    steps = None if sec.get("steps") is None else _positive_int(sec["steps"], "sweep.steps")
    if "name" in sec:
        if not isinstance(sec["name"], str) or not sec["name"].strip():
            raise SweepError("sweep.name", f"expected a non-empty string, got {sec['name']!r}.")
        name = sec["name"]
    out = sec.get("out", f"sweeps/{name}")
    if not isinstance(out, (str, os.PathLike)) or not str(out).strip():
        raise SweepError("sweep.out", f"expected a folder name, got {out!r}.")
    out = Path(out)
    if not out.is_absolute():
        out = here / out
    # [grid]
    grid_raw = raw.get("grid", {})
    if not isinstance(grid_raw, Mapping):
        raise SweepError("grid", f"expected a table [grid], got {grid_raw!r}.")
    grid = {}
    for key, values in _flatten(grid_raw).items():
        field = f"grid.{json.dumps(key)}"
        _check_key(key, field)
        if not isinstance(values, list):
            raise SweepError(field, f"expected a list of values, got {values!r}.",
                             f"write \"{key}\" = [value1, value2, ...].")
        if not values:
            raise SweepError(field, "the list of values is empty.", "give at least one value.")
        grid[key] = values
    # [[runs]]
    runs_raw = raw.get("runs", [])
    if isinstance(runs_raw, Mapping):
        runs_raw = [runs_raw]
    if not isinstance(runs_raw, list):
        raise SweepError("runs", "expected [[runs]] tables.")
    runs = []
    for k, run in enumerate(runs_raw):
        if not isinstance(run, Mapping):
            raise SweepError(f"runs[{k}]", f"expected a table of overrides, got {run!r}.")
        flat = _flatten(run)
        for key in flat:
            _check_key(key, f"runs[{k}].{json.dumps(key)}")
        runs.append(flat)
    return SweepSpec(base=base_scene, base_dir=scene_dir, grid=grid, runs=runs, out=out,
                     steps=steps, name=name, source=path.resolve() if path else None,
                     base_file=base_file)


def _check_key(key: str, field: str) -> None:
    try:
        parse_key(key)
    except ValueError as exc:
        raise SweepError(field, f"{exc}.") from None


def plan_sweep(spec, base_dir=None) -> list[Variation]:
    """All variations of a sweep, each validated completely (scene and run length)
    before anything runs. Raises :class:`SweepError` naming the first bad variation
    and the field.

    Examples
    --------
    >>> from lubdyn.sweep import plan_sweep
    >>> vs = plan_sweep("examples/sweep_phi.toml")                   # doctest: +SKIP
    >>> [(v.id, v.target_steps) for v in vs]                        # doctest: +SKIP
    """
    spec = load_sweep(spec, base_dir=base_dir)
    variations = spec.variations()
    total = len(variations)
    for v in variations:
        try:
            scene = load_scene(v.scene, base_dir=spec.base_dir)
            v.target_steps = scene.target_steps(spec.steps)
        except SceneError as exc:
            raise SweepError(_variation_field(v.index, total, v.overrides, v.id, exc.field),
                             _message_of(exc), exc.fix) from None
        if v.target_steps < 1:
            raise SweepError(_variation_field(v.index, total, v.overrides, v.id, "run.steps"),
                             "the run has no steps.", "give [run] steps >= 1 or [sweep] steps.")
        v.resolved = scene
    return variations

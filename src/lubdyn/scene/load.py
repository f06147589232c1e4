"""Reading and validating scenes.

:func:`load_scene` takes a TOML file (or a dict with the same structure), checks
every section against :mod:`lubdyn.scene.schema`, converts all quantities to
reduced units, builds each component once to let its own checks run, and returns
a :class:`Scene` whose ``resolved`` dict holds the complete, defaults-filled
description. Every problem is a :class:`~lubdyn.errors.SceneError` naming the
offending field (``integrator.dt``, ``interactions[0].cutoff``, ...), raised
before anything is simulated.
"""

from __future__ import annotations

import copy
import math
import os
import re
from collections.abc import Mapping
from pathlib import Path

import attrs
import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..box import Box
from ..builtins import REGISTRIES
from ..errors import RegistryError, SceneError
from ..interactions.base import WALL_FORCE, WALL_RESISTANCE, Interaction
from ..packing import PHI_MAX, closest_pair
from ..units import ANY, CHOICE, REDUCED, Param, UnitSystem, to_reduced
from . import schema as S
from .scales import scene_units

_REQUIRED = S.REQUIRED
_NUMERIC = S.NUMERIC
#: more particles than this is taken for a mistake (a box or radius in the wrong unit)
MAX_PARTICLES = 10_000_000
#: cells of one particle diameter the box may span (the cell lists allocate one slot each)
MAX_CELLS = 100_000_000


# ---------------------------------------------------------------------------- Scene


@attrs.define(eq=False)
class Scene:
    """A validated scene.

    Attributes
    ----------
    resolved : dict
        The complete scene in reduced units with every default filled in (the
        form written to ``summary.json``; ``load_scene(scene.resolved)`` gives the
        same scene back).
    base_dir : pathlib.Path
        Directory that relative file names in the scene refer to.
    source : pathlib.Path or None
        The scene file, if the scene was read from one.
    name : str
        Short name (the file stem, or ``title``, or ``"scene"``).

    All values in :attr:`resolved` are in reduced units: lengths in particle
    radii a, masses from the particle density, times in the scene's time unit.

    Examples
    --------
    >>> from lubdyn.scene import load_scene
    >>> scene = load_scene({"box": {"size": 20, "boundary": "none"},
    ...                     "particles": {"positions": [[10, 10, 10]], "radius": 1.0},
    ...                     "integrator": {"type": "euler", "dt": 0.01},
    ...                     "run": {"steps": 5}})
    >>> scene.box.lengths, scene.dt, scene.target_steps()
    ((20.0, 20.0, 20.0), 0.01, 5)
    """

    resolved: dict
    base_dir: Path
    source: Path | None = None
    name: str = "scene"
    #: arrays read from files or given inline (positions, velocities, omegas, radii)
    arrays: dict = attrs.field(factory=dict, repr=False)
    _packing: np.ndarray | None = attrs.field(default=None, repr=False, init=False)

    # -- convenience -------------------------------------------------------------
    @property
    def boundary(self) -> str:
        """``"walls"``, ``"lees_edwards"`` or ``"none"``."""
        return self.resolved["box"]["boundary"]

    @property
    def shear_rate(self) -> float:
        """Imposed shear rate gdot [1/time] (0 without flow)."""
        return float(self.resolved["flow"]["shear_rate"])

    @property
    def dt(self) -> float:
        """The integrator's time step [time]."""
        return float(self.resolved["integrator"]["dt"])

    @property
    def box(self) -> Box:
        """The simulation :class:`~lubdyn.box.Box` [length]: bounded in z for walls,
        periodic otherwise."""
        return Box(lengths=self.resolved["box"]["lengths"], periodic_z=self.boundary != "walls")

    def target_steps(self, steps: int | None = None) -> int:
        """Total number of steps of the run (from step 0): ``steps`` if given, else
        ``run.steps``, else ``run.strain`` divided by the strain per step."""
        if steps is not None:
            try:
                ok = not isinstance(steps, bool) and int(steps) == steps and \
                    1 <= steps <= MAX_STEPS
            except (TypeError, ValueError, OverflowError):
                ok = False
            if not ok:
                raise SceneError("run.steps", f"steps must be an integer from 1 to "
                                 f"{MAX_STEPS:.3g}, got {steps!r}.")
            return int(steps)
        run = self.resolved["run"]
        if "steps" in run:
            return int(run["steps"])
        if "strain" in run:
            rate = abs(self.shear_rate)
            from ..batch.keys import steps_for_strain

            n = steps_for_strain(run["strain"], rate, self.dt) if rate > 0 else math.inf
            if not 1 <= n <= MAX_STEPS:
                raise SceneError("run.strain", f"strain {run['strain']:g} at shear rate "
                                 f"{rate:g} and dt {self.dt:g} means {n:.3g} steps; it must "
                                 f"be from 1 to {MAX_STEPS:.3g}.",
                                 "give a smaller strain or a larger dt.")
            return int(n)
        raise SceneError("run", "the scene gives no run length.",
                         "add [run] steps = N or strain = X (or pass --steps).")

    def to_dict(self) -> dict:
        """A deep copy of :attr:`resolved`."""
        return copy.deepcopy(self.resolved)

    def to_toml(self) -> str:
        """The resolved scene as TOML text (loadable with :func:`load_scene`)."""
        import tomli_w

        return tomli_w.dumps(_tomlable(self.resolved))


def _tomlable(obj):
    if isinstance(obj, Mapping):
        return {str(k): _tomlable(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_tomlable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _tomlable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# ---------------------------------------------------------------------------- values


def _quantity_any(value, field: str, system: UnitSystem = REDUCED) -> float:
    """A numeric string of unknown kind: a plain number, or a quantity converted by
    its own dimension with the scene's scales."""
    return to_reduced(value, ANY, field, system)


def convert(value, kind: str, field: str, system: UnitSystem = REDUCED):
    """Convert one scene value of the given kind (see :mod:`lubdyn.units`) to reduced
    units with the scene's scales ``system``."""
    if kind == S.BOOLEAN:
        if not isinstance(value, bool):
            raise SceneError(field, f"expected true or false, got {value!r}.")
        return value
    if kind in (S.STRING, CHOICE):
        if not isinstance(value, str):
            raise SceneError(field, f"expected a string, got {value!r}.")
        return value
    if kind == S.INTEGER:
        if isinstance(value, bool):
            raise SceneError(field, f"expected an integer, got {value!r}.")
        if isinstance(value, int):
            return value
        try:
            x = to_reduced(value, "dimensionless", field)
        except SceneError:
            x = math.nan
        if not (math.isfinite(x) and x == int(x)):
            raise SceneError(field, f"expected an integer, got {value!r}.",
                             "give a whole number.")
        return int(x)
    if kind.endswith("-vectors"):
        base = kind[: -len("-vectors")]
        if not isinstance(value, (list, tuple)):
            raise SceneError(field, f"expected a list of 3-vectors, got {value!r}.")
        return [convert(v, base + "-vector", f"{field}[{k}]", system)
                for k, v in enumerate(value)]
    if kind.endswith("-vector"):
        base = kind[: -len("-vector")]
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise SceneError(field, f"expected three values [x, y, z], got {value!r}.")
        out = [to_reduced(v, base, f"{field}[{k}]", system) for k, v in enumerate(value)]
        for k, x in enumerate(out):
            _finite(float(x), f"{field}[{k}]")
        return out
    if kind == "integer-list":
        if not isinstance(value, (list, tuple)):
            raise SceneError(field, f"expected a list of particle indices, got {value!r}.")
        return [convert(v, S.INTEGER, f"{field}[{k}]") for k, v in enumerate(value)]
    if kind == S.DATA:
        return value
    if kind == S.ANY:
        if isinstance(value, str) and _NUMERIC.match(value):
            return _quantity_any(value, field, system)
        return value
    return to_reduced(value, kind, field, system)


def _finite(x: float, field: str, *, positive=False, non_negative=False) -> float:
    if not math.isfinite(x):
        raise SceneError(field, f"must be finite, got {x!r}.")
    if positive and not x > 0:
        raise SceneError(field, f"must be positive, got {x!r}.")
    if non_negative and x < 0:
        raise SceneError(field, f"must not be negative, got {x!r}.")
    return x


def _section(raw: dict, name: str) -> dict:
    sec = raw.get(name, {})
    if not isinstance(sec, Mapping):
        raise SceneError(name, f"expected a table [{name}], got {type(sec).__name__}.")
    return dict(sec)


def _fixed_section(raw: dict, name: str, skip=(), system: UnitSystem = REDUCED) -> dict:
    """Convert the keys of a fixed section; unknown keys are errors. Absent keys with
    a default get it; absent keys without one stay absent. Keys in ``skip`` are
    left to the caller. ``system``: the scene's scales."""
    spec = S.SECTIONS[name]
    sec = _section(raw, name)
    out = {}
    for key, value in sec.items():
        if key not in spec:
            raise S.unknown_key_error(name, key, spec)
        if key in skip:
            continue
        out[key] = convert(value, spec[key][0], f"{name}.{key}", system)
    for key, (_kind, default) in spec.items():
        if key not in out and default is not None:
            out[key] = default
    return out


# ---------------------------------------------------------------------------- arrays


def _split(line: str) -> list[str]:
    return [t for t in re.split(r"[,;\s]+", line.strip()) if t]


_COLUMN_NAMES = {
    "positions": (("x", "y", "z"),),
    "velocities": (("vx", "vy", "vz"), ("v_x", "v_y", "v_z"), ("x", "y", "z")),
    "omegas": (("wx", "wy", "wz"), ("omega_x", "omega_y", "omega_z"), ("x", "y", "z")),
}


def _read_text_table(path: Path, what: str, field: str) -> np.ndarray:
    rows = [ln for ln in path.read_text().splitlines()
            if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise SceneError(field, f"{path} holds no data.")
    first = _split(rows[0])
    header = None
    try:
        [float(t) for t in first]
    except ValueError:
        header = [t.strip().strip('"').lower() for t in first]
        rows = rows[1:]
    try:
        data = np.array([[float(t) for t in _split(ln)] for ln in rows], dtype=float)
    except ValueError as exc:
        raise SceneError(field, f"cannot read {path}: {exc}.",
                         "write one particle per line, three numbers each.") from None
    if data.ndim != 2:
        raise SceneError(field, f"{path}: rows have different numbers of columns.")
    if header is not None and data.shape[1] == len(header):
        for names in _COLUMN_NAMES.get(what, ()):
            if all(n in header for n in names):
                return data[:, [header.index(n) for n in names]]
    if data.shape[1] != 3:
        raise SceneError(field, f"{path} has {data.shape[1]} columns, expected 3 "
                         f"(or a header naming the columns {', '.join(_COLUMN_NAMES[what][0])}).")
    return data


def _read_xyz(path: Path, field: str) -> np.ndarray:
    lines = path.read_text().splitlines()
    try:
        n = int(lines[0].split()[0])
        body = lines[2: 2 + n]
        data = np.array([[float(t) for t in ln.split()[1:4]] for ln in body], dtype=float)
    except (IndexError, ValueError) as exc:
        raise SceneError(field, f"{path} is not a valid XYZ file ({exc}).",
                         "first line N, second a comment, then 'type x y z' per particle.") \
            from None
    if data.shape != (n, 3):
        raise SceneError(field, f"{path}: expected {n} particles with x y z, got {data.shape}.")
    return data


_ARRAY_KINDS = {"positions": "length", "velocities": "velocity", "omegas": "rate"}


def read_array(value, what: str, field: str, base_dir: Path,
               system: UnitSystem = REDUCED) -> tuple[np.ndarray, str | list]:
    """An (N, 3) array from an inline list or a file (.csv/.txt/.dat/.npy/.npz/.xyz).

    Inline entries may carry units; a file holds bare numbers in reduced units
    (positions in ``a``; velocities and angular velocities only where the scene's
    time scale is stated, see :meth:`lubdyn.units.UnitSystem.check_bare`).
    Returns the array and what to record in the resolved scene (the absolute file
    name, or the inline list)."""
    kind = _ARRAY_KINDS[what]
    if isinstance(value, (list, tuple)):
        try:
            arr = np.array([[to_reduced(x, kind, f"{field}[{i}]", system) for x in row]
                            for i, row in enumerate(value)], dtype=float)
        except TypeError:
            raise SceneError(field, "expected a list of [x, y, z] rows.") from None
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise SceneError(field, f"expected a list of [x, y, z] rows, got shape {arr.shape}.")
        return arr, [list(map(float, r)) for r in arr]
    if not isinstance(value, (str, os.PathLike)):
        raise SceneError(field, f"expected a file name or a list of [x, y, z] rows, got "
                         f"{type(value).__name__}.")
    path = Path(value)
    if not path.is_absolute():
        path = (base_dir / path).resolve()
    if not path.is_file():
        raise SceneError(field, f"file {path} does not exist.",
                         "file names are relative to the scene file's directory.")
    ext = path.suffix.lower()
    try:
        if ext == ".npy":
            arr = np.load(path, allow_pickle=False)
        elif ext == ".npz":
            with np.load(path, allow_pickle=False) as z:
                for key in (f"state_{what}", what):
                    if key in z.files:
                        arr = z[key]
                        break
                else:
                    raise SceneError(field, f"{path} has no array {what!r} or 'state_{what}' "
                                     f"(it has {', '.join(z.files)}).")
        elif ext == ".xyz":
            arr = _read_xyz(path, field)
        elif ext in (".csv", ".txt", ".dat", ".tsv"):
            arr = _read_text_table(path, what, field)
        else:
            raise SceneError(field, f"unsupported file type {ext!r} for {path.name}.",
                             "use .csv, .txt, .npy, .npz or .xyz.")
    except SceneError:
        raise
    except Exception as exc:  # numpy format errors and the like
        raise SceneError(field, f"cannot read {path}: {exc}.") from None
    arr = np.asarray(arr, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise SceneError(field, f"{path} holds an array of shape {arr.shape}, expected (N, 3).")
    nonzero = arr[arr != 0]
    if nonzero.size:
        system.check_bare(float(nonzero[0]), kind, f"{field} ({path.name})")
    return arr, str(path)


def _check_positions(pos: np.ndarray, radii: np.ndarray, box: Box, field: str) -> None:
    if pos.shape[0] < 1:
        raise SceneError(field, "no particles given.")
    bad = np.where(~np.all(np.isfinite(pos), axis=1))[0]
    if bad.size:
        raise SceneError(field, f"particle {bad[0]} has a non-finite position {pos[bad[0]]}.")
    lengths = box.array
    for k, name in enumerate("xyz"):
        x = pos[:, k]
        if k < 2 or box.periodic_z:
            out = np.where((x < 0) | (x >= lengths[k]))[0]
            if out.size:
                p = int(out[0])
                raise SceneError(field, f"particle {p} lies outside the box: {name} = {x[p]:g} "
                                 f"not in [0, {lengths[k]:g}).",
                                 "wrap the coordinates into the box or enlarge it.")
        else:
            lo = x - radii
            hi = lengths[2] - x - radii
            out = np.where((lo <= 0) | (hi <= 0))[0]
            if out.size:
                p = int(out[0])
                raise SceneError(field, f"particle {p} at z = {x[p]:g} (radius {radii[p]:g}) "
                                 f"crosses a wall (walls at z = 0 and z = {lengths[2]:g}).",
                                 "move it inside, at least one radius from each wall.")
    i, j, g = closest_pair(pos, radii, box)
    if g <= 0:
        raise SceneError(field, f"particles {i} and {j} overlap (surface gap {g:.4g}).",
                         "separate them (surface gaps must be positive; 0.01 is usual).")


# ---------------------------------------------------------------------------- components


component_parameters = S.component_parameters


def _plain(value):
    """A default value as it may appear in a resolved scene, or None to omit it."""
    if value is None or value is _REQUIRED:
        return None
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, (tuple, list)):
        items = [_plain(v) for v in value]
        return None if any(v is None for v in items) else items
    if isinstance(value, np.generic):
        return value.item()
    return None


def _is_wall_law(cls) -> bool:
    roles = getattr(cls, "roles", frozenset())
    return bool(roles) and set(roles) <= {WALL_RESISTANCE, WALL_FORCE}


def resolve_component(field: str, kind: str, table, defaults: Mapping | None = None,
                      default_type: str | None = None, system: UnitSystem = REDUCED):
    """Check one component table and return ``(resolved dict, instance)``.

    ``kind`` is the registry (``"interactions"``, ...); ``defaults`` fill parameters
    the table leaves out when the class accepts them (the fluid viscosity, the
    sampling interval). Each value is converted and checked according to the
    parameter's declared :class:`~lubdyn.units.Param` on the class
    (:func:`lubdyn.scene.schema.parameter_specs`), with the scene's scales
    ``system``."""
    if not isinstance(table, Mapping):
        raise SceneError(field, f"expected a table with a 'type' key, got {table!r}.")
    table = dict(table)
    registry = REGISTRIES[kind]
    name = table.pop("type", default_type)
    if name is None:
        raise SceneError(f"{field}.type", f"no {kind[:-1]} type given.",
                         f"add type = one of {', '.join(registry.names())}.")
    if not isinstance(name, str):
        raise SceneError(f"{field}.type", f"expected a name, got {name!r}.")
    try:
        cls = registry.get(name)
    except RegistryError as exc:
        raise SceneError(f"{field}.type", str(exc),
                         "run 'lubdyn plugins' to list every registered name.") from None
    params, any_kw = component_parameters(cls)
    try:
        specs = S.parameter_specs(cls)
    except ValueError as exc:  # a plugin declaring an unknown kind
        raise SceneError(f"{field}.type", f"{name!r} ({cls.__name__}) declares its "
                         f"parameters wrongly: {exc}.") from None
    kwargs = {}
    for key, value in table.items():
        pname = S.PARAMETER_ALIASES.get(key, key)
        if pname not in params and not any_kw:
            accepted = ", ".join(params) or "none"
            raise SceneError(f"{field}.{key}",
                             f"{name!r} ({cls.__name__}) has no parameter {key!r}."
                             f"{S.suggest(key, params)} Accepted parameters: {accepted}.",
                             "remove or rename it.")
        spec = specs.get(pname) or Param(ANY)
        kwargs[pname] = v = convert(value, spec.kind, f"{field}.{key}", system)
        _check_param(v, spec, f"{field}.{key}")
    for key, value in (defaults or {}).items():
        if key in params and key not in kwargs and value is not None:
            kwargs[key] = value
    missing = [p for p, d in params.items() if d is _REQUIRED and p not in kwargs]
    if missing:
        hint = (" (or set [fluid] viscosity)" if "viscosity" in missing else "")
        raise SceneError(f"{field}.{missing[0]}",
                         f"{name!r} needs the parameter {missing[0]!r}{hint}.",
                         f"add {missing[0]} = ... to the table.")
    if "dt" in kwargs:
        _finite(float(kwargs["dt"]), f"{field}.dt", positive=True)
    try:
        obj = cls(**kwargs)
    except SceneError:
        raise
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        where = next((p for p in kwargs if re.search(rf"\b{re.escape(p)}\b", msg)), None)
        raise SceneError(f"{field}.{where}" if where else field,
                         f"invalid parameters for {name!r}: {msg}.") from None
    if isinstance(obj, Interaction):
        obj.check(field)
    resolved = {"type": name}
    for p, d in params.items():
        v = _plain(kwargs.get(p, d))
        if v is not None:
            resolved[p] = v
    for p in kwargs:
        if p not in resolved and _plain(kwargs[p]) is not None:
            resolved[p] = _plain(kwargs[p])
    return resolved, obj


def _check_param(value, spec: Param, field: str) -> None:
    """A converted value against its declared choices and bounds."""
    if spec.kind == CHOICE and value not in spec.choices:
        raise SceneError(field, f"unknown value {value!r}.{S.suggest(value, spec.choices)}",
                         f"use one of {', '.join(map(repr, spec.choices))}.")
    if spec.low is None and spec.high is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    lo = -math.inf if spec.low is None else spec.low
    hi = math.inf if spec.high is None else spec.high
    if not lo <= value <= hi:
        raise SceneError(field, f"{value!r} is outside {spec.low} ... {spec.high}.")


# ---------------------------------------------------------------------------- sections


def _resolve_box(raw, system: UnitSystem = REDUCED) -> dict:
    box = _fixed_section(raw, "box", system=system)
    if "box" not in raw:
        raise SceneError("box", "the scene has no [box] section.",
                         "add [box] lengths = [Lx, Ly, Lz] (or size = L) and boundary.")
    if "lengths" in box and "size" in box:
        raise SceneError("box.size", "give either lengths or size, not both.")
    if "size" in box:
        lengths = [box.pop("size")] * 3
    elif "lengths" in box:
        lengths = box.pop("lengths")
    else:
        raise SceneError("box.lengths", "the box has no size.",
                         "add lengths = [Lx, Ly, Lz] or size = L.")
    for k, x in enumerate(lengths):
        _finite(x, f"box.lengths[{k}]", positive=True)
    if box["boundary"] not in S.BOUNDARIES:
        raise SceneError("box.boundary", f"unknown boundary {box['boundary']!r}."
                         f"{S.suggest(box['boundary'], S.BOUNDARIES)}",
                         f"use one of {', '.join(S.BOUNDARIES)}.")
    return {"lengths": [float(x) for x in lengths], "boundary": box["boundary"]}


def _resolve_particles(raw, box: Box, boundary: str, base_dir: Path, arrays: dict,
                       system: UnitSystem = REDUCED) -> dict:
    if "particles" not in raw:
        raise SceneError("particles", "the scene has no [particles] section.",
                         "add [particles] phi = 0.4 (or n = ..., or positions = 'file').")
    p = _fixed_section(raw, "particles", skip=("radius", "size_distribution"), system=system)
    given = [k for k in ("phi", "n", "positions") if k in p]
    if len(given) != 1:
        raise SceneError("particles", "give exactly one of phi, n or positions"
                         + (f" (got {', '.join(given)})." if given else "."),
                         "phi = 0.4 packs spheres randomly; positions = 'file.csv' reads them.")
    _finite(p["density"], "particles.density", positive=True)
    _finite(p["min_gap"], "particles.min_gap", non_negative=True)
    if "wall_gap" in p:
        _finite(p["wall_gap"], "particles.wall_gap", non_negative=True)
    if "max_iter" in p and p["max_iter"] < 1:
        raise SceneError("particles.max_iter", "must be >= 1.")
    if p["seed"] < 0:
        raise SceneError("particles.seed", f"must be >= 0, got {p['seed']}.")
    # radius: one value for all particles, or a list with one per particle
    rad = raw["particles"].get("radius", 1.0)
    if isinstance(rad, (list, tuple)):
        radii = np.array([to_reduced(r, "length", f"particles.radius[{k}]", system)
                          for k, r in enumerate(rad)])
        p["radius"] = radii.tolist()
    else:
        p["radius"] = to_reduced(rad, "length", "particles.radius", system)
        radii = np.array([p["radius"]], float)
    if radii.size == 0 or not np.all(np.isfinite(radii) & (radii > 0)):
        raise SceneError("particles.radius", "radii must be positive numbers.")
    # size distribution: radii drawn from the seed (lubdyn.polydisperse); ``radius`` is
    # its reference length (small radius, unit of min/max, or mean radius)
    dist = None
    if "size_distribution" in raw["particles"]:
        from ..polydisperse import mean_cubed_factor, radius_range, resolve_size_distribution

        if radii.size > 1:
            raise SceneError("particles.size_distribution", "give either a list of radii or "
                             "a size distribution, not both.",
                             "drop the list and keep radius = one value (the reference "
                             "radius of the distribution).")
        if "positions" in p:
            raise SceneError("particles.size_distribution", "a size distribution draws the "
                             "radii of a packing lubdyn generates; given positions need their "
                             "radii given too.", "use radius = [a_1, ..., a_N] with positions, "
                             "or phi / n with size_distribution.")
        dist = resolve_size_distribution(raw["particles"]["size_distribution"])
        p["size_distribution"] = dist
        _, a_hi = radius_range(dist, float(radii[0]))
        radii = np.array([a_hi], float)  # the largest possible radius, for the checks below
    diameter = 2.0 * float(radii.max())
    with np.errstate(all="ignore"):
        cells = math.prod(max(1.0, float(np.floor(L / diameter))) for L in box.lengths)
    if not cells <= MAX_CELLS:
        raise SceneError("box.lengths", f"the box {list(box.lengths)} spans {cells:.3g} cells "
                         f"of one particle diameter ({diameter:g}), more than lubdyn's cell "
                         f"lists handle ({MAX_CELLS:.0e}).",
                         "check the box lengths and the radius (and their units).")
    if "phi" in p:
        phi = p["phi"]
        if not (math.isfinite(phi) and 0.0 < phi <= PHI_MAX):
            raise SceneError("particles.phi", f"volume fraction {phi!r} is outside (0, {PHI_MAX}].",
                             f"choose 0 < phi <= {PHI_MAX} (dense suspensions: 0.40-0.58).")
        if radii.size > 1:
            raise SceneError("particles.radius", "a list of radii needs n or positions, not phi.")
        with np.errstate(all="ignore"):  # float64 powers overflow to inf, not raise
            a3 = float(np.float64(radii[0]) ** 3 if dist is None else
                       np.float64(p["radius"]) ** 3 * mean_cubed_factor(dist))
            count = float(phi) * float(box.volume) / (4.0 / 3.0 * math.pi * a3) \
                if a3 > 0 else math.inf
        if not (math.isfinite(count) and count <= MAX_PARTICLES):
            raise SceneError("particles.phi", f"phi = {phi} in a box of {box.volume:.3g} a^3 "
                             f"with radius {radii[0]:g} means {count:.3g} particles, more "
                             f"than lubdyn handles ({MAX_PARTICLES:.0e}).",
                             "check the box lengths and the radius (and their units).")
        n = int(round(count))
        if n < 1:
            raise SceneError("particles.phi", f"phi = {phi} leaves no particle in this box.",
                             "increase phi or the box size.")
        if dist is not None:
            from ..polydisperse import sample_radii

            radii = sample_radii(dist, float(p["radius"]), p["seed"],
                                 volume=float(phi) * float(box.volume))
            n = radii.size
        if n < 1:
            raise SceneError("particles.phi", f"phi = {phi} leaves no particle in this box.",
                             "increase phi or the box size.")
    elif "n" in p:
        n = p["n"]
        if n < 1:
            raise SceneError("particles.n", f"need at least one particle, got {n}.")
        if n > MAX_PARTICLES:
            raise SceneError("particles.n", f"{n} particles are more than lubdyn handles "
                             f"({MAX_PARTICLES:.0e}).", "use fewer particles.")
        if dist is not None:
            from ..polydisperse import sample_radii

            radii = sample_radii(dist, float(p["radius"]), p["seed"], n=n)
    else:
        pos, rec = read_array(p["positions"], "positions", "particles.positions", base_dir,
                              system)
        p["positions"] = rec
        n = pos.shape[0]
        arrays["positions"] = pos
    if radii.size not in (1, n):
        raise SceneError("particles.radius", f"{radii.size} radii for {n} particles.")
    radii = np.broadcast_to(radii, (n,)).astype(float)
    arrays["radii"] = radii
    if "positions" in arrays:
        _check_positions(arrays["positions"], radii, box, "particles.positions")
    else:
        implied = 4.0 / 3.0 * math.pi * float(np.sum(radii ** 3)) / box.volume
        if implied > PHI_MAX:
            raise SceneError("particles.n", f"{n} particles fill phi = {implied:.3f} of the box, "
                             f"above {PHI_MAX}.", "use fewer particles or a larger box.")
    if p["initial_velocity"] not in S.INITIAL_VELOCITIES:
        raise SceneError("particles.initial_velocity",
                         f"unknown initial velocity {p['initial_velocity']!r}.",
                         f"use one of {', '.join(S.INITIAL_VELOCITIES)} or a velocities file.")
    if "velocities" in p:
        if "initial_velocity" in raw["particles"]:
            raise SceneError("particles.velocities", "give either velocities (a file) or "
                             "initial_velocity, not both.")
        del p["initial_velocity"]
    for what in ("velocities", "omegas"):
        if what not in p:
            continue
        arr, rec = read_array(p[what], what, f"particles.{what}", base_dir, system)
        if arr.shape != (n, 3):
            raise SceneError(f"particles.{what}", f"expected {n} rows of 3 values, got "
                             f"{arr.shape[0]}.")
        if not np.all(np.isfinite(arr)):
            raise SceneError(f"particles.{what}", "contains non-finite values.")
        p[what] = rec
        arrays[what] = arr
    if not p["rotation"] and "omegas" in p:
        raise SceneError("particles.omegas", "angular velocities given but rotation = false.",
                         "drop omegas or set rotation = true.")
    arrays["n"] = n
    return p


def _check_particle_indices(indices, n: int, field: str) -> None:
    """Particle indices of a component: each in [0, n), none twice."""
    if not isinstance(indices, list):
        return
    if not indices:
        raise SceneError(field, "the list of particles is empty.",
                         "list the particles it acts on, or drop particles to mean all.")
    seen = set()
    for k, i in enumerate(indices):
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < n:
            raise SceneError(f"{field}[{k}]", f"particle index {i!r} is not in 0 ... {n - 1} "
                             f"(the scene has {n} particles).", "use indices from 0 to N - 1.")
        if i in seen:
            raise SceneError(f"{field}[{k}]", f"particle {i} is listed twice.",
                             "list each particle once.")
        seen.add(i)


def _check_per_particle_values(res: dict, field: str) -> None:
    """``forces`` (one per listed particle) need ``particles`` of the same length."""
    forces = res.get("forces")
    if forces is None:
        return
    particles = res.get("particles")
    if not isinstance(particles, list):
        raise SceneError(f"{field}.forces", "forces (one per particle) need the list of "
                         "particles they act on.", "add particles = [i, j, ...], or give one "
                         "force for all particles as force = [fx, fy, fz].")
    if len(forces) != len(particles):
        raise SceneError(f"{field}.forces", f"{len(forces)} forces for {len(particles)} "
                         "particles.", "give one [fx, fy, fz] per listed particle.")


def _check_columns(obj, field: str, seen: dict) -> None:
    """Two observables must not write the same sample column."""
    from ..simulation import BASE_COLUMNS

    try:
        cols = list(obj.columns())
    except Exception:  # leave it to the simulation to complain
        return
    for c in cols:
        other = seen.get(c, "the step counter" if c in BASE_COLUMNS else None)
        if other is not None:
            raise SceneError(f"{field}.type", f"{type(obj).__name__} writes the column "
                             f"{c!r}, which {other} writes already.",
                             "list each observable once.")
        seen[c] = field


def _default_observables(boundary: str) -> list[dict]:
    if boundary == "none":
        return [{"type": "diagnostics"}, {"type": "momentum"}]
    names = ["shear_rate", "stress"] + (["wall_stress"] if boundary == "walls" else []) + \
        ["diagnostics", "velocity_profile"]
    return [{"type": n} for n in names]


#: the longest run: step numbers and the time step * dt stay exact in float64 up to
#: here (and 2**53 steps of a microsecond would take 285 years)
MAX_STEPS = 2**53


def _check_count(value: int, field: str, low: int, what: str = "") -> None:
    if not low <= value <= MAX_STEPS:
        raise SceneError(field, f"must be from {low} to {MAX_STEPS:.3g}{what}, got {value}.")


def _resolve_run(raw, shear_rate: float) -> dict:
    run = _fixed_section(raw, "run")
    if "steps" in run and "strain" in run:
        raise SceneError("run", "give either steps or strain, not both.")
    if "steps" in run:
        if run["steps"] == 0:
            raise SceneError("run.steps", "must be >= 1, got 0 (a run of no steps).",
                             "give the number of steps to run, e.g. steps = 1000.")
        _check_count(run["steps"], "run.steps", 1)
    if "strain" in run:
        _finite(run["strain"], "run.strain", positive=True)
        if not shear_rate:
            raise SceneError("run.strain", "a run length in strain needs a shear rate.",
                             "set [flow] shear_rate, or give [run] steps instead.")
    if "threads" in run and run["threads"] < 1:
        raise SceneError("run.threads", f"must be >= 1, got {run['threads']}.",
                         "use 1 (the default) or the number of cores to use.")
    return run


def _resolve_output(raw) -> dict:
    out = _fixed_section(raw, "output")
    if out["sample_every"] < 1:
        raise SceneError("output.sample_every", "must be >= 1.")
    _check_count(out["sample_every"], "output.sample_every", 1)
    for key in ("trajectory_every", "checkpoint_every"):
        if out[key] < 0:
            raise SceneError(f"output.{key}", "must be >= 0 (0 = never).")
        _check_count(out[key], f"output.{key}", 0, " (0 = never)")
    f = out["steady_fraction"]
    if not (0.0 < f <= 1.0):
        raise SceneError("output.steady_fraction", f"must be in (0, 1], got {f}.")
    if "steady_strain" in out:
        _finite(out["steady_strain"], "output.steady_strain", non_negative=True)
    return out


def resolve(raw: Mapping, base_dir: Path) -> tuple[dict, dict]:
    """Validate a raw scene dict; return ``(resolved, arrays)``."""
    if not isinstance(raw, Mapping):
        raise SceneError("scene", f"expected a table of sections, got {type(raw).__name__}.")
    raw = dict(raw)
    for key in raw:
        if key not in S.ALL_TOP_LEVEL:
            raise S.unknown_key_error("", key, S.ALL_TOP_LEVEL)
    for key in S.TOP_LEVEL_TEXT:
        if key in raw and not isinstance(raw[key], str):
            raise SceneError(key, "expected a string.")
    arrays: dict = {}
    resolved: dict = {k: raw[k] for k in S.TOP_LEVEL_TEXT if k in raw}
    # the scene's scales: reduced numbers as written, or SI and the units it implies
    system = scene_units(raw)
    if system.si:
        resolved["units"] = system.record()

    box_d = _resolve_box(raw, system)
    boundary = box_d["boundary"]
    box = Box(lengths=box_d["lengths"], periodic_z=boundary != "walls")
    resolved["box"] = box_d

    flow = _fixed_section(raw, "flow", system=system)
    _finite(flow["shear_rate"], "flow.shear_rate")
    if boundary == "none" and flow["shear_rate"] != 0.0:
        raise SceneError("flow.shear_rate", "boundary = 'none' imposes no flow, but a shear "
                         "rate is given.", "use boundary = 'walls' or 'lees_edwards', or drop "
                         "the shear rate.")
    resolved["flow"] = flow

    fluid = _fixed_section(raw, "fluid", system=system)
    if "viscosity" in fluid:
        _finite(fluid["viscosity"], "fluid.viscosity", positive=True)
    resolved["fluid"] = fluid

    particles = _resolve_particles(raw, box, boundary, base_dir, arrays, system)
    resolved["particles"] = particles

    # interactions
    tables = raw.get("interactions", [])
    if isinstance(tables, Mapping):
        tables = [tables]
    if not isinstance(tables, list):
        raise SceneError("interactions", "expected [[interactions]] tables.")
    inter_res, inter_objs = [], []
    for k, table in enumerate(tables):
        field = f"interactions[{k}]"
        if not isinstance(table, Mapping):
            raise SceneError(field, f"expected a table, got {table!r}.")
        table = dict(table)
        cls = None
        if isinstance(table.get("type"), str) and table["type"] in REGISTRIES["interactions"]:
            cls = REGISTRIES["interactions"].get(table["type"])
        if cls is not None and boundary != "walls":
            if _is_wall_law(cls):
                raise SceneError(f"{field}.type", f"{table['type']!r} acts between particles and "
                                 f"walls, but boundary = {boundary!r} has no walls.",
                                 "remove it, or use boundary = 'walls'.")
            params, _ = component_parameters(cls)
            if "walls" in params and isinstance(params["walls"], bool):
                if table.get("walls") is True:
                    raise SceneError(f"{field}.walls", f"walls = true, but boundary = "
                                     f"{boundary!r} has no walls.", "drop it.")
                table["walls"] = False
        res, obj = resolve_component(field, "interactions", table,
                                     {"viscosity": fluid.get("viscosity")}, system=system)
        _check_particle_indices(res.get("particles"), arrays["n"], f"{field}.particles")
        _check_per_particle_values(res, field)
        inter_res.append(res)
        inter_objs.append(obj)
    resolved["interactions"] = inter_res

    # reach against the periodic lengths (minimum image)
    reach = max((it.pair_reach() for it in inter_objs), default=0.0) * float(arrays["radii"].max())
    for k, name in enumerate("xyz"):
        if (k < 2 or box.periodic_z) and reach and box.lengths[k] <= 2.0 * reach:
            raise SceneError("box.lengths", f"L{name} = {box.lengths[k]:g} is not larger than "
                             f"twice the interaction reach ({reach:g}); pairs would see two "
                             "images of each other.", f"make L{name} > {2 * reach:g}.")

    if "integrator" not in raw:
        raise SceneError("integrator", "the scene has no [integrator] section.",
                         "add [integrator] type = 'semi_implicit' and dt = ...")
    resolved["integrator"], _ = resolve_component("integrator", "integrators",
                                                  _section(raw, "integrator"),
                                                  default_type=S.DEFAULT_TYPES["integrator"],
                                                  system=system)
    resolved["neighbours"], _ = resolve_component("neighbours", "neighbours",
                                                  _section(raw, "neighbours"),
                                                  default_type=S.DEFAULT_TYPES["neighbours"],
                                                  system=system)

    output = _resolve_output(raw)
    obs_tables = raw.get("observables")
    if obs_tables is None:
        obs_tables = _default_observables(boundary)
    if isinstance(obs_tables, Mapping):
        obs_tables = [obs_tables]
    if not isinstance(obs_tables, list):
        raise SceneError("observables", "expected [[observables]] tables.")
    obs_res = []
    columns: dict = {}
    for k, table in enumerate(obs_tables):
        field = f"observables[{k}]"
        if isinstance(table, Mapping) and table.get("type") == "wall_stress" \
                and boundary != "walls":
            raise SceneError(f"{field}.type", f"wall_stress needs walls, but boundary = "
                             f"{boundary!r}.", "remove it or use boundary = 'walls'.")
        res, obj = resolve_component(field, "observables", table,
                                     {"every": output["sample_every"]}, system=system)
        _check_columns(obj, field, columns)
        obs_res.append(res)
    resolved["observables"] = obs_res

    resolved["run"] = _resolve_run(raw, flow["shear_rate"])
    resolved["output"] = output
    if system.deferred:  # a bare number an SI scene leaves ambiguous
        raise system.deferred[0]
    return resolved, arrays


# ---------------------------------------------------------------------------- entry


def _scene_text(path: Path) -> str:
    """The text of a scene file: UTF-8 (a UTF-8 byte-order mark is dropped); binary
    files and other encodings are SceneErrors saying so."""
    data = path.read_bytes()
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    for bom, name in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                      (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom):
            raise SceneError(path.name, f"the file is encoded as {name}; scene files must "
                             "be UTF-8.", f"save it as UTF-8 (e.g. iconv -f {name} -t UTF-8 "
                             f"{path.name} > scene.toml).")
    if b"\x00" in data[:4096]:
        utf16 = len(data) > 1 and data[1:2] == b"\x00" or data[:1] == b"\x00"
        raise SceneError(path.name, "the file is binary, not a text (TOML) scene file"
                         + (" (or UTF-16 text without a byte-order mark)" if utf16 else "")
                         + ".", "give the .toml scene file (UTF-8 text).")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(path.name, f"the file is not UTF-8 text (byte {exc.start} is "
                         f"0x{data[exc.start]:02x}).", "save it as UTF-8; if it is not a "
                         "scene file, give the .toml scene file instead.") from None


def read_toml(path: str | os.PathLike) -> dict:
    """Parse a TOML scene file (errors become SceneError naming the file)."""
    path = Path(path)
    try:
        is_dir, is_file, exists = path.is_dir(), path.is_file(), path.exists()
    except OSError as exc:  # a name too long, a loop of links, ...
        raise SceneError(str(path)[:100], f"cannot use this path: {exc.strerror or exc}.",
                         "give the path of a .toml scene file.") from None
    if exists and not is_dir and not is_file:
        raise SceneError(str(path), "is not a regular file (a device, pipe or socket).",
                         "give the path of a .toml scene file.")
    if is_dir:
        inside = sorted(p.name for p in path.glob("*.toml"))[:5]
        hint = (f"give one of the scene files in it ({', '.join(inside)})." if inside else
                "give the path of a .toml scene file.")
        raise SceneError(str(path), "is a folder, not a scene file.", hint)
    if not is_file:
        raise FileNotFoundError(f"scene file {path} does not exist")
    try:
        text = _scene_text(path)
    except OSError as exc:  # permission denied, an I/O error, ...
        raise SceneError(str(path), f"cannot read the file: {exc.strerror or exc}.",
                         "check that it is readable (ls -l).") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path.name, f"not valid TOML: {exc}.",
                         "check quotes, brackets and '=' signs near that line.") from None


def load_scene(source, base_dir: str | os.PathLike | None = None) -> Scene:
    """Read and validate a scene.

    Values given with SI units (strings such as ``"1 um"``) are converted to
    reduced units with the scene's own scales; bare numbers are reduced already
    (lengths in particle radii a). Every default is filled in.

    Parameters
    ----------
    source : path to a TOML file, a dict with the same structure, or a Scene
        (returned unchanged)
    base_dir : directory that relative file names refer to (default: the scene
        file's directory, or the working directory for a dict)

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For anything wrong in the scene; ``FileNotFoundError`` for a missing file.

    Examples
    --------
    >>> from lubdyn.scene import load_scene
    >>> scene = load_scene({"box": {"lengths": [20, 20, 10], "boundary": "walls"},
    ...                     "flow": {"shear_rate": 0.1},
    ...                     "particles": {"positions": [[10, 10, 5]], "radius": 1.0},
    ...                     "integrator": {"type": "euler", "dt": 0.01},
    ...                     "run": {"steps": 5}})
    >>> scene.boundary, scene.shear_rate, scene.box.periodic_z
    ('walls', 0.1, False)
    >>> load_scene({"box": {"size": -1}})  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    lubdyn.errors.SceneError: ...
    """
    if isinstance(source, Scene):
        return source
    path = None
    if isinstance(source, Mapping):
        raw = copy.deepcopy(dict(source))
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        name = raw.get("title") if isinstance(raw.get("title"), str) else "scene"
        name = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "scene"
    else:
        path = Path(source)
        raw = read_toml(path)
        base = Path(base_dir) if base_dir is not None else path.resolve().parent
        name = path.stem
    resolved, arrays = resolve(raw, base)
    return Scene(resolved=resolved, base_dir=base, source=path, name=name, arrays=arrays)

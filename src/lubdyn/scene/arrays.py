"""Stage 3 of loading a scene: per-particle arrays (positions, velocities, angular
velocities) given inline or read from files.

:func:`read_array` reads an (N, 3) array from an inline list (entries may carry
units) or a ``.csv/.txt/.dat/.tsv/.npy/.npz/.xyz`` file of bare numbers in reduced
units (positions in particle radii a).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..units import REDUCED, UnitSystem, to_reduced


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

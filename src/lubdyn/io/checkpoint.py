"""Checkpoints: uncompressed ``.npz`` archives written atomically, with a backup.

Layout of a checkpoint file: one ``.npy`` member per array plus ``__meta__``,
a 0-d unicode array holding the metadata as a JSON string. Saving keeps the
previous checkpoint as ``<path>.prev`` before the new one takes its place, so
that a single damaged file is never the only copy; :func:`load_checkpoint`
falls back to it with a warning.

Save sequence (each step atomic):

1. write ``<path>`` content to a temporary file, ``fsync``;
2. if ``<path>`` exists and is a valid archive, make it ``<path>.prev``
   (hard link + replace, or rename where links are unsupported);
3. replace ``<path>`` by the temporary file, ``fsync`` the directory.
"""

from __future__ import annotations

import json
import os
import warnings
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..box import Box
from ..errors import LubdynError
from ..state import State
from .atomic import _commit, _discard, _make_temp, fsync_dir, to_jsonable

__all__ = [
    "CheckpointError",
    "CheckpointFallbackWarning",
    "load_checkpoint",
    "load_state",
    "save_checkpoint",
    "save_state",
    "save_state_arrays",
    "state_from_arrays",
]

META_KEY = "__meta__"
STATE_PREFIX = "state_"


class CheckpointError(LubdynError, ValueError):
    """A checkpoint file is missing, truncated or otherwise unreadable.

    Examples
    --------
    >>> from lubdyn.io import CheckpointError
    >>> issubclass(CheckpointError, ValueError)  # a bad file is a bad value
    True
    """


class CheckpointFallbackWarning(RuntimeWarning):
    """The checkpoint was damaged and its backup ``<path>.prev`` was used instead."""


def _prev_path(path: Path) -> Path:
    return path.with_name(path.name + ".prev")


def _looks_valid(path: Path) -> bool:
    """Cheap integrity check: a readable zip whose members pass their CRC."""
    try:
        with zipfile.ZipFile(path) as zf:
            return zf.testzip() is None and f"{META_KEY}.npy" in zf.namelist()
    except (OSError, zipfile.BadZipFile, ValueError, EOFError):
        return False


def _rotate_to_prev(path: Path) -> None:
    prev = _prev_path(path)
    fd, tmp = _make_temp(prev)
    os.close(fd)
    os.unlink(tmp)
    try:
        os.link(path, tmp)
    except OSError:
        # No hard links here: fall back to a rename. Until the new file is in
        # place only <path>.prev exists, which load_checkpoint handles.
        os.replace(path, prev)
    else:
        try:
            os.replace(tmp, prev)
        except BaseException:
            _discard(tmp)
            raise
    fsync_dir(path.parent)


def save_checkpoint(path: str | os.PathLike, arrays: Mapping[str, np.ndarray],
                    meta: Mapping[str, Any] | None = None) -> None:
    """Write a checkpoint atomically, keeping the previous one as ``.prev``.

    Parameters
    ----------
    path : path-like
        Destination (conventionally ending in ``.npz``; the name is used as
        given).
    arrays : dict of str -> ndarray
        Arrays to store, bit-for-bit. Object arrays are refused because they
        would need pickling.
    meta : dict, optional
        JSON-serialisable metadata (numpy scalars and arrays are converted).

    Raises
    ------
    ValueError
        For a reserved or invalid key, or an object array.

    Examples
    --------
    >>> import pathlib, tempfile; d = pathlib.Path(tempfile.mkdtemp())
    >>> import numpy as np
    >>> from lubdyn.io import load_checkpoint, save_checkpoint
    >>> save_checkpoint(d / "c.npz", {"x": np.arange(3.0)}, {"step": 7})
    >>> arrays, meta = load_checkpoint(d / "c.npz")
    >>> arrays["x"].tolist(), meta["step"]
    ([0.0, 1.0, 2.0], 7)
    """
    path = Path(path)
    payload = {}
    for key, value in arrays.items():
        key = str(key)
        if key == META_KEY:
            raise ValueError(f"{META_KEY!r} is reserved for the metadata")
        if not key or "/" in key or "\\" in key:
            raise ValueError(f"invalid array name {key!r}")
        arr = np.asarray(value)
        if arr.dtype.hasobject:
            raise ValueError(f"array {key!r} has dtype object; checkpoints store plain arrays")
        payload[key] = arr
    meta_text = json.dumps(to_jsonable(dict(meta or {})), allow_nan=True)
    payload[META_KEY] = np.array(meta_text)

    fd, tmp = _make_temp(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)
            fh.flush()
            os.fsync(fh.fileno())
        if path.exists() and _looks_valid(path):
            _rotate_to_prev(path)
        _commit(tmp, path)
    except BaseException:
        _discard(tmp)
        raise


def _read(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    try:
        with np.load(path, allow_pickle=False) as archive:
            if META_KEY not in archive.files:
                raise CheckpointError(f"{path}: not a lubdyn checkpoint (no {META_KEY})")
            arrays = {k: archive[k] for k in archive.files if k != META_KEY}
            meta = json.loads(str(archive[META_KEY][()]))
    except CheckpointError:
        raise
    except FileNotFoundError as exc:
        raise CheckpointError(f"{path}: checkpoint file does not exist") from exc
    except Exception as exc:  # zipfile, numpy format and JSON errors alike
        raise CheckpointError(f"{path}: corrupt checkpoint ({type(exc).__name__}: {exc})") \
            from exc
    if not isinstance(meta, dict):
        raise CheckpointError(f"{path}: metadata is not a JSON object")
    return arrays, meta


def load_checkpoint(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a checkpoint, falling back to ``<path>.prev`` if it is damaged.

    Parameters
    ----------
    path : path-like
        Checkpoint written by :func:`save_checkpoint`.

    Returns
    -------
    arrays : dict of str -> ndarray
    meta : dict

    Raises
    ------
    CheckpointError
        (a ``ValueError``) if neither ``path`` nor ``<path>.prev`` can be read.

    Warns
    -----
    CheckpointFallbackWarning
        When the backup ``<path>.prev`` is used.

    Examples
    --------
    >>> import pathlib, tempfile; d = pathlib.Path(tempfile.mkdtemp())
    >>> import numpy as np
    >>> from lubdyn.io import load_checkpoint, save_checkpoint
    >>> save_checkpoint(d / "c.npz", {"x": np.ones(2)}, {"step": 1})
    >>> save_checkpoint(d / "c.npz", {"x": np.zeros(2)}, {"step": 2})  # the first is .prev
    >>> load_checkpoint(d / "c.npz")[1]["step"], (d / "c.npz.prev").exists()
    (2, True)
    """
    path = Path(path)
    try:
        return _read(path)
    except CheckpointError as primary:
        prev = _prev_path(path)
        if not prev.exists():
            raise CheckpointError(f"{primary} and no backup {prev.name} exists") from primary
        try:
            result = _read(prev)
        except CheckpointError as backup:
            raise CheckpointError(f"{primary}; the backup is unusable too: {backup}") \
                from primary
        warnings.warn(f"the checkpoint {path} is damaged ({primary}); using the previous "
                      f"checkpoint {prev.name} instead", CheckpointFallbackWarning,
                      stacklevel=2)
        return result


def save_state_arrays(state: State, prefix: str = STATE_PREFIX) -> dict[str, np.ndarray]:
    """Everything needed to rebuild ``state`` exactly, as a dict of arrays.

    Parameters
    ----------
    state : State
    prefix : str
        Prefix of every key (lets one checkpoint hold several states).

    Returns
    -------
    dict of str -> ndarray
        Copies of the particle arrays (``omegas`` and ``inertia`` only when
        not None) plus 0-d / small arrays for the box, time, step and
        Lees-Edwards offset. Pass it to :func:`save_checkpoint`.

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.io import save_state_arrays, state_from_arrays
    >>> st = State.from_arrays([[1.0, 1.0, 1.0]], [1.0], Box((5.0, 5.0, 5.0)))
    >>> arrays = save_state_arrays(st)
    >>> state_from_arrays(arrays).positions.tolist()
    [[1.0, 1.0, 1.0]]
    """
    out = {
        "positions": state.positions.copy(),
        "velocities": state.velocities.copy(),
        "radii": state.radii.copy(),
        "masses": state.masses.copy(),
        "box_lengths": np.asarray(state.box.lengths, dtype=np.float64),
        "periodic_z": np.array(bool(state.box.periodic_z)),
        "time": np.array(state.time, dtype=np.float64),
        "step": np.array(int(state.step), dtype=np.int64),
        "le_offset": np.array(state.le_offset, dtype=np.float64),
    }
    if state.omegas is not None:
        out["omegas"] = state.omegas.copy()
    if state.inertia is not None:
        out["inertia"] = np.asarray(state.inertia, dtype=np.float64).copy()
    return {prefix + k: v for k, v in out.items()}


def state_from_arrays(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None,
                      prefix: str = STATE_PREFIX) -> State:
    """Rebuild a :class:`State` from :func:`save_state_arrays` output.

    Parameters
    ----------
    arrays : dict of str -> ndarray
        As returned by :func:`save_state_arrays` or :func:`load_checkpoint`.
    meta : dict, optional
        Checkpoint metadata; not needed, accepted so that the output of
        :func:`load_checkpoint` can be passed straight through.
    prefix : str
        Key prefix used when saving.

    Returns
    -------
    State
        Bit-identical to the saved state.

    Raises
    ------
    CheckpointError
        If a required array is missing or has the wrong shape.

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.io import save_state_arrays, state_from_arrays
    >>> st = State.from_arrays([[1.0, 2.0, 3.0]], [0.5], Box((5.0, 5.0, 5.0)))
    >>> again = state_from_arrays(save_state_arrays(st))
    >>> again.radii.tolist(), again.box.lengths
    ([0.5], (5.0, 5.0, 5.0))
    """
    del meta

    def get(name, required=True):
        key = prefix + name
        if key not in arrays:
            if required:
                raise CheckpointError(f"checkpoint has no {key!r} array")
            return None
        return np.array(arrays[key], copy=True)

    try:
        lengths = get("box_lengths")
        box = Box(lengths=tuple(lengths.tolist()), periodic_z=bool(get("periodic_z")))
        return State(
            positions=get("positions"),
            velocities=get("velocities"),
            omegas=get("omegas", required=False),
            radii=get("radii"),
            masses=get("masses"),
            inertia=get("inertia", required=False),
            box=box,
            time=float(get("time")),
            step=int(get("step")),
            le_offset=float(get("le_offset")),
        )
    except CheckpointError:
        raise
    except (ValueError, TypeError) as exc:
        raise CheckpointError(f"checkpoint state arrays are inconsistent: {exc}") from exc


def save_state(path: str | os.PathLike, state: State,
               meta: Mapping[str, Any] | None = None,
               extra: Mapping[str, np.ndarray] | None = None) -> None:
    """Checkpoint a state (and optional extra arrays) in one call.

    Parameters
    ----------
    path : path-like
        Destination.
    state : State
    meta : dict, optional
        JSON metadata.
    extra : dict of str -> ndarray, optional
        Further arrays (e.g. integrator or observable accumulators); keys must
        not start with ``"state_"``.

    Examples
    --------
    >>> import pathlib, tempfile; d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn import Box, State
    >>> from lubdyn.io import load_state, save_state
    >>> st = State.from_arrays([[1.0, 1.0, 1.0]], [1.0], Box((5.0, 5.0, 5.0)))
    >>> save_state(d / "s.npz", st, meta={"note": "start"})
    >>> state, extra, meta = load_state(d / "s.npz")
    >>> state.n, meta["note"]
    (1, 'start')
    """
    arrays = save_state_arrays(state)
    for key, value in (extra or {}).items():
        if str(key).startswith(STATE_PREFIX):
            raise ValueError(f"extra array names must not start with {STATE_PREFIX!r}")
        arrays[str(key)] = value
    save_checkpoint(path, arrays, meta)


def load_state(path: str | os.PathLike) -> tuple[State, dict[str, np.ndarray], dict[str, Any]]:
    """Load a checkpoint written by :func:`save_state`.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    state : State
    extra : dict of str -> ndarray
        The non-state arrays.
    meta : dict

    Examples
    --------
    >>> import pathlib, tempfile; d = pathlib.Path(tempfile.mkdtemp())
    >>> import numpy as np
    >>> from lubdyn import Box, State
    >>> from lubdyn.io import load_state, save_state
    >>> st = State.from_arrays([[1.0, 1.0, 1.0]], [1.0], Box((5.0, 5.0, 5.0)))
    >>> save_state(d / "s.npz", st, extra={"gaps": np.array([0.1])})
    >>> state, extra, meta = load_state(d / "s.npz")
    >>> extra["gaps"].tolist()
    [0.1]
    """
    arrays, meta = load_checkpoint(path)
    state = state_from_arrays(arrays, meta)
    extra = {k: v for k, v in arrays.items() if not k.startswith(STATE_PREFIX)}
    return state, extra, meta

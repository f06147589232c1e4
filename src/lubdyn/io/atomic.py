"""Crash-safe file replacement.

Every writer here follows the same recipe: the new content goes into a
temporary file in the destination directory, which is flushed and
``fsync``-ed, then moved over the destination with :func:`os.replace` (an
atomic rename on POSIX and Windows), and finally the directory itself is
``fsync``-ed where the platform allows it so that the rename is durable.
An interruption at any point therefore leaves either the complete old file or
the complete new file at ``path``, never a mixture; at worst a stray hidden
temporary file (``.<name>.*.tmp``) remains next to it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "atomic_output",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "finite_or_null",
    "to_jsonable",
]


def _current_umask() -> int:
    # os.umask can only be read by setting it; do it once, at import time.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


def fsync_dir(directory: str | os.PathLike) -> None:
    """Flush a directory entry to disk, ignoring platforms that cannot.

    Parameters
    ----------
    directory : path-like
        Directory whose entries (e.g. a just-renamed file) should be durable.
    """
    try:
        fd = os.open(os.fspath(directory), os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def fsync_file(path: str | os.PathLike) -> None:
    """``fsync`` an existing file given by name.

    Parameters
    ----------
    path : path-like
        File to flush to stable storage.
    """
    with open(path, "rb+") as fh:
        os.fsync(fh.fileno())


def _target_mode(path: Path) -> int:
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        return 0o666 & ~_UMASK


def _make_temp(path: Path) -> tuple[int, Path]:
    directory = path.parent
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".tmp")
    return fd, Path(tmp)


def _commit(tmp: Path, path: Path) -> None:
    try:
        os.chmod(tmp, _target_mode(path))
    except OSError:
        pass
    os.replace(tmp, path)
    fsync_dir(path.parent)


def _discard(tmp: Path) -> None:
    with contextlib.suppress(OSError):
        os.unlink(tmp)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Give a temporary path that replaces ``path`` when the block succeeds.

    Use this for writers that want a file *name* (e.g. GSD or Parquet
    libraries). The temporary file exists (empty) when the block starts; on
    normal exit it is ``fsync``-ed and moved over ``path``; on an exception it
    is removed and ``path`` is untouched.

    Parameters
    ----------
    path : path-like
        Final destination.

    Yields
    ------
    pathlib.Path
        Temporary file in the same directory as ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn.io import atomic_path
    >>> with atomic_path(d / "out.bin") as tmp:
    ...     _ = tmp.write_bytes(b"data")
    >>> (d / "out.bin").read_bytes()
    b'data'
    """
    path = Path(path)
    fd, tmp = _make_temp(path)
    os.close(fd)
    try:
        yield tmp
        fsync_file(tmp)
        _commit(tmp, path)
    except BaseException:
        _discard(tmp)
        raise


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "wb",
                  encoding: str | None = None) -> Iterator[IO[Any]]:
    """Open a temporary file that atomically replaces ``path`` on success.

    Parameters
    ----------
    path : path-like
        Final destination.
    mode : {"wb", "w"}
        Binary or text mode.
    encoding : str, optional
        Text encoding (text mode only; UTF-8 when omitted).

    Yields
    ------
    file object
        Writable file; do not close it yourself.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn.io import atomic_output
    >>> with atomic_output(d / "out.txt", "w") as fh:
    ...     _ = fh.write("hello")
    >>> (d / "out.txt").read_text()
    'hello'
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}")
    path = Path(path)
    fd, tmp = _make_temp(path)
    try:
        if mode == "w":
            fh = os.fdopen(fd, "w", encoding=encoding or "utf-8", newline="")
        else:
            fh = os.fdopen(fd, "wb")
    except BaseException:
        os.close(fd)
        _discard(tmp)
        raise
    try:
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        _commit(tmp, path)
    except BaseException:
        _discard(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Replace ``path`` by ``data`` atomically and durably.

    Parameters
    ----------
    path : path-like
        Destination file; its directory must exist.
    data : bytes
        Complete new content.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn.io import atomic_write_bytes
    >>> atomic_write_bytes(d / "b.bin", b"x")
    >>> (d / "b.bin").read_bytes()
    b'x'
    """
    with atomic_output(path, "wb") as fh:
        fh.write(bytes(data))


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Replace ``path`` by ``text`` atomically and durably.

    Parameters
    ----------
    path : path-like
        Destination file; its directory must exist.
    text : str
        Complete new content (written verbatim, no newline translation).
    encoding : str
        Text encoding.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn.io import atomic_write_text
    >>> atomic_write_text(d / "t.txt", "eta_r = 2.5")
    >>> (d / "t.txt").read_text()
    'eta_r = 2.5'
    """
    atomic_write_bytes(path, text.encode(encoding))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy values (and paths, tuples, sets) to plain JSON types.

    Parameters
    ----------
    obj : object
        Nested structure of dicts, sequences, numbers, strings, numpy scalars
        or arrays.

    Returns
    -------
    object
        Same structure built from ``dict``, ``list``, ``str``, ``int``,
        ``float``, ``bool`` and ``None`` only. Dictionary keys are converted
        the same way and must end up as ``str``, ``int``, ``float``, ``bool``
        or ``None`` (which :func:`json.dumps` turns into strings).

    Raises
    ------
    TypeError
        For an object without a JSON representation.

    Examples
    --------
    >>> import numpy as np
    >>> from lubdyn.io import to_jsonable
    >>> to_jsonable({"n": np.int64(3), "x": np.array([0.5, 1.0]), "t": (1, 2)})
    {'n': 3, 'x': [0.5, 1.0], 't': [1, 2]}
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, (int, float)):
        return obj
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            key = to_jsonable(k)
            if not isinstance(key, (str, int, float, bool)) and key is not None:
                raise TypeError(f"cannot use {k!r} as a JSON object key")
            out[key] = to_jsonable(v)
        return out
    if isinstance(obj, (list, tuple, set, frozenset)):
        items = sorted(obj, key=repr) if isinstance(obj, (set, frozenset)) else obj
        return [to_jsonable(v) for v in items]
    if isinstance(obj, complex):
        raise TypeError("complex numbers have no JSON representation")
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable")


def finite_or_null(obj: Any) -> Any:
    """The same JSON-like structure with every NaN or infinite float replaced by None
    (``null``), which every JSON reader accepts; bare ``NaN`` is not JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [finite_or_null(v) for v in obj]
    return obj


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write ``obj`` as indented, standard JSON, replacing ``path`` atomically.

    Parameters
    ----------
    path : path-like
        Destination file.
    obj : object
        JSON-like structure; numpy scalars and arrays are converted with
        :func:`to_jsonable`. Non-finite floats (NaN, infinities) are written as
        ``null``, so that the file is valid JSON for every reader.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> import json
    >>> import numpy as np
    >>> from lubdyn.io import atomic_write_json
    >>> atomic_write_json(d / "s.json", {"eta_r": np.float64(2.5), "bad": float("nan")})
    >>> json.loads((d / "s.json").read_text())
    {'eta_r': 2.5, 'bad': None}
    """
    text = json.dumps(finite_or_null(to_jsonable(obj)), indent=2, allow_nan=False) + "\n"
    atomic_write_text(path, text)

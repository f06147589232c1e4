"""Stage 1 of loading a scene: the TOML file to a plain dict.

:func:`read_toml` reads a UTF-8 scene file (a byte-order mark is dropped) and parses
it; a folder, a device, a binary file, another encoding or invalid TOML is a
:class:`~lubdyn.errors.SceneError` naming the file.
"""

from __future__ import annotations

import os
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..errors import SceneError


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

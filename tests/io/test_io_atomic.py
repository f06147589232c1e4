import json
import os

import numpy as np
import pytest

from lubdyn.io import atomic_write_bytes, atomic_write_json, atomic_write_text


def _leftovers(directory):
    return [p for p in os.listdir(directory) if p.endswith(".tmp")]


def test_bytes_and_text_content(tmp_path):
    p = tmp_path / "a.bin"
    atomic_write_bytes(p, b"\x00\x01abc")
    assert p.read_bytes() == b"\x00\x01abc"
    atomic_write_text(p, "héllo\nworld\n")
    assert p.read_text(encoding="utf-8") == "héllo\nworld\n"
    assert _leftovers(tmp_path) == []


def test_json_converts_numpy(tmp_path):
    p = tmp_path / "m.json"
    obj = {"n": np.int64(3), "x": np.float32(0.5), "a": np.arange(3), "flag": np.bool_(True),
           "nested": [np.float64(1.25), (1, 2)]}
    atomic_write_json(p, obj)
    back = json.loads(p.read_text())
    assert back == {"n": 3, "x": 0.5, "a": [0, 1, 2], "flag": True, "nested": [1.25, [1, 2]]}
    assert p.read_text().startswith("{\n  ")  # indent 2
    assert _leftovers(tmp_path) == []


def test_crash_during_replace_keeps_old_file(tmp_path, monkeypatch):
    p = tmp_path / "state.json"
    atomic_write_text(p, "old")

    def boom(*args, **kwargs):
        raise OSError("simulated crash")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="simulated crash"):
        atomic_write_text(p, "new content")
    monkeypatch.undo()
    assert p.read_text() == "old"
    assert _leftovers(tmp_path) == []


def test_crash_while_writing_keeps_old_file(tmp_path, monkeypatch):
    p = tmp_path / "f.txt"
    atomic_write_text(p, "old")

    def failing_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(OSError):
        atomic_write_bytes(p, b"x" * 1000)
    monkeypatch.undo()
    assert p.read_text() == "old"
    assert _leftovers(tmp_path) == []


def test_existing_permissions_kept(tmp_path):
    p = tmp_path / "perm.txt"
    p.write_text("x")
    os.chmod(p, 0o640)
    atomic_write_text(p, "y")
    assert (os.stat(p).st_mode & 0o777) == 0o640

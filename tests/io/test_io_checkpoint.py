import numpy as np
import pytest

from lubdyn.box import Box
from lubdyn.io import (
    CheckpointError,
    load_checkpoint,
    load_state,
    save_checkpoint,
    save_state,
    save_state_arrays,
    state_from_arrays,
)
from lubdyn.state import State


def _state(rotation, seed=0):
    rng = np.random.default_rng(seed)
    box = Box((7.5, 6.25, 9.1), periodic_z=True)
    s = State.from_arrays(rng.uniform(0, 6, (6, 3)), radii=rng.uniform(0.9, 1.1, 6), box=box,
                          velocities=rng.standard_normal((6, 3)), rotation=rotation)
    if rotation:
        s.omegas[:] = rng.standard_normal((6, 3))
    s.time = 0.1 + 0.2  # not exactly representable
    s.step = 123456789
    s.le_offset = 1 / 3
    return s


def _assert_same(a, b):
    for name in ("positions", "velocities", "radii", "masses"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x.view(np.uint64), y.view(np.uint64))
    for name in ("omegas", "inertia"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None)
        if x is not None:
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64))
    assert a.box == b.box
    assert a.time == b.time and a.step == b.step and a.le_offset == b.le_offset
    assert type(b.step) is int and type(b.time) is float


@pytest.mark.parametrize("rotation", [True, False])
def test_state_round_trip(tmp_path, rotation):
    s = _state(rotation)
    path = tmp_path / "ck.npz"
    save_checkpoint(path, save_state_arrays(s), {"scene": "x", "n": np.int64(6)})
    arrays, meta = load_checkpoint(path)
    assert meta == {"scene": "x", "n": 6}
    _assert_same(s, state_from_arrays(arrays, meta))
    if not rotation:
        assert "state_omegas" not in arrays


def test_save_state_with_extra(tmp_path):
    s = _state(True)
    path = tmp_path / "ck.npz"
    save_state(path, s, meta={"a": 1}, extra={"acc": np.arange(4.0)})
    s2, extra, meta = load_state(path)
    _assert_same(s, s2)
    assert np.array_equal(extra["acc"], np.arange(4.0)) and meta == {"a": 1}


def test_prev_kept_and_fallback(tmp_path):
    path = tmp_path / "ck.npz"
    s1, s2 = _state(True, 1), _state(True, 2)
    s2.step = 2
    save_checkpoint(path, save_state_arrays(s1), {"k": 1})
    save_checkpoint(path, save_state_arrays(s2), {"k": 2})
    prev = tmp_path / "ck.npz.prev"
    assert prev.exists()
    assert load_checkpoint(path)[1] == {"k": 2}
    # corrupt the newest checkpoint in place
    data = bytearray(path.read_bytes())
    data[len(data) // 2: len(data) // 2 + 64] = b"\xff" * 64
    path.write_bytes(bytes(data))
    with pytest.warns(RuntimeWarning, match="previous checkpoint"):
        arrays, meta = load_checkpoint(path)
    assert meta == {"k": 1}
    _assert_same(s1, state_from_arrays(arrays, meta))
    # saving again over a corrupt file keeps the good backup
    save_checkpoint(path, save_state_arrays(s2), {"k": 3})
    assert load_checkpoint(prev)[1] == {"k": 1}
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_missing_and_truncated(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_checkpoint(tmp_path / "nope.npz")
    path = tmp_path / "ck.npz"
    save_checkpoint(path, {"a": np.arange(1000.0)}, {})
    path.write_bytes(path.read_bytes()[:300])
    with pytest.raises(CheckpointError, match="corrupt"):
        load_checkpoint(path)
    with pytest.raises(ValueError):
        save_checkpoint(path, {"__meta__": np.zeros(1)}, {})

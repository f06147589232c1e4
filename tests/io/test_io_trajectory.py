import gsd.hoomd
import numpy as np

from lubdyn.box import Box
from lubdyn.io import TrajectoryWriter, read_frames, truncate_trajectory
from lubdyn.state import State

BOX = Box((10.0, 8.0, 12.0), periodic_z=False)


def _state(rng, step, rotation=True):
    n = 5
    pos = rng.uniform(0, 1, (n, 3)) * BOX.array
    s = State.from_arrays(pos, radii=rng.uniform(0.9, 1.1, n), box=BOX,
                          velocities=rng.standard_normal((n, 3)), rotation=rotation)
    if rotation:
        s.omegas[:] = rng.standard_normal((n, 3))
    s.step, s.time = step, 0.01 * step
    return s


def _write(path, states, mode="w"):
    with TrajectoryWriter(path, BOX, states[0].radii, mode=mode) as w:
        for s in states:
            w.write(s)


def test_write_and_read(tmp_path):
    rng = np.random.default_rng(0)
    states = [_state(rng, k * 100) for k in range(3)]
    for s in states[1:]:
        s.radii[:] = states[0].radii
    path = tmp_path / "t.gsd"
    _write(path, states)
    frames = read_frames(path)
    assert [f[0] for f in frames] == [0, 100, 200]
    for (_step, pos, vel), s in zip(frames, states, strict=True):
        assert pos.dtype == np.float64
        np.testing.assert_allclose(pos, s.positions, rtol=0, atol=1e-5)
        np.testing.assert_allclose(vel, s.velocities, rtol=1e-6, atol=1e-6)
    with gsd.hoomd.open(str(path), "r") as traj:
        assert len(traj) == 3
        f = traj[1]
        assert f.configuration.step == 100
        np.testing.assert_allclose(f.configuration.box, [10, 8, 12, 0, 0, 0])
        assert f.particles.N == 5 and list(f.particles.types) == ["A"]
        np.testing.assert_allclose(f.particles.diameter, 2 * states[0].radii, rtol=1e-6)
        assert f.particles.position.dtype == np.float32
        half = np.array([5.0, 4.0, 6.0], np.float32)
        assert np.all(f.particles.position >= -half) and np.all(f.particles.position < half)
        np.testing.assert_allclose(f.log["particles/omega"], states[1].omegas, rtol=1e-6)
        np.testing.assert_allclose(f.log["lubdyn/time"], [1.0])


def test_positions_at_box_edge_stay_inside(tmp_path):
    rng = np.random.default_rng(5)
    s = _state(rng, 0, rotation=False)
    s.positions[0] = np.nextafter(BOX.array, 0)  # just below L: rounds to L/2 in float32
    path = tmp_path / "edge.gsd"
    _write(path, [s])
    with gsd.hoomd.open(str(path), "r") as traj:
        p = traj[0].particles.position
        assert np.all(p < np.array([5.0, 4.0, 6.0], np.float32))
        assert "particles/omega" not in traj[0].log


def test_truncate_and_append(tmp_path):
    rng = np.random.default_rng(1)
    states = [_state(rng, k * 10) for k in range(5)]
    for s in states[1:]:
        s.radii[:] = states[0].radii
    path = tmp_path / "t.gsd"
    _write(path, states)
    assert truncate_trajectory(path, 25) == 3
    assert [f[0] for f in read_frames(path)] == [0, 10, 20]
    assert TrajectoryWriter.truncate_after(path, 20) == 3
    extra = [_state(rng, 30), _state(rng, 40)]
    for s in extra:
        s.radii[:] = states[0].radii
    _write(path, extra, mode="a")
    frames = read_frames(path)
    assert [f[0] for f in frames] == [0, 10, 20, 30, 40]
    np.testing.assert_allclose(frames[1][1], states[1].positions, atol=1e-5)
    np.testing.assert_allclose(frames[4][1], extra[1].positions, atol=1e-5)
    with gsd.hoomd.open(str(path), "r") as traj:
        np.testing.assert_allclose(traj[3].log["lubdyn/time"], [0.3])
        np.testing.assert_allclose(traj[2].particles.diameter, 2 * states[0].radii, rtol=1e-6)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]

"""GSD trajectories in the HOOMD schema (readable by OVITO, freud, MDAnalysis).

lubdyn boxes span ``[0, L)``; HOOMD boxes are centred on the origin, so
positions are stored shifted by ``-L/2`` and shifted back by
:func:`read_frames`. Per frame the writer stores

* ``configuration/step`` and ``configuration/box = [Lx, Ly, Lz, 0, 0, 0]``,
* ``particles/N``, ``particles/types = ['A']``, ``particles/position``
  (float32), ``particles/velocity``, ``particles/diameter = 2 a``,
* ``log/particles/omega`` (float32, only when rotation is simulated),
* ``log/lubdyn/time`` and ``log/lubdyn/le_offset`` (float64).

The Lees-Edwards offset is not encoded as a box tilt: the HOOMD box stays
orthorhombic and ``log/lubdyn/le_offset`` records the image displacement.
"""

from __future__ import annotations

import os
from pathlib import Path

import gsd.hoomd
import numpy as np

from ..box import Box
from ..state import State
from .atomic import atomic_path

__all__ = ["TrajectoryWriter", "read_frames", "truncate_after", "truncate_trajectory"]


def _hoomd_positions(positions: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Shift to the centred HOOMD box and convert to float32.

    A coordinate just below ``L/2`` can round up to exactly ``L/2`` in single
    precision, which HOOMD readers consider outside the box; such rounding
    artefacts are moved to the next float32 below ``L/2``.
    """
    half = 0.5 * lengths
    shifted = positions - half
    out = shifted.astype(np.float32)
    half32 = half.astype(np.float32)
    bad = (out >= half32) & (shifted < half)
    if np.any(bad):
        below = np.nextafter(half32, np.float32(-np.inf)).astype(np.float32)
        out = np.where(bad, np.broadcast_to(below, out.shape), out)
    return out


class TrajectoryWriter:
    """Append frames of a :class:`~lubdyn.state.State` to a GSD file.

    Parameters
    ----------
    path : path-like
        GSD file.
    box : Box
        Simulation box of the run (frames record the box of each state).
    radii : array_like, shape (N,)
        Particle radii; stored as ``particles/diameter``.
    mode : {"w", "a"}
        ``"w"`` creates or overwrites, ``"a"`` appends to an existing file
        (creating it if needed), e.g. after :func:`truncate_trajectory` when
        resuming.
    flush : bool
        Flush the GSD index after every frame, so that a crash loses at most
        the frame being written.

    Examples
    --------
    >>> with TrajectoryWriter("run.gsd", state.box, state.radii) as traj:  # doctest: +SKIP
    ...     traj.write(state)
    """

    def __init__(self, path: str | os.PathLike, box: Box, radii, mode: str = "w",
                 flush: bool = True):
        if mode not in ("w", "a"):
            raise ValueError(f"mode must be 'w' or 'a', got {mode!r}")
        self.path = Path(path)
        self.box = box
        self.radii = np.ascontiguousarray(radii, dtype=np.float64)
        if self.radii.ndim != 1:
            raise ValueError(f"radii must be a 1-d array, got shape {self.radii.shape}")
        self.flush_each_frame = bool(flush)
        self._file = gsd.hoomd.open(os.fspath(self.path), mode)

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._file is None

    def __len__(self) -> int:
        return 0 if self._file is None else len(self._file)

    def write(self, state: State) -> None:
        """Append one frame.

        Parameters
        ----------
        state : State
            Current state; its particle number must match ``radii``. The
            frame records ``state.box`` (normally the box given at
            construction).
        """
        if self._file is None:
            raise ValueError("write to a closed TrajectoryWriter")
        n = state.n
        if n != self.radii.shape[0]:
            raise ValueError(f"state has {n} particles, the trajectory {self.radii.shape[0]}")
        lengths = state.box.array
        frame = gsd.hoomd.Frame()
        frame.configuration.step = int(state.step)
        frame.configuration.dimensions = 3
        frame.configuration.box = [lengths[0], lengths[1], lengths[2], 0.0, 0.0, 0.0]
        frame.particles.N = n
        frame.particles.types = ["A"]
        frame.particles.typeid = np.zeros(n, dtype=np.uint32)
        frame.particles.position = _hoomd_positions(state.positions, lengths)
        frame.particles.velocity = state.velocities.astype(np.float32)
        frame.particles.diameter = (2.0 * self.radii).astype(np.float32)
        if state.omegas is not None:
            frame.log["particles/omega"] = state.omegas.astype(np.float32)
        frame.log["lubdyn/time"] = np.array([state.time], dtype=np.float64)
        frame.log["lubdyn/le_offset"] = np.array([state.le_offset], dtype=np.float64)
        self._file.append(frame)
        if self.flush_each_frame:
            self._file.flush()

    def flush(self) -> None:
        """Write buffered frames and the index to the file."""
        if self._file is not None:
            self._file.flush()

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None

    @staticmethod
    def truncate_after(path: str | os.PathLike, step: int) -> int:
        """Keep only frames with ``step <= step``; see :func:`truncate_trajectory`.

        Parameters
        ----------
        path : path-like
            GSD file (close any writer on it first).
        step : int
            Last step to keep.

        Returns
        -------
        int
            Number of frames kept.
        """
        return truncate_trajectory(path, step)

    def __enter__(self) -> TrajectoryWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


def truncate_trajectory(path: str | os.PathLike, step: int) -> int:
    """Keep only the frames with ``configuration.step <= step``.

    The file is rewritten into a temporary file that then replaces ``path``
    atomically, so an interruption leaves the original trajectory intact.

    Parameters
    ----------
    path : path-like
        GSD file written by :class:`TrajectoryWriter`.
    step : int
        Last step to keep.

    Returns
    -------
    int
        Number of frames kept.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn import Box, State
    >>> from lubdyn.io import TrajectoryWriter, read_frames, truncate_trajectory
    >>> st = State.from_arrays([[1.0, 1.0, 1.0]], [1.0], Box((5.0, 5.0, 5.0)))
    >>> with TrajectoryWriter(d / "t.gsd", st.box, st.radii) as traj:
    ...     for step in (0, 10, 20):
    ...         st.step = step
    ...         traj.write(st)
    >>> truncate_trajectory(d / "t.gsd", 10), [f[0] for f in read_frames(d / "t.gsd")]
    (2, [0, 10])
    """
    path = Path(path)
    kept = 0
    with atomic_path(path) as tmp:
        with gsd.hoomd.open(os.fspath(path), "r") as src, \
                gsd.hoomd.open(os.fspath(tmp), "w") as dst:
            for frame in src:
                if int(frame.configuration.step) <= step:
                    dst.append(frame)
                    kept += 1
    return kept


def read_frames(path: str | os.PathLike) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """Read all frames back in lubdyn coordinates.

    Parameters
    ----------
    path : path-like
        GSD file.

    Returns
    -------
    list of (int, ndarray, ndarray)
        ``(step, positions, velocities)`` per frame; positions are float64
        in box coordinates ``[0, L)`` (up to single-precision rounding),
        velocities float64.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> from lubdyn import Box, State
    >>> from lubdyn.io import TrajectoryWriter, read_frames
    >>> st = State.from_arrays([[1.0, 2.0, 3.0]], [1.0], Box((5.0, 5.0, 5.0)))
    >>> with TrajectoryWriter(d / "t.gsd", st.box, st.radii) as traj:
    ...     traj.write(st)
    >>> step, positions, velocities = read_frames(d / "t.gsd")[0]
    >>> step, positions.tolist(), velocities.tolist()
    (0, [[1.0, 2.0, 3.0]], [[0.0, 0.0, 0.0]])
    """
    out = []
    with gsd.hoomd.open(os.fspath(path), "r") as traj:
        for frame in traj:
            lengths = np.asarray(frame.configuration.box[:3], dtype=np.float64)
            pos = frame.particles.position.astype(np.float64) + 0.5 * lengths
            vel = frame.particles.velocity.astype(np.float64)
            out.append((int(frame.configuration.step), pos, vel))
    return out


#: Alias of :func:`truncate_trajectory` (module-level spelling used by resume code).
truncate_after = truncate_trajectory

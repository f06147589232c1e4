"""The kernel layer: every numba kernel of a time step, serial and parallel.

This package is the bottom layer of lubdyn: it imports only numpy, numba, the
standard library and its own modules, never anything of lubdyn above it (the
import contract in ``pyproject.toml`` enforces it). Each module owns one part of
a step and holds every serial kernel with its parallel variant beside it:

:mod:`~lubdyn.kernels.schedule`
    thread configuration, equal pieces, the slab-and-colour phases of a pass over
    the pair list, and :class:`~lubdyn.kernels.schedule.PieceExecutor` (a law's
    per-pair kernel on pieces of the pair list, concurrently).
:mod:`~lubdyn.kernels.geometry`
    minimum image, active pairs, wall pairs, smallest gaps.
:mod:`~lubdyn.kernels.pair_pass`
    one Gauss-Seidel pass of the exact backward-Euler pair and wall updates.
:mod:`~lubdyn.kernels.forces`
    explicit pair and wall forces of the pair form, largest stiffness.
:mod:`~lubdyn.kernels.gap_limit`
    the gap limiter's projection passes.
:mod:`~lubdyn.kernels.motion`
    position updates with periodic wrapping, velocity kicks.
``lubdyn.kernels.neighbours``
    displacement check, list order (slabs and edge colours).
:mod:`~lubdyn.kernels.convergence`
    the iteration's convergence norm (largest velocity change of a pass).
:mod:`~lubdyn.kernels.records`
    the typed records the kernels take (pairs, coefficients, bodies, walls, box,
    candidates, schedule, pass scalars, force sums): the one definition of their
    fields, order and units.

Kernels take records: a kernel's arguments are its count (``nt`` first for a
parallel kernel), its records (called as plain tuples, the fast path of numba's
dispatch) and the few scalars and outputs that belong to none; no kernel takes
more than about ten.

Every parallel kernel returns bit for bit what its serial kernel returns, for any
number of threads (see :mod:`~lubdyn.kernels.schedule`). All arrays are float64
(indices int64) in reduced units. Each kernel's NumPy reference is in
:mod:`lubdyn.testing.reference` or beside the code that uses it.
"""

"""The paper's semi-implicit scheme, as published (paper Sec. 3).

One step of ``dt`` is split into ``n`` sub-steps of ``dt/n``, each a single
Gauss-Seidel pass of the exact pair updates over the pairs and then the wall
pairs; ``n`` is chosen every step by the paper's test of Eq. (30): the velocities
after ``n`` and ``n/2`` passes agree to the relative L2 tolerance ``eps``
(``control = "published"``), and the repulsion is integrated explicitly
(``implicit_repulsion = false``). Those are the defaults here; every parameter
of :class:`~lubdyn.integrators.semi_implicit.SemiImplicit` may still be set
(e.g. ``control = "monitored"``: the same test run as an occasional check, at
about half the cost per step; ``implicit_repulsion = true``).

This scheme carries splitting errors of 0.2-3 % in eta_r and needs dt ~ 1e-4 on
the paper's scenes (docs/accuracy-cost.md); lubdyn's default ``semi_implicit``
(the iterated single sub-step) does not. The gap limiter, lubdyn's last line of
defence, stays on (``gap_limit = 0`` switches it off); in resolved runs it never
acts.
"""

from __future__ import annotations

from .pass_control import PassControl
from .semi_implicit import SemiImplicit


class SemiImplicitPaper(SemiImplicit):
    """The paper's sub-stepped semi-implicit scheme with its published pass control.

    Parameters are those of :class:`SemiImplicit` (``dt`` [time], ``tolerance``
    [dimensionless], ...); only the defaults differ: ``control = "published"``,
    ``iterations = 1`` (one pass per sub-step), ``implicit_repulsion = False``,
    ``tolerance = 1e-3``, ``max_sweeps = 1024``,
    ``warm_start = False``.

    Examples
    --------
    >>> from lubdyn.integrators import SemiImplicitPaper
    >>> paper = SemiImplicitPaper(dt=1e-4)   # dt [time]
    >>> paper.control.name, paper.iterations, paper.implicit_repulsion
    ('published', 1, False)
    """

    def __init__(self, dt: float, tolerance: float = 1e-3, max_sweeps: int = 1024,
                 control: str | PassControl = "published", implicit_repulsion: bool = False,
                 n_sweep: int = 1, picard_tolerance: float = 1e-6, max_picard: int = 50,
                 max_interval: int = 64, velocity_scale: float | None = None,
                 gap_limit: float = 0.5, iterations: int = 1,
                 iteration_tolerance: float | None = None, relaxation: float = 1.4,
                 gap_aware: bool = True, warm_start: bool = False):
        super().__init__(dt, tolerance=tolerance, max_sweeps=max_sweeps, control=control,
                         implicit_repulsion=implicit_repulsion, n_sweep=n_sweep,
                         picard_tolerance=picard_tolerance, max_picard=max_picard,
                         max_interval=max_interval, velocity_scale=velocity_scale,
                         gap_limit=gap_limit, iterations=iterations,
                         iteration_tolerance=iteration_tolerance, relaxation=relaxation,
                         gap_aware=gap_aware, warm_start=warm_start)

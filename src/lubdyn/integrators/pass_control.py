"""How many passes (sub-steps of one Gauss-Seidel pass each) a semi-implicit step uses.

(This module was ``sweep_control``; "sweep" now means only a parameter sweep. The
scene keys ``n_sweep`` and ``max_sweeps`` and the ``n_sweep`` output column keep
their names.)

All controls compare velocities obtained from the same start-of-step state with
``n`` and ``n/2`` passes through the relative L2 differences of Eq. (30),

    e_v = |V^(n) - V^(n/2)| / |V^(n)|,   e_w likewise for the angular velocities,

and accept ``n`` when both are below the tolerance.

:class:`PublishedControl`
    The paper's scheme, every step: at ``n = 1`` it computes 1 and 2 passes (three
    passes of work to keep one); it halves ``n`` while the comparison passes and
    doubles it until it does.
:class:`MonitoredControl`
    The same test, but run as a *check*: after a passing check the control uses
    the accepted ``n`` for the following steps without re-testing, for an
    interval that doubles after every check passing with a margin (``e < tol/4``)
    up to ``max_interval``, and drops to 1 when a check comes close (``e > tol/2``)
    or fails. A check is also forced at once when the stiffest pair resistance
    ``max(h K_n (1/m_i + 1/m_j))`` has grown by more than ``trigger`` since the last
    check, so a pair closing in never runs unchecked. At the checks the criterion
    is exactly the published one; between them ``n`` is that of a passed check on a
    configuration whose stiffness has not grown beyond ``trigger``.
:class:`FixedControl` (the default of ``SemiImplicit``)
    A fixed number of passes, no test; with one pass per step iterated to the
    coupled solution (``iterations = 30``) it is lubdyn's default step.
"""

from __future__ import annotations

import math

import numpy as np


def relative_l2(a: np.ndarray, b: np.ndarray, floor: float = 0.0) -> float:
    den = max(float(np.sqrt(np.sum(a * a))), floor)
    num = float(np.sqrt(np.sum((a - b) ** 2)))
    if den == 0.0:
        return 0.0 if num == 0.0 else math.inf
    return num / den


class _Result:
    __slots__ = ("n", "v", "w", "extra")

    def __init__(self, n, v, w, extra):
        self.n = n
        self.v = v
        self.w = w
        self.extra = extra


def _errors(fine: _Result, coarse: _Result, vfloor=0.0, wfloor=0.0) -> tuple[float, float]:
    ev = relative_l2(fine.v, coarse.v, vfloor)
    ew = 0.0 if fine.w is None else relative_l2(fine.w, coarse.w, wfloor)
    return ev, ew


class PassControl:
    """Base of the pass controls: choose ``n``, the passes of sub-step ``dt/n``.

    Parameters
    ----------
    tolerance : the relative L2 tolerance eps of Eq. (30) [dimensionless]
    max_sweeps : largest ``n`` (scene key name kept)

    Examples
    --------
    >>> from lubdyn.integrators.pass_control import FixedControl
    >>> c = FixedControl(2)
    >>> res, spent, checked = c.solve(lambda n: (n, None, None), 0.0)
    >>> res.n, spent, checked
    (2, 2, False)
    """

    name = ""

    def __init__(self, tolerance: float = 1e-3, max_sweeps: int = 1024):
        if not (tolerance > 0 and math.isfinite(tolerance)):
            raise ValueError(f"tolerance must be positive, got {tolerance!r}")
        if int(max_sweeps) < 1:
            raise ValueError(f"max_sweeps must be >= 1, got {max_sweeps!r}")
        self.tolerance = float(tolerance)
        self.max_sweeps = int(max_sweeps)
        self.n = 1
        self.last_error = (math.nan, math.nan)
        self.velocity_floor = 0.0   # absolute floors of the norms' denominators
        self.omega_floor = 0.0

    def solve(self, run, stiffness: float):
        """Return (result, passes spent, checked); ``run(n)`` solves with ``n``
        passes and returns ``(v, w, extra)``."""
        raise NotImplementedError

    def _published(self, run):
        tol = self.tolerance
        n = max(1, min(self.n, self.max_sweeps))
        spent = 0
        if n >= 2:
            hi = _Result(n, *run(n))
            lo = _Result(n // 2, *run(n // 2))
            spent += n + n // 2
        else:
            lo = _Result(1, *run(1))
            hi = _Result(2, *run(2))
            spent += 3
        ev, ew = _errors(hi, lo, self.velocity_floor, self.omega_floor)
        if ev < tol and ew < tol:
            keep = lo
            self.last_error = (ev, ew)
            while keep.n >= 2:
                c = _Result(keep.n // 2, *run(keep.n // 2))
                spent += c.n
                cv, cw = _errors(keep, c, self.velocity_floor, self.omega_floor)
                if cv < tol and cw < tol:
                    keep = c
                    self.last_error = (cv, cw)
                else:
                    break
        else:
            keep = hi
            self.last_error = (ev, ew)
            while keep.n < self.max_sweeps:
                c = _Result(2 * keep.n, *run(2 * keep.n))
                spent += c.n
                ev, ew = _errors(c, keep, self.velocity_floor, self.omega_floor)
                keep = c
                self.last_error = (ev, ew)
                if ev < tol and ew < tol:
                    break
        self.n = keep.n
        return keep, spent

    def state_dict(self) -> dict:
        return {"n": self.n}

    def load_state_dict(self, d: dict) -> None:
        self.n = int(d.get("n", self.n))

    def describe(self) -> dict:
        return {"type": self.name, "tolerance": self.tolerance, "max_sweeps": self.max_sweeps}


class PublishedControl(PassControl):
    name = "published"

    def solve(self, run, stiffness: float):
        keep, spent = self._published(run)
        return keep, spent, True


class MonitoredControl(PassControl):
    name = "monitored"

    def __init__(self, tolerance: float = 1e-3, max_sweeps: int = 1024,
                 max_interval: int = 64, trigger: float = 1.5):
        super().__init__(tolerance, max_sweeps)
        if int(max_interval) < 1:
            raise ValueError("max_interval must be >= 1")
        if not trigger > 1:
            raise ValueError("trigger must exceed 1")
        self.max_interval = int(max_interval)
        self.trigger = float(trigger)
        self.interval = 1
        self.countdown = 0
        self.stiffness_at_check = 0.0

    def solve(self, run, stiffness: float):
        due = self.countdown <= 0 or stiffness > self.trigger * self.stiffness_at_check
        if not due:
            self.countdown -= 1
            res = _Result(self.n, *run(self.n))
            return res, self.n, False
        keep, spent = self._published(run)
        e = max(self.last_error)
        if e < 0.25 * self.tolerance:
            self.interval = min(2 * self.interval, self.max_interval)
        elif e > 0.5 * self.tolerance:
            self.interval = 1
        self.countdown = self.interval - 1
        self.stiffness_at_check = stiffness
        return keep, spent, True

    def state_dict(self) -> dict:
        return {"n": self.n, "interval": self.interval, "countdown": self.countdown,
                "stiffness_at_check": self.stiffness_at_check}

    def load_state_dict(self, d: dict) -> None:
        self.n = int(d.get("n", self.n))
        self.interval = int(d.get("interval", self.interval))
        self.countdown = int(d.get("countdown", self.countdown))
        self.stiffness_at_check = float(d.get("stiffness_at_check", self.stiffness_at_check))

    def describe(self) -> dict:
        return {**super().describe(), "max_interval": self.max_interval, "trigger": self.trigger}


class FixedControl(PassControl):
    name = "fixed"

    def __init__(self, n_sweep: int = 1):
        super().__init__(1.0, max(1, int(n_sweep)))
        self.n = max(1, int(n_sweep))

    def solve(self, run, stiffness: float):
        return _Result(self.n, *run(self.n)), self.n, False

    def describe(self) -> dict:
        return {"type": self.name, "n_sweep": self.n}


CONTROLS = {"published": PublishedControl, "monitored": MonitoredControl, "fixed": FixedControl}

#: the old name of :class:`PassControl`
SweepControl = PassControl

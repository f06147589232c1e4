"""Stress-controlled shear: the imposed shear stress sets the rate.

Rate control prescribes the wall velocities (or the Lees-Edwards rate) and measures
the stress; stress control prescribes the total shear stress ``sigma`` [force/length^2]
and the rate follows. The total stress is the particle stress plus the solvent's,

    sigma = sigma_p + eta gdot ,

so that ``1 + eta_r = sigma / (eta gdot)`` with ``eta_r`` the particle contribution
reported by the stress observables (as for rate control).

Walls (:class:`StressWalls`)
    The walls are massless: the x-force on each balances the imposed traction
    (the two balances and their 2x2 solution are in ``lubdyn.stress_walls``).
    Inside the iterated semi-implicit step the two wall velocities are two more
    unknowns of the Gauss-Seidel iteration: after each pass over the wall pairs
    (:meth:`StressControl.wall_pass`) they are set to the solution of the two
    balances at the current particle velocities, and a uniform x-shift of all
    velocities restores the suspension's x-momentum (the one zero mode, a rigid
    translation, which only the particles' inertia pins). Both are exact at
    convergence, and the momentum is conserved. The solvent term keeps the update
    finite when a wall has no wall pairs; it needs ``eta > 0``. Explicit integrators
    balance the walls at the velocities the forces are evaluated at
    (:meth:`StressControl.balance`), so no lag either.

Lees-Edwards (:class:`StressLeesEdwards`)
    The rate is global. After every ``every``-th step the total stress ``sigma_m =
    sigma_xz + eta gdot`` of that step (Irving-Kirkwood over the box) corrects the rate
    multiplicatively, ``ln gdot <- ln gdot + gain * ln(sigma / (eta_f gdot))`` (ratio
    clipped to [1/2, 2], ``gdot <= sigma / eta``), with ``eta_f`` the viscosity
    ``sigma_m / gdot`` averaged over the last two updates (default; blind to a stress
    that alternates from step to step, as frictional contacts make it) or the last
    one's (``average = "last_step"``), optionally smoothed over a strain window
    (``filter_strain``): :mod:`lubdyn.stress_feedback`. Works with every integrator.

The controller state (wall velocities, rate, strain, the feedback's memory) is in
checkpoints, so a resumed run is bit-identical. One boundary object serves one
simulation.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from .boundaries import LeesEdwards, Walls
from .errors import LubdynError
from .stress_feedback import (
    DEFAULT_AVERAGE,
    check_average,
    check_filter_strain,
    filter_weight,
    next_rate,
)
from .stress_walls import wall_pass_kernel, wall_pass_reference, wall_update

__all__ = ["StressControl", "StressWalls", "StressLeesEdwards", "wall_update",
           "wall_pass_kernel", "wall_pass_reference", "checkpoint_state", "restore_state",
           "summary_fields"]


def _positive(name):
    def check(_, attribute, value):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive number, got {value!r}")
    return check


@attrs.define(eq=False)
class StressControl:
    """The runtime state of a stress-controlled boundary.

    Attributes
    ----------
    kind : ``"walls"`` or ``"lees_edwards"``
    shear_stress : imposed total shear stress sigma [force/length^2]
    viscosity : solvent viscosity eta [mass/(length time)]
    gain, every, average, filter_strain : the Lees-Edwards feedback, whose memory
        is ``filter_state`` (:func:`lubdyn.stress_feedback.next_rate`)
    u : x-velocities of the bottom and top wall [length/time] (walls)
    rate : the shear rate of the next step [1/time] (Lees-Edwards: gdot; walls:
        ``(U_t - U_b)/Lz``)
    step_rate : the rate of the last step [1/time]
    strain : accumulated strain ``sum step_rate dt`` [dimensionless]
    measured : the last measured total stress [force/length^2] (Lees-Edwards)

    Examples
    --------
    >>> from lubdyn.stress_control import StressWalls
    >>> b = StressWalls(shear_stress=2.0, viscosity=4.0)
    >>> b.control.kind, b.shear_rate, float(b.control.state_dict()["scalars"][0])
    ('walls', 0.5, 0.5)
    """

    kind: str
    shear_stress: float
    viscosity: float
    rate: float
    gain: float = 0.5
    every: int = 1
    filter_strain: float = 0.0
    u: np.ndarray = attrs.field(factory=lambda: np.zeros(2))
    u_start: np.ndarray = attrs.field(factory=lambda: np.zeros(2))
    step_rate: float = math.nan
    strain: float = 0.0
    measured: float = math.nan
    average: str = "two_steps"
    filter_state: tuple = (math.nan, math.nan, 0.0)
    _sim: object = attrs.field(default=None, repr=False)
    _p_target: float | None = attrs.field(default=None, repr=False)
    # -- set-up ----------------------------------------------------------------------
    def setup(self, sim) -> None:
        """Check the integrator and put the initial wall velocities (or rate) in the
        model. Walls need an integrator with the implicit (Gauss-Seidel) solve."""
        self._sim = sim
        lz = sim.state.box.lengths[2]
        if self.kind == "walls":
            if not sim.model.has_walls:
                raise LubdynError("stress-controlled walls need a box with walls")
            if not np.any(self.u):
                self.u[:] = (-0.5 * self.rate * lz, 0.5 * self.rate * lz)
            self.u_start[:] = self.u
        self._push()

    def _push(self) -> None:
        """Copy the state into the model (wall velocities or the LE velocity jump)."""
        sim = self._sim
        if sim is None:
            return
        lz = sim.state.box.lengths[2]
        if self.kind == "walls":
            sim.model.vwall[:, 0] = self.u
        else:
            sim.model.le_dv = self.rate * lz
        sim.shear_rate = self.step_rate if math.isfinite(self.step_rate) else self.rate

    # -- inside the implicit solve (walls) ---------------------------------------------
    def start_solve(self, model, v) -> None:
        """Every velocity solve of a step starts from the step's initial wall velocities
        (so trial solves of a sweep control see the same start), and records the
        x-momentum the solve must keep: that of the start velocities ``v``
        (there is no external x-force on the suspension: the two walls pull with
        +sigma A and -sigma A). Body forces make the target unknown inside the sweep:
        then the frame correction is off."""
        model.vwall[:, 0] = self.u_start
        st = self._sim.state
        self._p_target = None if model.body_forces else float(st.masses @ v[:, 0])

    def _pass(self, model, v, shift: bool) -> None:
        st = self._sim.state
        lx, ly, lz = st.box.lengths
        area = lx * ly
        wn = model.walls.n if model.has_wall_pairs else 0
        wl = model.walls
        kt = model.wres.tangential if wn else np.zeros(0)
        target = self._p_target if (shift and self._p_target is not None) else np.nan
        ok = wall_pass_kernel(wn, wl.p if wn else np.zeros(0, np.int64),
                              wl.wall if wn else np.zeros(0, np.int64), kt, v, st.masses,
                              target, self.shear_stress, area, self.viscosity * area / lz,
                              model.vwall, np.ascontiguousarray(model.wall_kick[:, 0]))
        if not ok:
            wall_update((0.0, 0.0), (0.0, 0.0), self.shear_stress, area, 0.0, 0.0)  # raises

    def balance(self, model, vel) -> None:
        """Explicit integrators: set the wall velocities that balance both walls at
        the velocities the forces are evaluated at (the walls are massless, so their
        balance is algebraic; no lag, and the x-forces on the suspension cancel)."""
        self._pass(model, vel, shift=False)

    def wall_pass(self, model, v) -> None:
        """After a pass over the wall pairs: the wall velocities that balance both
        walls at the current particle velocities (:func:`wall_update`), then the
        frame correction: the uniform x-shift ``delta`` of every velocity (walls
        included) that restores the suspension's x-momentum. The shift changes no
        relative velocity, so no force; it removes the one mode (a rigid
        translation of everything) that only the particles' inertia pins and that
        Gauss-Seidel would relax slowly. Both are exact at convergence. One compiled
        pass (``wall_pass_kernel``; NumPy reference ``wall_pass_reference``)."""
        self._pass(model, v, shift=True)

    # -- around the step ------------------------------------------------------------------
    def wants_pair_forces(self, step: int) -> bool:
        """Whether the step numbered ``step`` must record the pair forces (the
        Lees-Edwards feedback measures the stress)."""
        return self.kind == "lees_edwards" and step % self.every == 0

    def after_step(self, sim) -> None:
        """Record the step's rate and strain; for Lees-Edwards, correct the rate."""
        dt = sim.integrator.dt
        lz = sim.state.box.lengths[2]
        if self.kind == "walls":
            self.u[:] = sim.model.vwall[:, 0]
            self.u_start[:] = self.u
            self.step_rate = float((self.u[1] - self.u[0]) / lz)
            self.rate = self.step_rate
        else:
            self.step_rate = self.rate
            if sim.state.step % self.every == 0:
                self.measured = self.measure(sim)
                weight = filter_weight(self.step_rate * dt * self.every, self.filter_strain)
                self.rate, self.filter_state = next_rate(
                    self.rate, self.measured, self.shear_stress, self.gain,
                    self.filter_state, weight, self.shear_stress / self.viscosity,
                    self.average == "two_steps")
        self.strain += self.step_rate * dt
        self._push()

    def measure(self, sim) -> float:
        """Total shear stress ``sigma_xz + eta gdot`` [force/length^2] of the last step
        (Irving-Kirkwood over the periodic box, Cauchy convention)."""
        from .observables.stress import irving_kirkwood

        st = sim.state
        g = sim.model.geometry
        n = g.n if sim.model.has_pairs else 0
        pf = sim.integrator.pair_force
        lx, ly, lz = st.box.lengths
        sig = irving_kirkwood(st.positions, st.velocities, st.masses, g.i[:n], g.j[:n],
                              g.r[:n], g.e[:n], pf if n else None, 0.0, lz, lx * ly,
                              self.step_rate, 0.5 * lz, True)
        return float(sig[0, 2] + self.viscosity * self.step_rate)

    # -- checkpoints --------------------------------------------------------------------
    def state_dict(self) -> dict:
        """The controller state (reduced units) for a checkpoint."""
        return {"u": self.u.copy(), "u_start": self.u_start.copy(),
                "scalars": np.array([self.rate, self.step_rate, self.strain, self.measured,
                                     *self.filter_state])}

    def load_state_dict(self, d: dict) -> None:
        """Restore what :meth:`state_dict` returned (and push it into the model)."""
        if not d:
            return
        self.u[:] = np.asarray(d["u"], float)
        self.u_start[:] = np.asarray(d["u_start"], float)
        sc = [float(x) for x in np.asarray(d["scalars"], float)]
        self.rate, self.step_rate, self.strain, self.measured = sc[:4]
        # a checkpoint from before the two-step feedback: its memory starts anew
        self.filter_state = tuple(sc[4:7]) if len(sc) > 6 else (math.nan, math.nan, 0.0)
        self._push()


def _control_field():
    return attrs.field(init=False, eq=False, repr=False)


def _positive_field(name):
    return attrs.field(converter=float, validator=_positive(name), kw_only=True)


def _rate_field():
    return attrs.field(default=None, kw_only=True,
                       converter=attrs.converters.optional(float))


def _default_rate(b) -> None:
    """The reference rate: given, or the solvent's rate ``sigma / eta``."""
    if b.shear_rate is None:
        object.__setattr__(b, "shear_rate", b.shear_stress / b.viscosity)
    if not (math.isfinite(b.shear_rate) and b.shear_rate > 0):
        raise ValueError(f"shear_rate (the reference rate) must be a positive number, "
                         f"got {b.shear_rate!r}")


@attrs.frozen
class StressWalls(Walls):
    """Two massless flat walls driven by the shear stress ``shear_stress`` instead of a
    rate: the top wall is pulled along +x and the bottom one along -x with the
    traction sigma, and their velocities follow from the force balance (module
    docstring). Build it with :meth:`lubdyn.Walls.stress_controlled`.

    Parameters
    ----------
    shear_stress : imposed total shear stress sigma [force/length^2]
    viscosity : solvent viscosity eta [mass/(length time)] (> 0)
    shear_rate : reference rate [1/time] (default ``sigma / eta``, the solvent's rate):
        the initial wall velocities ``-/+ shear_rate Lz / 2`` and the velocity scale of
        the integrator's tolerances and of the runaway-speed check

    Examples
    --------
    >>> from lubdyn import Walls
    >>> w = Walls.stress_controlled(0.5, viscosity=2.0)
    >>> w.shear_stress, w.input_shear_rate(10.0), w.wall_velocities(10.0)[:, 0].tolist()
    (0.5, 0.25, [-1.25, 1.25])
    """

    shear_stress: float = _positive_field("shear_stress")
    viscosity: float = _positive_field("viscosity")
    shear_rate: float = _rate_field()
    control: StressControl = _control_field()

    def __attrs_post_init__(self):
        _default_rate(self)
        object.__setattr__(self, "control", StressControl(
            "walls", self.shear_stress, self.viscosity, self.shear_rate))

    def wall_velocities(self, lz: float) -> np.ndarray:
        """The current velocities [length/time] of the bottom and top wall, (2, 3)."""
        out = np.zeros((2, 3))
        if np.any(self.control.u):
            out[:, 0] = self.control.u
            return out
        return super().wall_velocities(lz)

    @property
    def wall_control(self):
        """The controller the implicit solve updates after each wall pass."""
        return self.control


@attrs.frozen
class StressLeesEdwards(LeesEdwards):
    """Lees-Edwards images whose rate follows the imposed shear stress (feedback of
    the module docstring). Build it with :meth:`lubdyn.LeesEdwards.stress_controlled`.

    Parameters
    ----------
    shear_stress : imposed total shear stress sigma [force/length^2]
    viscosity : solvent viscosity eta [mass/(length time)] (> 0)
    shear_rate : initial and reference rate [1/time] (default ``sigma / eta``)
    gain : feedback gain in (0, 1] per update (default 0.5)
    every : steps between updates (default 1)
    average : ``"two_steps"`` (default: the feedback uses the mean of the viscosities
        ``sigma_m / gdot`` of the last two updates, blind to a stress that alternates
        from step to step) or ``"last_step"`` (the last update's stress alone, the
        controller before the average), :mod:`lubdyn.stress_feedback`
    filter_strain : strain window [dimensionless] of an additional moving average
        of that viscosity, with an integral term that holds the arithmetic mean
        stress (default 0: none)

    Examples
    --------
    >>> from lubdyn import LeesEdwards
    >>> le = LeesEdwards.stress_controlled(0.5, viscosity=2.0, gain=1.0)
    >>> le.current_shear_rate(), le.control.gain
    (0.25, 1.0)
    """

    shear_stress: float = _positive_field("shear_stress")
    viscosity: float = _positive_field("viscosity")
    shear_rate: float = _rate_field()
    gain: float = attrs.field(default=0.5, converter=float, kw_only=True)
    every: int = attrs.field(default=1, converter=int, kw_only=True)
    average: str = attrs.field(default=DEFAULT_AVERAGE, kw_only=True,
                               converter=check_average)
    filter_strain: float = attrs.field(default=0.0, kw_only=True,
                                       converter=check_filter_strain)
    control: StressControl = _control_field()

    def __attrs_post_init__(self):
        _default_rate(self)
        if not (0.0 < self.gain <= 1.0):
            raise ValueError(f"gain must be in (0, 1], got {self.gain!r}")
        if self.every < 1:
            raise ValueError(f"every must be >= 1, got {self.every!r}")
        object.__setattr__(self, "control", StressControl(
            "lees_edwards", self.shear_stress, self.viscosity, self.shear_rate,
            gain=self.gain, every=self.every, filter_strain=self.filter_strain,
            average=self.average))

    def current_shear_rate(self) -> float:
        """The rate gdot [1/time] of the coming step (the controller's)."""
        return self.control.rate


def control_of(boundary):
    """The :class:`StressControl` of a boundary, or None for rate control."""
    return getattr(boundary, "control", None) if isinstance(
        boundary, (StressWalls, StressLeesEdwards)) else None


def checkpoint_state(sim) -> dict:
    """The stress controller's state for a checkpoint ({} for rate control)."""
    c = control_of(sim.boundary)
    return c.state_dict() if c is not None else {}


def restore_state(sim, d: dict) -> None:
    """Restore :func:`checkpoint_state` into a set-up simulation."""
    c = control_of(sim.boundary)
    if c is not None:
        c.load_state_dict(d)


def summary_fields(sim) -> dict:
    """``{"stress_control": {...}}`` for summary.json ({} for rate control): the
    imposed stress, the solvent viscosity, the last rate and the strain."""
    c = control_of(sim.boundary)
    if c is None:
        return {}
    return {"stress_control": {
        "boundary": c.kind, "shear_stress": c.shear_stress, "viscosity": c.viscosity,
        "shear_rate_last": c.step_rate, "strain": c.strain,
        **({"average": c.average, "filter_strain": c.filter_strain}
           if c.kind == "lees_edwards" else {}),
        "wall_velocities_last": c.u.tolist() if c.kind == "walls" else None}}

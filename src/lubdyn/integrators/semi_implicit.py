"""The semi-implicit pairwise splitting integrator (paper Sec. 3).

One step of size ``dt`` (positions frozen during the velocity solve):

1. ``model.prepare``: neighbours, pair geometry, resistances, central forces, wall
   pairs (positions at the start of the step).
2. Velocity solve with ``n`` passes of sub-step ``h = dt/n``; each sub-step first
   applies the explicit body forces (``V += h F_body / m``), then visits the
   particle pairs in the candidate-list order, then the particle-wall pairs, and
   applies the exact backward-Euler pair update of
   :mod:`lubdyn.kernels.pair_pass` in place (Gauss-Seidel). Central forces
   enter each pair update as an impulse ``h f``; with ``implicit_repulsion`` their
   stiffness is linearised over the step (``lookahead = dt``), which keeps stiff
   repulsion stable at large dt. ``n`` comes from the pass control. A gap-limiter
   projection then makes sure no pair (or wall) gap closes by more than the
   fraction ``gap_limit`` in this step: passes over the pairs apply central
   impulses to pairs that would, until none does (the hard-sphere limit of a
   repulsion too stiff for the step; momentum is conserved). With resolved time
   steps it never acts.
   Velocity-dependent (non-Newtonian) resistances are lagged: the solve is repeated
   with the resistances re-evaluated at the new velocities until they change by
   less than ``picard_tolerance`` (relative, max norm).
3. Positions advance explicitly: ``x += dt V'``.
"""

from __future__ import annotations

import numpy as np

from ..kernels.forces import max_stiffness, max_stiffness_parallel, max_wall_stiffness
from ..units import Param
from .base import Integrator, StepInfo
from .contact_step import contact_kicks, solve_slip
from .motion import advance_le_offset, advance_positions, le_params
from .pass_control import CONTROLS, FixedControl, MonitoredControl, PassControl
from .solver_settings import adopt, apply, choose_acceleration, resolved
from .velocity_solve import converged, solve_lagged, solve_passes
from .warm_start import warm_start_for

#: accelerations of the iterated step (``lubdyn.integrators.anderson``)
ACCELERATIONS = ("none", "anderson")


class SemiImplicit(Integrator):
    """Semi-implicit pairwise splitting; by default the iterated, stable fast step.

    The defaults (``SemiImplicit(dt)``, or a scene's ``type = "semi_implicit"`` with
    only ``dt``) are the validated setting of docs/accuracy-cost.md and
    docs/stability.md: one sub-step per step (``control = "fixed"``,
    ``n_sweep = 1``), iterated as over-relaxed block Gauss-Seidel (``iterations =
    30``, ``relaxation = 1.4``, ``tolerance = 1e-3``) with gap-aware convergence,
    each step's iteration starting from the previous step's pair impulses
    (``warm_start = True``: several times fewer iterations; ``warm_start = False``
    starts every step from zero impulses, the step of earlier releases).
    The paper's sub-stepped scheme (one pass per sub-step, adaptive pass count)
    is :class:`~lubdyn.integrators.semi_implicit_paper.SemiImplicitPaper`
    (``type = "semi_implicit_paper"``).

    Parameters
    ----------
    dt : time step [time]
    tolerance : pass-control tolerance eps of Eq. (30) (paper: 1e-3); also the
        default ``iteration_tolerance``
    max_sweeps : largest number of passes (paper: 1024)
    control : ``"fixed"`` (default: ``n_sweep`` passes, no test), ``"monitored"``
        (the paper's test run as a check, cheaper) or ``"published"`` (the paper's)
    implicit_repulsion : linearise central forces over the step (default True;
        False is the paper's explicit repulsion)
    n_sweep : initial (or, with ``"fixed"``, constant) number of passes
    picard_tolerance, max_picard : for velocity-dependent resistances
    iterations : Gauss-Seidel iterations per sub-step. Default (None): 30 with the
        fixed control (the iterated step; 120 when a law has frictional contacts,
        ``mu > 0``, set at :meth:`setup`), 1 with an adaptive control (the paper's
        single pass per sub-step). More than 1 iterate the coupled backward-Euler
        system towards its exact solution (each pair takes back its previous
        impulse and re-solves), stopping when no particle's velocity changes by
        more than ``iteration_tolerance`` (default: ``tolerance``) times ``gdot a``
        (angular: times ``gdot``). This keeps stiff force chains stable at large dt.
    relaxation : over-relaxation weight omega of the iterated Gauss-Seidel impulses
        (default 1.4; 1 is plain Gauss-Seidel; any 0 < omega < 2 has the same
        converged step, 1.4 needs about 1.5x fewer iterations and stays stable at
        looser tolerances, docs/accuracy-cost.md). Ignored with ``iterations = 1``.
    gap_aware : iterated step only (default True): the iteration counts as converged
        only when the gap limiter would not act (no gap closes by more than
        ``gap_limit`` of itself); otherwise it goes on, up to twice ``iterations``.
    gap_limit : largest fraction of a gap (pair or wall) that may close within one
        step (default 0.5; 0 switches the limiter off). See
        :mod:`lubdyn.kernels.pair_pass`.
    warm_start : iterated single sub-step only (default True): start each step's
        iteration from the impulses the same pairs had at the end of the previous
        step (``lubdyn.integrators.warm_start``) instead of from zero impulses.
        Each step converges to the same tolerance; on the Table 3 case it needs
        2-4x fewer iterations (docs/performance.md). The default since the
        replica study's second rule (docs/studies/warm_start_replicas: warm and
        cold alike over 36 packings of the CI replica scene, and three new full
        runs at dt 2e-2 within the cold replicas' errors). Where it does not apply
        (an adaptive control, ``n_sweep > 1`` or ``iterations = 1``) every step
        starts from zero and ``warm_start`` reads False.
    acceleration : ``"anderson"`` or ``"none"``: Anderson acceleration (type II,
        with a restart safeguard; :mod:`lubdyn.integrators.anderson`) of the
        iterated Gauss-Seidel passes, or the plain iteration. Default (None):
        ``"anderson"`` when the scene has contact laws (set at :meth:`setup`;
        with friction 1.5-2.3x fewer passes and 1.07-1.7x less CPU on the dense
        frictional boxes; with ``mu = 0`` about 10 % more CPU, but one solver along a
        critical-load flow curve, whose frictionless limit stays the ``mu = 0`` run
        to the last digit), ``"none"`` otherwise (on the Table 3 case it saves 1-14 %
        of the passes and costs more than it saves; docs/performance.md). Reads
        ``"none"`` where it does not apply (``iterations = 1``, stress-controlled
        walls).
    anderson_memory : Anderson memory m, the number of past pass results mixed
        (default 3).

    Examples
    --------
    >>> from lubdyn.integrators import SemiImplicit
    >>> si = SemiImplicit(dt=1e-3)          # dt [time]
    >>> si.control.name, si.iterations, si.relaxation, si.gap_limit, si.warm_start
    ('fixed', 30, 1.4, 0.5, True)
    """

    #: Anderson memory m when ``acceleration = "anderson"``
    DEFAULT_ANDERSON_MEMORY = 3
    #: Gauss-Seidel iterations of the default (fixed-control) iterated step
    DEFAULT_ITERATIONS = 30
    #: the same with frictional contacts (a law with ``mu > 0``): sticking contacts
    #: make rigid clusters on which the iteration converges slowly; 30 let a phi 0.52
    #: box overlap at dt 5e-3, 120 hold it (docs/friction.md, stability)
    DEFAULT_FRICTIONAL_ITERATIONS = 120

    implicit = True
    #: scene parameters and their kinds (the defaults are those of ``__init__``)
    parameters = {
        "tolerance": Param("dimensionless", "pass-control tolerance eps"),
        "max_sweeps": Param("integer", "largest number of passes", low=1),
        "control": Param("choice", "pass control", choices=tuple(CONTROLS)),
        "implicit_repulsion": Param("boolean", "linearise central forces over the step"),
        "n_sweep": Param("integer", "initial (fixed: constant) number of passes", low=1),
        "picard_tolerance": Param("dimensionless", "Picard tolerance (relative)"),
        "max_picard": Param("integer", "largest number of Picard iterations", low=1),
        "max_interval": Param("integer", "largest steps between pass-count checks", low=1),
        "velocity_scale": Param("velocity", "velocity scale of the pass-control floor"),
        "gap_limit": Param("dimensionless", "largest fraction of a gap closed in a step"),
        "iterations": Param("integer", "Gauss-Seidel iterations per sub-step (default: 30 "
                            "with the fixed control, 1 with an adaptive one)", low=1),
        "iteration_tolerance": Param("dimensionless",
                                     "iteration tolerance, in units of gdot a"),
        "relaxation": Param("dimensionless", "over-relaxation weight omega, in (0, 2)"),
        "gap_aware": Param("boolean", "iterate until the gap limiter would not act"),
        "warm_start": Param("boolean", "start the iteration from the previous step's "
                            "impulses"),
        "acceleration": Param("choice", "acceleration of the iteration (default: "
                              "anderson with contact laws, else none)",
                              choices=ACCELERATIONS),
        "anderson_memory": Param("integer", "Anderson memory m (default 3)", low=1),
    }

    def __init__(self, dt: float, tolerance: float = 1e-3, max_sweeps: int = 1024,
                 control: str | PassControl = "fixed", implicit_repulsion: bool = True,
                 n_sweep: int = 1, picard_tolerance: float = 1e-6, max_picard: int = 50,
                 max_interval: int = 64, velocity_scale: float | None = None,
                 gap_limit: float = 0.5, iterations: int | None = None,
                 iteration_tolerance: float | None = None, relaxation: float = 1.4,
                 gap_aware: bool = True, warm_start: bool = True,
                 acceleration: str | None = None, anderson_memory: int | None = None):
        super().__init__(dt)
        #: the automatic settings named explicitly; those taken from a checkpoint
        #: (``lubdyn.integrators.solver_settings``)
        self._explicit = frozenset(k for k, v in (
            ("acceleration", acceleration), ("anderson_memory", anderson_memory),
            ("iterations", iterations), ("iteration_tolerance", iteration_tolerance))
            if v is not None)
        self._adopted: dict = {}
        self._contacts = self._wall_control = False  # known at setup
        for name, value in (("tolerance", tolerance), ("picard_tolerance", picard_tolerance),
                            ("iteration_tolerance", iteration_tolerance),
                            ("velocity_scale", velocity_scale)):
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        for name, value in (("max_picard", max_picard), ("n_sweep", n_sweep)):
            if int(value) < 1:
                raise ValueError(f"{name} must be >= 1, got {value!r}")
        if not (np.isfinite(relaxation) and 0.0 < relaxation < 2.0):
            raise ValueError(f"relaxation must be in (0, 2), got {relaxation!r}")
        self.relaxation = float(relaxation)
        fixed = control == "fixed" or isinstance(control, FixedControl)
        # the automatic choice: iterate the single fixed sub-step (more with friction,
        # decided in setup when the laws are known)
        self._auto_iterations = iterations is None and fixed
        if iterations is None:
            iterations = self.DEFAULT_ITERATIONS if fixed else 1
        if int(iterations) < 1:
            raise ValueError(f"iterations must be >= 1, got {iterations!r}")
        self.iterations = int(iterations)
        self.gap_aware = bool(gap_aware)
        self.gap_extensions = 0  # iterated sub-steps extended because the limiter would act
        self.iteration_tolerance = (float(iteration_tolerance) if iteration_tolerance
                                    is not None else float(tolerance))
        self.iterations_done = 0  # cumulative Gauss-Seidel iterations
        self._iter_vscale = 0.0
        self._iter_wscale = 0.0
        if not 0.0 <= gap_limit < 1.0:
            raise ValueError(f"gap_limit must be in [0, 1), got {gap_limit!r}")
        self.gap_limit = float(gap_limit)
        self.max_projections = 50
        self.limited = 0  # pair corrections made by the gap limiter (cumulative)
        #: gap floor [length] below which an unresolved iterate gets plain passes
        #: (set in setup: 1e-9 of the mean radius)
        self.gap_floor = 0.0
        self.gap_resolved = 0  # steps that needed them (velocity_solve.resolve_plain)
        self.uncertified = 0  # projections that ran out of passes without a certificate
        self.velocity_scale = velocity_scale
        if isinstance(control, PassControl):
            self.control = control
        elif control == "fixed":
            self.control = CONTROLS["fixed"](n_sweep)
        elif control == "monitored":
            self.control = MonitoredControl(tolerance, max_sweeps, max_interval=max_interval)
        elif control in CONTROLS:
            self.control = CONTROLS[control](tolerance, max_sweeps)
        else:
            raise ValueError(f"unknown pass control {control!r}; use one of {sorted(CONTROLS)}")
        self.control.n = max(1, int(n_sweep))
        self.implicit_repulsion = bool(implicit_repulsion)
        self.picard_tolerance = float(picard_tolerance)
        self.max_picard = int(max_picard)
        self.picard_iterations = 0
        self.warm_start = bool(warm_start)
        self._warm = warm_start_for(self)
        self.warm_start = self._warm is not None  # what the step does (describe, summary)
        if acceleration is not None and acceleration not in ACCELERATIONS:
            raise ValueError(f"unknown acceleration {acceleration!r}; use one of "
                             f"{list(ACCELERATIONS)}")
        if anderson_memory is not None and int(anderson_memory) < 1:
            raise ValueError(f"anderson_memory must be >= 1, got {anderson_memory!r}")
        self._acceleration = acceleration  # None: the automatic choice (setup)
        self.anderson_memory = (int(anderson_memory) if anderson_memory is not None
                                else self.DEFAULT_ANDERSON_MEMORY)
        self.acceleration = "none"
        self._anderson = None
        choose_acceleration(self)

    def setup(self, model, state) -> None:
        """Set the absolute floor of the pass-control norms: ``1e-6`` of a velocity
        scale (``velocity_scale`` or the imposed ``gdot Lz/2``) times sqrt(N), so that
        a suspension coming to rest does not drive ``n`` up on round-off."""
        scale = self.velocity_scale
        if scale is None:
            b = model.boundary
            scale = abs(b.input_shear_rate(state.box.lengths[2])) * state.box.lengths[2] / 2 \
                if b is not None else 0.0
        self.control.velocity_floor = 1e-6 * float(scale) * np.sqrt(state.n)
        frictional = any(getattr(it, "mu", 0.0) > 0.0
                         for it in getattr(model, "kick_laws", ()))
        if self._auto_iterations:
            self.iterations = (self.DEFAULT_FRICTIONAL_ITERATIONS if frictional
                               else self.DEFAULT_ITERATIONS)
        b = model.boundary
        rate = abs(b.input_shear_rate(state.box.lengths[2])) if b is not None else 0.0
        self._iter_vscale = rate * float(state.radii.mean()) if state.n else 0.0
        self.gap_floor = 1e-9 * (float(state.radii.mean()) if state.n else 1.0)
        self._iter_wscale = rate
        self.control.omega_floor = self.control.velocity_floor / max(float(state.radii.mean()),
                                                                      1e-300)
        if self._warm is not None:
            self._warm.clear()  # a new simulation starts from zero impulses
        self._contacts = bool(getattr(model, "kick_laws", ()))
        self._wall_control = getattr(model.boundary, "wall_control", None) is not None
        apply(self)  # the automatic acceleration, or a checkpoint's settings

    def remedy(self) -> str:
        if self.iterations > 1:
            return (f"Reduce dt (now {self.dt:g}) or the iteration tolerance (now "
                    f"{self.iteration_tolerance:g}), or allow more iterations (now "
                    f"{self.iterations}); relaxation = 1.4 (the default; now "
                    f"{self.relaxation:g}) also helps.")
        text = (f"Reduce dt (now {self.dt:g}) or iterate the coupled step: type = "
                "'semi_implicit' with only dt (control = 'fixed', iterations = 30)")
        if not self.implicit_repulsion:
            text += " with implicit_repulsion = true (its default)"
        return text + "."

    def describe(self) -> dict:
        return {**super().describe(), "control": self.control.describe(),
                "implicit_repulsion": self.implicit_repulsion, "gap_limit": self.gap_limit,
                "iterations": self.iterations, "iteration_tolerance": self.iteration_tolerance,
                "relaxation": self.relaxation, "gap_aware": self.gap_aware,
                "warm_start": self.warm_start, "acceleration": self.acceleration,
                "anderson_memory": self.anderson_memory}

    def solver_settings(self) -> dict:
        """The resolved solver settings
        (:func:`~lubdyn.integrators.solver_settings.resolved`): acceleration,
        Anderson memory, iteration cap and tolerance, pass control, warm start."""
        return resolved(self)

    def state_dict(self) -> dict:
        d = {"control": self.control.state_dict(), "solver": resolved(self)}
        if self._warm is not None:
            d["warm"] = self._warm.state_dict()
        return d

    def load_state_dict(self, d: dict) -> None:
        """Restore a checkpoint's state; the run continues with the checkpoint's
        resolved solver settings (``d["solver"]``; none stored: the plain iteration
        of earlier versions), see :func:`~lubdyn.integrators.solver_settings.adopt`."""
        adopt(self, d.get("solver"))
        self.control.load_state_dict(d.get("control", {}))
        if self._warm is not None:
            self._warm.load_state_dict(d.get("warm", {}))

    def _stiffness(self, model, state, lookahead) -> float:
        g = model.geometry
        s = 0.0
        if model.has_pairs and g.n:
            if getattr(model, "threads", 1) > 1:
                s = max_stiffness_parallel(model.threads, g.n, g.record(),
                                           model.pair_coefficients(), lookahead, state.inv_m)
            else:
                s = max_stiffness(g.n, g.record(), model.pair_coefficients(), lookahead,
                                  state.inv_m)
        if model.has_wall_pairs and model.walls.n:
            w = model.walls
            s = max(s, max_wall_stiffness(w.n, w.record(), model.wall_coefficients(),
                                          lookahead, state.inv_m))
        return s * self.dt / max(self.control.n, 1)

    def _passes(self, n, state, model, v0, w0, lookahead, accumulate, accel=None, alpha=None):
        """The velocity solve (:func:`~lubdyn.integrators.velocity_solve.solve_passes`)."""
        return solve_passes(self, n, state, model, v0, w0, lookahead, accumulate, accel, alpha)

    def _converged(self, v, v_prev, w, w_prev) -> bool:
        """The iteration's convergence test (:func:`~lubdyn.integrators.velocity_solve.
        converged`)."""
        return converged(self, v, v_prev, w, w_prev)

    def _solve_lagged(self, n, state, model, v0, w0, lookahead, accumulate, accel=None,
                      alpha=None):
        """The Picard-lagged solve (:func:`~lubdyn.integrators.velocity_solve.
        solve_lagged`)."""
        return solve_lagged(self, n, state, model, v0, w0, lookahead, accumulate, accel, alpha)

    def step(self, state, model, want_pair_forces: bool = False) -> StepInfo:
        dt = self.dt
        passes0 = self.iterations_done
        lookahead = dt if self.implicit_repulsion else 0.0
        contacts = bool(getattr(model, "kick_laws", None))
        if contacts:
            model.prepare(state, lookahead)
        else:
            model.prepare(state)
        v0 = state.velocities
        bf = model.body_force(state)
        accel = None if bf is None else bf * state.inv_m[:, None]
        w0 = state.omegas
        solve = self._solve_lagged if model.velocity_dependent else self._passes
        kicks = [accel, None]

        def run(n):
            return solve(n, state, model, v0, w0, lookahead, want_pair_forces, *kicks)

        if contacts:
            kicks[:] = contact_kicks(model, state, accel)
        stiffness = self._stiffness(model, state, lookahead) if isinstance(
            self.control, MonitoredControl) else 0.0
        res, spent, checked = self.control.solve(run, stiffness)
        if contacts:
            res, spent, checked = solve_slip(model, state, self.control, run, stiffness, kicks,
                                             accel, res, spent, checked, lookahead)
            model.advance_history(state, res.v, res.w, dt)
        state.velocities[:] = res.v
        if w0 is not None:
            state.omegas[:] = res.w
        imp, wimp, gap_bound = res.extra
        pair_force = imp / dt if want_pair_forces else None
        wall_force = wimp / dt if want_pair_forces else None
        if pair_force is not None and contacts and len(model.kick) == len(imp):
            pair_force = pair_force + model.kick
        if wall_force is not None and contacts:
            wall_force = wall_force + model.wall_kick
        lx, ly, lz = state.box.lengths
        advance_le_offset(state, model.boundary, dt)  # wrap with the offset at t + dt
        off, dv = le_params(state, model.boundary)
        vmax2 = advance_positions(state.positions, state.velocities, dt, lx, ly, lz,
                                  state.box.periodic_z, off, dv,
                                  threads=getattr(model, "threads", 1))
        state.time += dt
        state.step += 1
        ev, ew = self.control.last_error if checked else (np.nan, np.nan)
        return self._report(StepInfo(
            n_sweep=res.n, sweeps_spent=spent, max_speed=float(np.sqrt(vmax2)), error_v=ev,
            error_w=ew, gap_bound=gap_bound, pair_force=pair_force, wall_force=wall_force,
            passes=self.iterations_done - passes0))

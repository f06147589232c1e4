"""Explicit baselines: Velocity-Verlet as in the paper (Eq. 31) and forward Euler.

Both evaluate the total force and torque (pair resistances turned into forces at
the current velocities, central forces, wall forces, body forces) and are limited
by the stiffest resistance: roughly ``dt < 2 m_eff / K_max``.
"""

from __future__ import annotations

import numpy as np

from ..units import Param
from .base import Integrator, StepInfo
from .motion import (
    advance_le_offset,
    advance_positions,
    advance_positions_quadratic,
    kick,
    kick_average,
    le_params,
)


class VelocityVerlet(Integrator):
    """The paper's Velocity-Verlet (Eq. 31) with predictor weight ``lambda_``.

    ::

        r(t+dt) = r + dt V + dt^2/(2m) F(t)
        V* = V + lambda dt F(t)/m ;  w* = w + lambda dt T(t)/I
        F(t+dt), T(t+dt) at r(t+dt), V*, w*
        V(t+dt) = V + dt/(2m) (F(t) + F(t+dt)) ; w likewise

    The velocity-dependent (lubrication) forces at t + dt are evaluated with the
    predicted velocities V*, w*; ``lambda = 1/2`` is the standard choice. Being
    explicit, the step is stable only for dt well below the viscous relaxation
    time m / R of the stiffest pair resistance R [force/velocity].

    Parameters
    ----------
    dt : time step [time] (reduced units: the scene's time unit)
    lambda_ : predictor weight lambda [dimensionless] (TOML: ``lambda``;
        default 0.5)

    Examples
    --------
    >>> from lubdyn.integrators import VelocityVerlet
    >>> vv = VelocityVerlet(dt=1e-3, lambda_=0.5)
    >>> vv.describe()["lambda"], vv.dt
    (0.5, 0.001)
    """

    parameters = {"lambda_": Param("dimensionless", "predictor weight lambda (TOML: lambda)")}

    def __init__(self, dt: float, lambda_: float = 0.5):
        super().__init__(dt)
        if not np.isfinite(lambda_):
            raise ValueError("lambda must be finite")
        self.lambda_ = float(lambda_)
        self._f = None
        self._t = None
        self._vs = None
        self._ws = None

    def describe(self) -> dict:
        return {**super().describe(), "lambda": self.lambda_}

    def setup(self, model, state) -> None:
        self._f = None

    def state_dict(self) -> dict:
        if self._f is None:
            return {}
        return {"force": self._f, "torque": self._t}

    def load_state_dict(self, d: dict) -> None:
        if "force" in d:
            self._f = np.asarray(d["force"], float)
            self._t = None if d.get("torque") is None else np.asarray(d["torque"], float)

    def step(self, state, model, want_pair_forces: bool = False) -> StepInfo:
        dt = self.dt
        rot = state.omegas is not None
        if self._f is None:
            model.prepare(state)
            self._f, self._t, _, _ = model.total_forces(state, state.velocities, state.omegas,
                                                        False)
        f0, t0 = self._f, self._t
        lx, ly, lz = state.box.lengths
        advance_le_offset(state, model.boundary, dt)  # wrap with the offset at t + dt
        off, dv = le_params(state, model.boundary)
        nt = model.threads
        vmax2 = advance_positions_quadratic(state.positions, state.velocities, f0, state.inv_m,
                                            dt, lx, ly, lz, state.box.periodic_z, off, dv,
                                            threads=nt)
        if self._vs is None or self._vs.shape != state.velocities.shape:
            self._vs = np.empty_like(state.velocities)
            self._ws = np.empty_like(state.velocities)
        v_star, w_star = self._vs, (self._ws if rot else None)
        kick(state.velocities, f0, state.inv_m, self.lambda_ * dt, v_star, threads=nt)
        if rot:
            kick(state.omegas, t0, state.inv_i, self.lambda_ * dt, w_star, threads=nt)
        model.prepare(state)
        gaps = model.prepared_min_gaps(state)  # the geometry is at the new positions
        f1, t1, pf, wf = model.total_forces(state, v_star, w_star, want_pair_forces)
        if getattr(model, "kick_laws", None):  # contact history: forward over the step
            model.advance_history(state, v_star, w_star, dt)
        kick_average(state.velocities, f0, f1, state.inv_m, 0.5 * dt, threads=nt)
        if rot:
            kick_average(state.omegas, t0, t1, state.inv_i, 0.5 * dt, threads=nt)
        self._f, self._t = f1, t1
        state.time += dt
        state.step += 1
        return self._report(StepInfo(max_speed=float(np.sqrt(vmax2)), min_gaps=gaps,
                                     pair_force=pf, wall_force=wf))


class Euler(Integrator):
    """Forward Euler: ``r += dt V(t)``, ``V += dt F(t)/m``, ``w += dt T(t)/I``.

    First order in dt; for tests and simple explicit runs (stable only for dt
    well below the viscous relaxation time m / R of the stiffest resistance R).

    Parameters
    ----------
    dt : time step [time] (reduced units: the scene's time unit)

    Examples
    --------
    A free sphere with velocity 1 [length/time] moves dt [length] per step:

    >>> from lubdyn import Box, Simulation, State
    >>> from lubdyn.integrators import Euler
    >>> from lubdyn.neighbours import BruteForce
    >>> st = State.from_arrays([[5.0, 5.0, 5.0]], radii=1.0, rotation=False,
    ...                        box=Box((10, 10, 10), periodic_z=True),
    ...                        velocities=[[1.0, 0, 0]])
    >>> sim = Simulation(st, [], Euler(dt=0.1), neighbours=BruteForce())
    >>> _ = sim.run(steps=3)
    >>> st.positions[0].round(6).tolist()
    [5.3, 5.0, 5.0]
    """

    def step(self, state, model, want_pair_forces: bool = False) -> StepInfo:
        dt = self.dt
        model.prepare(state)
        f, t, pf, wf = model.total_forces(state, state.velocities, state.omegas,
                                          want_pair_forces)
        if getattr(model, "kick_laws", None):  # contact history: forward Euler
            model.advance_history(state, state.velocities, state.omegas, dt)
        lx, ly, lz = state.box.lengths
        advance_le_offset(state, model.boundary, dt)  # wrap with the offset at t + dt
        off, dv = le_params(state, model.boundary)
        v_old = state.velocities.copy()
        nt = model.threads
        vmax2 = advance_positions(state.positions, v_old, dt, lx, ly, lz,
                                  state.box.periodic_z, off, dv, threads=nt)
        # v_old received the Lees-Edwards velocity shift of particles that crossed z
        kick(v_old, f, state.inv_m, dt, state.velocities, threads=nt)
        if t is not None:
            kick(state.omegas, t, state.inv_i, dt, state.omegas, threads=nt)
        state.time += dt
        state.step += 1
        return self._report(StepInfo(max_speed=float(np.sqrt(vmax2)), pair_force=pf,
                                     wall_force=wf))

"""The imposed stress and the resulting rate of a stress-controlled run."""

from __future__ import annotations

import math

from .base import Observable, SampleContext


class StressControlled(Observable):
    """Imposed stress, measured stress and the rate it produced (stress control).

    Columns (NaN where they do not apply, e.g. rate control):

    ``shear_stress``
        the imposed total shear stress sigma [force/length^2]
    ``shear_stress_measured``
        walls: the traction the suspension and the solvent exert on the top wall,
        ``-F_top,x / A + eta (U_t - U_b)/Lz`` (equal to sigma when the wall velocities
        have converged: the force balance of the massless wall); Lees-Edwards: the
        controller's last measurement ``sigma_xz + eta gdot`` [force/length^2]
    ``shear_rate_in``
        the rate of the step [1/time]: ``(U_t - U_b)/Lz`` or the Lees-Edwards gdot
    ``wall_velocity_bottom``, ``wall_velocity_top``
        the wall x-velocities U_b, U_t [length/time] (walls)

    Parameters
    ----------
    every : sampling interval [steps]

    Examples
    --------
    >>> from lubdyn.observables import StressControlled
    >>> StressControlled(every=10).columns()[:3]
    ['shear_stress', 'shear_stress_measured', 'shear_rate_in']
    """

    needs_pair_forces = True

    def columns(self):
        return ["shear_stress", "shear_stress_measured", "shear_rate_in",
                "wall_velocity_bottom", "wall_velocity_top"]

    def sample(self, ctx: SampleContext, row: dict) -> dict:
        from ..stress_control import control_of

        c = control_of(ctx.model.boundary)
        out = dict.fromkeys(self.columns(), math.nan)
        if c is None:
            return out
        lx, ly, lz = ctx.state.box.lengths
        out["shear_stress"] = c.shear_stress
        if c.kind == "walls":
            # the wall velocities the step was solved with
            ub, ut = (float(x) for x in ctx.model.vwall[:, 0])
            out["wall_velocity_bottom"], out["wall_velocity_top"] = ub, ut
            rate = (ut - ub) / lz
            out["shear_rate_in"] = rate
            wf = ctx.wall_force
            if wf is not None:
                out["shear_stress_measured"] = float(-wf[1, 0] / (lx * ly)
                                                     + c.viscosity * rate)
        else:
            out["shear_rate_in"] = c.step_rate
            out["shear_stress_measured"] = c.measured
        return out

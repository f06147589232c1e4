"""The composed physics of one simulation: interactions grouped by role.

:class:`ForceModel` owns the per-step work arrays (pair geometry, resistances,
central forces, wall pairs) and fills them by calling each interaction in its
roles; integrators read those arrays and never ask which laws produced them.
Roles nobody fills cost nothing: with no wall interaction no wall pairs are found,
with no central force the force arrays stay zero and untouched.

Threads reach the laws through the model alone: its executor
(:class:`~lubdyn.kernels.schedule.PieceExecutor`, ``lubdyn.model.pair_laws``)
runs every ``pair_resistance`` and ``pair_force`` law on contiguous pieces of the
active pair list, one piece per thread, all at once: the law's compiled per-pair
kernel if it declares one (``pair_resistance_kernel`` / ``pair_force_kernel``,
see :mod:`lubdyn.interactions.base`), else its ``add_*`` method on a
:meth:`~lubdyn.geometry.PairGeometry.view` and the matching slices of the output
arrays (same result; concurrent only where ``add_*`` releases the GIL). A law is
written once, serially, and never looks at threads. For the result to be bit for
bit that of one thread a law must be *per-pair independent*: what it adds to
``out[k]`` depends only on pair ``k``'s geometry, the state and its parameters,
and it writes nothing but ``out[k]`` (every law of the role conventions is).
"""

from __future__ import annotations

import numpy as np

from ..boundaries import LeesEdwards, Walls
from ..geometry import PairGeometry, WallContacts
from ..interactions.base import (
    BODY_FORCE,
    PAIR_FORCE,
    PAIR_KICK,
    PAIR_RESISTANCE,
    WALL_FORCE,
    WALL_RESISTANCE,
    Interaction,
    PairForces,
    PairResistances,
    WallResistances,
    check_interaction,
)
from ..kernels.forces import (
    explicit_pair_forces,
    explicit_pair_forces_parallel,
    explicit_wall_forces,
)
from ..kernels.schedule import PieceExecutor, zero_rows_parallel
from ..neighbours.base import NeighbourFinder
from .gaps import GapQueries
from .pair_laws import law_kernels, run_pair_laws


class ForceModel(GapQueries):
    """Interactions composed by role, plus the neighbour finder and the boundary.

    Parameters
    ----------
    interactions : list of Interaction
    neighbours : NeighbourFinder
    boundary : Walls, LeesEdwards or None (quiescent, walls at rest if a wall
        interaction is present)
    threads : threads for the per-step kernels (default 1). With more than one, the
        geometry pass, the explicit pair forces and the semi-implicit passes use the
        block-parallel kernels of :mod:`lubdyn.kernels`, and the executor runs every
        pair law on ``threads`` pieces of the pair list at once (see the module
        docstring); the results are bit for bit those of one thread.
        ``parallel_min_block`` is the shortest block (or law piece) split among
        the threads [pairs].

    Everything it fills is in reduced units: pair resistances [force/velocity]
    and [torque/angular velocity], central forces [force] and their stiffnesses
    [force/length], gaps [length].

    Examples
    --------
    >>> from lubdyn import Box, State
    >>> from lubdyn.interactions import ConstantForce
    >>> from lubdyn.model import ForceModel
    >>> from lubdyn.neighbours import BruteForce
    >>> st = State.from_arrays([[2, 2, 2]], radii=1.0, box=Box((4, 4, 4)))
    >>> model = ForceModel([ConstantForce(force=(1.0, 0, 0))], BruteForce())
    >>> model.setup(st)
    >>> model.body_force(st).tolist(), model.rotation_coupled
    ([[1.0, 0.0, 0.0]], False)
    """

    def __init__(self, interactions: list[Interaction], neighbours: NeighbourFinder,
                 boundary=None, threads: int = 1):
        for it in interactions:
            check_interaction(it)
        self.interactions = list(interactions)
        self.neighbours = neighbours
        self.boundary = boundary
        by = {r: [it for it in interactions if r in it.roles] for r in
              (PAIR_RESISTANCE, PAIR_FORCE, WALL_RESISTANCE, WALL_FORCE, BODY_FORCE)}
        self.pair_resistances = by[PAIR_RESISTANCE]
        self.pair_forces_laws = by[PAIR_FORCE]
        self.wall_resistances = by[WALL_RESISTANCE]
        self.wall_forces_laws = [it for it in by[WALL_FORCE] if it.wall_reach() > 0]
        self.body_forces = by[BODY_FORCE]
        # the compiled per-pair kernels the executor's threads call (None: add_* per piece)
        self._res_kernels = law_kernels(self.pair_resistances, "pair_resistance_kernel")
        self._force_kernels = law_kernels(self.pair_forces_laws, "pair_force_kernel")
        # explicit pair force vectors with history (frictional contacts)
        self.kick_laws = [it for it in interactions if PAIR_KICK in it.roles]
        self.kick = np.zeros((0, 3))
        self.wall_kick = np.zeros((2, 3))
        self.velocity_dependent = any(it.velocity_dependent for it in self.pair_resistances)
        pair_laws = self.pair_resistances + self.pair_forces_laws + self.kick_laws
        self.has_pairs = bool(pair_laws)
        self.reach_factor = max((it.pair_reach() for it in pair_laws), default=0.0)
        self.max_gap_factor = max((it.max_gap() for it in pair_laws), default=np.inf)
        if any(it.max_gap() == np.inf for it in pair_laws):
            self.max_gap_factor = np.inf
        self._set_walls(isinstance(boundary, Walls) or (
            boundary is None and bool(self.wall_resistances or self.wall_forces_laws)))
        self.geometry = PairGeometry()
        self.walls = WallContacts()
        self.res = PairResistances.zeros(0)
        self.forces = PairForces.zeros(0)
        self.wres = WallResistances.zeros(0)
        self.wforces = PairForces.zeros(0)
        self._res_buf = np.zeros((4, 0))
        self._f_buf = np.zeros((2, 0))
        self._w_buf = np.zeros((4, 0))
        self.vwall = np.zeros((2, 3))
        self.le_dv = 0.0
        self._last_gaps = None
        self._min_block = 256
        self.threads = int(threads)

    def _set_walls(self, present: bool) -> None:
        """Whether the box has walls at z = 0 and z = Lz, and so wall pairs."""
        self.has_walls = bool(present)
        wall_laws = (self.wall_resistances + self.wall_forces_laws) if present else []
        self.wall_reach = max((it.wall_reach() for it in wall_laws), default=0.0)
        self.has_wall_pairs = self.has_walls and bool(wall_laws)

    def _check_walls(self, box) -> None:
        """A box periodic in z has no walls: a law acting only at walls is refused
        (it would silently do nothing), and the wall roles of laws that also act
        between particles (a repulsion with ``walls = True``) are switched off, as a
        scene with ``boundary = "lees_edwards"`` or ``"none"`` does."""
        if not box.periodic_z:
            return
        wall_roles = {WALL_RESISTANCE, WALL_FORCE}
        only_walls = [it for it in self.interactions if it.roles and set(it.roles) <= wall_roles]
        if only_walls:
            raise ValueError(f"{only_walls[0].name} acts between particles and walls, but the "
                             "box is periodic in z and has no walls: remove it, or use a box "
                             "with periodic_z=False (and a Walls boundary)")
        self._set_walls(False)

    @property
    def threads(self) -> int:
        """Threads (pieces) of the per-step kernels; setting it also sets those of
        the pair geometry and of the neighbour finder's displacement check."""
        return self._threads

    @threads.setter
    def threads(self, value: int) -> None:
        self._threads = int(value)
        self.geometry.threads = self._threads
        if hasattr(self.neighbours, "threads"):
            self.neighbours.threads = self._threads
        self.executor = PieceExecutor(self._threads, self._min_block)

    @property
    def parallel_min_block(self) -> int:
        """Shortest pair block [pairs] the parallel kernels split among threads, and
        shortest piece of the pair list the executor gives a thread (speed only;
        the results do not depend on it)."""
        return self._min_block

    @parallel_min_block.setter
    def parallel_min_block(self, value: int) -> None:
        self._min_block = int(value)
        self.executor = PieceExecutor(self._threads, self._min_block)

    def _fill_pair_laws(self, state, with_forces: bool = True) -> None:
        """Let the ``pair_resistance`` (and with ``with_forces`` the ``pair_force``)
        laws add into ``self.res`` and ``self.forces``: with one thread each law once
        over the whole list, otherwise each piece of the executor in its own thread
        (``lubdyn.model.pair_laws``)."""
        g = self.geometry
        if self._threads <= 1:
            for it in self.pair_resistances:
                it.add_pair_resistance(g, state, self.res)
            if with_forces:
                for it in self.pair_forces_laws:
                    it.add_pair_force(g, state, self.forces)
            return
        run_pair_laws(self.executor, g, state, self._res_kernels,
                      self._force_kernels if with_forces else (), self.res, self.forces)

    # -- set-up -----------------------------------------------------------------
    def setup(self, state) -> None:
        """Prepare for ``state``: the neighbour finder's reach (reach factor times
        the largest radius [length]), the wall velocities [length/time] and the
        Lees-Edwards velocity jump ``gdot Lz`` [length/time]."""
        self._check_walls(state.box)
        amax = float(state.radii.max()) if state.n else 1.0
        if self.has_pairs:
            self.neighbours.setup(self.reach_factor * amax)
        if isinstance(self.boundary, Walls):
            self.vwall = self.boundary.wall_velocities(state.box.lengths[2])
        if isinstance(self.boundary, LeesEdwards) and not state.box.periodic_z:
            raise ValueError("Lees-Edwards boundaries need a box periodic in z")
        self.le_dv = (self.boundary.shear_rate * state.box.lengths[2]
                      if isinstance(self.boundary, LeesEdwards) else 0.0)

    @property
    def rotation_coupled(self) -> bool:
        """Whether the pair resistances couple translation and rotation (any
        ``pair_resistance`` law present)."""
        return bool(self.pair_resistances)

    # -- per-step fill --------------------------------------------------------
    def prepare(self, state, lookahead: float = 0.0) -> None:
        """Neighbours, pair geometry, wall pairs, resistances and central forces.
        ``lookahead`` [time]: the implicit horizon of history laws (``pair_kick``),
        ``dt`` in the semi-implicit step, 0 for explicit integrators."""
        if self.has_pairs:
            self.neighbours.update(state)
            ci, cj = self.neighbours.pairs_i, self.neighbours.pairs_j
            coff = None
            if self.threads > 1:
                # the parallel kernels need the blocks of the candidate list (a finder
                # that does not order its list in blocks runs the serial kernels)
                coff = getattr(self.neighbours, "block_offsets", None)
                if coff is None or len(coff) < 1 or coff[-1] != self.neighbours.n_pairs:
                    coff = None
            self.geometry.update(state, ci, cj, self.neighbours.n_pairs, self.reach_factor,
                                 self.max_gap_factor, self.le_dv, coff,
                                 getattr(self.neighbours, "n_domains", 1))
            n = self.geometry.n
            if self._res_buf.shape[1] < n:
                cap = int(n * 1.25) + 16
                self._res_buf = np.zeros((4, cap))
                self._f_buf = np.zeros((2, cap))
            rb = self._res_buf[:, :n]
            fb = self._f_buf[:, :n]
            if self.threads > 1:
                zero_rows_parallel(self.threads, self._res_buf, n)
                zero_rows_parallel(self.threads, self._f_buf, n)
            else:
                rb[:] = 0.0
                fb[:] = 0.0
            self.res = PairResistances(rb[0], rb[1], rb[2], rb[3])
            self.forces = PairForces(fb[0], fb[1])
            for it in self.kick_laws:  # once per step: contacts and their history
                it.begin_step(self.geometry, state, lookahead)
            self._fill_pair_laws(state)
        if self.has_wall_pairs:
            self.walls.update(state, self.wall_reach)
            n = self.walls.n
            if self._w_buf.shape[1] < n:
                self._w_buf = np.zeros((4, 2 * state.n + 2))
            wb = self._w_buf[:, :n]
            wb[:] = 0.0
            self.wres = WallResistances(wb[0], wb[1])
            self.wforces = PairForces(wb[2], wb[3])
            for it in self.wall_resistances:
                it.add_wall_resistance(self.walls, state, self.wres)
            for it in self.wall_forces_laws:
                it.add_wall_force(self.walls, state, self.wforces)

    def refresh_resistances(self, state) -> None:
        """Re-evaluate the pair resistances at the velocities of ``state`` (a trial
        view, :meth:`~lubdyn.state.State.with_velocities`, in the Picard iteration)."""
        self.res.squeeze[:] = 0.0
        self.res.shear[:] = 0.0
        self.res.pump[:] = 0.0
        self.res.twist[:] = 0.0
        self._fill_pair_laws(state, with_forces=False)

    def body_force(self, state) -> np.ndarray | None:
        """Sum of the ``body_force`` laws [force], shape (N, 3), or None without any."""
        if not self.body_forces:
            return None
        out = np.zeros((state.n, 3))
        for it in self.body_forces:
            it.add_body_force(state, out)
        return out

    # -- the kernels' records ---------------------------------------------------
    def pair_coefficients(self) -> tuple:
        """The ``PairCoefficients`` record (:mod:`lubdyn.kernels.records`) of the last
        :meth:`prepare`: ``(squeeze, shear, pump, twist, force, stiffness)``."""
        res, frc = self.res, self.forces
        return (res.squeeze, res.shear, res.pump, res.twist, frc.force, frc.stiffness)

    def wall_coefficients(self) -> tuple:
        """The ``WallCoefficients`` record of the last :meth:`prepare`: ``(normal,
        tangential, force, stiffness)``."""
        return (self.wres.normal, self.wres.tangential, self.wforces.force,
                self.wforces.stiffness)

    # -- explicit evaluation ----------------------------------------------------
    def total_forces(self, state, vel, omg, store: bool):
        """Forces and torques at positions of the last :meth:`prepare` and the given
        velocities. Returns (force, torque or None, pair_force or None,
        wall_force (2,3) or None)."""
        n = state.n
        force = np.zeros((n, 3))
        rot = omg is not None
        torque = np.zeros((n, 3)) if rot else np.zeros((1, 3))
        pair_force = None
        g = self.geometry
        if self.has_pairs and g.n:
            pair_force = np.zeros((g.n, 3)) if store else np.zeros((1, 3))
            # the records of lubdyn.kernels.records, as plain tuples
            bodies = ((vel, omg, state.inv_m, state.inv_i) if rot else
                      (vel, vel, state.inv_m, state.inv_m))                      # Bodies
            out = (force, torque, pair_force)                                    # ForceSums
            if self.threads > 1 and g.block_offsets is not None:
                explicit_pair_forces_parallel(
                    self.threads, (g.block_offsets, g.n_domains, self.parallel_min_block),
                    g.record(), self.pair_coefficients(), bodies, rot, store, out)
            else:
                explicit_pair_forces(g.n, g.record(), self.pair_coefficients(), bodies, rot,
                                     store, out)
        wall_force = None
        wall_ctl = getattr(self.boundary, "wall_control", None)
        if wall_ctl is not None:  # stress-controlled walls: balanced at these velocities
            wall_ctl.balance(self, vel)
        if self.has_wall_pairs and self.walls.n:
            w = self.walls
            wall_force = np.zeros((2, 3))
            explicit_wall_forces(w.n, w.record(), self.wall_coefficients(), vel, self.vwall,
                                 True, (force, wall_force))
        kicks = self.pair_kicks(state)
        if kicks is not None:
            force += kicks[0]
            if rot:
                torque += kicks[1]
            if store and pair_force is not None:
                pair_force += self.kick
            if wall_force is not None:
                wall_force += self.wall_kick
        bf = self.body_force(state)
        if bf is not None:
            force += bf
        return force, (torque if rot else None), (pair_force if store else None), wall_force

    # -- pair kicks and contact history (laws with the ``pair_kick`` role) ---------
    def pair_kicks(self, state):
        """(force, torque or None) per particle [force], [torque] of the explicit pair
        force vectors of the ``pair_kick`` laws, or None without any; the per-pair
        vectors stay in ``self.kick`` (n, 3)."""
        g = self.geometry
        if not self.kick_laws or not self.has_pairs:
            return None
        from ..interactions.contact_kernels import pair_kick_sums

        self.kick = np.zeros((g.n, 3))
        for it in self.kick_laws:
            it.add_pair_kick(g, state, self.kick)
        rot = state.omegas is not None
        force = np.zeros((state.n, 3))
        torque = np.zeros((state.n if rot else 1, 3))
        pair_kick_sums(g.n, g.i, g.j, g.e, g.r, g.ai, g.aj, self.kick, rot, force, torque)
        self.wall_kick = np.zeros((2, 3))  # reaction of the wall-contact kicks on the walls
        for it in self.kick_laws:
            if hasattr(it, "add_particle_kicks"):
                it.add_particle_kicks(self, state, force, torque if rot else None, self.wall_kick)
        return force, (torque if rot else None)

    def update_slip(self, state, vel, omg) -> int:
        """Contacts switched from sticking to sliding at the solved velocities."""
        return sum(it.update_slip(self.geometry, state, vel, omg) for it in self.kick_laws)

    def advance_history(self, state, vel, omg, dt: float) -> None:
        """Advance the history of the ``pair_kick`` laws over a step of ``dt``."""
        for it in self.kick_laws:
            it.advance_history(self.geometry, state, vel, omg, dt)

    def state_dict(self) -> dict:
        """History of the interactions that keep one (for checkpoints)."""
        return {f"law{k}": it.state_dict() for k, it in enumerate(self.interactions)
                if it in self.kick_laws}

    def load_state_dict(self, d: dict) -> None:
        """Restore :meth:`state_dict` (a checkpoint's history of the laws that keep
        one, by position in the interaction list)."""
        for k, it in enumerate(self.interactions):
            if it in self.kick_laws and f"law{k}" in d:
                it.load_state_dict(d[f"law{k}"])

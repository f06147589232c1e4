"""The model's executor for pair laws: every ``pair_resistance`` and ``pair_force``
law on contiguous pieces of the active pair list, one piece per thread, all at once.

A law that declares its compiled per-pair kernel
(:meth:`~lubdyn.interactions.base.Interaction.pair_resistance_kernel`,
:meth:`~lubdyn.interactions.base.Interaction.pair_force_kernel`) is called as
``kernel(a, b, pairs, vel, omg, params, out)`` on its piece ``[a, b)`` with the
whole arrays: one call of compiled code per piece and law, no Python objects built
in between, and the kernel (compiled ``nogil=True``) runs while the other thread
runs its own piece. A law without it gets a :class:`~lubdyn.geometry.PairView`
of its piece and the matching slices of the outputs through its ``add_*`` method,
as on one thread: the result is the same, but the pieces run at once only while
that method is inside code that releases the interpreter's lock (a ``nogil``
kernel); its Python and NumPy work takes turns, so such a law gets no
speed-up it can rely on.

In each piece the laws add into ``out[k]`` in the model's order (resistance laws,
then force laws, each in scene order), exactly as one thread does over the whole
list; each pair's sums are thus formed from the same terms in the same order, and
the result is bit for bit that of one thread.
"""

from __future__ import annotations

from ..interactions.base import PairForces, PairKernel, PairResistances, check_pair_kernel


def law_kernels(laws, hook: str) -> list[tuple[object, PairKernel | None]]:
    """Each law with what its hook (``"pair_resistance_kernel"`` or
    ``"pair_force_kernel"``) returns, type-checked (asked once: laws are frozen)."""
    out = []
    for law in laws:
        pk = getattr(law, hook)()
        check_pair_kernel(law, pk)
        out.append((law, None if pk is None else PairKernel(*pk)))
    return out


def run_pair_laws(executor, g, state, resistances, forces, res: PairResistances,
                  frc: PairForces) -> None:
    """Let the ``resistances`` and ``forces`` laws (lists of ``(law, PairKernel or
    None)``) add into ``res`` and ``frc`` over the pieces of ``executor``
    (:class:`~lubdyn.kernels.schedule.PieceExecutor`) of the active pairs ``g``."""
    pairs = g.record()  # the PairArrays record (lubdyn.kernels.records)
    vel = state.velocities
    omg = state.omegas if state.omegas is not None else vel
    out_r = (res.squeeze, res.shear, res.pump, res.twist)
    out_f = (frc.force, frc.stiffness)
    python_laws = any(pk is None for _, pk in (*resistances, *forces))

    def piece(a: int, b: int) -> None:
        view = g.view(a, b) if python_laws else None
        for law, pk in resistances:
            if pk is not None:
                pk.kernel(a, b, pairs, vel, omg, pk.params, out_r)
                continue
            law.add_pair_resistance(view, state, PairResistances(
                res.squeeze[a:b], res.shear[a:b], res.pump[a:b], res.twist[a:b]))
        for law, pk in forces:
            if pk is not None:
                pk.kernel(a, b, pairs, vel, omg, pk.params, out_f)
                continue
            law.add_pair_force(view, state, PairForces(frc.force[a:b], frc.stiffness[a:b]))

    executor.run(g.n, piece)

"""Block-parallel kernels (threads > 1): bit-for-bit the single-thread trajectory."""

import numpy as np
import pytest

from lubdyn import Box, Simulation, State
from lubdyn.errors import SceneError
from lubdyn.integrators import SemiImplicit
from lubdyn.interactions import BallMelroseLubrication, DLVORepulsion
from lubdyn.neighbours import BruteForce
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene

# split even the short colour blocks of these small systems among the threads
MIN_BLOCK = 4


def _scene(integrator: dict, rotation=True, walls=True, observables=None, steps=50):
    return example_scene("walls" if walls else "lees_edwards", integrator=integrator,
                         rotation=rotation, steps=steps,
                         observables=observables or [{"type": "diagnostics"},
                                                     {"type": "stress"}])


def _run(d, threads, steps, pieces=None, domain_width=None):
    sim = build_simulation(load_scene(d), threads=threads)
    sim.model.parallel_min_block = MIN_BLOCK
    if domain_width is not None:
        sim.model.neighbours.domain_width = domain_width  # slabs in this small box
    if pieces is not None:
        sim.model.threads = pieces  # split into this many pieces (any count is exact)
    df = sim.run(steps=steps)
    st = sim.state
    return sim, (st.positions.copy(), st.velocities.copy(),
                 None if st.omegas is None else st.omegas.copy(), df.to_numpy())


def _assert_identical(a, b):
    for x, y in zip(a, b, strict=True):
        if x is None:
            assert y is None
        else:
            assert np.array_equal(x, y, equal_nan=True)


@pytest.mark.parametrize("integrator", [
    {"type": "semi_implicit", "dt": 3e-4},
    {"type": "velocity_verlet", "dt": 2e-5},
], ids=["semi_implicit", "velocity_verlet"])
@pytest.mark.parametrize("domain_width", [None, 1.4, 0.9], ids=["1slab", "2slabs", "4slabs"])
def test_two_threads_bitwise_identical(integrator, domain_width):
    d = _scene(integrator)
    sim1, ref = _run(d, 1, 50, domain_width=domain_width)
    sim2, par = _run(d, 2, 50, domain_width=domain_width)
    assert sim2.model.geometry.block_offsets is not None  # the parallel path ran
    assert sim1.model.geometry.block_offsets is None
    slabs = {None: 1, 1.4: 2, 0.9: 4}[domain_width]
    assert sim1.model.neighbours.n_domains == sim2.model.geometry.n_domains == slabs
    assert sim2.model.geometry.n > 0 and sim2.model.walls.n > 0
    _assert_identical(ref, par)
    if integrator["type"] == "semi_implicit":
        assert sim1.sweeps_spent == sim2.sweeps_spent


def test_any_piece_count_and_other_paths_identical():
    """Three pieces on two threads; Gauss-Seidel iterations, translation-only sweeps
    with Lees-Edwards, and the published control."""
    d = _scene({"type": "semi_implicit", "dt": 1e-3, "iterations": 3}, steps=20)
    _assert_identical(_run(d, 1, 20)[1], _run(d, 2, 20, pieces=3)[1])
    # three pieces over four slabs, one piece per slab, more pieces than slabs
    ref = _run(d, 1, 20, domain_width=0.9)[1]
    for pieces in (3, 4, 7):
        _assert_identical(ref, _run(d, 2, 20, pieces=pieces, domain_width=0.9)[1])
    d = _scene({"type": "semi_implicit", "dt": 1e-3, "control": "published"},
               rotation=False, walls=False, observables=[{"type": "stress"}], steps=20)
    _assert_identical(_run(d, 1, 20)[1], _run(d, 2, 20)[1])


def test_momentum_conserved_with_threads():
    rng = np.random.default_rng(7)
    L, n = 14.0, 60
    pos = []
    while len(pos) < n:
        p = rng.uniform(0, L, 3)
        if all(np.linalg.norm((p - q + L / 2) % L - L / 2) > 2.05 for q in pos):
            pos.append(p)
    vel = rng.normal(0, 0.5, (n, 3))
    om = rng.normal(0, 0.5, (n, 3))
    out = []
    for threads in (1, 2):
        st = State.from_arrays(np.array(pos), 1.0, Box((L, L, L), periodic_z=True),
                               velocities=vel, omegas=om)
        p0 = st.linear_momentum()
        laws = [BallMelroseLubrication(8.46, 3.0), DLVORepulsion(8.4318e-3, walls=False)]
        sim = Simulation(st, laws, SemiImplicit(1e-3), neighbours=BruteForce(skin=0.3),
                         threads=threads)
        sim.model.parallel_min_block = MIN_BLOCK
        sim.run(steps=20)
        scale = np.abs(st.masses[:, None] * st.velocities).sum() + 1.0
        assert np.allclose(st.linear_momentum(), p0, atol=1e-13 * scale * 20)
        out.append((st.positions.copy(), st.velocities.copy(), st.omegas.copy()))
    _assert_identical(out[0], out[1])


@pytest.mark.parametrize("domain_width", [None, 0.9])
def test_active_block_offsets_match_filtered_candidates(domain_width):
    from lubdyn.kernels.geometry import active_pairs_parallel

    d = _scene({"type": "semi_implicit", "dt": 1e-3})
    sim = build_simulation(load_scene(d), threads=2)
    if domain_width is not None:
        sim.model.neighbours.domain_width = domain_width
    sim.setup()
    st, nb_ = sim.state, sim.model.neighbours
    nb_.update(st)
    g = sim.model.geometry
    g.threads = 1
    g.update(st, nb_.pairs_i, nb_.pairs_j, nb_.n_pairs, 3.0, 1.0, 0.0)
    ref = [a.copy() for a in (g.i, g.j, g.r, g.e, g.s, g.ai, g.aj, g.shift)]
    cand_off = nb_.block_offsets
    ndom = nb_.n_domains
    assert ndom == (1 if domain_width is None else 4)
    for pieces in (2, 3, 7):
        cap = nb_.n_pairs + 1
        out = (np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros((cap, 3)),
               np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap))
        # two pieces meet in place and need no scratch
        tmp = tuple(np.zeros((0,) + a.shape[1:], a.dtype) if pieces == 2 else np.zeros_like(a)
                    for a in out)
        lx, ly, lz = st.box.lengths
        start, n, off = active_pairs_parallel(pieces, cand_off, (nb_.pairs_i, nb_.pairs_j),
                                              st.positions, st.radii,
                                              (lx, ly, lz, st.box.periodic_z, 0.0, 0.0), 3.0,
                                              1.0, out, tmp)
        assert n == len(ref[0])
        assert 0 <= start <= nb_.n_pairs - n
        # the PairArrays fields in the order of ref
        out = [out[k][start:start + n] for k in (0, 1, 3, 2, 7, 4, 5, 6)]
        for x, y in zip(ref, out, strict=True):
            assert np.array_equal(x, y)
        # active block offsets: candidates kept before each candidate block offset
        ci, cj = nb_.pairs
        kept = np.isin(ci * st.n + cj, ref[0] * st.n + ref[1])
        expect = np.concatenate([[0], np.cumsum(kept)])[cand_off]
        assert np.array_equal(off, expect)
        slab_parts = []
        for c in range(len(off) - 1):
            a, b = off[c], off[c + 1]
            parts = np.concatenate([out[0][a:b], out[1][a:b]])
            if c < ndom:
                slab_parts.append(set(parts.tolist()))
            else:  # pairs of one colour share no particle
                assert len(np.unique(parts)) == len(parts)
        for a in range(len(slab_parts)):  # two slabs share no particle
            for b in range(a):
                assert not slab_parts[a] & slab_parts[b]


def test_threads_from_scene_and_validation():
    d = _scene({"type": "semi_implicit", "dt": 1e-3})
    d["run"]["threads"] = 2
    sc = load_scene(d)
    assert sc.resolved["run"]["threads"] == 2
    assert build_simulation(sc).threads == 2
    assert "threads" not in load_scene(_scene({"type": "euler", "dt": 1e-5})).resolved["run"]
    d["run"]["threads"] = 0
    with pytest.raises(SceneError, match="run.threads"):
        load_scene(d)
    with pytest.raises(ValueError):
        build_simulation(load_scene(_scene({"type": "euler", "dt": 1e-5})), threads=0)


def test_sweep_kernels_with_overflow_block_identical():
    """A star of 300 pairs around particle 0 needs more than 256 colours: single-pair
    colours plus an overflow block whose pairs share a particle (swept in order)."""
    from lubdyn.kernels import forces, gap_limit, pair_pass
    from lubdyn.kernels.neighbours import colour_pairs
    from lubdyn.kernels.records import Bodies, PairArrays, PairCoefficients, as_record

    rng = np.random.default_rng(5)
    npart = 301
    # star plus a random matching, so that the first colours hold several pairs
    ci = np.concatenate([np.zeros(300, np.int64), np.arange(1, 151)])
    cj = np.concatenate([np.arange(1, 301), np.arange(151, 301)])
    order, offsets = colour_pairs(ci, cj, len(ci), npart)
    assert len(offsets) == 258  # colours 0..255 and the overflow colour 256
    pi, pj = ci[order], cj[order]
    n = len(pi)
    e = rng.normal(size=(n, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    r = 2.0 + rng.uniform(0.01, 0.5, n)
    ai = np.ones(n)
    aj = np.ones(n)
    shift = rng.normal(0, 0.1, n)
    sq, sh, pu, tw = (rng.uniform(1, 50, n) for _ in range(4))
    f, kst = rng.uniform(0, 1e-2, n), rng.uniform(0, 10, n)
    gap = r - 2.0
    inv_m = rng.uniform(0.2, 0.3, npart)
    inv_i = rng.uniform(0.5, 0.7, npart)
    vel0 = rng.normal(size=(npart, 3))
    om0 = rng.normal(size=(npart, 3))
    for accumulate, iterate in ((True, 0.0), (False, 1.0), (False, 1.4)):
        out = []
        for par in (False, True):
            v, w = vel0.copy(), om0.copy()
            imp = np.zeros((n, 3))
            store = np.zeros((n, 9))
            store_t = np.zeros((n, 3))
            vt = vel0.copy()
            imp_t = np.zeros((n, 3))
            for _ in range(3):
                pairs = as_record(PairArrays(pi, pj, e, r, ai, aj, shift, gap))
                coef = as_record(PairCoefficients(sq, sh, pu, tw, f, kst))
                params = (1e-3, 1e-3, 0.5e3, iterate, accumulate)  # PassParams
                rot = (pairs, coef, as_record(Bodies(v, w, inv_m, inv_i)), params, imp, store)
                trans = (pairs, coef, as_record(Bodies(vt, vt, inv_m, inv_m)), params, imp_t,
                         store_t)
                if par:
                    pair_pass.pass_pairs_rot_parallel(3, (offsets, 0, 1), *rot)
                    pair_pass.pass_pairs_trans_parallel(3, (offsets, 0, 1), *trans)
                else:
                    pair_pass.pass_pairs_rot(n, *rot)
                    pair_pass.pass_pairs_trans(n, *trans)
            bound = np.full(1, np.inf)
            bodies = as_record(Bodies(v, w, inv_m, inv_i))
            c = (gap_limit.project_gap_limits_parallel(3, (offsets, 0, 1), pairs, bodies, 10.0,
                                                       1e-3, accumulate, imp, bound) if par else
                 gap_limit.project_gap_limits(n, pairs, bodies, 10.0, 1e-3, accumulate, imp,
                                              bound))
            force, torque = np.zeros((npart, 3)), np.zeros((npart, 3))
            pf = np.zeros((n, 3))
            if par:
                forces.explicit_pair_forces_parallel(3, (offsets, 0, 1), pairs, coef, bodies,
                                                     True, True, (force, torque, pf))
            else:
                forces.explicit_pair_forces(n, pairs, coef, bodies, True, True,
                                            (force, torque, pf))
            out.append((v, w, imp, store, vt, imp_t, store_t, c, bound, force, torque, pf))
        for x, y in zip(*out, strict=True):
            assert np.array_equal(x, y)


@pytest.mark.parametrize("pieces", [2, 3, 8])
def test_motion_kernels_in_pieces_identical(pieces):
    """Position updates and kicks split into pieces: the serial result, and a NaN
    velocity still reported as the largest speed."""
    from lubdyn.integrators import motion

    rng = np.random.default_rng(pieces)
    n = 101
    pos0 = rng.uniform(-1, 13, (n, 3))
    vel0 = rng.normal(0, 5, (n, 3))
    f0, f1 = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    inv_m = rng.uniform(0.1, 1, n)
    args = (0.01, 12.0, 12.0, 12.0, True, 0.7, 0.3)
    for nan in (False, True):
        v_in = vel0.copy()
        if nan:
            v_in[57, 1] = np.nan
        out = []
        for threads in (1, pieces):
            p, v = pos0.copy(), v_in.copy()
            m1 = motion.advance_positions(p, v, *args, threads=threads)
            m2 = motion.advance_positions_quadratic(p, v, f0, inv_m, *args, threads=threads)
            k = np.empty_like(v)
            motion.kick(v, f0, inv_m, 0.3, k, threads=threads)
            motion.kick_average(v, f0, f1, inv_m, 0.2, threads=threads)
            out.append((p, v, k, np.array([m1, m2])))
        for x, y in zip(*out, strict=True):
            assert np.array_equal(x, y, equal_nan=True)
        assert np.isnan(out[0][3]).all() == nan and np.isnan(out[1][3]).all() == nan


@pytest.mark.parametrize("threads", [1, 2])
def test_numpy_runs_on_one_blas_thread_during_a_run(threads):
    """OpenBLAS threads would contend with numba's spinning workers (and take a
    core a single-thread run does not own); the limit holds only inside run()."""
    threadpoolctl = pytest.importorskip("threadpoolctl")

    def blas_threads():
        return [p["num_threads"] for p in threadpoolctl.threadpool_info()
                if p["user_api"] == "blas"]

    before = blas_threads()
    if not before:
        pytest.skip("NumPy reports no BLAS thread pool here")
    seen = []
    sim = build_simulation(load_scene(_scene({"type": "semi_implicit", "dt": 1e-3})),
                           threads=threads)
    sim.run(steps=3, callbacks=[lambda s: seen.append(blas_threads())])
    assert seen and all(all(n == 1 for n in ns) for ns in seen)
    assert set(blas_threads()) == set(before)  # restored (scipy may load its own)


def test_only_callbacks_that_read_gaps_cost_an_exact_gap_pass(monkeypatch):
    """A callback that declares ``reads_gaps = False`` adds no gap pass; one that
    reads them (the default, and any plain function) gets exact gaps on the steps
    it fires, and sees them positive."""
    from lubdyn.simulation import Callback

    sim = build_simulation(load_scene(_scene({"type": "semi_implicit", "dt": 1e-3})))
    sim.setup()  # observables are sampled every 10 steps (they read the gaps too)
    calls = []
    real = sim.model.gaps_now

    def counted(state):
        calls.append(state.step)
        return real(state)

    monkeypatch.setattr(sim.model, "gaps_now", counted)

    class Quiet(Callback):
        every = 1
        reads_gaps = False

        def __call__(self, s):
            pass

    class Reader(Callback):
        every = 4

        def __init__(self):
            self.seen = []

        def __call__(self, s):
            self.seen.append(s.model.min_gaps())

    sim.run(steps=12, callbacks=[Quiet()])
    assert calls == [10]  # the sample; the integrator certified the other steps' gaps
    reader = Reader()
    sim.run(steps=12, callbacks=[Quiet(), reader])
    assert calls == [10, 16, 20, 24]
    assert all(g > 0 and w > 0 for (g, _), (w, _) in reader.seen)

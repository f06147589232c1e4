"""The kernels take typed records: few arguments, each record against a NumPy reference.

Every numba kernel of :mod:`lubdyn.kernels` groups its arrays into the records of
:mod:`lubdyn.kernels.records` (no kernel takes more than ten arguments); the
record kernels are checked here against plain NumPy references written from
their docstrings, the builders of the upper layers (``PairGeometry.record`` etc.)
against the records' field order, and the old positional forms kept in
``lubdyn.integrators.pair_algebra`` against the record kernels, bit for bit.
"""

import inspect
import re

import numba
import numpy as np
import pytest

import lubdyn.kernels.records as records
from lubdyn.geometry import PairGeometry, WallContacts, box_record
from lubdyn.integrators import pair_algebra
from lubdyn.kernels import forces, gap_limit, geometry, motion, neighbours, pair_pass, schedule
from lubdyn.kernels.records import (
    Bodies,
    BoxRecord,
    Candidates,
    ForceSums,
    PairArrays,
    PairCoefficients,
    Schedule,
    WallArrays,
    WallCoefficients,
    WallForceSums,
    as_record,
)
from lubdyn.scene import build_simulation, load_scene
from lubdyn.testing import example_scene
from lubdyn.testing.reference import pair_form_force_torque

MODULES = (forces, gap_limit, geometry, motion, neighbours, pair_pass, records, schedule)
RECORD_CLASSES = (PairArrays, PairCoefficients, Bodies, WallArrays, WallCoefficients, BoxRecord,
                  Candidates, Schedule, records.PassParams, ForceSums, WallForceSums)

# the kernels whose arguments this module's records group (before: 10 to 32 each)
GROUPED = ("active_pairs_parallel", "active_pairs_tail_kernel", "_active_pairs",
           "active_pairs_kernel", "current_min_gap", "wall_contacts_kernel",
           "explicit_pair_forces_parallel", "explicit_pair_forces", "explicit_wall_forces",
           "max_stiffness", "max_stiffness_parallel", "max_wall_stiffness",
           "project_gap_limits_parallel", "project_gap_limits", "project_wall_limits",
           "pass_walls", "pass_pairs_rot", "pass_pairs_trans", "pass_pairs_rot_parallel",
           "pass_pairs_trans_parallel")


def _kernels():
    for mod in MODULES:
        for name, obj in vars(mod).items():
            if isinstance(obj, numba.core.registry.CPUDispatcher) and \
                    obj.py_func.__module__ == mod.__name__:
                yield name, obj


def test_no_kernel_takes_more_than_ten_arguments():
    counts = {name: len(inspect.signature(k.py_func).parameters) for name, k in _kernels()}
    assert set(GROUPED) <= set(counts)
    assert {n: c for n, c in counts.items() if c > 10} == {}


def test_every_record_field_is_documented_with_the_record():
    """Each record has its paragraph in the module docstring naming all its fields."""
    doc = records.__doc__
    for rec in RECORD_CLASSES:
        head = f":class:`{rec.__name__}`"
        assert head in doc, rec.__name__
        para = doc[doc.index(head):].split("\n\n")[0]
        words = set(re.findall(r"\w+", para))
        missing = [f for f in rec._fields if f not in words]
        assert not missing, (rec.__name__, missing)


# ------------------------------------------------------------------ references

def _minimum_image_ref(d, box):
    """Minimum image of separations ``d`` (m, 3) in a ``BoxRecord`` (NumPy)."""
    lx, ly, lz, periodic_z, le_offset, _ = box
    d = d.copy()
    if periodic_z:
        kz = np.floor(d[:, 2] / lz + 0.5)
        d[:, 2] -= kz * lz
        d[:, 0] -= kz * le_offset
    d[:, 0] -= lx * np.floor(d[:, 0] / lx + 0.5)
    d[:, 1] -= ly * np.floor(d[:, 1] / ly + 0.5)
    return d


def _active_pairs_ref(ci, cj, pos, radii, box, reach, max_gap):
    """The active pairs as ``PairArrays`` fields (NumPy, candidate order)."""
    d0 = pos[ci] - pos[cj]
    d = _minimum_image_ref(d0, box)
    r = np.sqrt((d ** 2).sum(1))
    ai, aj = radii[ci], radii[cj]
    s = r - ai - aj
    keep = (r < 0.5 * reach * (ai + aj)) & (s * (ai + aj) <= max_gap * 2 * ai * aj)
    shift = np.floor(d0[:, 2] / box[2] + 0.5) * box[5] if box[3] else np.zeros(len(ci))
    e = d / r[:, None]
    return tuple(a[keep] for a in (ci, cj, e, r, ai, aj, shift, s))


def _cloud(seed, n=60, size=6.0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, size, (n, 3))
    radii = rng.uniform(0.3, 0.6, n)
    ci, cj = (a.astype(np.int64) for a in np.triu_indices(n, 1))
    return rng, pos, radii, ci, cj


def _empty_pairs(cap):
    return as_record(PairArrays(np.zeros(cap, np.int64), np.zeros(cap, np.int64),
                                np.zeros((cap, 3)), *(np.zeros(cap) for _ in range(5))))


@pytest.mark.parametrize("periodic_z", [False, True])
def test_active_pairs_match_the_numpy_reference(periodic_z):
    _, pos, radii, ci, cj = _cloud(1)
    box = as_record(BoxRecord(6.0, 6.0, 6.0, periodic_z, 1.7 if periodic_z else 0.0,
                        0.4 if periodic_z else 0.0))
    ref = _active_pairs_ref(ci, cj, pos, radii, box, 3.0, 1.0)
    assert 0 < len(ref[0]) < len(ci)
    out = _empty_pairs(len(ci))
    n = geometry.active_pairs_kernel(len(ci), as_record(Candidates(ci, cj)), pos, radii, box,
                                     3.0, 1.0, out)
    assert n == len(ref[0])
    for field, a, b in zip(PairArrays._fields, out, ref, strict=True):
        assert np.allclose(a[:n], b, rtol=0, atol=1e-12), field
    # the tail form fills the same list ending at a given slot
    tail = _empty_pairs(len(ci) + 5)
    m = geometry.active_pairs_tail_kernel(len(ci), (ci, cj), pos, radii, box, 3.0, 1.0,
                                          len(ci) + 5, tail)
    assert m == n
    for a, b in zip(out, tail, strict=True):
        assert np.array_equal(a[:n], b[len(ci) + 5 - n: len(ci) + 5])


@pytest.mark.parametrize("nt", [2, 3, 4])
def test_active_pairs_parallel_is_the_serial_list(nt):
    _, pos, radii, ci, cj = _cloud(2)
    box = (6.0, 6.0, 6.0, True, 0.9, 0.2)
    cand_offsets = np.array([0, 400, 700, 1000, len(ci)], np.int64)
    serial = _empty_pairs(len(ci))
    n = geometry.active_pairs_kernel(len(ci), (ci, cj), pos, radii, box, 3.0, 1.0, serial)
    out = _empty_pairs(len(ci))
    tmp = _empty_pairs(len(ci))
    start, m, offsets = geometry.active_pairs_parallel(nt, cand_offsets, (ci, cj), pos, radii,
                                                       box, 3.0, 1.0, out, tmp)
    assert m == n
    for a, b in zip(serial, out, strict=True):
        assert np.array_equal(a[:n], b[start:start + n])
    kept = np.concatenate([[0], np.cumsum(np.isin(ci * 100 + cj, serial[0][:n] * 100 +
                                                  serial[1][:n]))])
    assert np.array_equal(offsets, kept[cand_offsets])


def test_current_min_gap_and_wall_pairs_match_numpy():
    _, pos, radii, ci, cj = _cloud(3)
    box = as_record(BoxRecord(6.0, 6.0, 6.0, True, 2.5, 0.0))
    d = _minimum_image_ref(pos[ci] - pos[cj], box)
    gaps = np.sqrt((d ** 2).sum(1)) - radii[ci] - radii[cj]
    g, k = geometry.current_min_gap(len(ci), as_record(Candidates(ci, cj)), pos, radii, box)
    assert k == int(np.argmin(gaps)) and np.isclose(g, gaps.min(), rtol=0, atol=1e-12)
    assert geometry.current_min_gap(0, (ci, cj), pos, radii, box)[1] == -1
    cap = 2 * len(radii)
    out = as_record(WallArrays(np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros(cap),
                               np.zeros(cap)))
    n = geometry.wall_contacts_kernel(pos, radii, 6.0, 1.0, out)
    hb, ht = pos[:, 2] - radii, 6.0 - pos[:, 2] - radii
    ref = sorted([(p, 0, 1.0, hb[p]) for p in range(len(radii)) if hb[p] < radii[p]] +
                 [(p, 1, -1.0, ht[p]) for p in range(len(radii)) if ht[p] < radii[p]])
    got = sorted(zip(*(a[:n].tolist() for a in out), strict=True))
    assert n == len(ref) > 0
    assert np.allclose(np.array(got), np.array(ref), rtol=0, atol=1e-12)


def _pair_problem(seed, n=80, npart=50):
    """A random pair list with coefficients and bodies: the pairs before the last
    ``npart // 2`` may share particles, those share none (one colour block)."""
    rng = np.random.default_rng(seed)
    m = n - npart // 2
    pi = np.concatenate([rng.integers(0, npart, m), np.arange(0, npart - 1, 2)])
    pj = np.concatenate([(pi[:m] + 1 + rng.integers(0, npart - 1, m)) % npart,
                         np.arange(1, npart, 2)])
    e = rng.normal(size=(n, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    ai, aj = rng.uniform(0.5, 1.5, n), rng.uniform(0.5, 1.5, n)
    gap = rng.uniform(0.01, 0.3, n)
    pairs = (pi, pj, e, ai + aj + gap, ai, aj, rng.normal(0, 0.1, n), gap)
    coef = tuple(rng.uniform(0.1, 5.0, n) for _ in range(6))
    bodies = (rng.normal(size=(npart, 3)), rng.normal(size=(npart, 3)),
              rng.uniform(0.5, 2.0, npart), rng.uniform(0.5, 2.0, npart))
    return pairs, coef, bodies


def test_explicit_pair_forces_match_the_pair_form_reference():
    pairs, coef, bodies = _pair_problem(4)
    pi, pj, e, r, ai, aj, shift, _ = pairs
    vel, omg = bodies[0], bodies[1]
    npart, n = vel.shape[0], len(pi)
    out = as_record(ForceSums(np.zeros((npart, 3)), np.zeros((npart, 3)), np.zeros((n, 3))))
    forces.explicit_pair_forces(n, pairs, coef, bodies, True, True, out)
    f_ref, t_ref, pf_ref = np.zeros((npart, 3)), np.zeros((npart, 3)), np.zeros((n, 3))
    for k in range(n):
        i, j = pi[k], pj[k]
        vj = vel[j] + np.array([shift[k], 0.0, 0.0])   # j's Lees-Edwards image
        fi, ti, tj = pair_form_force_torque(e[k], r[k], ai[k], aj[k], vel[i], vj, omg[i],
                                            omg[j], coef[0][k], coef[1][k], coef[2][k],
                                            coef[3][k], coef[4][k])
        f_ref[i] += fi
        f_ref[j] -= fi
        t_ref[i] += ti
        t_ref[j] += tj
        pf_ref[k] = fi
    for a, b in zip(out, (f_ref, t_ref, pf_ref), strict=True):
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12)
    # in the phases of a schedule (a serial block, then a colour block split among
    # the threads): the serial sums bit for bit
    par = (np.zeros((npart, 3)), np.zeros((npart, 3)), np.zeros((n, 3)))
    sched = as_record(Schedule(np.array([0, n - npart // 2, n]), 1, 1))
    forces.explicit_pair_forces_parallel(3, sched, pairs, coef, bodies, True, True, par)
    for a, b in zip(out, par, strict=True):
        assert np.array_equal(a, b)


def test_explicit_wall_forces_and_stiffness_match_numpy():
    rng = np.random.default_rng(5)
    npart, n = 20, 12
    walls = (rng.integers(0, npart, n), rng.integers(0, 2, n), rng.choice([-1.0, 1.0], n),
             rng.uniform(0.01, 0.2, n))
    coef = tuple(rng.uniform(0.1, 3.0, n) for _ in range(4))
    vel, vwall = rng.normal(size=(npart, 3)), rng.normal(size=(2, 3))
    out = as_record(WallForceSums(np.zeros((npart, 3)), np.zeros((2, 3))))
    forces.explicit_wall_forces(n, as_record(WallArrays(*walls)),
                                as_record(WallCoefficients(*coef)), vel, vwall, True, out)
    p, w, nz = walls[0], walls[1], walls[2]
    rel = vel[p] - vwall[w]
    fk = -coef[1][:, None] * rel
    fk[:, 2] = (coef[2] - coef[0] * rel[:, 2] * nz) * nz
    f_ref, w_ref = np.zeros((npart, 3)), np.zeros((2, 3))
    np.add.at(f_ref, p, fk)
    np.add.at(w_ref, w, -fk)
    assert np.allclose(out[0], f_ref, rtol=0, atol=1e-12)
    assert np.allclose(out[1], w_ref, rtol=0, atol=1e-12)
    inv_m = rng.uniform(0.5, 2.0, npart)
    assert forces.max_wall_stiffness(n, walls, coef, 0.1, inv_m) == \
        pytest.approx(((coef[0] + 0.1 * coef[3]) * inv_m[p]).max(), rel=1e-15)
    pairs, pcoef, bodies = _pair_problem(6)
    pi, pj, inv_m = pairs[0], pairs[1], bodies[2]
    expect = ((pcoef[0] + 0.1 * pcoef[5]) * (inv_m[pi] + inv_m[pj])).max()
    n = len(pi)
    assert forces.max_stiffness(n, pairs, pcoef, 0.1, inv_m) == pytest.approx(expect, rel=1e-15)
    assert forces.max_stiffness_parallel(3, n, pairs, pcoef, 0.1, inv_m) == \
        forces.max_stiffness(n, pairs, pcoef, 0.1, inv_m)


def test_gap_limit_projection_matches_numpy_on_disjoint_pairs():
    """Pairs that share no particle: the sequential pass is the vectorised projection."""
    rng = np.random.default_rng(7)
    n, dt, lim = 25, 1e-2, 50.0
    pi, pj = np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)
    e = rng.normal(size=(n, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    gap, shift = rng.uniform(0.01, 0.1, n), rng.normal(0, 0.5, n)
    pairs = (pi, pj, e, gap + 2, np.ones(n), np.ones(n), shift, gap)
    vel = rng.normal(scale=3.0, size=(2 * n, 3))
    inv_m = rng.uniform(0.5, 2.0, 2 * n)
    v0 = vel.copy()
    imp, bound = np.zeros((n, 3)), np.full(1, np.inf)
    c = gap_limit.project_gap_limits(n, pairs, (vel, vel, inv_m, inv_m), lim, dt, True, imp,
                                     bound)
    dv = v0[pi] - v0[pj] - shift[:, None] * np.array([1.0, 0, 0])
    vn = (dv * e).sum(1)
    vmin = -lim * gap
    act = vn < vmin
    jn = np.where(act, (vmin - vn) / (inv_m[pi] + inv_m[pj]), 0.0)
    v_ref = v0.copy()
    v_ref[pi] += (jn * inv_m[pi])[:, None] * e
    v_ref[pj] -= (jn * inv_m[pj])[:, None] * e
    assert c == act.sum() > 0
    assert np.allclose(vel, v_ref, rtol=0, atol=1e-12)
    assert np.allclose(imp, jn[:, None] * e, rtol=0, atol=1e-12)
    assert np.isclose(bound[0], (gap + dt * np.maximum(vn, vmin)).min(), rtol=0, atol=1e-12)


# ------------------------------------------------------------ builders, old forms

def test_the_upper_layers_build_records_in_field_order():
    sim = build_simulation(load_scene(example_scene("walls", n=60, steps=1)))
    sim.run(steps=1)
    st, model = sim.state, sim.model
    g = model.geometry
    assert g.n > 0 and model.walls.n > 0
    names = {"gap": "s"}
    for field, a in zip(PairArrays._fields, g.record(), strict=True):
        assert np.array_equal(a, getattr(g, names.get(field, field)))
    wnames = {"gap": "h"}
    for field, a in zip(WallArrays._fields, model.walls.record(), strict=True):
        assert np.array_equal(a, getattr(model.walls, wnames.get(field, field)))
    coef = dict(zip(PairCoefficients._fields, model.pair_coefficients(), strict=True))
    assert coef["squeeze"] is model.res.squeeze and coef["stiffness"] is model.forces.stiffness
    wcoef = dict(zip(WallCoefficients._fields, model.wall_coefficients(), strict=True))
    assert wcoef["normal"] is model.wres.normal and wcoef["force"] is model.wforces.force
    box = dict(zip(BoxRecord._fields, box_record(st, 0.25), strict=True))
    assert (box["lx"], box["ly"], box["lz"]) == tuple(st.box.lengths)
    assert box["periodic_z"] == st.box.periodic_z and box["le_dv"] == 0.25
    assert PairGeometry().record()[0].size == 0 and WallContacts().record()[0].size == 0


def test_the_old_positional_forms_are_the_record_kernels():
    pairs, coef, bodies = _pair_problem(8)
    pi, pj, e, r, ai, aj, shift, gap = pairs
    sq, sh, pu, tw, f, kst = coef
    vel, omg, inv_m, _ = bodies
    npart, n = vel.shape[0], len(pi)
    a = [np.zeros((npart, 3)), np.zeros((npart, 3)), np.zeros((n, 3))]
    b = [np.zeros((npart, 3)), np.zeros((npart, 3)), np.zeros((n, 3))]
    pair_algebra.explicit_pair_forces(n, pi, pj, e, r, ai, aj, shift, sq, sh, pu, tw, f, vel,
                                      omg, True, *a[:2], True, a[2])
    forces.explicit_pair_forces(n, pairs, coef, bodies, True, True, tuple(b))
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert pair_algebra.max_stiffness(n, pi, pj, sq, kst, 0.1, inv_m) == \
        forces.max_stiffness(n, pairs, coef, 0.1, inv_m)
    v1, v2 = vel.copy(), vel.copy()
    b1, b2 = np.full(1, np.inf), np.full(1, np.inf)
    i1, i2 = np.zeros((n, 3)), np.zeros((n, 3))
    c1 = pair_algebra.project_gap_limits(n, pi, pj, e, shift, gap, v1, inv_m, 30.0, True, i1,
                                         1e-2, b1)
    c2 = gap_limit.project_gap_limits(n, pairs, (v2, v2, inv_m, inv_m), 30.0, 1e-2, True, i2, b2)
    assert c1 == c2 > 0
    assert np.array_equal(v1, v2) and np.array_equal(i1, i2) and np.array_equal(b1, b2)


def test_the_parallel_geometry_pass_refuses_offsets_of_another_list():
    """The parallel pass reads the candidate count from the block offsets: offsets
    that end elsewhere are an error, not a shorter list."""
    sim = build_simulation(load_scene(example_scene("walls", n=60, steps=1)))
    sim.setup()
    st, nb_ = sim.state, sim.model.neighbours
    nb_.update(st)
    g = PairGeometry(threads=2)
    offsets = np.array([0, nb_.n_pairs - 1], np.int64)
    with pytest.raises(ValueError, match="candidate block offsets"):
        g.update(st, nb_.pairs_i, nb_.pairs_j, nb_.n_pairs, 3.0, 1.0, 0.0, offsets)
    offsets[-1] = nb_.n_pairs
    g.update(st, nb_.pairs_i, nb_.pairs_j, nb_.n_pairs, 3.0, 1.0, 0.0, offsets)
    serial = PairGeometry()
    serial.update(st, nb_.pairs_i, nb_.pairs_j, nb_.n_pairs, 3.0, 1.0, 0.0)
    assert g.n == serial.n > 0
    assert all(np.array_equal(a, b) for a, b in zip(g.record(), serial.record(), strict=True))

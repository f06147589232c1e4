"""Vectorised pair loops that were tried and lost (kept to re-run the comparison).

numba vectorises a loop only if LLVM can prove that its stores do not overlap its
loads: for arrays passed to a plain ``@njit`` function it needs run-time overlap
tests, and it cannot bound the addresses of a gather (``pos[cand_i[k]]``), so no
loop that both gathers and stores is vectorised ("cannot identify array
bounds"). The variants here therefore split a pair loop into a scalar gather
loop, a branch-free loop over contiguous per-pair arrays (which LLVM does
vectorise where its run-time tests stay few) and a scalar compaction or
scatter-add. Per pair they perform the operations of the loops they replace, in
the same order, so their results are the same bit for bit (checked by
``benchmarks/kernel_levers.py`` before it times them):

* :func:`split_active_pairs`: the active pairs with per-candidate scratch arrays
  owned by the caller (:func:`geometry_scratch`); its distance loop is
  vectorised (``vsqrtpd`` on ``ymm`` registers, four candidates per
  instruction);
* :func:`split_active_pairs_alloc`: the same with the scratch allocated on every
  call (what commit 2187d52 put into ``lubdyn.kernels.geometry``; reverted);
* :func:`split_pair_forces`: the explicit pair forces as gathers, a per-pair loop
  and a scatter-add in list order (its per-pair loop is not vectorised: under
  Python's error model ``/ asum`` has a zero test, an exit from the loop; without
  it LLVM needs "too many memory checks" for its 30 arrays).

Run on its own, the script times the active-pair kernel of this checkout against
both split variants on the paper scene tiled ``--tile`` x ``--tile`` in x and y
(about 28,000 particles and 185,000 candidates for 3), where the scratch no
longer fits the caches:

    python benchmarks/vector_levers.py --out benchmarks/results_levers_vector_large.json
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402

from lubdyn.kernels.geometry import minimum_image  # noqa: E402

HERE = Path(__file__).resolve().parent


def geometry_scratch(n: int) -> tuple:
    """Per-candidate scratch of :func:`split_active_pairs` for ``n`` candidates:
    ``(g, r, s, drop, shift)`` with ``g = (dx, dy, dz, ai, aj)``."""
    return (tuple(np.empty(n) for _ in range(5)), np.empty(n), np.empty(n),
            np.empty(n, np.uint8), np.empty(n))


@nb.njit(inline="always")
def _split(n_cand, cand, pos, radii, box, limits, out, scr, periodic_z):
    """Gathers, the branch-free distance loop, the compaction (forwards)."""
    cand_i, cand_j = cand
    lx, ly, lz, _pz, le_offset, le_dv = box
    reach_factor, max_gap_factor = limits
    g, r_o, s_o, drop, shift = scr
    gx, gy, gz, ga, gb = g
    for k in range(n_cand):  # scalar: gathers beside stores do not vectorise
        i = cand_i[k]
        j = cand_j[k]
        gx[k] = pos[i, 0] - pos[j, 0]
        gy[k] = pos[i, 1] - pos[j, 1]
        gz[k] = pos[i, 2] - pos[j, 2]
        ga[k] = radii[i]
        gb[k] = radii[j]
    for k in range(n_cand):  # vectorised: contiguous arrays, no branch, no division
        dz0 = gz[k]
        dx, dy, dz = minimum_image(gx[k], gy[k], dz0, lx, ly, lz, periodic_z, le_offset)
        r2 = dx * dx + dy * dy + dz * dz
        ai = ga[k]
        aj = gb[k]
        rc = 0.5 * reach_factor * (ai + aj)
        r = np.sqrt(r2)
        s = r - ai - aj
        drop[k] = (r2 >= rc * rc) | (s * (ai + aj) > max_gap_factor * 2.0 * ai * aj)
        gx[k] = dx
        gy[k] = dy
        gz[k] = dz
        r_o[k] = r
        s_o[k] = s
        if periodic_z:
            shift[k] = np.floor(dz0 / lz + 0.5) * le_dv
    out_i, out_j, out_e, out_r, out_ai, out_aj, out_shift, out_s = out
    n = 0
    for k in range(n_cand):  # the compaction: the data-dependent branch
        if drop[k]:
            continue
        out_i[n] = cand_i[k]
        out_j[n] = cand_j[k]
        r = r_o[k]
        out_r[n] = r
        inv = 1.0 / r
        out_e[n, 0] = gx[k] * inv
        out_e[n, 1] = gy[k] * inv
        out_e[n, 2] = gz[k] * inv
        out_s[n] = s_o[k]
        out_ai[n] = ga[k]
        out_aj[n] = gb[k]
        out_shift[n] = shift[k] if periodic_z else 0.0
        n += 1
    return n


@nb.njit(nogil=True)
def split_active_pairs(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out, scr):
    """``lubdyn.kernels.geometry.active_pairs_kernel`` in three loops over the
    caller's scratch ``scr`` (:func:`geometry_scratch`, at least ``n_cand`` long)."""
    if box[3]:  # the flags as constants in the call, so that they fold
        return _split(n_cand, cand, pos, radii, box, (reach_factor, max_gap_factor), out, scr,
                      True)
    return _split(n_cand, cand, pos, radii, box, (reach_factor, max_gap_factor), out, scr,
                  False)


@nb.njit(nogil=True)
def split_active_pairs_alloc(n_cand, cand, pos, radii, box, reach_factor, max_gap_factor, out):
    """:func:`split_active_pairs` with its scratch allocated on every call."""
    scr = ((np.empty(n_cand), np.empty(n_cand), np.empty(n_cand), np.empty(n_cand),
            np.empty(n_cand)), np.empty(n_cand), np.empty(n_cand), np.empty(n_cand, np.uint8),
           np.empty(n_cand))
    if box[3]:
        return _split(n_cand, cand, pos, radii, box, (reach_factor, max_gap_factor), out, scr,
                      True)
    return _split(n_cand, cand, pos, radii, box, (reach_factor, max_gap_factor), out, scr,
                  False)


@nb.njit(nogil=True, error_model="numpy")
def split_pair_forces(n, pairs, coef, bodies, rotation, store, out):
    """The explicit pair forces (rotation on, not stored) in three loops: the
    gathers of the velocities, a branch-free per-pair loop over contiguous
    arrays writing each pair's force and torques, and the scatter-add in list
    order. The same operations per pair and the same order of the sums as
    ``lubdyn.kernels.forces.explicit_pair_forces``. ``error_model="numpy"`` drops
    the zero test of ``/ asum`` (radii are positive)."""
    pi, pj, e, r, ai, aj, shift, _gap = pairs
    sq, sh, pu, tw, f, _kst = coef
    vel, omg, _inv_m, _inv_i = bodies
    force, torque, _pair_force = out
    g = np.empty((12, n))   # dv (3), omega_i (3), omega_j (3), e (3)
    o = np.empty((9, n))    # force on i (3), torque on i (3), torque on j (3)
    for k in range(n):
        i = pi[k]
        j = pj[k]
        for c in range(3):
            g[c, k] = vel[i, c] - vel[j, c]
            g[3 + c, k] = omg[i, c]
            g[6 + c, k] = omg[j, c]
            g[9 + c, k] = e[k, c]
    for k in range(n):
        ex = g[9, k]
        ey = g[10, k]
        ez = g[11, k]
        vx = g[0, k] - shift[k]
        vy = g[1, k]
        vz = g[2, k]
        vn = vx * ex + vy * ey + vz * ez
        ux = vx - vn * ex
        uy = vy - vn * ey
        uz = vz - vn * ez
        asum = ai[k] + aj[k]
        li = r[k] * ai[k] / asum
        lj = r[k] * aj[k] / asum
        sx = li * g[3, k] + lj * g[6, k]
        sy = li * g[4, k] + lj * g[7, k]
        sz = li * g[5, k] + lj * g[8, k]
        ux += ey * sz - ez * sy
        uy += ez * sx - ex * sz
        uz += ex * sy - ey * sx
        fn = f[k] - sq[k] * vn
        fx = fn * ex - sh[k] * ux
        fy = fn * ey - sh[k] * uy
        fz = fn * ez - sh[k] * uz
        cx = ey * fz - ez * fy
        cy = ez * fx - ex * fz
        cz = ex * fy - ey * fx
        dx = g[3, k] - g[6, k]
        dy = g[4, k] - g[7, k]
        dz = g[5, k] - g[8, k]
        dn = dx * ex + dy * ey + dz * ez
        tpx = pu[k] * (dx - dn * ex) + tw[k] * dn * ex
        tpy = pu[k] * (dy - dn * ey) + tw[k] * dn * ey
        tpz = pu[k] * (dz - dn * ez) + tw[k] * dn * ez
        o[0, k] = fx
        o[1, k] = fy
        o[2, k] = fz
        o[3, k] = -li * cx - tpx
        o[4, k] = -li * cy - tpy
        o[5, k] = -li * cz - tpz
        o[6, k] = -lj * cx + tpx
        o[7, k] = -lj * cy + tpy
        o[8, k] = -lj * cz + tpz
    for k in range(n):
        i = pi[k]
        j = pj[k]
        for c in range(3):
            force[i, c] += o[c, k]
            force[j, c] -= o[c, k]
        for c in range(3):
            torque[i, c] += o[3 + c, k]
            torque[j, c] += o[6 + c, k]


def tiled(d: dict, tile: int):
    """The paper scene's positions, radii and candidates (``kernel_levers.scene_arrays``)
    repeated ``tile`` x ``tile`` times in x and y (box ``32 tile`` x ``32 tile`` x
    32, walls). Candidates across the original x, y faces become distant pairs
    and are dropped: a larger list to time, not a packing to simulate."""
    st = d["state"]
    n0, nc0, size = st.positions.shape[0], d["n_cand"], st.box.lengths[0]
    ci0, cj0 = (np.asarray(a[:nc0]) for a in d["cand"])
    pos, rad, ci, cj = [], [], [], []
    for t in range(tile * tile):
        p = st.positions.copy()
        p[:, 0] += size * (t // tile)
        p[:, 1] += size * (t % tile)
        pos.append(p)
        rad.append(st.radii)
        ci.append(ci0 + t * n0)
        cj.append(cj0 + t * n0)
    box = (size * tile, size * tile, st.box.lengths[2], False, 0.0, 0.0)
    return (np.concatenate(pos), np.concatenate(rad), (np.concatenate(ci), np.concatenate(cj)),
            box)


def main(argv=None) -> int:
    import kernel_levers

    from lubdyn.kernels import geometry

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tile", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=300)
    ap.add_argument("--out", default=str(HERE / "results_levers_vector_large.json"))
    args = ap.parse_args(argv)
    pos, radii, cand, box = tiled(kernel_levers.scene_arrays(args.warmup), args.tile)
    nc = cand[0].shape[0]

    def empty():
        return (np.zeros(nc, np.int64), np.zeros(nc, np.int64), np.zeros((nc, 3)),
                *(np.zeros(nc) for _ in range(5)))
    outs = {k: empty() for k in ("kernel", "split", "split_alloc")}
    scr = geometry_scratch(nc)
    legs = {
        "kernel": lambda: geometry.active_pairs_kernel(nc, cand, pos, radii, box, 3.0, 1.0,
                                                       outs["kernel"]),
        "split": lambda: split_active_pairs(nc, cand, pos, radii, box, 3.0, 1.0, outs["split"],
                                            scr),
        "split_alloc": lambda: split_active_pairs_alloc(nc, cand, pos, radii, box, 3.0, 1.0,
                                                        outs["split_alloc"])}
    counts = {k: fn() for k, fn in legs.items()}
    n = counts["kernel"]
    same = {k: counts[k] == n and all(np.array_equal(a[:n], b[:n]) for a, b in
                                      zip(outs["kernel"], outs[k], strict=True))
            for k in ("split", "split_alloc")}
    load0 = os.getloadavg()
    times = {k: [] for k in legs}
    for rnd in range(args.rounds):
        for k in (list(legs) if rnd % 2 == 0 else list(legs)[::-1]):
            c = time.process_time()
            for _ in range(args.reps):
                legs[k]()
            times[k].append(1e3 * (time.process_time() - c) / args.reps)
    res = {"what": "CPU ms per call of the active-pair kernel (A: this checkout's) and the "
                   "split variants (B) on the paper scene tiled in x and y, interleaved",
           "tile": args.tile, "particles": int(pos.shape[0]), "candidates": int(nc),
           "active": int(n), "rounds": args.rounds, "reps": args.reps,
           "loadavg_start": list(load0), "loadavg_end": list(os.getloadavg()),
           "A_ms": times["kernel"], "A_median": float(np.median(times["kernel"])), "levers": {}}
    for k in ("split", "split_alloc"):
        r = np.array(times[k]) / np.array(times["kernel"])
        res["levers"][k] = {
            "B_ms": times[k], "B_median": float(np.median(times[k])), "same_output": same[k],
            "ratio_B_over_A_per_round": r.tolist(), "ratio_median": float(np.median(r)),
            "ratio_quartiles": [float(np.quantile(r, 0.25)), float(np.quantile(r, 0.75))]}
        x = res["levers"][k]
        print(f"{k:12s} A {res['A_median']:.3f}  B {x['B_median']:.3f} ms  B/A median "
              f"{x['ratio_median']:.3f} (quartiles {x['ratio_quartiles'][0]:.3f}-"
              f"{x['ratio_quartiles'][1]:.3f}), same output {same[k]}")
    Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

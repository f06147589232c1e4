"""Anderson acceleration of the iterated semi-implicit step's Gauss-Seidel passes.

The iterated step (``lubdyn.integrators.velocity_solve``) is a fixed-point
iteration ``x -> G(x)``: one over-relaxed block Gauss-Seidel pass over the pairs
and the wall pairs, on the solver state ``x = (V, w, P, P_wall)``, the velocities
[length/time], angular velocities [1/time] and the stored pair and wall impulses
[mass length/time]. The velocities follow from the impulses affinely,
``V = V0 + M^-1 sum_k B_k^T P_k`` (every pair impulse conserves linear and angular
momentum), and each pass keeps this relation. Anderson acceleration (type II,
memory ``m``) replaces the next iterate by an affine combination of the last
``m + 1`` pass results,

    x_{k+1} = G(x_k) - sum_i gamma_i (G(x_{i+1}) - G(x_i)),

with ``gamma`` the least-squares solution of ``min |f_k - sum_i gamma_i (f_{i+1} -
f_i)|``, ``f = G(x) - x`` the pass's change of the velocities (in units of the
velocity scale ``gdot a``, angular ``gdot``). The weights of the combination sum to
one, so the mixed state is again of the form above: its velocities are those of
its impulses, and linear and angular momentum are those of every iterate (to
round-off). The whole state is mixed with the same weights.

Safeguard: when a pass after a mixed iterate changes the velocities by more (in
the L2 norm) than the pass before it, the history is dropped and the iteration
restarts from the plain pass result (``restarts`` counts this). The convergence
test of the step is unchanged: it compares each pass result with the state the
pass started from, mixed or not, so the step ends on a plain pass result.

The kernel (:func:`mix`) keeps the last ``m`` pass results and their velocity
changes in rings and solves the equivalent form ``min |f_k + sum_i gamma_i (f_i -
f_k)|``, ``x_{k+1} = (1 - sum_i gamma_i) G(x_k) + sum_i gamma_i G(x_i)``, by the
normal equations of the ``m x m`` Gram matrix (Tikhonov-regularised at
``REGULARISATION`` of its trace); one mixing step sweeps over the state and the
``m`` stored results ``m`` times (one fused sweep for the oldest, then one axpy per
other result), which costs about 0.35-0.4 of a pass (docs/performance.md).
:class:`AndersonReference` is the plain NumPy reference the tests compare it with.
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: Tikhonov weight of the least-squares solve, relative to the Gram matrix's trace
REGULARISATION = 1e-12


@nb.njit(cache=True)
def gather(arrs, bounds, x):
    """Copy the state arrays (flat views) into ``x`` at ``bounds``."""
    for a in range(len(arrs)):
        src = arrs[a]
        lo = bounds[a]
        for q in range(src.size):
            x[lo + q] = src[q]


@nb.njit(cache=True)
def _solve_small(A, b, n):
    """Solve the ``n x n`` system in place by Gaussian elimination with partial
    pivoting; returns False when it is singular."""
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if A[p, c] == 0.0:
            return False
        if p != c:
            for q in range(n):
                A[c, q], A[p, q] = A[p, q], A[c, q]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            t = A[r, c] / A[c, c]
            for q in range(c, n):
                A[r, q] -= t * A[c, q]
            b[r] -= t * b[c]
    for c in range(n - 1, -1, -1):
        t = b[c]
        for q in range(c + 1, n):
            t -= A[c, q] * b[q]
        b[c] = t / A[c, c]
    return True


@nb.njit(cache=True)
def mix(arrs, bounds, n_res, scales, x_res, f, G, F, meta, last_norm, gram, rhs):
    """One Anderson step on the pass result ``g_k`` held in ``arrs`` (flat views of
    the state), whose pass started from the state with velocities ``x_res``.

    ``G`` and ``F`` are rings of the last ``memory`` pass results and their scaled
    velocity changes ``f_i``; ``meta`` = [count, head, was_mixed, restarts, mixed].
    With ``D_i = f_i - f_k``, ``gamma`` minimises ``|f_k + sum_i gamma_i D_i|`` and
    the next iterate ``(1 - sum_i gamma_i) g_k + sum_i gamma_i g_i`` is written into
    ``arrs``; ``g_k``, ``f_k`` join the rings and ``x_res`` takes the new iterate's
    velocities."""
    memory = G.shape[0]
    nres = bounds[n_res]
    norm = 0.0
    for a in range(n_res):
        src = arrs[a]
        lo = bounds[a]
        s = scales[a]
        for q in range(src.size):
            d = s * (src[q] - x_res[lo + q])
            f[lo + q] = d
            norm += d * d
    if not np.isfinite(norm):
        return
    if meta[2] == 1 and norm > last_norm[0]:
        meta[3] += 1  # the mixed iterate did worse: restart from the pass result
        meta[0] = 0
        meta[1] = 0
    meta[2] = 0
    last_norm[0] = norm
    m = meta[0]
    slot = meta[1]
    ok = m > 0
    trace = 0.0
    if ok:
        for r in range(m):
            fr = F[r]
            t = 0.0
            for q in range(nres):
                t -= (fr[q] - f[q]) * f[q]
            rhs[r] = t
            for c in range(r, m):
                fc = F[c]
                t = 0.0
                for q in range(nres):
                    t += (fr[q] - f[q]) * (fc[q] - f[q])
                gram[r, c] = t
                gram[c, r] = t
            trace += gram[r, r]
        ok = trace > 0.0
    if ok:
        for r in range(m):
            gram[r, r] += REGULARISATION * trace
        ok = _solve_small(gram, rhs, m)
    c0 = 1.0
    if ok:
        for r in range(m):
            c0 -= rhs[r]
    # mix, and push g_k into the ring in place of the oldest (row ``slot``)
    for a in range(len(arrs)):
        dst = arrs[a]
        lo = bounds[a]
        n = dst.size
        gs = G[slot, lo:lo + n]
        if ok:
            if slot < m:  # the ring is full: row ``slot`` is the oldest iterate
                cs = rhs[slot]
                for q in range(n):
                    v = dst[q]
                    dst[q] = c0 * v + cs * gs[q]
                    gs[q] = v
            else:  # an unused row (never read before it is written)
                for q in range(n):
                    v = dst[q]
                    dst[q] = c0 * v
                    gs[q] = v
            for r in range(m):
                if r != slot:
                    gr = G[r, lo:lo + n]
                    c = rhs[r]
                    for q in range(n):
                        dst[q] += c * gr[q]
        else:
            for q in range(n):
                gs[q] = dst[q]
    fs = F[slot]
    for q in range(nres):
        fs[q] = f[q]
    for a in range(n_res):
        src = arrs[a]
        lo = bounds[a]
        for q in range(src.size):
            x_res[lo + q] = src[q]
    meta[1] = (slot + 1) % memory
    meta[0] = min(m + 1, memory)
    if ok:
        meta[2] = 1
        meta[4] += 1


class Anderson:
    """Anderson (type II) mixer for the velocity solve; ``memory`` past pass results.

    Call ``begin`` with the state arrays at the start of each sub-step's
    iteration and ``after`` after each pass that did not converge; it writes
    the next iterate into the arrays in place. The first ``n_res`` arrays (the
    velocities) carry the residual, each scaled by one over its entry of ``scales``
    (1 where that is 0).
    """

    def __init__(self, memory: int):
        if int(memory) < 1:
            raise ValueError(f"anderson_memory must be >= 1, got {memory!r}")
        self.memory = int(memory)
        self._meta = np.zeros(5, np.int64)
        self._size = (-1, -1)
        m = self.memory
        self._gram = np.empty((m, m))
        self._rhs = np.empty(m)
        self._last = np.zeros(1)

    @property
    def restarts(self) -> int:
        """Histories dropped by the safeguard (cumulative)."""
        return int(self._meta[3])

    @property
    def mixed(self) -> int:
        """Mixed iterates (cumulative)."""
        return int(self._meta[4])

    def begin(self, arrays, n_res: int, scales) -> None:
        self.arrs = tuple(a.reshape(-1) for a in arrays)
        self.n_res = int(n_res)
        self.scales = np.array([1.0 / s if s > 0 else 1.0 for s in scales][:n_res]
                               + [1.0] * (len(arrays) - n_res))
        self.bounds = np.concatenate([[0], np.cumsum([a.size for a in self.arrs])]
                                     ).astype(np.int64)
        total, nres = int(self.bounds[-1]), int(self.bounds[self.n_res])
        if (total, nres) != self._size:
            m = self.memory
            self._size = (total, nres)
            self.x_res = np.empty(nres)
            self.f = np.empty(nres)
            self.G = np.zeros((m, total))
            self.F = np.zeros((m, nres))
        self._meta[:3] = 0
        self._last[0] = np.inf
        gather(self.arrs[:self.n_res], self.bounds, self.x_res)  # the first pass's start

    def after(self) -> None:
        """Mix: from the pass result in the arrays and the history, the next iterate."""
        mix(self.arrs, self.bounds, self.n_res, self.scales, self.x_res, self.f, self.G,
            self.F, self._meta, self._last, self._gram, self._rhs)


class AndersonReference:
    """Plain NumPy reference of :class:`Anderson` (same interface and arithmetic up
    to round-off; for the tests): the history as lists, newest last."""

    def __init__(self, memory: int):
        self.memory = int(memory)
        self.restarts = 0
        self.mixed = 0

    def begin(self, arrays, n_res: int, scales) -> None:
        self.arrays = [a.reshape(-1) for a in arrays]
        self.n_res = int(n_res)
        self.scales = [1.0 / s if s > 0 else 1.0 for s in scales][:n_res]
        self.gs, self.fs = [], []
        self.last = np.inf
        self.was_mixed = False
        self.x_res = [a.copy() for a in self.arrays[:self.n_res]]

    def after(self) -> None:
        g = np.concatenate(self.arrays)
        f = np.concatenate([s * (a - x) for s, a, x in
                            zip(self.scales, self.arrays[:self.n_res], self.x_res, strict=True)])
        norm = float(f @ f)
        if not np.isfinite(norm):
            return
        if self.was_mixed and norm > self.last:
            self.restarts += 1
            self.gs, self.fs = [], []
        self.was_mixed = False
        self.last = norm
        new = g
        if self.fs:
            D = np.array([fi - f for fi in self.fs])
            gram = D @ D.T
            tr = float(np.trace(gram))
            if tr > 0.0:
                gamma = np.linalg.solve(gram + REGULARISATION * tr * np.eye(len(D)), -D @ f)
                new = (1.0 - gamma.sum()) * g + gamma @ np.array(self.gs)
                self.was_mixed = True
                self.mixed += 1
        self.gs.append(g)
        self.fs.append(f)
        del self.gs[:-self.memory], self.fs[:-self.memory]
        lo = 0
        for a in self.arrays:
            a[:] = new[lo:lo + a.size]
            lo += a.size
        self.x_res = [a.copy() for a in self.arrays[:self.n_res]]

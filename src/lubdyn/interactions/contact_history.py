"""The tangential-spring history of frictional contacts, keyed by the particle pair.

The history lives with the contact, not with a slot of the neighbour list: it is
stored as the sorted keys ``lo * N + hi`` (``lo < hi`` the particle indices) and
the spring stretch ``xi`` [length] oriented from ``hi`` to ``lo`` (the stretch of
``lo``'s surface relative to ``hi``'s). A pair listed as (i, j) with ``i > j`` gets
``-xi``. So the history survives neighbour-list rebuilds (which may reorder or
swap pairs) and Lees-Edwards wrapping (which changes positions, never indices);
a new contact, and a contact that has opened, start from zero. With each stretch
the history keeps whether the contact slides (the state it starts the next step in).

Examples
--------
>>> import numpy as np
>>> h = ContactHistory()
>>> h.store(np.array([3, 0]), np.array([1, 2]), np.array([[0.1, 0, 0], [0, 0.2, 0]]), 4)
>>> xi, slide = h.match(np.array([1, 0, 2]), np.array([3, 2, 3]), 4)
>>> xi.tolist(), slide.tolist()
([[-0.1, -0.0, -0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.0]], [False, False, False])
"""

from __future__ import annotations

import numpy as np


class ContactHistory:
    """Spring stretches of the contacts of the last step, keyed by particle pair.

    Attributes: ``keys`` (int64, sorted), ``xi`` (m, 3) [length], ``slide`` (m,)
    bool, ``n_particles``.
    """

    def __init__(self):
        self.keys = np.zeros(0, np.int64)
        self.xi = np.zeros((0, 3))
        self.slide = np.zeros(0, bool)
        self.n_particles = 0

    @staticmethod
    def _keys(i, j, n):
        i = np.asarray(i, np.int64)
        j = np.asarray(j, np.int64)
        lo = np.minimum(i, j)
        hi = np.maximum(i, j)
        sign = np.where(i < j, 1.0, -1.0)
        return lo * np.int64(n) + hi, sign

    def match(self, i, j, n_particles: int):
        """``(xi, slide)``: the stored stretch of each pair (i[c], j[c]) in the
        orientation of the pair as listed, shape (m, 3), and its sliding flag
        (zero and False for a pair without history)."""
        out = np.zeros((len(i), 3))
        slide = np.zeros(len(i), bool)
        if not len(self.keys) or not len(i) or n_particles != self.n_particles:
            return out, slide
        keys, sign = self._keys(i, j, n_particles)
        pos = np.searchsorted(self.keys, keys)
        pos = np.minimum(pos, len(self.keys) - 1)
        found = self.keys[pos] == keys
        out[found] = self.xi[pos[found]] * sign[found, None]
        slide[found] = self.slide[pos[found]]
        return out, slide

    def store(self, i, j, xi, n_particles: int, slide=None) -> None:
        """Replace the history by the stretches ``xi`` (and sliding flags) of the
        pairs (i, j)."""
        keys, sign = self._keys(i, j, n_particles)
        order = np.argsort(keys, kind="stable")
        self.keys = keys[order]
        self.xi = np.ascontiguousarray(xi[order] * sign[order, None])
        self.slide = (np.zeros(len(keys), bool) if slide is None
                      else np.asarray(slide, bool)[order].copy())
        self.n_particles = int(n_particles)

    def __len__(self) -> int:
        return len(self.keys)

    def state_dict(self) -> dict:
        """Arrays for a checkpoint (bit-exact)."""
        return {"keys": self.keys.copy(), "xi": self.xi.copy(), "slide": self.slide.copy(),
                "n_particles": int(self.n_particles)}

    def load_state_dict(self, d: dict) -> None:
        """Restore from :meth:`state_dict` output."""
        self.keys = np.asarray(d.get("keys", np.zeros(0)), np.int64).copy()
        self.xi = np.asarray(d.get("xi", np.zeros((0, 3))), float).reshape(-1, 3).copy()
        self.slide = np.asarray(d.get("slide", np.zeros(len(self.keys), bool)), bool).copy()
        self.n_particles = int(d.get("n_particles", 0))
        if not len(self.keys) == len(self.xi) == len(self.slide):
            raise ValueError("contact history: keys and stretches differ in length")

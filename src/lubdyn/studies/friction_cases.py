"""Frictional dense suspensions for the stability suite (and their frictionless twins).

Lees-Edwards boxes at phi = 0.50-0.56 with the stability suite's shear-test
interactions (Ball-Melrose lubrication, DLVO repulsion F0, tau = 1000) plus
frictional contacts (:class:`~lubdyn.interactions.contact.FrictionalContact`,
``mu = 1``, constant friction, roughness ``delta_c = 1e-3``). The contact
stiffness is ``k_n = 1e5 F_v / a`` at phi = 0.52 and ``1e6 F_v / a`` at 0.56, with
the viscous force scale ``F_v = 6 pi eta a^2 gdot``. The spring must hold the
largest contact forces within the roughness layer (``F < k_n delta_c a_e``), or
the gap closes to what lubrication and repulsion alone allow (with ``k_n = 1e4
F_v / a`` the phi = 0.52 case overlaps at dt = 5e-3, with ``1e5`` the 0.56 one at
2e-3; docs/friction.md).
The point of the cases: a scene with contacts must be stable at the time step of
the same scene without them (the contact stiffness is in the implicit solve).

Examples
--------
>>> from lubdyn.studies.friction_cases import frictional_suspensions
>>> [c[0] for c in frictional_suspensions(True, 0.052875, 8.46, 8.4318e-3)]
['friction_phi0.52_L8', 'frictionless_phi0.52_L8', 'friction_phi0.56_L8', 'frictionless_phi0.56_L8']
"""

from __future__ import annotations

import math


def contact_table(gdot: float, eta: float, mu: float = 1.0, f_cl: float = 0.0,
                  stiffness: float = 1e5) -> dict:
    """The scene table of the cases' contact law (k_n = ``stiffness`` F_v / a)."""
    fv = 6.0 * math.pi * eta * gdot
    return {"type": "contact", "kn": stiffness * fv, "mu": mu, "f_cl": f_cl,
            "delta_c": 1e-3}


def _scene(L: float, phi: float, gdot: float, eta: float, f0: float, contact: bool,
           seed: int, stiffness: float = 1e5) -> dict:
    inter = [{"type": "lubrication", "cutoff": 3.0, "regularisation": 1e-3},
             {"type": "repulsion", "f0": f0, "tau": 1000.0, "cutoff": 3.0}]
    if contact:
        inter.append(contact_table(gdot, eta, stiffness=stiffness))
    return {"box": {"size": float(L), "boundary": "lees_edwards"},
            "flow": {"shear_rate": gdot}, "fluid": {"viscosity": eta},
            "particles": {"phi": phi, "seed": seed, "min_gap": 0.01, "rotation": True,
                          "initial_velocity": "linear"},
            "interactions": inter, "observables": [],
            "output": {"checkpoint_every": 0, "plots": False}}


def frictional_suspensions(quick: bool, gdot: float, eta: float, f0: float) -> list:
    """``(name, description, scene, tags)`` of the cases: phi 0.52 and 0.56, each
    with and without contacts (quick: box 8, N 64-68; full: box 12, N 216-231)."""
    L = 8.0 if quick else 12.0
    out = []
    for phi, contact in ((0.52, True), (0.52, False), (0.56, True), (0.56, False)):
        kind = "friction" if contact else "frictionless"
        desc = (f"phi = {phi:.2f}, Lees-Edwards box {L:g}, "
                + ("frictional contacts mu = 1" if contact else "the same without contacts"))
        scene = _scene(L, phi, gdot, eta, f0, contact, seed=7,
                       stiffness=1e5 if phi < 0.54 else 1e6)
        out.append((f"{kind}_phi{phi:.2f}_L{L:g}", desc, scene,
                    {"box": L, "phi": phi, "mu": 1.0 if contact else 0.0}))
    return out

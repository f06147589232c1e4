"""Frictional jamming study: eta_r(phi) at high stress for mu = 0, 0.5, 1.

The validation of docs/friction.md against Mari, Seto, Morris and Denn (J. Rheol.
58, 1693, 2014) and Singh, Mari, Denn and Morris (J. Rheol. 62, 457, 2018). Each
case is a Lees-Edwards box of bidisperse spheres, radii a and 1.4 a in equal
volume fractions (as in Mari et al.: number fraction of the large ones
1/(1 + 1.4^3) = 0.267), sheared at a fixed rate with

* Ball-Melrose lubrication (cutoff 3, regularisation 1e-3),
* the DLVO repulsion at ``F0 = 1e-3 F_v`` (``F_v = 6 pi eta a^2 gdot``): the
  "high-stress" limit of those papers, where repulsion no longer keeps the
  particles apart and every contact force is frictional (``f_cl = 0``),
* frictional contacts (normal spring ``k_n``, tangential ``k_t = k_n/2``, Coulomb
  ``mu``; ``mu = 0``: the normal spring only, the frictionless reference),

integrated with the iterated semi-implicit step at the time step the stability
suite found stable (5e-3 up to phi = 0.52, 2e-3 above). The cases of one phi
share the packing (same seed), so the only difference between the mu's is the
friction.

Every case is one :class:`~lubdyn.batch.BatchTask`; a finished case is a row of
``cases.csv`` (keyed by its scene key) and is not run again.

Examples
--------
>>> from lubdyn.studies.friction_jamming import case_scene, LARGE_FRACTION
>>> sc = case_scene(0.54, 1.0, box=10.0, seed=3)
>>> sc["particles"]["size_distribution"]["ratio"], round(LARGE_FRACTION, 4)
(1.4, 0.2671)
>>> sc["integrator"]["dt"], sc["interactions"][2]["mu"]
(0.002, 1.0)
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..batch.keys import scene_key, steps_for_strain

__all__ = ["ETA", "GDOT", "FV", "RATIO", "LARGE_FRACTION", "Case", "case_scene",
           "default_cases", "run_case", "collect_row", "ROW_FIELDS"]

#: the paper's shear-test viscosity and rate (reduced units a = 1, density 1)
ETA = 8.46
GDOT = 0.052875
#: viscous force scale F_v = 6 pi eta a^2 gdot [force]
FV = 6.0 * math.pi * ETA * GDOT
#: size ratio and the large spheres' number fraction for equal volume fractions
RATIO = 1.4
LARGE_FRACTION = 1.0 / (1.0 + RATIO ** 3)

#: columns of a case's row (cases.csv)
ROW_FIELDS = ("case", "phi", "mu", "box", "seed", "N", "kn_over_fv", "dt", "strain",
              "status", "steady", "eta_r", "eta_r_err", "eta_r_last_half",
              "eta_r_last_half_err", "eta_r_contact", "z_contact", "z_friction",
              "contact_load_max", "min_gap", "cpu_s", "scene_key", "error", "more_strain")


def dt_for(phi: float) -> float:
    """The time step [time] the stability suite found stable (docs/friction.md):
    5e-3 up to phi = 0.52, 2e-3 above."""
    return 5e-3 if phi <= 0.52 + 1e-9 else 2e-3


def case_scene(phi: float, mu: float, box: float = 10.0, seed: int = 1,
               kn: float = 1e6, strain: float = 1.0, sample_strain: float = 0.02,
               dt: float | None = None) -> dict:
    """The scene dict of one case (``kn`` in units of F_v / a)."""
    dt = dt_for(phi) if dt is None else float(dt)
    every = steps_for_strain(sample_strain, GDOT, dt, rounding="nearest")
    return {
        "title": f"friction_jamming_phi{phi:.3f}_mu{mu:g}",
        "box": {"size": float(box), "boundary": "lees_edwards"},
        "flow": {"shear_rate": GDOT},
        "fluid": {"viscosity": ETA},
        "particles": {"phi": float(phi), "radius": 1.0, "seed": int(seed), "min_gap": 0.01,
                      "rotation": True, "initial_velocity": "linear",
                      "size_distribution": {"type": "bidisperse", "ratio": RATIO,
                                            "number_fraction": LARGE_FRACTION}},
        "interactions": [
            {"type": "lubrication", "cutoff": 3.0, "regularisation": 1e-3},
            {"type": "repulsion", "f0": 1e-3 * FV, "tau": 1000.0, "cutoff": 3.0},
            {"type": "contact", "kn": kn * FV, "mu": float(mu), "f_cl": 0.0,
             "delta_c": 1e-3},
        ],
        "integrator": {"type": "semi_implicit", "dt": dt},
        "neighbours": {"type": "cell_list"},
        "run": {"strain": float(strain)},
        "output": {"sample_every": every, "trajectory_every": 0, "checkpoint_every": 0,
                   "plots": False, "steady_strain": 0.3 * float(strain)},
    }


@dataclass(frozen=True)
class Case:
    """One run of the study: volume fraction, friction, box [a], packing seed,
    strain, contact stiffness ``kn`` [F_v/a], time step (None: :func:`dt_for`) and
    the strain between samples."""

    phi: float
    mu: float
    box: float = 10.0
    seed: int = 1
    strain: float = 1.0
    kn: float = 1e6
    dt: float | None = None
    sample_strain: float = 0.02

    @property
    def name(self) -> str:
        return f"phi{self.phi:.3f}_mu{self.mu:g}_L{self.box:g}_s{self.seed}"

    #: the columns of this study's rows (cases.csv)
    fields = ROW_FIELDS

    def describe(self) -> str:
        return f"phi = {self.phi}, mu = {self.mu:g}"

    def collect(self, out, error: str = "") -> dict:
        """The row of this case from its run folder (:func:`collect_row`)."""
        return collect_row(self, out, error)

    def scene(self) -> dict:
        return case_scene(self.phi, self.mu, self.box, self.seed, self.kn, self.strain,
                          self.sample_strain, self.dt)


def default_cases(phis=(0.50, 0.53, 0.555), mus=(0.0, 0.5, 1.0), box: float = 10.0,
                  seed: int = 1, strain: float = 1.0) -> list:
    """The study's cases, ordered so that the cheap ones come first."""
    return [Case(p, m, box, seed, strain) for p in phis for m in mus]


def add_contact_columns(row: dict, window, df, columns) -> None:
    """Write into ``row`` the window means of the contact observables ``columns``
    that ``window`` has, and the run's extremes over all of ``df``: the largest
    ``contact_load_max`` (a fraction of what the spring holds) and the smallest
    ``min_gap`` [length]."""
    for col in columns:
        if col in window:
            row[col] = float(window[col].mean())
    if "contact_load_max" in df:
        row["contact_load_max"] = float(df["contact_load_max"].max())
    if "min_gap" in df:
        row["min_gap"] = float(df["min_gap"].min())


def _mean_err(values) -> tuple[float, float]:
    """Mean and the standard error of the means of 4 consecutive blocks."""
    import numpy as np

    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan
    if x.size < 4:
        return float(x.mean()), math.nan
    blocks = np.array([b.mean() for b in np.array_split(x, 4)])
    return float(x.mean()), float(blocks.std(ddof=1) / 2.0)


def run_case(arg) -> dict:
    """Run one case (``arg = (case, out_dir)``) and return its row (``case.fields``,
    from ``case.collect``: :func:`collect_row` for a :class:`Case`)."""
    from ..errors import LubdynError
    from ..runner import run_scene

    case, out_dir = arg
    out = Path(out_dir) / case.name
    error = ""
    try:
        run_scene(case.scene(), out, progress=False, overwrite=True)
    except LubdynError as exc:  # instability: the samples so far are still on disk
        error = f"{type(exc).__name__}: {str(exc).splitlines()[0]}"
    return case.collect(out, error)


def collect_row(case: Case, out, error: str = "") -> dict:
    """The row of a case from its run folder ``out``.

    ``eta_r`` is the steady-state mean of summary.json (its window decided from
    the data, blocking error bar; empty when no steady state was detected);
    ``eta_r_last_half`` the plain mean over the last half of the strain (4 blocks),
    reported as well because short runs near jamming are often not detected as
    steady; ``more_strain`` the steady test's estimate of the strain still
    needed when it found none."""
    import pandas as pd

    out = Path(out)
    scene = case.scene()
    row = {k: "" for k in ROW_FIELDS}
    row.update(case=case.name, phi=case.phi, mu=case.mu, box=case.box, seed=case.seed,
               kn_over_fv=case.kn, dt=scene["integrator"]["dt"], scene_key=scene_key(scene),
               error=error)
    summ_path = out / "summary.json"
    if summ_path.exists():
        summ = json.loads(summ_path.read_text())
        row["status"] = summ.get("status", "")
        row["N"] = summ.get("N", "")
        row["strain"] = summ.get("strain", "")
        row["cpu_s"] = summ.get("cpu_time_s", "")
        st = summ.get("steady") or {}
        row["steady"] = bool(st.get("detected", False))
        if row["steady"]:
            row["eta_r"] = st.get("eta_r", "")
            row["eta_r_err"] = st.get("eta_r_err", "")
        elif st.get("more_strain") is not None:
            row["more_strain"] = st["more_strain"]
    obs = out / "observables.csv"
    if obs.exists():
        df = pd.read_csv(obs)
        if len(df):
            half = df[df["strain"] >= 0.5 * df["strain"].max()]
            row["eta_r_last_half"], row["eta_r_last_half_err"] = _mean_err(half["eta_r"])
            add_contact_columns(row, half, df, ("eta_r_contact", "z_contact", "z_friction"))
            if row["strain"] == "":
                row["strain"] = float(df["strain"].max())
    if row["status"] == "":
        row["status"] = "failed"
    return row


def read_rows(path: Path) -> list:
    """The rows of a cases.csv (empty if it does not exist)."""
    if not Path(path).exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def append_row(path: Path, row: dict, fields=ROW_FIELDS) -> None:
    """Append one row to cases.csv (header ``fields`` on the first; a table that
    exists keeps its own header, so a row is never written under the wrong
    columns when ``fields`` has grown since the table was begun)."""
    path = Path(path)
    new = not path.exists() or path.stat().st_size == 0
    if not new:
        with open(path, newline="") as fh:
            fields = next(csv.reader(fh), None) or fields
    with open(path, "a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        if new:
            w.writeheader()
        w.writerow({k: row.get(k, "") for k in fields})

"""How dense the packing generator gets, and at what cost: docs/studies/dense_flow/packing.csv.

For cubes of edge ``L`` (10.7 a: N ~ 120 bidisperse; 21.4 a: N ~ 1000), periodic
(the Lees-Edwards scenes' packings) and with walls, bidisperse 1:1.4 in equal volume
fractions (the flow-curve scenes' radii, drawn as a scene draws them) and equal
spheres, at phi = 0.60, 0.62, 0.64 with ``min_gap = 0.01`` and seed 1, one row per
packing: ``ok`` with the CPU seconds and the smallest surface gap (pairs and walls),
or ``fail`` with the fraction the compression reached (from the error).

::

    python -m lubdyn.studies.dense_packing docs/studies/dense_flow/packing.csv \\
        [--boxes 10.7 21.4] [--phis 0.60 0.62 0.64]
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import time

import numpy as np

from ..box import Box
from ..errors import SceneError
from ..packing import generate_packing, min_surface_gap, min_wall_gap
from ..polydisperse import sample_radii
from .friction_jamming import LARGE_FRACTION, RATIO

__all__ = ["FIELDS", "packing_row", "main"]

FIELDS = ("box", "boundary", "radii", "phi", "N", "result", "cpu_s", "min_gap",
          "reached_phi")
_BIDISPERSE = {"type": "bidisperse", "ratio": RATIO, "number_fraction": LARGE_FRACTION}


def packing_row(edge: float, periodic: bool, bidisperse: bool, phi: float,
                seed: int = 1, min_gap: float = 0.01) -> dict:
    """Generate one packing and return its row (see the module docstring)."""
    box = Box((edge, edge, edge), periodic_z=periodic)
    if bidisperse:
        radii = sample_radii(_BIDISPERSE, 1.0, seed, volume=phi * box.volume)
    else:
        radii = np.ones(int(round(phi * box.volume / (4.0 / 3.0 * math.pi))))
    row = {"box": edge, "boundary": "periodic" if periodic else "walls",
           "radii": "bidisperse 1:1.4" if bidisperse else "equal", "phi": phi,
           "N": radii.size, "min_gap": "", "reached_phi": ""}
    t0 = time.process_time()
    try:
        pos = generate_packing(box, radii=radii, min_gap=min_gap, seed=seed)
    except SceneError as e:
        m = re.search(r"reached phi = ([0-9.]+)", str(e))
        row.update(result="fail", reached_phi=m.group(1) if m else "")
    else:
        gap = min(min_surface_gap(pos, radii, box), min_wall_gap(pos, radii, box))
        row.update(result="ok", min_gap=f"{gap:.4f}")
    row["cpu_s"] = f"{time.process_time() - t0:.2f}"
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lubdyn.studies.dense_packing",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("out", help="the csv to write")
    ap.add_argument("--boxes", type=float, nargs="+", default=[10.7, 21.4])
    ap.add_argument("--phis", type=float, nargs="+", default=[0.60, 0.62, 0.64])
    a = ap.parse_args(argv)
    with open(a.out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for edge in a.boxes:
            for periodic in (True, False):
                for bi in (True, False):
                    for phi in a.phis:
                        row = packing_row(edge, periodic, bi, phi)
                        w.writerow(row)
                        fh.flush()
                        print(row, flush=True)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())

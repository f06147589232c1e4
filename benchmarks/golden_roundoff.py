"""How far the golden cases of two checkouts differ: final positions and samples.

A change that is meant to alter results only by round-off (a reciprocal instead
of a division, one exponential instead of two) changes the golden digests of
``tests/golden/hashes.json``; this script shows that the change is round-off. It
runs the named golden cases (``lubdyn.testing.golden``: 40 steps of each small
example scene) with checkout A and with checkout B, each in a fresh process that
imports lubdyn from that checkout's ``src``, and records for each case the largest
difference of the final positions relative to the box length [dimensionless], and
of the sampled ``eta_r``, ``N1``, ``N2`` (and of every other sampled column: the
columns that changed and the worst) relative to the largest magnitude of that
column in A.

    python benchmarks/golden_roundoff.py --a /work/main --b . \\
        --cases-from changed.txt --out benchmarks/results_golden_roundoff.json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
COLUMNS = ("eta_r", "N1", "N2")

LEG = r"""
import json, sys
import numpy as np
sys.path.insert(0, {src!r})
import lubdyn
assert lubdyn.__file__.startswith({src!r}), lubdyn.__file__
from lubdyn.testing import golden
from lubdyn.scene import build_simulation, load_scene
cases = {{c.name: c for c in golden.golden_cases()}}
out = {{}}
for name in {names!r}:
    c = cases[name]
    sim = build_simulation(load_scene(golden._scene_for(c), base_dir=golden.EXAMPLES))
    sim.run(steps=c.steps)
    df = golden.canonical_columns(sim.samples)
    out[name + "/positions"] = np.asarray(sim.state.positions, float)
    out[name + "/box"] = np.asarray(sim.state.box.lengths, float)
    for col in df.columns:
        out[name + "/col/" + col] = df[col].to_numpy(dtype=float)
np.savez({path!r}, **out)
"""


def run(checkout: str, names: list[str], path: str, cache: str) -> dict:
    src = str((Path(checkout) / "src").resolve())
    code = LEG.format(src=src, names=names, cols=COLUMNS, path=path)
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def compare(a: dict, b: dict, names: list[str]) -> dict:
    """Per case: the largest position difference / box length, and per column the
    largest difference / the largest |value| of A (and the bare largest difference)."""
    out = {}
    for name in names:
        pa, pb = a[name + "/positions"], b[name + "/positions"]
        box = float(np.max(a[name + "/box"]))
        row = {"positions_max_abs_diff_over_box": float(np.max(np.abs(pa - pb)) / box),
               "positions_identical": bool(np.array_equal(pa, pb))}
        worst, worst_col, changed = 0.0, None, []
        for key in sorted(k for k in a if k.startswith(name + "/col/")):
            col = key.split("/col/", 1)[1]
            xa, xb = a[key], b[key]
            if xa.size == 0:
                continue
            scale = float(np.nanmax(np.abs(xa)))
            d = float(np.nanmax(np.abs(xa - xb)))
            rel = d / scale if scale else d
            if not np.array_equal(xa, xb, equal_nan=True):
                changed.append(col)
            if col in COLUMNS:
                row[col] = {"max_abs_diff": d, "max_abs_diff_over_max_abs": rel}
            if rel > worst:
                worst, worst_col = rel, col
        row["changed_columns"] = changed
        row["all_columns_worst"] = {"column": worst_col, "max_abs_diff_over_max_abs": worst}
        out[name] = row
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", required=True, help="checkout A (e.g. the main branch)")
    ap.add_argument("--b", required=True, help="checkout B (e.g. this branch)")
    ap.add_argument("--cases", nargs="*", default=[], help="golden case names")
    ap.add_argument("--cases-from", help="a file with one golden case name per line")
    ap.add_argument("--out", default=str(HERE / "results_golden_roundoff.json"))
    args = ap.parse_args(argv)
    names = list(args.cases)
    if args.cases_from:
        names += [x.strip() for x in Path(args.cases_from).read_text().splitlines() if x.strip()]
    base = os.environ.get("NUMBA_CACHE_DIR", tempfile.gettempdir())
    with tempfile.TemporaryDirectory() as tmp:
        a = run(args.a, names, str(Path(tmp) / "a.npz"), base + "-goldA")
        b = run(args.b, names, str(Path(tmp) / "b.npz"), base + "-goldB")
    cases = compare(a, b, names)
    worst = {"positions_max_abs_diff_over_box": max(
        (c["positions_max_abs_diff_over_box"] for c in cases.values()), default=0.0)}
    for col in COLUMNS:
        worst[col] = max((c[col]["max_abs_diff_over_max_abs"] for c in cases.values()
                          if col in c), default=0.0)
    worst["any_column"] = max((c["all_columns_worst"]["max_abs_diff_over_max_abs"]
                               for c in cases.values()), default=0.0)
    out = {"what": "golden cases (40 steps of the small example scenes) of two checkouts: "
                   "largest difference of the final positions over the box length, and of "
                   "the sampled columns over their largest magnitude in A",
           "a": args.a, "b": args.b, "n_cases": len(names), "worst": worst, "cases": cases}
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(worst, indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

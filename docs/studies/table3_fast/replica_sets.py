"""Two replica sets of the same case compared column by column.

Each set is a ``replicas.csv`` of ``docs/studies/table3_replicas/analyse.py``
(replica mean and replica standard error, from the scatter of one window mean per
packing). For each column both have, the difference of the replica means over the
combined standard error ``(mean_b - mean_a) / sqrt(se_a^2 + se_b^2)`` and the
ratio of the replica scatter to the runs' own error bars in set B
(``chi2_per_dof``: about 1 when the single-run error bars cover the scatter of
packings)::

    python docs/studies/table3_fast/replica_sets.py \
        docs/studies/table3_replicas/replicas.csv \
        docs/studies/table3_fast/replicas_dt2e-2/replicas.csv \
        --out docs/studies/table3_fast/replicas_dt2e-2/against_reference.csv

(docs/performance.md, "Time to solution", has the runs and the commands.)
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd


def compare(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """One row per column common to both replica tables (in ``b``'s order)."""
    a, b = a.set_index("column"), b.set_index("column")
    rows = []
    for c in b.index:
        if c not in a.index:
            continue
        ma, sa = float(a.loc[c, "mean"]), float(a.loc[c, "replica_se"])
        mb, sb = float(b.loc[c, "mean"]), float(b.loc[c, "replica_se"])
        se = math.hypot(sa, sb)
        rows.append({"column": c, "n_a": int(a.loc[c, "n"]), "mean_a": ma, "se_a": sa,
                     "n_b": int(b.loc[c, "n"]), "mean_b": mb, "se_b": sb,
                     "difference": mb - ma, "relative": (mb - ma) / abs(ma),
                     "z": (mb - ma) / se if se > 0 else math.nan,
                     "chi2_per_dof_b": float(b.loc[c, "chi2_per_dof"]),
                     "consistent_b": bool(b.loc[c, "consistent"])})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reference", type=Path, help="replicas.csv of set A (the reference)")
    ap.add_argument("candidate", type=Path, help="replicas.csv of set B")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    df = compare(pd.read_csv(args.reference), pd.read_csv(args.candidate))
    df.to_csv(args.out, index=False, float_format="%.6g")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(df.to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

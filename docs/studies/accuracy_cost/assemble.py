"""Rebuild the accuracy-cost tables, plots and docs page from the stored results.

Run from the repository root: ``python docs/studies/accuracy_cost/assemble.py``.

The phi = 0.40 study ran its semi-implicit rungs and its explicit rungs in two
folders (two processes, one core each, the same start states); this merges them.
The phi = 0.30 and 0.45 studies (``run_table3.py``) are re-analysed in place. The
headline table is computed from the analysed results; the notes below it are
written by hand and quote the same numbers.
"""

import json
from pathlib import Path

import pandas as pd

from lubdyn.studies.accuracy_cost import analyse, docs_page, report, rung_table

ROOT = Path("docs/studies/accuracy_cost")
PROJECT = 10.56  # the paper's Table 3 run length in strain
# the setting the validation runs use for strain 10 (long-run stability shown there)
VALIDATED = {"integrator": "semi_implicit", "dt": 5e-3, "tolerance": 1e-3,
             "iterations": 30, "relaxation": 1.4}


def _merge_040() -> Path:
    merged = ROOT / "phi040_merged"
    merged.mkdir(exist_ok=True)
    frames = [pd.read_csv(ROOT / d / "results.csv") for d in ("phi040", "phi040_explicit")
              if (ROOT / d / "results.csv").exists()]
    df = pd.concat(frames).drop_duplicates("key", keep="first")
    # The study's own finest rung (semi-implicit, dt 2.5e-5, sub-stepped) turned out
    # not converged (the dt 5e-5 sub-stepped rung differs from it by +-2 %, while
    # Velocity-Verlet at 1e-5 and 2e-5 and every iterated semi-implicit rung agree to
    # 0.01-0.02 %): the converged explicit run is the reference.
    vv_ref = df["key"].astype(str).str.startswith("velocity_verlet|dt=1e-05|")
    if vv_ref.sum() == int(df["window"].nunique()):
        df["is_reference"] = vv_ref
    df.to_csv(merged / "results.csv", index=False)
    meta = json.loads((ROOT / "phi040" / "study.json").read_text())
    (merged / "study.json").write_text(json.dumps({**meta, "reference": {
        "type": "velocity_verlet", "dt": 1e-5}}, indent=2, default=str))
    return merged


def _analyse(folder: Path) -> pd.DataFrame | None:
    if not (folder / "results.csv").exists():
        return None
    meta = json.loads((folder / "study.json").read_text())
    df = pd.read_csv(folder / "results.csv")
    a = analyse(df, meta["window_strain"], PROJECT, float(meta["scene"]["flow"]["shear_rate"]))
    a.to_csv(folder / "analysed.csv", index=False)
    report(a, folder, meta, PROJECT)
    return a


def _pick(t: pd.DataFrame, **want):
    m = pd.Series(True, index=t.index)
    for k, v in want.items():
        m &= (t[k] == v) if not isinstance(v, float) else ((t[k] - v).abs() < 1e-12 * max(
            abs(v), 1.0))
    rows = t[m]
    return rows.iloc[0] if len(rows) else None


def headline(tables: dict) -> list[str]:
    lines = ["## Headline", "",
             "Cost is CPU seconds of one core per unit strain (each rung's median over its "
             "windows), error the mean relative difference of eta_r from the reference "
             "over the windows. *Validated* is the setting the validation runs use to "
             "strain 10 in box 32 (dt 5e-3, iteration tolerance 1e-3, omega 1.4): stable "
             "there to strain 10 at phi <= 0.40 (at 0.45 see the notes). *Cheapest in the "
             "windows* is the cheapest semi-implicit rung stable in both short windows "
             "and within 1 % "
             "(so also 5 %); it is not a recommendation (tolerance 1e-2 crossed a wall "
             "at strain 1.7 of a full run, see below). Velocity-Verlet: its cheapest "
             "stable rung within 1 %; speed-ups are its cost over the semi-implicit "
             "rung's.", "",
             "| phi | N | Velocity-Verlet: dt, error, CPU s/strain | cheapest in the "
             "windows: dt, tol, omega, error, CPU s/strain | speed-up | validated: error, "
             "CPU s/strain | speed-up | Table 3 run (strain 10.56), validated, projected [min] | "
             "paper [h] |",
             "|---|---|---|---|---|---|---|---|---|"]
    paper = {0.30: 7.22, 0.40: 11.90, 0.45: 14.32}
    for phi, (t, n) in sorted(tables.items()):
        ok = t[~t["is_reference"].astype(bool) & t["stable"] & (t["error"] <= 0.01)]
        vv = ok[ok["integrator"] == "velocity_verlet"].sort_values("wall_per_strain")
        si = ok[ok["integrator"] == "semi_implicit"].sort_values("wall_per_strain")
        val = _pick(t, **VALIDATED)
        if not len(vv) or not len(si):
            lines.append(f"| {phi:.2f} | {n} | (not finished) | | | | | | {paper[phi]} |")
            continue
        v, s = vv.iloc[0], si.iloc[0]
        row = (f"| {phi:.2f} | {n} | {v['dt']:g}, {v.error:.2%}, {v.wall_per_strain:.0f} | "
               f"{s['dt']:g}, {s.tolerance:g}, {s.relaxation:g}, {s.error:.2%}, "
               f"{s.wall_per_strain:.1f} | **{v.wall_per_strain / s.wall_per_strain:.0f}x** | ")
        if val is not None and bool(val.stable):
            row += (f"{val.error:.2%}, {val.wall_per_strain:.1f} | "
                    f"**{v.wall_per_strain / val.wall_per_strain:.0f}x** | "
                    f"**{val.projected_wall_time / 60:.1f}** | {paper[phi]} |")
        else:
            row += f"(not run) | | | {paper[phi]} |"
        lines.append(row)
    return lines + [""]


def main() -> None:
    dirs = {0.30: ROOT / "phi030", 0.40: _merge_040(), 0.45: ROOT / "phi045"}
    tables = {}
    for phi, folder in dirs.items():
        a = _analyse(folder)
        if a is not None:
            meta = json.loads((folder / "study.json").read_text())
            tables[phi] = (rung_table(a), meta["N"])
    page = Path(docs_page(dirs, "docs/accuracy-cost.md", PROJECT))
    text = page.read_text()
    head, _, rest = text.partition("\n## phi = ")
    page.write_text(head + "\n" + "\n".join(headline(tables)) + NOTES + "\n## phi = " + rest)
    print(page)


NOTES = (Path(__file__).parent / "notes.md").read_text() if (
    Path(__file__).parent / "notes.md").exists() else ""

if __name__ == "__main__":
    main()

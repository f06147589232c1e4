"""phi = 0.45 against experiment in the box-32 wall-bounded scene: the table and figure.

Reads run folders of ``lubdyn run`` (``summary.json`` and ``observables.csv``; made by
``run.sh`` in this folder, see ``README.md``) and writes ``results.csv`` (one row per
run) and ``results.png`` (1 + eta_r per case against the printed-pump reference and
Zarraga et al.'s value; eta_r against strain per run)::

    python docs/studies/phi45_physics/analyse.py runs/phi45_physics/a_bm_dt2e-2 ... \
        [--out docs/studies/phi45_physics] [--min-strain 0.5]

Each run's window is found by lubdyn's steady-state test (``lubdyn.analysis.steady``,
the same call as the run's own summary, no earlier than ``--min-strain`` or the
scene's ``output.steady_strain``). ``steady`` is that test's verdict; where it is
false the means are still given over the window the test found (a transient mean,
labelled so), with the same correlation-aware errors; ``min_gap``,
``min_wall_gap`` and ``contact_load_max`` are the extremes over the window. ``1 + eta_r`` is the relative
viscosity (eta_r is the particle part, over the bulk shear rate, as everywhere in
lubdyn). The ratio to the reference divides by the printed-pump value of the
validation page (11.65 +- 0.06; its error propagated), the gap is relative to
Zarraga et al.'s 16.28. ``contact_rule`` says how the frictional contacts slid:
``return map`` (the current rule, docs/friction.md), ``earlier rule`` for the run
folders given with ``--earlier-rule`` (made before the return map, kept for
comparison: "Why the earlier rule was wrong" there) and ``none`` without contacts.

The step test (``--step-test``): runs of one case at several dt over the same short
strain from the same state; for each run the window means of eta_r, N1, N2 over a
fixed strain window (``--window``, default strain 0.25, to ``--window-to``,
default the end), their
correlation-aware errors (``lubdyn.analysis.series.series_stats``), the differences
from the same case's smallest-dt run in units of the combined error and as the
mean sample-by-sample difference at the same strains (paired, with its error), the
Gauss-Seidel iterations per step and the CPU-s (both of the whole run folder, whose
end strain is ``strain``: a step-test run taken further reports the longer run),
the smallest gaps over the window, and where the run has contacts the window means
of ``z_contact`` and ``z_sliding`` and the largest ``contact_load_max``, to
``step_test.csv`` (and ``step_test.png``, eta_r against strain per case)::

    python docs/studies/phi45_physics/analyse.py --step-test runs/phi45_physics/*_dt*
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from lubdyn.analysis.series import series_stats
from lubdyn.analysis.steady import steady_state

#: the printed-pump, frictionless box-32 value of the validation page (1 + eta_r)
REFERENCE = (11.65, 0.06)
#: Zarraga, Hill and Leighton (J. Rheol. 44, 185, 2000) at phi = 0.45 (1 + eta_r)
ZARRAGA = 16.28
#: series averaged over the window (those missing from a run are skipped)
COLUMNS = ("eta_r", "N1", "N2", "shear_rate_eff", "slip", "eta_r_in", "eta_r_wall",
           "eta_r_contact", "eta_r_lubrication", "eta_r_repulsion", "z_contact",
           "z_friction", "z_sliding", "contact_load_max", "min_gap", "min_wall_gap")
HERE = Path(__file__).parent


def _law_and_friction(scene: dict) -> tuple[str, float]:
    """Pair lubrication law (with its pump form) and the contact mu (0: no contacts)."""
    law, mu = "?", 0.0
    for it in scene.get("interactions", []):
        t = it.get("type")
        if t == "lubrication":
            law = f"ball_melrose ({it.get('pump_form', 'jeffrey_onishi')} pump)"
        elif t == "lubrication_near_field":
            law = "near_field"
        elif t == "contact":
            mu = float(it.get("mu", 1.0))
    return law, mu


#: ``contact_rule`` of a frictional run made before the return map
EARLIER_RULE = "earlier rule"
#: ``contact_rule`` of a frictional run with the current Coulomb rule
RETURN_MAP = "return map"


def analyse_run(run_dir: Path, min_strain: float | None = None,
                earlier_rule: bool = False) -> dict:
    """One row of ``results.csv`` for the run in ``run_dir`` (``earlier_rule``: the
    run was made with the stick-slip rule before the return map)."""
    run_dir = Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    scene = summary.get("scene", {})
    df = pd.read_csv(run_dir / "observables.csv")
    if min_strain is None:
        min_strain = scene.get("output", {}).get("steady_strain")
    cols = [c for c in COLUMNS if c in df.columns]
    st = steady_state(df, cols, min_strain=min_strain)
    law, mu = _law_and_friction(scene)
    row = {"case": run_dir.name.split("_dt")[0], "run": run_dir.name, "law": law,
           "friction_mu": mu,
           "contact_rule": ("none" if mu == 0 else EARLIER_RULE if earlier_rule
                            else RETURN_MAP),
           "dt": float(summary["dt"]),
           "strain": float(df["strain"].iloc[-1]), "steady": bool(st.detected),
           "window_from": st.strain_from, "window_to": st.strain_to,
           "effective_samples": st.n_effective,
           "cpu_s": float(summary.get("cpu_time_s", float("nan")))}
    for c in cols:
        s = st.stats.get(c)
        row[c] = s.mean if s is not None else float("nan")
        row[c + "_err"] = s.error if s is not None else float("nan")
    for c in ("min_gap", "min_wall_gap", "contact_load_max"):
        if c in cols:      # extremes over the window, not means
            w = df[c].iloc[st.start:]
            row[c] = float(w.max() if c == "contact_load_max" else w.min())
            row[c + "_err"] = float("nan")
    one = 1.0 + row["eta_r"]
    row["one_plus_eta_r"], row["one_plus_eta_r_err"] = one, row["eta_r_err"]
    ref, ref_err = REFERENCE
    ratio = one / ref
    row["ratio_to_printed_pump"] = ratio
    row["ratio_err"] = ratio * np.hypot(row["eta_r_err"] / one, ref_err / ref)
    row["gap_to_zarraga"] = one / ZARRAGA - 1.0
    row["gap_to_zarraga_err"] = row["eta_r_err"] / ZARRAGA
    row["gap_closed"] = (one - ref) / (ZARRAGA - ref)
    row["message"] = st.message()
    return row


def analyse(run_dirs, min_strain: float | None = None, earlier_rule=()) -> pd.DataFrame:
    """The table: one row per run folder, in the order given; the folders also in
    ``earlier_rule`` are marked as made with the earlier stick-slip rule."""
    earlier = {Path(d).resolve() for d in earlier_rule}
    return pd.DataFrame([analyse_run(d, min_strain, Path(d).resolve() in earlier)
                         for d in run_dirs])


STEP_COLUMNS = ("eta_r", "N1", "N2")
#: contact series of the step test: window means (the load: its largest value)
STEP_CONTACT = ("z_contact", "z_sliding", "contact_load_max")


def step_test(run_dirs, window_from: float = 0.25,
              window_to: float | None = None, reference: str | None = None) -> pd.DataFrame:
    """One row per run: window means over ``window_from <= strain <= window_to``
    (default: to the run's end) and their
    differences from the smallest-dt run of the same case (``*_z``: in units of
    the combined error of the two means; ``*_paired``: the mean of the sample-by-sample
    difference at the strains both runs sampled, with its own error). With
    ``reference`` (a run folder name) every run is compared with that run instead."""
    rows = []
    for d in map(Path, run_dirs):
        summary = json.loads((d / "summary.json").read_text())
        df = pd.read_csv(d / "observables.csv")
        w = df[(df["strain"] >= window_from)
               & (df["strain"] <= (np.inf if window_to is None else window_to))]
        row = {"case": d.name.split("_dt")[0], "run": d.name, "dt": float(summary["dt"]),
               "strain": float(df["strain"].iloc[-1]), "window_from": window_from,
               "window_to": float(w["strain"].iloc[-1]) if len(w) else float("nan"),
               "samples": len(w), "status": summary.get("status"),
               "gs_iterations_per_step": summary.get("gs_iterations_per_step"),
               "min_gap": float(w["min_gap"].min()),
               "min_wall_gap": float(w["min_wall_gap"].min()),
               "cpu_s": float(summary.get("cpu_time_s", float("nan")))}
        for c in STEP_COLUMNS:
            st = series_stats(w[c].to_numpy())
            row[c], row[c + "_err"] = st.mean, st.error
        for c in STEP_CONTACT:
            if c in w.columns:
                row[c] = float(w[c].max() if c == "contact_load_max" else w[c].mean())
        row["_window"] = w.set_index(np.round(w["strain"].to_numpy(), 6))
        rows.append(row)
    out = pd.DataFrame(rows)
    windows = out.pop("_window")
    for c in STEP_COLUMNS:
        for k in ("_diff", "_z", "_paired", "_paired_err"):
            out[c + k] = np.nan
    groups = (out.groupby("case") if reference is None
              else [("all", out)])
    for case, grp in groups:
        ref = (grp.loc[grp["dt"].idxmin()] if reference is None
               else grp[grp["run"] == reference].iloc[0])
        for i in grp.index:
            # samples at the same strains in both runs: the paired difference
            both = windows[i].index.intersection(windows[ref.name].index)
            for c in STEP_COLUMNS:
                diff = out.at[i, c] - ref[c]
                out.at[i, c + "_diff"] = diff
                comb = float(np.hypot(out.at[i, c + "_err"], ref[c + "_err"]))
                out.at[i, c + "_z"] = diff / comb if i != ref.name and comb > 0 else 0.0
                if i != ref.name and len(both) > 1:
                    p = series_stats((windows[i].loc[both, c]
                                      - windows[ref.name].loc[both, c]).to_numpy())
                    out.at[i, c + "_paired"], out.at[i, c + "_paired_err"] = p.mean, p.error
    return out


LABELS = {"a_bm": "a: Ball–Melrose, corrected pump", "b_nf": "b: near field",
          "c_bm_mu1": "c: corrected pump + contacts mu = 1",
          "c_bm_mu05": "c': corrected pump + contacts mu = 0.5",
          "d_nf_mu1": "d: near field + contacts mu = 1"}


def _pm(x: float, e: float) -> str:
    """``x ± e`` with e to two significant digits."""
    if not (np.isfinite(e) and e > 0):
        return f"{x:.4g}"
    d = max(0, -int(np.floor(np.log10(e))) + 1)
    return f"{x:.{d}f} ± {e:.{d}f}"


def _label(r) -> str:
    """The case's label, with the contact rule of a run made with the earlier one."""
    lab = LABELS.get(r["case"], r["case"])
    if r.get("contact_rule") == EARLIER_RULE:
        lab += " (earlier rule)"
    return lab


def results_markdown(csv_path: Path) -> str:
    """The results table of docs/near_field.md, rendered from ``results.csv``."""
    t = pd.read_csv(csv_path)
    out = ["| case | dt | strain | steady | window (strain) | eff. samples | 1 + eta_r "
           "| N1 | N2 | slip | CPU s | / printed pump (11.65) | against Zarraga (16.28) |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in t.iterrows():
        out.append(
            f"| {_label(r)} | {r['dt']:g} | {r['strain']:.2f} "
            f"| {'yes' if r['steady'] else 'no'} "
            f"| {r['window_from']:.2f}–{r['window_to']:.2f} | {r['effective_samples']:.1f} "
            f"| {_pm(r['one_plus_eta_r'], r['one_plus_eta_r_err'])} "
            f"| {_pm(r['N1'], r['N1_err'])} | {_pm(r['N2'], r['N2_err'])} "
            f"| {r['slip']:.3f} | {r['cpu_s']:.0f} "
            f"| {_pm(r['ratio_to_printed_pump'], r['ratio_err'])} "
            f"| {100 * r['gap_to_zarraga']:+.1f} % |")
    return "\n".join(out) + "\n"


#: the contact columns of ``contacts_markdown``
CONTACT_SPLIT = ("eta_r_contact", "eta_r_lubrication", "eta_r_repulsion", "z_contact",
                 "z_sliding")


def contacts_markdown(csv_path: Path) -> str:
    """The contact table of docs/near_field.md (frictional rows of ``results.csv``):
    the stress split (contact, lubrication, repulsion parts of eta_r), the contacts
    and sliding contacts per particle, and the largest spring load over the window."""
    t = pd.read_csv(csv_path)
    t = t[t["friction_mu"] > 0]
    out = ["| case | dt | window (strain) | eta_r | contact | lubrication | repulsion "
           "| z_contact | z_sliding | largest load / spring capacity |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in t.iterrows():
        cells = " | ".join(_pm(r[c], r[c + "_err"]) for c in CONTACT_SPLIT)
        out.append(f"| {_label(r)} | {r['dt']:g} "
                   f"| {r['window_from']:.2f}–{r['window_to']:.2f} "
                   f"| {_pm(r['eta_r'], r['eta_r_err'])} | {cells} "
                   f"| {r['contact_load_max']:.2f} |")
    return "\n".join(out) + "\n"


def step_figure(table: pd.DataFrame, run_dirs, path: Path) -> None:
    """1 + eta_r against strain of every step-test run, one panel per case."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = list(dict.fromkeys(table["case"]))
    fig, axes = plt.subplots(1, len(cases), figsize=(4 * len(cases), 3.6), squeeze=False)
    for ax, case in zip(axes[0], cases):
        for d, (_, r) in zip(run_dirs, table.iterrows()):
            if r["case"] != case:
                continue
            df = pd.read_csv(Path(d) / "observables.csv")
            ax.plot(df["strain"], 1.0 + df["eta_r"], lw=0.8, label=f"dt {r['dt']:g}")
        ax.set_title(case, fontsize=9)
        ax.set_xlabel("strain from the start state")
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("1 + eta_r")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def figure(table: pd.DataFrame, run_dirs, path: Path) -> None:
    """1 + eta_r per run with its error against the reference and experiment (left),
    eta_r against strain with the detected window marked (right)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    x = np.arange(len(table))
    colors = ["C0" if s else "C3" for s in table["steady"]]
    ax.errorbar(x, table["one_plus_eta_r"], yerr=table["one_plus_eta_r_err"], fmt="none",
                ecolor="k", capsize=4)
    ax.scatter(x, table["one_plus_eta_r"], c=colors, zorder=3)
    ax.axhspan(REFERENCE[0] - REFERENCE[1], REFERENCE[0] + REFERENCE[1], color="0.7")
    ax.axhline(REFERENCE[0], color="0.4", lw=1, label="printed pump, frictionless (reference)")
    ax.axhline(ZARRAGA, color="C2", lw=1.5, ls="--", label="Zarraga et al. 2000")
    ax.set_xticks(x, [f"{c}\ndt {d:g}" + ("\n(earlier rule)" if r == EARLIER_RULE else "")
                      for c, d, r in zip(table["case"], table["dt"],
                                         table.get("contact_rule", [""] * len(table)))],
                  fontsize=7)
    ax.set_ylabel("1 + eta_r (window mean)")
    ax.set_title("phi 0.45, box 32, walls (red: not steady)", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    for d, (_, r) in zip(run_dirs, table.iterrows()):
        df = pd.read_csv(Path(d) / "observables.csv")
        label = r["run"] + (" (earlier rule)" if r.get("contact_rule") == EARLIER_RULE else "")
        line, = bx.plot(df["strain"], 1.0 + df["eta_r"], lw=0.6, label=label)
        bx.axvspan(r["window_from"], r["window_to"], color=line.get_color(), alpha=0.08)
        bx.hlines(r["one_plus_eta_r"], r["window_from"], r["window_to"],
                  color=line.get_color(), lw=2)
    bx.axhline(ZARRAGA, color="C2", lw=1.5, ls="--")
    bx.axhline(REFERENCE[0], color="0.4", lw=1)
    bx.set_xlabel("strain from the developed printed-pump state")
    bx.set_ylabel("1 + eta_r")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="*", type=Path, help="run folders")
    ap.add_argument("--out", type=Path, default=HERE, help="folder for results.csv/png")
    ap.add_argument("--min-strain", type=float, default=None,
                    help="earliest window start (default: the scene's steady_strain)")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--earlier-rule", nargs="*", type=Path, default=[], metavar="RUN",
                    help="of the run folders, those made with the stick-slip rule before "
                         "the return map (marked so in results.csv)")
    ap.add_argument("--markdown", action="store_true",
                    help="print the results table of OUT/results.csv as markdown and stop")
    ap.add_argument("--step-test", action="store_true",
                    help="compare runs of each case at several dt (step_test.csv)")
    ap.add_argument("--window", type=float, default=0.25,
                    help="step test: window from this strain on")
    ap.add_argument("--suffix", default="",
                    help="step test: write step_test{SUFFIX}.csv/png")
    ap.add_argument("--reference", default=None,
                    help="step test: compare every run with this run (folder name)")
    ap.add_argument("--window-to", type=float, default=None,
                    help="step test: window up to this strain (default: the run's end)")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    if a.markdown:
        print(results_markdown(a.out / "results.csv"))
        print(contacts_markdown(a.out / "results.csv"), end="")
        return 0
    if not a.runs:
        ap.error("give at least one run folder")
    if a.step_test:
        st = step_test(a.runs, a.window, a.window_to, a.reference)
        st.to_csv(a.out / f"step_test{a.suffix}.csv", index=False, float_format="%.8g")
        if not a.no_plot:
            step_figure(st, a.runs, a.out / f"step_test{a.suffix}.png")
        show = ["run", "status", "gs_iterations_per_step", "eta_r", "eta_r_err", "eta_r_z",
                "N1_z", "N2_z", "eta_r_paired", "eta_r_paired_err", "min_gap",
                "min_wall_gap", "cpu_s"] + [c for c in STEP_CONTACT if c in st]
        print(st[show].to_string(index=False))
        return 0
    table = analyse(a.runs, a.min_strain, a.earlier_rule)
    table.to_csv(a.out / "results.csv", index=False, float_format="%.8g")
    if not a.no_plot:
        figure(table, a.runs, a.out / "results.png")
    show = ["run", "steady", "strain", "window_from", "effective_samples",
            "one_plus_eta_r", "one_plus_eta_r_err", "N1", "N2", "ratio_to_printed_pump",
            "gap_to_zarraga", "cpu_s"]
    print(table[show].to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

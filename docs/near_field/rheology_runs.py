"""Paired rheology runs with both pair lubrication laws (make and extend them).

For each phi in PHIS one packing (seed 0) of a 16 a box between walls is sheared
twice from the same initial state: with ``lubrication`` (Ball-Melrose, corrected
pump, the default) and with ``lubrication_near_field``; everything else is the
quickstart scene (wall law, repulsion, default iterated integrator at dt = 5e-3).
The runs are made in passes of increasing strain (``--resume`` continues each run
bit for bit), so that at any moment every pair has run to the same strain; no new
run is started after ``--until`` (UTC, HH:MM). One simulation at a time, niced.

    python docs/near_field/rheology_runs.py --strains 0.5 1 1.5 2 --until 11:55
    python docs/near_field/rheology_analysis.py     # -> rheology.csv, rheology.png

Run folders go to runs/near_field/ (not in git).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "runs" / "near_field"
PHIS = (0.30, 0.35, 0.40, 0.45, 0.48)
LAWS = ("lubrication", "lubrication_near_field")
#: the paper's printed pump (``pump_form = "paper"``), run at phi 0.45 only: it
#: separates the pump correction from the near-field law in the comparison with
#: experiment (the validation page's runs use the printed pump)
PAPER_PUMP = "lubrication_paper_pump"
EXTRA = {0.45: (PAPER_PUMP,)}
BOX = 16.0
DT = 5e-3
SEED = 0


def run_name(phi: float, law: str) -> str:
    """Folder name of one run, e.g. ``phi0.45_lubrication``."""
    return f"phi{phi:.2f}_{law}"


def scene(phi: float, law: str) -> dict:
    """The quickstart scene with the box, phi, pair law and outputs of this study."""
    with open(ROOT / "examples" / "quickstart.toml", "rb") as fh:
        s = tomllib.load(fh)
    s["title"] = run_name(phi, law)
    s["description"] = f"paired rheology run, {law}, phi {phi}, box {BOX:g} a"
    s["box"]["lengths"] = [BOX, BOX, BOX]
    s["particles"]["phi"] = phi
    s["particles"]["seed"] = SEED
    assert s["interactions"][0]["type"] == "lubrication"
    if law == PAPER_PUMP:
        s["interactions"][0]["pump_form"] = "paper"
    else:
        s["interactions"][0]["type"] = law
    s["integrator"]["dt"] = DT
    s["run"].pop("strain", None)
    s["run"]["steps"] = 1
    s["output"].update(trajectory_every=0, plots=False, checkpoint_every=2000)
    return s


def steps_for(strain: float, shear_rate: float = 0.052875) -> int:
    """Steps of dt = DT to reach ``strain`` at the scene's input rate."""
    return int(round(strain / (shear_rate * DT)))


def done_steps(out: Path) -> int:
    """Steps a run folder has completed (0 if none)."""
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return 0
    return int(summary.get("steps", 0)) if summary.get("status") == "completed" else 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--strains", type=float, nargs="+", default=[0.5, 1.0, 1.5, 2.0])
    p.add_argument("--until", default=None, help="start no run after this UTC time HH:MM")
    p.add_argument("--phis", type=float, nargs="+", default=list(PHIS))
    a = p.parse_args(argv)
    stop = None
    if a.until:
        h, m = (int(v) for v in a.until.split(":"))
        now = dt.datetime.now(dt.timezone.utc)
        stop = now.replace(hour=h, minute=m, second=0, microsecond=0)
    RUNS.mkdir(parents=True, exist_ok=True)
    for strain in a.strains:
        n = steps_for(strain)
        for phi in a.phis:
            for law in LAWS + EXTRA.get(phi, ()):
                if stop is not None and dt.datetime.now(dt.timezone.utc) >= stop:
                    print("deadline reached; stopping", flush=True)
                    return 0
                name = run_name(phi, law)
                if done_steps(RUNS / name) >= n:
                    continue
                path = RUNS / f"{name}.toml"
                path.write_text(tomli_w.dumps(scene(phi, law)))
                out = RUNS / name
                cmd = ["nice", "-n", "15", sys.executable, "-m", "lubdyn", "run", str(path),
                       "--out", str(out), "--steps", str(n), "--no-progress"]
                if (out / "checkpoint.npz").exists():
                    cmd.append("--resume")
                print(dt.datetime.now(dt.timezone.utc).strftime("%H:%M:%S"), " ".join(cmd[3:]),
                      flush=True)
                subprocess.run(cmd, check=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

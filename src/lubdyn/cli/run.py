"""``lubdyn run SCENE``: run a scene file and print what it measured."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..errors import (
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_UNSTABLE,
    signal_exit_code,
)
from .commands import register_command, report_error

RUN_EPILOG = """\
examples:
  lubdyn run examples/quickstart.toml
      run the scene; outputs go to runs/quickstart/
  lubdyn run my_scene.toml --out /scratch/run1 --steps 2000
      a short trial run of 2000 steps into /scratch/run1
  lubdyn run my_scene.toml --out /scratch/run1 --resume
      continue an interrupted run from /scratch/run1/checkpoint.npz
  lubdyn run my_scene.toml --out /scratch/run1 --force
      start again from step 0, replacing the run in /scratch/run1

outputs (in the output directory):
  observables.csv     one row per sample: step, time, strain, eta_r, N1, N2, ...
  summary.json        steady-state means with error bars, timings, resolved scene
  checkpoint.npz      to continue with --resume (bit-identical continuation)
  final_state.npz     the last state; trajectory.gsd if [output] trajectory_every > 0
  observables.png, velocity_profile.png   quick-look plots

A folder that holds a run is never overwritten silently: use --resume or --force.
Ctrl-C, SIGTERM (kill, timeout, SLURM pre-emption) and SIGHUP stop the run at the
end of the current step with a checkpoint; --resume continues it bit for bit.

exit codes:
  0    completed, every output written
  2    invalid scene, scene file or command line (nothing was run)
  3    the run became unstable (last_good_state.npz, samples and summary kept)
  4    outputs could not be written (disk full, read-only, permission denied):
       fix the cause, then --resume
  5    refused to start: the folder holds a run (use --resume or --force), or the
       scene does not fit in this machine's memory
  130  stopped by Ctrl-C, 143 by SIGTERM, 129 by SIGHUP (128 + the signal): --resume
  141  standard output was closed early (e.g. | head); the run itself is unaffected
  1    internal error (a bug; the message says where the details were saved)
See docs/robustness.md.
"""


def _add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file (TOML), e.g. examples/quickstart.toml")
    p.add_argument("--out", "-o", metavar="DIR",
                   help="output directory (default: runs/<scene file name without .toml>)")
    p.add_argument("--steps", type=_positive_steps, metavar="N",
                   help="run N steps in total, overriding [run] steps/strain of the scene")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true",
                      help="continue from DIR/checkpoint.npz up to the same final step")
    mode.add_argument("--force", action="store_true",
                      help="replace a run already in DIR (its outputs are deleted)")
    p.add_argument("--no-progress", action="store_true", help="do not show the progress bar")


def _fmt(summary: dict, col: str) -> str:
    """``mean +- error`` of a steady-state column, ``n/a`` if there is none."""
    st = summary.get("steady", {})
    v, e = st.get(col), st.get(col + "_err")
    if not isinstance(v, (int, float)) or not math.isfinite(v):
        return "n/a"
    return (f"{v:.4g} +- {e:.2g}" if isinstance(e, (int, float)) and math.isfinite(e)
            else f"{v:.4g}")


def _round_up_2(x: float) -> int:
    """``x`` rounded up to two significant digits."""
    x = int(math.ceil(x))
    scale = 10 ** max(len(str(x)) - 2, 0)
    return -(-x // scale) * scale


def _steady_lines(s: dict) -> list[str]:
    """The steady-state block of the printout: the window, then each viscosity with
    the rate it is divided by (bulk and wall over the same rate side by side)."""
    st = s.get("steady") or {}
    if not st.get("detected", False):
        msg = st.get("message") or "no steady state reached: run longer"
        lines = [f"  {msg}"]
        more, strain, steps = st.get("more_strain"), s.get("strain"), s.get("steps")
        if isinstance(more, (int, float)) and math.isfinite(more) and \
                isinstance(strain, (int, float)) and strain > 0 and steps:
            total = _round_up_2(steps * (strain + more) / strain)
            scene = s.get("scene_file") or "SCENE"
            lines.append(f"  continue it to strain {strain + more:.3g} with\n"
                         f"    lubdyn run {scene} --out {s.get('output_dir', 'DIR')} "
                         f"--resume --steps {total}")
        lines.append("  (no means are given for a transient; the samples are in "
                     "observables.csv)")
        return lines
    lines = [f"  {st.get('message') or 'steady state'}"]
    rate_in = (s.get("viscosities") or {}).get("shear_rate_in")
    has = [c for c in ("eta_r", "eta_r_wall_eff", "N1", "N2") if st.get(c) is not None]
    if has:
        rate = f"gdot_eff = {_fmt(s, 'shear_rate_eff')}"
        if st.get("slip") is not None:
            rate += f", slip {_fmt(s, 'slip')}"
        lines.append(f"  over the bulk shear rate {rate}:")
        parts = [f"{c} = {_fmt(s, c)}" + (" (bulk)" if c == "eta_r" else
                                          " (wall)" if c == "eta_r_wall_eff" else "")
                 for c in has]
        lines.append("    " + ", ".join(parts))
    has_in = [c for c in ("eta_r_in", "eta_r_wall") if st.get(c) is not None]
    if has_in:
        rate = f"gdot_in = {rate_in:.4g}" if isinstance(rate_in, (int, float)) else "gdot_in"
        lines.append(f"  over the input shear rate {rate}:")
        lines.append("    " + ", ".join(
            f"{c} = {_fmt(s, c)}" + (" (bulk)" if c == "eta_r_in" else " (wall)")
            for c in has_in))
    return lines


def _near_contact_line(s: dict) -> str:
    """One line when the semi-implicit step needed its gap floor or a projection
    ended without a certificate (``summary.json``: ``gap_resolved_steps``,
    ``uncertified_projections``; docs/stability.md); empty otherwise."""
    resolved = s.get("gap_resolved_steps") or 0
    uncertified = s.get("uncertified_projections") or 0
    if not (resolved or uncertified):
        return ""
    parts = []
    if resolved:
        parts.append(f"{resolved} step{'s' if resolved != 1 else ''} needed plain "
                     "Gauss-Seidel passes to keep a gap above 1e-9 a")
    if uncertified:
        parts.append(f"{uncertified} gap-limiter projection"
                     f"{'s' if uncertified != 1 else ''} ran out of passes (the health "
                     "check verified the gaps)")
    return "  near contact: " + "; ".join(parts) + " (docs/stability.md, the gap floor)"


def print_summary(summary: dict, stream=None) -> None:
    stream = stream or sys.stdout
    s = summary
    print(f"lubdyn: {s['scene_name']}: {s['status']} after {s['steps']} of {s['target_steps']} "
          f"steps (strain {s['strain']:.4g}), N = {s['N']}", file=stream)
    for line in _steady_lines(s):
        print(line, file=stream)
    ms = s.get("ms_per_step", math.nan)
    cpu = s.get("cpu_time_s")
    cpu_txt = f", CPU time {cpu:.1f} s" if isinstance(cpu, (int, float)) else ""
    near = _near_contact_line(s)
    if near:
        print(near, file=stream)
    print(f"  {ms:.3g} ms/step, wall time {s['wall_time_s']:.1f} s{cpu_txt}", file=stream)
    print(f"  outputs in {s['output_dir']}/ ({', '.join(s.get('outputs', []))})", file=stream)


def _positive_steps(text: str) -> int:
    """argparse type of --steps: an integer >= 1 (no 1e20, no 0)."""
    from ..scene.load import MAX_STEPS

    try:
        value = int(text)
    except ValueError:
        try:
            f = float(text)  # 1e6 is fine
        except ValueError:
            f = math.nan
        if not (math.isfinite(f) and f.is_integer()):
            raise argparse.ArgumentTypeError(
                f"expected a whole number of steps, got {text!r}") from None
        value = int(f)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    if value > MAX_STEPS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_STEPS:.3g}, got {value}")
    return value


def _cmd_run(args) -> int:
    from ..errors import InstabilityError, LubdynError, OutputError
    from ..runner import run_scene

    if args.out is not None and not args.out.strip():
        raise LubdynError("--out is empty: give the output folder, e.g. --out runs/trial.")
    scene_path = Path(args.scene)
    out = Path(args.out) if args.out else Path("runs") / scene_path.stem
    try:
        summary = run_scene(scene_path, out, steps=args.steps, progress=not args.no_progress,
                            resume=args.resume, overwrite=args.force)
    except InstabilityError as exc:
        report_error(f"the run became unstable: {exc} The last good state is in "
                     f"{out / 'last_good_state.npz'}, the samples so far in "
                     f"{out / 'observables.csv'} and the details in {out / 'summary.json'}.")
        return EXIT_UNSTABLE
    except OutputError as exc:
        report_error(str(exc))
        return EXIT_OUTPUT
    print_summary(summary)
    if summary["status"] == "interrupted":
        sig = summary.get("stop_signal")
        import signal as _signal

        return signal_exit_code(getattr(_signal, sig, None) if sig else None)
    return EXIT_OK


register_command("run", "run a scene file and write its outputs", _add_run_arguments,
                 _cmd_run,
                 description="Run the simulation described by a scene file (TOML). The scene "
                             "is checked completely before anything runs.",
                 epilog=RUN_EPILOG)

"""The Lees-Edwards stress controller with frictional contacts: step-to-step alternation.

The stress-controlled critical-load flow curves at phi = 0.58
(:mod:`lubdyn.studies.stress_flow`, N = 116, dt = 2e-3) showed a measured stress that
alternates from one step to the next. This study measures, from one state, what
each feedback (:mod:`lubdyn.stress_feedback`) does with it, step by step.

Protocol, for each ``sigma*``: the fresh stress-flow case runs ``PREP_STEPS`` steps
under the feedback ``average = "last_step"`` (the controller the flow curves used),
which gives the state the alternation was seen in. From that state, with the same
contact history, warm start and neighbour list, ``STEPS`` more steps are run

- ``last_step``: the same feedback;
- ``two_steps``: the feedback on the two-step mean viscosity (the default);
- ``two_steps+ema``: that, plus the moving average over ``FILTER_STRAIN``;
- ``rate``: the rate held at the mean rate of ``two_steps`` (the feedback switched
  off, so the stress is measured the same way: rate control).

Every step's rate gdot and measured total stress ``sigma_m = sigma_xz + eta gdot`` are
recorded. A row gives the relative spread (s.d. / mean) and the lag-1
autocorrelation of ``sigma_m``, half the rms step-to-step change of ``ln sigma_m``
(``sigma_alternation``: ``a`` for an alternation of +-a, s.d./sqrt 2 for uncorrelated
scatter; slow changes do not count), the rms step-to-step change of ``ln gdot``, the
arithmetic and geometric means of ``sigma_m`` over ``sigma``, the mean rate and ``1 +
eta_r`` with batch-means errors (10 batches): ``sigma / (eta <gdot>)`` under stress
control and ``<sigma_m> / (eta gdot)`` under rate control.

Also (``--fresh-rate``): rate control at gdot = 0.05 from the fresh packing, never
stress-controlled, with the detrended lag-1 autocorrelation of the per-step stress
(:func:`fresh_rate_control`): whether the alternation is there without any feedback.

::

    python -m lubdyn.studies.stress_alternation --out docs/studies/stress_alternation/cases.csv
    python -m lubdyn.studies.stress_alternation --out - --fresh-rate --stresses 1.5

Examples
--------
>>> a = np.array([[1.0, 2.0], [1.0, 1.0], [1.0, 2.0], [1.0, 1.0]])
>>> r = series_row(a, 10.0, 1.5, rate_control=False)
>>> r["sigma_lag1"], r["sigma_mean_rel"], round(r["sigma_gmean_rel"], 4)
(-0.75, 1.0, 0.9428)
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from .friction_jamming import ETA

__all__ = ["PREP_STEPS", "STEPS", "FILTER_STRAIN", "MODES", "series_row", "run_case",
           "detrended_lag1", "fresh_rate_control", "main"]

PREP_STEPS = 5000
STEPS = 12000
FILTER_STRAIN = 0.01
#: (label, average, filter_strain); "rate" holds the rate
MODES = (("last_step", "last_step", 0.0), ("two_steps", "two_steps", 0.0),
         ("two_steps+ema", "two_steps", FILTER_STRAIN), ("rate", None, 0.0))


def _mean_err(x, batches: int = 10) -> tuple[float, float]:
    x = np.asarray(x, float)
    b = [float(np.mean(y)) for y in np.array_split(x, min(batches, len(x)))]
    return float(np.mean(x)), float(np.std(b, ddof=1) / math.sqrt(len(b)))


def _lag1(x) -> float:
    d = np.asarray(x, float) - np.mean(x)
    return float(np.sum(d[1:] * d[:-1]) / np.sum(d * d))


def series_row(a, sigma_star: float, sigma: float, rate_control: bool) -> dict:
    """The statistics of a per-step series ``a`` (columns gdot [1/time], sigma_m
    [force/length^2]) at the imposed (or, for rate control, reference) ``sigma``."""
    rate, sig = np.asarray(a[:, 0], float), np.asarray(a[:, 1], float)
    r, r_err = _mean_err(rate)
    m, m_err = _mean_err(sig)
    if rate_control:
        e, e_err = m / (ETA * r), m_err / (ETA * r)
    else:
        e, e_err = sigma / (ETA * r), sigma * r_err / (ETA * r * r)
    return {"sigma_star": sigma_star, "steps": len(sig),
            "sigma_spread": float(np.std(sig) / m), "sigma_lag1": _lag1(sig),
            "sigma_alternation": float(np.sqrt(np.mean(np.diff(np.log(sig)) ** 2)) / 2.0),
            "rate_step_rms": float(np.sqrt(np.mean(np.diff(np.log(rate)) ** 2))),
            "rate_spread": float(np.std(rate) / r),
            "sigma_mean_rel": m / sigma, "sigma_mean_rel_err": m_err / sigma,
            "sigma_gmean_rel": float(np.exp(np.mean(np.log(sig))) / sigma),
            "gdot": r, "gdot_err": r_err, "one_plus_eta_r": e, "one_plus_eta_r_err": e_err}


def _record(sim, steps: int) -> np.ndarray:
    c = sim.boundary.control
    out = []

    def cb(_):
        out.append((c.step_rate, c.measured))

    cb.every, cb.reads_gaps = 1, False
    sim.run(steps=steps, callbacks=[cb])
    return np.array(out)


def run_case(sigma_star: float, prep: int = PREP_STEPS, steps: int = STEPS,
             modes=MODES, log=print) -> list[dict]:
    """The rows of one ``sigma*`` (module docstring)."""
    from ..io import restore_simulation, simulation_checkpoint, state_from_arrays
    from ..scene import build_simulation, load_scene
    from .stress_flow import StressCase

    d = StressCase(0.58, sigma_star).scene()
    d["flow"]["stress_average"] = "last_step"
    d["output"].update(sample_every=10 ** 9, steady_strain=0.0)
    d["run"] = {"steps": prep + steps}
    sc = load_scene(d)
    sim = build_simulation(sc)
    t0 = time.process_time()
    sim.run(steps=prep)
    snap = simulation_checkpoint(sim)
    sigma = sim.boundary.control.shear_stress
    log(f"sigma* {sigma_star:g}: prepared {prep} steps, strain {sim.strain:.3f}, "
        f"{time.process_time() - t0:.0f} s")
    rows, held = [], None
    for label, average, w in modes:
        s2 = build_simulation(sc, state=state_from_arrays(snap[0]))
        restore_simulation(s2, *snap)
        c = s2.boundary.control
        if average is None:  # rate control: the feedback off, the rate held
            c.gain, c.rate = 0.0, held
            c._push()
        else:
            c.average, c.filter_strain = average, w
        t0 = time.process_time()
        a = _record(s2, steps)
        cpu = time.process_time() - t0
        row = {"mode": label, **series_row(a, sigma_star, sigma, average is None),
               "strain": float(np.sum(a[:, 0]) * s2.integrator.dt), "cpu_s": cpu}
        if label == "two_steps":
            held = row["gdot"]
        rows.append(row)
        log(f"  {label}: " + ", ".join(f"{k} {v:.4g}" for k, v in row.items()
                                        if isinstance(v, float)))
    return rows


def detrended_lag1(x, width: int = 20) -> tuple[float, float]:
    """Lag-1 autocorrelation and s.d. of ``ln x`` minus its running mean over
    ``width`` steps: the step-to-step part of a series (-1 for a pure alternation).

    >>> lag, sd = detrended_lag1(np.exp(0.1 * (-1.0) ** np.arange(200)))
    >>> round(lag, 3), round(sd, 3)   # -(n - 1)/n for the n = 160 points kept
    (-0.994, 0.1)
    """
    y = np.log(np.asarray(x, float))
    d = (y - np.convolve(y, np.ones(width) / width, mode="same"))[width:-width]
    return float(np.sum(d[1:] * d[:-1]) / np.sum(d * d)), float(np.std(d))


def fresh_rate_control(sigma_star: float, rate: float = 0.05, steps: int = 4000,
                       window: int = 1000, log=print) -> list[tuple]:
    """Rate control at ``rate`` [1/time] from the fresh packing of the stress-flow case
    (never stress-controlled): ``(first step, detrended lag-1, s.d.)`` of the per-step
    total stress in windows of ``window`` steps."""
    from ..scene import build_simulation, load_scene
    from .stress_flow import StressCase

    d = StressCase(0.58, sigma_star).scene()
    d["output"].update(sample_every=10 ** 9, steady_strain=0.0)
    d["run"] = {"steps": steps}
    sim = build_simulation(load_scene(d))
    c = sim.boundary.control
    c.gain, c.rate = 0.0, float(rate)
    c._push()
    a = _record(sim, steps)
    out = [(k, *detrended_lag1(a[k:k + window, 1])) for k in range(0, steps, window)]
    for k, lag, sd in out:
        log(f"rate control, sigma* {sigma_star:g}, steps {k}-{k + window}: detrended "
            f"lag-1 {lag:.3f}, s.d. {sd:.3f}")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="CSV of the rows")
    ap.add_argument("--stresses", type=float, nargs="+", default=[1.5, 10.0])
    ap.add_argument("--prep", type=int, default=PREP_STEPS)
    ap.add_argument("--steps", type=int, default=STEPS)
    ap.add_argument("--fresh-rate", action="store_true",
                    help="only the fresh rate-controlled check (fresh_rate_control)")
    a = ap.parse_args(argv)
    if a.fresh_rate:
        for s in a.stresses:
            fresh_rate_control(s)
        return
    rows = []
    for s in a.stresses:
        rows += run_case(s, a.prep, a.steps)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


if __name__ == "__main__":
    main()

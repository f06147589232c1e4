"""The Lees-Edwards stress feedback (lubdyn.stress_feedback) and its scene keys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lubdyn import LeesEdwards
from lubdyn.errors import SceneError
from lubdyn.scene import build_simulation, load_scene
from lubdyn.stress_feedback import filter_weight, next_rate
from lubdyn.studies.stress_alternation import _record, series_row
from lubdyn.studies.stress_flow import StressCase
from test_stress_control import ETA, _le_scene

NAN = math.nan


def _plant(n, sigma, eta, alternation, average, filter_strain=0.0, gain=0.5,
           slow=None, dt=1.0):
    """Run the feedback against a model suspension whose stress is ``eta_n gdot (1 +
    alternation (-1)^n)``: viscous at fixed structure (s = 1), with a stress that
    alternates from step to step at a fixed rate, and ``eta_n = eta`` times
    ``slow[n]`` if given. Returns the rates and the measured stresses."""
    rate, state = sigma / ETA, (NAN, NAN, 0.0)
    rates, meas = np.empty(n), np.empty(n)
    for k in range(n):
        e = eta * (1.0 if slow is None else slow[k])
        m = e * rate * (1.0 + alternation * (-1) ** k)
        rates[k], meas[k] = rate, m
        w = filter_weight(rate * dt, filter_strain)
        rate, state = next_rate(rate, m, sigma, gain, state, w, sigma / ETA,
                                average == "two_steps")
    return rates, meas


def test_two_step_average_is_blind_to_an_alternating_stress():
    """A stress alternating by +-20 % at fixed rate: the last-step feedback makes the
    rate alternate (by 2 g a / (2 - g) in ln, a = 0.2) and holds the geometric mean
    of the stress; the two-step mean settles on the exact rate sigma / eta, keeps
    it constant and holds the arithmetic mean."""
    sigma, eta, a = 2.0, 80.0, 0.2
    r1, m1 = _plant(400, sigma, eta, a, "last_step")
    r2, m2 = _plant(400, sigma, eta, a, "two_steps")
    late = slice(200, None)
    step1 = np.abs(np.diff(np.log(r1[late])))
    assert np.allclose(step1, step1[0], rtol=1e-6)
    # the periodic solution of x' = (1-g) x - g ln(1 +- a): |dx| = g ln((1+a)/(1-a)) / (2-g)
    assert step1[0] == pytest.approx(0.5 * math.log(1.2 / 0.8) / 1.5, rel=1e-6)
    assert math.exp(np.mean(np.log(m1[late]))) == pytest.approx(sigma, rel=1e-6)
    assert np.mean(m1[late]) > 1.005 * sigma
    assert np.allclose(r2[late], sigma / eta, rtol=1e-9)
    assert np.mean(m2[late]) == pytest.approx(sigma, rel=1e-9)


def test_filter_integral_holds_the_work_under_a_slow_viscosity():
    """A viscosity that wanders slowly (log-normal, correlation over ~50 steps): the
    moving average lags behind it, and its integral term, which advances with the
    strain, holds the strain-weighted mean of the stress, <sigma_m gdot> / <gdot> =
    sigma (the work done is sigma times the strain), to 1e-3; the time mean is
    within 1 %. The moving average also halves the rate's step-to-step change."""
    rng = np.random.default_rng(4)
    n = 40000
    x = np.zeros(n)
    for k in range(1, n):
        x[k] = 0.98 * x[k - 1] + 0.2 * math.sqrt(1 - 0.98 ** 2) * rng.normal()
    slow = np.exp(x)
    sigma, eta = 1.0, 50.0
    # dt = 1 and gdot = sigma / eta_n ~ 0.02: a window of 0.4 strain is ~20 steps
    r, m = _plant(n, sigma, eta, 0.1, "two_steps", filter_strain=0.4, slow=slow)
    r0, _ = _plant(n, sigma, eta, 0.1, "two_steps", slow=slow)
    r, m, r0 = r[2000:], m[2000:], r0[2000:]
    assert abs(np.sum(m * r) / np.sum(r) / sigma - 1.0) < 1e-3
    assert abs(np.mean(m) / sigma - 1.0) < 1e-2
    rms = [float(np.sqrt(np.mean(np.diff(np.log(y)) ** 2))) for y in (r, r0)]
    assert rms[0] < 0.6 * rms[1]


def test_next_rate_bounds_and_bad_measurements():
    """The rate never exceeds the solvent's sigma / eta nor falls below its floor; a
    measurement that is not positive doubles the rate (up to the bound)."""
    r, st = next_rate(0.1, 1e-9, 1.0, 1.0, (NAN, NAN, 0.0), 1.0, 0.15, True)
    assert r == 0.15
    r, st2 = next_rate(0.1, NAN, 1.0, 1.0, st, 1.0, 10.0, True)
    assert r == 0.2 and st2 == st
    r = 1.0
    for _ in range(200):
        r, st = next_rate(r, 1e6, 1.0, 1.0, (NAN, NAN, 0.0), 1.0, 1.0, False)
    assert r == pytest.approx(1e-12)


def test_last_step_is_the_controller_before_the_average():
    """``average = "last_step"`` without a filter is the old update ln gdot += g
    ln(sigma / sigma_m), clipped, bit for bit."""
    rng = np.random.default_rng(1)
    rate, st = 0.3, (NAN, NAN, 0.0)
    for m in rng.uniform(0.3, 5.0, 50):
        new, st = next_rate(rate, m, 1.7, 0.5, st, 1.0, 1e3, False)
        assert new > 1e-9  # above the floor
        assert new == float(rate * min(max(1.7 / m, 0.5), 2.0) ** 0.5)
        rate = new


# ---------------------------------------------------------------------------- a frictional scene


def _frictional(average, steps=900, prep=300):
    """phi = 0.58, critical load sigma* = 10, N = 60 (the stress-flow study's scene in
    a box of 8.6 a)."""
    d = StressCase(0.58, 10.0, box=8.6).scene()
    d["flow"]["stress_average"] = average
    d["output"].update(sample_every=10 ** 9, steady_strain=0.0)
    d["run"] = {"steps": steps}
    sim = build_simulation(load_scene(d))
    sim.run(steps=prep)
    a = _record(sim, steps - prep)
    return a, series_row(a, 10.0, sim.boundary.control.shear_stress, False)


def test_frictional_scene_holds_sigma_without_alternation():
    """With frictional contacts at phi 0.58 neither feedback alternates: the stress of
    one step stays within a few per cent of sigma (no step-to-step flip), the rate
    changes by under 1 % per step, the arithmetic mean of the measured stress is
    within 1 % of sigma, and both give the same mean rate. (With the earlier
    stick-slip rule, contacts that had slid flipped their friction force every step,
    the stress alternated by +-44 % here and the last-step feedback made the rate
    alternate by 17 % per step; docs/stress-control.md.)"""
    rows = {avg: _frictional(avg) for avg in ("last_step", "two_steps")}

    def lag1(x):
        d = x - x.mean()
        return float(np.sum(d[1:] * d[:-1]) / np.sum(d * d))

    for avg, (a, r) in rows.items():
        assert r["sigma_alternation"] < 0.02, avg
        assert lag1(np.diff(np.log(a[:, 0]))) > -0.3, avg
        assert r["rate_step_rms"] < 0.01, avg
        assert abs(r["sigma_mean_rel"] - 1.0) < 0.01, avg
    # the same mean rate (the viscosity does not depend on the feedback)
    assert rows["two_steps"][1]["gdot"] == pytest.approx(rows["last_step"][1]["gdot"],
                                                         rel=0.05)


# ---------------------------------------------------------------------------- scenes


def test_frictionless_lees_edwards_holds_sigma_with_the_default():
    """The default feedback holds a frictionless scene's stress as the last-step one
    did: within 2 % of sigma at every step after the first 100 (of 300)."""
    for avg in ("two_steps", "last_step"):
        d = _le_scene({"shear_stress": 1.0, "stress_average": avg})
        d["output"]["sample_every"] = 1
        df = build_simulation(load_scene(d)).run(steps=300)
        meas = df["shear_stress_measured"].to_numpy()[100:]
        assert np.max(np.abs(meas - 1.0)) < 0.025, avg
        assert np.sum(np.abs(meas - 1.0) > 0.02) <= 2, avg
        assert abs(np.mean(meas) - 1.0) < 2e-3, avg


def test_feedback_keys_resolve_and_reach_the_boundary():
    sc = load_scene(_le_scene({"shear_stress": 1.0}))
    assert sc.resolved["flow"] == {"shear_stress": 1.0, "stress_average": "two_steps",
                                   "stress_filter_strain": 0.0}
    assert load_scene(sc.resolved).resolved == sc.resolved
    sc = load_scene(_le_scene({"shear_stress": 1.0, "stress_average": "last_step",
                               "stress_filter_strain": 0.02}))
    c = build_simulation(sc).boundary.control
    assert (c.average, c.filter_strain) == ("last_step", 0.02)
    le = LeesEdwards.stress_controlled(1.0, ETA)
    assert (le.control.average, le.control.filter_strain) == ("two_steps", 0.0)


@pytest.mark.parametrize("flow, field, text", [
    ({"shear_stress": 1.0, "stress_average": "mean"}, "flow.stress_average", "one of"),
    ({"shear_stress": 1.0, "stress_filter_strain": -0.1}, "flow.stress_filter_strain",
     ">= 0"),
    ({"shear_stress": 1.0, "stress_filter_strain": "1 s"}, "flow.stress_filter_strain",
     ""),
    ({"shear_rate": 0.1, "stress_average": "two_steps"}, "flow.stress_average",
     "no shear stress"),
])
def test_feedback_key_errors(flow, field, text):
    with pytest.raises(SceneError) as exc:
        load_scene(_le_scene(flow))
    assert exc.value.field == field and text in str(exc.value)


def test_walls_refuse_the_feedback_keys():
    from test_stress_control import _tiny_stress

    d = _tiny_stress()
    d["flow"]["stress_filter_strain"] = 0.01
    with pytest.raises(SceneError, match="walls balance") as exc:
        load_scene(d)
    assert exc.value.field == "flow.stress_filter_strain"


def test_python_arguments_validate():
    with pytest.raises(ValueError, match="average"):
        LeesEdwards.stress_controlled(1.0, ETA, average="median")
    with pytest.raises(ValueError, match="filter_strain"):
        LeesEdwards.stress_controlled(1.0, ETA, filter_strain=math.inf)

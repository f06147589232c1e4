"""Steady state decided from the data: statistical inefficiency, equilibration
detection, the common window, the verdict, the printout and the plot."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter

from lubdyn.analysis.equilibration import (
    autocorrelation,
    detect_equilibration,
    statistical_inefficiency,
)
from lubdyn.analysis.steady import KEY_COLUMNS, series_stats, steady_state
from lubdyn.analysis.viscosity import with_rate_columns
from lubdyn.cli import print_summary
from lubdyn.io.plots import observables_figure


def _ar1(rho, n, seed, sigma=1.0):
    """Stationary AR(1) with unit innovations scaled to marginal std ``sigma``."""
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(n) * sigma * np.sqrt(1 - rho**2)
    x0 = rng.standard_normal() * sigma
    return lfilter([1.0], [1.0, -rho], e, zi=[rho * x0])[0]


def _g_reference(x, mintime=3, fast=False):
    """Direct-sum statistical inefficiency (the loop of the definition)."""
    x = np.asarray(x, float)
    n = x.size
    d = x - x.mean()
    var = d @ d / n
    g, t, gap = 1.0, 1, 1
    while t < n - 1:
        c = (d[: n - t] @ d[t:]) / ((n - t) * var)
        if c <= 0.0 and t > mintime:
            break
        g += 2.0 * c * (1.0 - t / n) * gap
        t += gap
        if fast:
            gap += 1
    return max(g, 1.0)


def _table(n, ds=0.01, **series):
    df = pd.DataFrame({"strain": ds * np.arange(1, n + 1)})
    for k, v in series.items():
        df[k] = v
    return df


# ---------------------------------------------------------------------------- g


@pytest.mark.parametrize("fast", [False, True])
def test_statistical_inefficiency_matches_the_direct_sum(fast):
    for seed, rho, n in [(0, 0.0, 50), (1, 0.7, 300), (2, 0.95, 500)]:
        x = _ar1(rho, n, seed) + 3.0
        assert statistical_inefficiency(x, fast=fast) == pytest.approx(
            _g_reference(x, fast=fast), rel=1e-10)
    c = autocorrelation(_ar1(0.5, 64, 3))
    x = _ar1(0.5, 64, 3)
    d = x - x.mean()
    assert c[0] == pytest.approx(1.0)
    assert c[5] == pytest.approx((d[:-5] @ d[5:]) / (59 * (d @ d) / 64), rel=1e-10)


@pytest.mark.parametrize("rho", [0.5, 0.9])
def test_statistical_inefficiency_of_ar1(rho):
    x = _ar1(rho, 2**15, 7)
    assert statistical_inefficiency(x) == pytest.approx((1 + rho) / (1 - rho), rel=0.12)
    assert statistical_inefficiency(np.random.default_rng(0).standard_normal(4096)) < 1.15
    assert np.isnan(statistical_inefficiency(np.ones(10)))


def test_detection_finds_the_end_of_a_transient():
    n = 2000
    t = np.arange(n)
    x = _ar1(0.8, n, 11) + 20.0 * np.exp(-t / 60.0)   # decays below the noise by t ~ 300
    eq = detect_equilibration(x)
    assert 150 < eq.start < 700
    assert abs(x[eq.start:].mean()) < 4 * np.sqrt(eq.g / (n - eq.start))
    # the whole series gives a biased mean, and more inefficiency
    assert x.mean() > 0.4
    assert statistical_inefficiency(x) > 3 * eq.g
    with pytest.raises(ValueError):
        detect_equilibration([1.0, 2.0])


def test_detection_agrees_with_pymbar():
    timeseries = pytest.importorskip("pymbar.timeseries")
    rng = np.random.default_rng(5)
    for _ in range(6):
        n = int(rng.integers(80, 600))
        rho = float(rng.uniform(0.0, 0.95))
        x = _ar1(rho, n, int(rng.integers(1 << 30))) + 5 * np.exp(
            -np.arange(n) / rng.uniform(5, 60))
        for fast in (False, True):
            assert statistical_inefficiency(x, fast=fast) == pytest.approx(
                timeseries.statistical_inefficiency(x, fast=fast), rel=1e-9)
        ours = detect_equilibration(x, fast=True)
        t0, g, _ = timeseries.detect_equilibration(x, fast=True)
        assert ours.start == t0
        assert ours.g == pytest.approx(float(g), rel=1e-6)   # pymbar keeps float32


# ---------------------------------------------------------------------------- window


def test_stationary_series_is_steady_with_honest_errors():
    n, rho = 4000, 0.9
    df = _table(n, eta_r=8 + _ar1(rho, n, 1, 0.5), N1=-1 + _ar1(rho, n, 2, 0.5),
                N2=-0.5 + _ar1(rho, n, 3, 0.3), shear_rate_eff=0.05 + _ar1(rho, n, 4, 1e-3))
    st = steady_state(df)
    assert st.detected, st.reasons
    assert st.start <= n // 2 and st.n_effective > 100
    m = st.stats["eta_r"]
    # standard error of the mean of AR(1): sigma sqrt((1 + rho) / (1 - rho) / n)
    exact = 0.5 * np.sqrt((1 + rho) / (1 - rho) / st.n_samples)
    assert m.error == pytest.approx(exact, rel=0.25)
    assert m.error > 3 * df["eta_r"].iloc[st.start:].std() / np.sqrt(st.n_samples)
    assert abs(m.mean - 8) < 4 * m.error
    steady, window = st.to_summary(["eta_r", "N1"])
    assert steady["detected"] is True and steady["eta_r"] == m.mean
    assert steady["eta_r_err"] == m.error and steady["eta_r_neff"] == pytest.approx(m.n_effective)
    assert window["samples"] == n - st.start and window["start_set_by"] in KEY_COLUMNS
    assert "steady from strain" in st.message()


def _quickstart_like(n=113, ds=0.0052875, seed=0):
    """The shape of examples/quickstart.toml at strain 0.6: eta_r climbing 6.4 -> 7.5,
    N1 falling +0.8 -> -0.4 over the last half, with little noise."""
    s = ds * np.arange(1, n + 1)
    rng = np.random.default_rng(seed)
    eta = 6.4 + 1.1 * np.clip((s - 0.3) / 0.3, 0, None) ** 2 + 0.02 * rng.standard_normal(n)
    n1 = 0.8 - 1.2 * np.clip((s - 0.3) / 0.3, 0, None) ** 1.5 + 0.02 * rng.standard_normal(n)
    n2 = -1.1 + 0.05 * rng.standard_normal(n)
    rate = 0.045 - 0.003 * np.clip((s - 0.3) / 0.3, 0, None) + 2e-4 * rng.standard_normal(n)
    return pd.DataFrame({"strain": s, "eta_r": eta, "N1": n1, "N2": n2,
                         "shear_rate_eff": rate})


def test_a_transient_is_not_a_steady_state():
    """Issue 15, finding 1: the last half of the quick start was averaged as if steady."""
    df = _quickstart_like()
    st = steady_state(df, fraction=0.5)
    assert not st.detected
    assert any("drift" in r for r in st.reasons)
    assert st.more_strain is not None and st.more_strain > 0.1
    msg = st.message()
    assert msg.startswith("no steady state reached: run longer, about ")
    assert "more strain" in msg
    steady, _ = st.to_summary(["eta_r", "N1"])
    assert steady["detected"] is False
    assert steady["eta_r"] is None and steady["N1_err"] is None   # no mean of a transient


def test_one_window_from_the_latest_start():
    n = 3000
    t = np.arange(n)
    df = _table(n, eta_r=5 + _ar1(0.5, n, 1) + 30 * np.exp(-t / 40),     # short transient
                N1=_ar1(0.5, n, 2) + 30 * np.exp(-t / 200),              # long transient
                N2=_ar1(0.5, n, 3), shear_rate_eff=0.05 + 1e-3 * _ar1(0.5, n, 4))
    st = steady_state(df, ["eta_r", "N1", "N2", "shear_rate_eff"])
    assert st.detected, st.reasons
    assert st.start_set_by == "N1"
    assert st.starts["N1"] > st.starts["eta_r"]
    assert st.strain_from == st.starts["N1"]
    for c in ("eta_r", "N1"):
        assert st.stats[c].mean == pytest.approx(df[c].iloc[st.start:].mean(), rel=1e-12)
        assert st.stats[c].n == n - st.start


def test_bounds_and_short_runs():
    n = 400
    df = _table(n, eta_r=_ar1(0.3, n, 1), N1=_ar1(0.3, n, 2))
    st = steady_state(df, min_strain=2.0)
    assert st.strain_from >= 2.0
    st = steady_state(df, fraction=0.25)
    assert st.start >= n - 100
    short = steady_state(_table(8, eta_r=np.arange(8.0)))
    assert not short.detected and "only 8 samples" in short.reasons[0]
    assert short.more_strain is not None and short.more_strain > 0
    none = steady_state(_table(50, step=np.arange(50.0)))
    assert not none.detected and none.more_strain is None
    assert none.message().startswith("no steady-state analysis")
    empty = steady_state(_table(0, eta_r=[]))
    assert not empty.detected


def test_more_strain_estimate_is_enough():
    """Too short a stationary run: the extra strain it asks for makes it steady."""
    rho, ds = 0.9, 0.01
    n = 400
    x = {c: _ar1(rho, 20000, k) for k, c in enumerate(KEY_COLUMNS)}
    first = steady_state(_table(n, ds, **{c: v[:n] for c, v in x.items()}))
    assert not first.detected and first.more_strain > 0
    m = n + int(np.ceil(first.more_strain / ds))
    assert m < 20000
    second = steady_state(_table(m, ds, **{c: v[:m] for c, v in x.items()}))
    assert second.detected, second.reasons


def test_series_stats_edge_cases():
    s = series_stats([2.0, 2.0, 2.0])
    assert s.mean == 2.0 and s.error == 0.0 and s.g == 1.0
    assert np.isnan(series_stats([np.nan]).mean)
    s = series_stats(np.r_[np.random.default_rng(0).standard_normal(64), np.nan])
    assert s.n == 64 and np.isfinite(s.error)


# ---------------------------------------------------------------------------- rates


def test_wall_viscosity_over_the_bulk_rate():
    """Issue 15, finding 7: the wall value over the same rate as the bulk one."""
    df = pd.DataFrame({"eta_r_wall": [5.0, 6.0, 7.0], "shear_rate_eff": [0.04, 0.05, 0.0]})
    out = with_rate_columns(df, 0.05)
    assert list(out.columns) == ["eta_r_wall", "eta_r_wall_eff", "shear_rate_eff"]
    assert out["eta_r_wall_eff"].iloc[0] == pytest.approx(5.0 * 0.05 / 0.04)
    assert out["eta_r_wall_eff"].iloc[1] == pytest.approx(6.0)
    assert np.isnan(out["eta_r_wall_eff"].iloc[2])
    assert "eta_r_wall_eff" not in df.columns
    assert with_rate_columns(df.drop(columns="shear_rate_eff"), 0.05).shape[1] == 1


def _summary(detected: bool) -> dict:
    steady = {"detected": detected, "more_strain": None if detected else 2.5,
              "message": ("steady from strain 1 to 10 (900 samples, 40 effectively "
                          "independent; start set by N1)") if detected else
              "no steady state reached: run longer, about 2.5 more strain (drift)"}
    vals = {"eta_r": (8.5, 0.2), "eta_r_wall_eff": (8.4, 0.2), "eta_r_in": (7.2, 0.2),
            "eta_r_wall": (7.1, 0.15), "N1": (-1.0, 0.4), "N2": (-2.0, 0.3),
            "shear_rate_eff": (0.045, 0.001), "slip": (0.15, 0.01)}
    for k, (v, e) in vals.items():
        steady[k], steady[k + "_err"] = (v, e) if detected else (None, None)
    return {"scene_name": "q", "status": "completed", "steps": 10, "target_steps": 10,
            "strain": 10.0, "N": 165, "steady": steady, "steady_window": {},
            "viscosities": {"shear_rate_in": 0.052875}, "ms_per_step": 1.0,
            "wall_time_s": 1.0, "cpu_time_s": 2.0, "output_dir": "o", "outputs": []}


def test_printout_names_the_rate_of_each_viscosity():
    buf = io.StringIO()
    print_summary(_summary(True), buf)
    text = buf.getvalue()
    bulk, inp = text.index("over the bulk shear rate gdot_eff"), text.index(
        "over the input shear rate gdot_in = 0.05287")
    assert bulk < text.index("eta_r = 8.5 +- 0.2 (bulk)") < \
        text.index("eta_r_wall_eff = 8.4 +- 0.2 (wall)") < inp
    assert inp < text.index("eta_r_in = 7.2 +- 0.2 (bulk)") < \
        text.index("eta_r_wall = 7.1 +- 0.15 (wall)")
    assert "slip 0.15 +- 0.01" in text and "steady from strain 1" in text
    buf = io.StringIO()
    print_summary(_summary(False), buf)
    text = buf.getvalue()
    assert "no steady state reached: run longer, about 2.5 more strain" in text
    # strain 10 in 10 steps: 2.5 more strain is 3 more steps
    assert "continue it to strain 12.5 with\n    lubdyn run SCENE --out o --resume --steps 13" \
        in text
    assert "eta_r =" not in text and "+-" not in text
    assert "near contact" not in text  # nothing to say: no line


def test_printout_reports_the_gap_floor_and_uncertified_projections():
    """The counters of docs/stability.md's gap floor reach the printout when set."""
    s = _summary(True)
    s.update(gap_resolved_steps=62, uncertified_projections=1)
    buf = io.StringIO()
    print_summary(s, buf)
    text = buf.getvalue()
    assert "near contact: 62 steps needed plain Gauss-Seidel passes" in text
    assert "1 gap-limiter projection ran out of passes" in text
    assert text.index("near contact") < text.index("ms/step")
    s.update(gap_resolved_steps=0, uncertified_projections=None)
    buf = io.StringIO()
    print_summary(s, buf)
    assert "near contact" not in buf.getvalue()


# ---------------------------------------------------------------------------- plot


def test_plot_shows_window_and_means():
    n = 2000
    df = _table(n, eta_r=8 + _ar1(0.8, n, 1), N1=_ar1(0.8, n, 2), N2=_ar1(0.8, n, 3),
                shear_rate_eff=0.05 + 1e-3 * _ar1(0.8, n, 4))
    st = steady_state(df)
    assert st.detected
    fig = observables_figure(df, steady=st)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "steady window" in labels
    m = st.stats["eta_r"]
    assert f"mean {m.mean:.4g} +- {m.error:.2g}" in labels
    assert fig.get_supxlabel().startswith("steady from strain")
    bad = steady_state(_quickstart_like(), fraction=0.5)
    fig = observables_figure(_quickstart_like(), steady=bad)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["not steady"]
    assert fig.get_supxlabel().startswith("no steady state reached")


# ---------------------------------------------------------------------------- quick start


@pytest.mark.slow
def test_quickstart_reports_an_honest_verdict(tmp_path, capsys):
    """examples/quickstart.toml (strain 3): either a detected steady state with
    means, or the transient said so with the strain still needed; never a mean of a
    transient (its old length, strain 0.6, printed eta_r and N1 of a transient)."""
    import json
    from pathlib import Path

    from lubdyn.cli import main

    scene = Path(__file__).resolve().parents[2] / "examples" / "quickstart.toml"
    out = tmp_path / "qs"
    assert main(["run", str(scene), "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    if s["steady"]["detected"]:
        assert "over the bulk shear rate gdot_eff" in text and "eta_r = " in text
    else:
        assert "no steady state reached: run longer, about" in text
        assert "--resume --steps" in text and "eta_r = " not in text
        assert s["steady"]["eta_r"] is None and s["steady"]["more_strain"] > 0


def _late_correlated(n, seed=51, n0=600):
    """A window too short in effective samples although the run is long: the key
    series ``eta_r`` relaxes until sample 300, so the window starts there, and
    ``shear_rate_eff`` is white noise before it and strongly correlated after, so
    its correlation over the whole run is much shorter than over the window."""
    total = 4000
    t = np.arange(total)
    rate = np.r_[_ar1(0.0, n0 // 2, seed), _ar1(0.95, total - n0 // 2, seed + 100)]
    eta = 5 + _ar1(0.0, total, seed + 200) + np.clip(1 - t / (0.5 * n0), 0, None)
    return _table(n, 0.01, eta_r=eta[:n], shear_rate_eff=0.05 + 1e-3 * rate[:n])


def test_more_strain_covers_the_windows_own_shortfall():
    """A window short of effectively independent samples asks for at least the strain
    that brings its own count to the threshold (before: one sample more, from the
    run's shorter correlation)."""
    ds = 0.01
    st = steady_state(_late_correlated(600), ["eta_r", "shear_rate_eff"])
    assert not st.detected
    assert st.reasons == ("too few effectively independent samples: shear_rate_eff 14 "
                          "(20 needed)",)
    window = st.strain_to - st.strain_from + ds
    neff = st.stats["shear_rate_eff"].n_effective
    assert st.more_strain >= window * (st.min_effective / neff - 1) > 10 * ds
    # one sample more, what was asked before, is not enough
    one_more = steady_state(_late_correlated(601), ["eta_r", "shear_rate_eff"])
    assert not one_more.detected

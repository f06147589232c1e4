import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter

from lubdyn.analysis import (
    block_standard_error,
    blocking_analysis,
    linear_fit_slope,
    steady_mean,
    steady_window,
)

N = 2**14


def _ar1(rho, n, seed):
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(n)
    x0 = e[0] / np.sqrt(1 - rho**2)  # start in the stationary distribution
    return lfilter([1.0], [1.0, -rho], e[1:], zi=[rho * x0])[0]


def test_white_noise():
    sigma = 2.5
    x = np.random.default_rng(0).normal(3.0, sigma, N)
    se = block_standard_error(x)
    assert se == pytest.approx(sigma / np.sqrt(N), rel=0.15)


@pytest.mark.parametrize("rho,seed", [(0.5, 1), (0.9, 2)])
def test_ar1(rho, seed):
    x = _ar1(rho, N, seed)
    n = x.size
    sigma = 1.0 / np.sqrt(1 - rho**2)
    analytic = sigma * np.sqrt((1 + rho) / (1 - rho)) / np.sqrt(n)
    naive = x.std(ddof=1) / np.sqrt(n)
    se = block_standard_error(x)
    assert se > 1.5 * naive
    assert se == pytest.approx(analytic, rel=0.25)
    res = blocking_analysis(x)
    assert res.converged and res.block_sizes[res.level] > 1


def test_short_and_degenerate():
    assert np.isnan(block_standard_error([1.0, 2.0, 3.0]))
    assert block_standard_error(np.ones(100)) == 0.0
    assert np.isfinite(block_standard_error([1.0, 2.0, 3.0, 5.0]))
    x = np.random.default_rng(3).standard_normal(64)
    x[5] = np.nan
    assert np.isfinite(block_standard_error(x))


def test_steady_window_and_mean():
    strain = np.linspace(0, 10, 101)
    m = steady_window(strain, strain, min_strain=4.0)
    assert m.sum() == 61 and m[-1] and not m[39]
    m = steady_window(np.zeros(11), fraction=0.5)
    assert m.sum() == 6 and m[-6:].all()
    rng = np.random.default_rng(4)
    df = pd.DataFrame({"strain": strain, "eta_r": np.where(strain < 5, 100.0, 10.0)
                       + 0.1 * rng.standard_normal(101), "N1": np.nan})
    out = steady_mean(df, ["eta_r", "N1"], min_strain=5.0)
    assert set(out) == {"eta_r", "eta_r_err", "N1", "N1_err"}
    assert out["eta_r"] == pytest.approx(10.0, abs=0.1)
    assert 0 < out["eta_r_err"] < 0.1
    assert np.isnan(out["N1"]) and np.isnan(out["N1_err"])
    assert steady_mean(df, "eta_r")["eta_r"] == pytest.approx(
        df["eta_r"].iloc[50:].mean())
    with pytest.raises(KeyError):
        steady_mean(df, ["missing"])


def test_linear_fit_slope():
    z = np.linspace(0, 10, 11)
    v = 0.3 * z - 1.5
    v[3] = np.nan
    slope, intercept = linear_fit_slope(z, v)
    assert slope == pytest.approx(0.3) and intercept == pytest.approx(-1.5)
    assert np.isnan(linear_fit_slope([1.0], [2.0])[0])

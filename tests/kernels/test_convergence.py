"""The convergence norm of the iterated step: ``max |a - b|`` in one pass, the same
value on any number of threads, NaN when the iterate is not finite."""

import numpy as np
import pytest

from lubdyn.integrators.velocity_solve import PARALLEL_NORM_MIN, largest_change
from lubdyn.kernels.convergence import max_abs_change, max_abs_change_parallel


@pytest.mark.parametrize("shape", [(1, 3), (7, 3), (1000, 3), (33,)])
def test_largest_change_is_the_numpy_maximum_on_any_thread_count(shape):
    rng = np.random.default_rng(3)
    a = rng.normal(size=shape)
    b = a + rng.normal(scale=1e-3, size=shape)
    want = float(np.max(np.abs(a - b)))
    assert max_abs_change(a, b) == want
    for nt in (1, 2, 3, 8):
        assert max_abs_change_parallel(nt, a, b) == want


def test_a_nan_anywhere_is_never_converged():
    a = np.zeros((50, 3))
    b = np.zeros((50, 3))
    b[37, 1] = np.nan
    assert np.isnan(max_abs_change(a, b))
    for nt in (1, 2, 4):
        assert np.isnan(max_abs_change_parallel(nt, a, b))
    assert not largest_change(2, a, b) < 1.0


def test_empty_arrays_have_no_change():
    e = np.zeros((0, 3))
    assert largest_change(1, e, e) == 0.0 == largest_change(2, e, e)
    assert max_abs_change(e, e) == 0.0


def test_the_parallel_norm_is_used_only_for_large_arrays():
    rng = np.random.default_rng(5)
    n = PARALLEL_NORM_MIN // 3 + 1
    a = rng.normal(size=(n, 3))
    b = a.copy()
    b[n // 2, 2] += 0.5
    assert largest_change(2, a, b) == largest_change(1, a, b) == pytest.approx(0.5)

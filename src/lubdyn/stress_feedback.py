"""The Lees-Edwards stress feedback: the rate of the next step from the measured stress.

Without walls the rate gdot [1/time] of a stress-controlled run is global. Every
``every``-th step the controller measures the total shear stress of that step,
``sigma_m = sigma_xz + eta gdot`` [force/length^2], and corrects the rate
multiplicatively towards the imposed ``sigma``,

    ln gdot <- ln gdot + gain * [ln(sigma / (eta_f gdot)) + b]    (ratio clipped to [1/2, 2])
    RATE_FLOOR sigma / eta <= gdot <= sigma / eta

where ``eta_f`` [mass/(length time)] estimates the suspension's viscosity from the
step viscosities ``eta_m = sigma_m / gdot`` of the updates. At fixed microstructure
an overdamped suspension's stress is proportional to the rate (lubrication, and the
contacts in their rigid limit) plus a rate-independent part (repulsion, contacts
below the critical load), so ``s = d ln sigma_m / d ln gdot`` is about 1 (1.06
measured with frictional contacts at phi 0.58). Dividing by the rate removes the
part of the stress that follows the rate at once, and the update settles within a
few steps for ``gain * s < 2``.

``average = "last_step"``: ``eta_f = eta_m`` of the last update, so ``eta_f gdot =
sigma_m`` (the controller before the average). Frictional contacts at phi 0.58 make
the stress alternate from step to step at a fixed rate (+-9 % at sigma* 1.5, +-35 %
at sigma* 10; the contacts' own dynamics at the time step). This update passes a
period-two input of amplitude a into ln gdot with the weight g / (2 - g H(-1)) and
into the stress with 2 / (2 - g H(-1)), H(-1) ~ 1.24 the stress's response to a
rate that alternates: the rate changed by 7 % and 17 % per step and the stress
alternated by +-14 % and +-44 %. It holds the geometric mean of ``sigma_m`` at
``sigma``, so the arithmetic mean lies above it (by 1 % and 5 %).

``average = "two_steps"`` (the default): ``eta_f = (eta_m + eta_last) / 2``, the
mean over the last two updates, which is blind to a period-two alternation (the
filter ``(1 + z^-1)/2`` has its zero there). The loop's characteristic polynomial is
``z^2 - (1 - gain s / 2) z + gain s / 2``, stable for the same ``gain s < 2``. The
rate stays smooth, the stress alternates only as much as at a fixed rate, and the
arithmetic mean over two steps is what is held.

``filter_strain = w > 0`` adds an exponential moving average over a strain window
``w``, ``eta_f <- eta_f + (1 - exp(-dgamma / w)) (est - eta_f)`` with ``dgamma =
gdot dt every``, and an integral term ``b <- b + (1 - exp(-dgamma / w)) (1 -
sigma_m / sigma)`` (clipped to ``+-BIAS_MAX``, frozen while the correction is
clipped) so that the strain-weighted mean ``<sigma_m gdot> / <gdot> = sigma`` is
held despite the filter's lag (the work done is sigma times the strain). It smooths
the rate further but lags behind a changing microstructure (docs/stress-control.md
has the measured cost).

All of it is a pure function of the controller's state (rate, ``eta_last``,
``eta_f``, ``b``), which the checkpoints carry, so a resumed run is bit-identical.
"""

from __future__ import annotations

import math

__all__ = ["AVERAGES", "DEFAULT_AVERAGE", "BIAS_MAX", "RATE_FLOOR", "filter_weight", "next_rate",
           "check_average", "check_filter_strain"]

#: what the feedback measures: the mean of the last two updates, or the last one
AVERAGES = ("two_steps", "last_step")
DEFAULT_AVERAGE = "two_steps"
#: bound of the integral term |b| (a factor 2 on the rate)
BIAS_MAX = math.log(2.0)
#: the lowest rate, as a fraction of the solvent's sigma / eta
RATE_FLOOR = 1e-12


def check_average(value) -> str:
    """``value`` if it names a feedback average (``AVERAGES``), else ValueError."""
    if value not in AVERAGES:
        raise ValueError(f"average must be one of {', '.join(AVERAGES)}, got {value!r}")
    return value


def check_filter_strain(value) -> float:
    """``value`` as a strain window ``w >= 0`` [dimensionless], or ValueError.

    >>> check_filter_strain(0.02)
    0.02
    """
    try:
        w = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"filter_strain must be a strain >= 0, got {value!r}") from None
    if not (math.isfinite(w) and w >= 0.0):
        raise ValueError(f"filter_strain must be a finite strain >= 0 (0: no filter), "
                         f"got {value!r}")
    return w


def filter_weight(strain_step: float, window: float) -> float:
    """Weight ``1 - exp(-dgamma / w)`` of the newest sample in the moving average,
    for an update that covers the strain ``dgamma`` with window ``w`` (1 for
    ``w = 0``: no memory).

    >>> filter_weight(1e-4, 0.0), round(filter_weight(1e-4, 0.01), 6)
    (1.0, 0.00995)
    """
    if window == 0.0:
        return 1.0
    return -math.expm1(-abs(strain_step) / window)


def next_rate(rate: float, measured: float, sigma: float, gain: float,
              state: tuple, weight: float, rate_max: float, pair: bool = True):
    """The rate of the next step and the new filter state ``(gdot, (eta_last, eta_f,
    b))``.

    ``rate`` [1/time] is the rate the stress ``measured`` [force/length^2] was
    measured at, ``sigma`` the imposed stress, ``gain`` in (0, 1], ``state`` the
    filter state: the last update's viscosity ``eta_last`` and the filtered one
    ``eta_f`` [mass/(length time)] (NaN: none yet) and the integral term ``b``;
    ``weight`` from :func:`filter_weight` (1: no moving average, and no integral
    term), ``rate_max`` the bound ``sigma / eta`` (the floor is ``RATE_FLOOR`` times
    it), and ``pair`` whether the estimate is the mean of the last two updates'
    viscosities (else the last one's). A measurement that is not a positive number
    doubles the rate (up to the bound) and leaves the filter alone.

    >>> nan = math.nan
    >>> next_rate(0.1, 2.0, 1.0, 1.0, (nan, nan, 0.0), 1.0, 10.0)   # the first update
    (0.05, (20.0, 20.0, 0.0))
    >>> r, st = next_rate(0.1, 2.0, 1.8, 1.0, (20.0, 25.0, 0.0), 0.5, 10.0)
    >>> st[1], round(st[2], 12), round(r, 12) == round(0.08 * math.exp(st[2]), 12)
    (22.5, -0.055555555556, True)
    """
    def bound(x):
        return min(max(float(x), RATE_FLOOR * rate_max), rate_max)

    eta_last, eta_f, bias = state
    if not (math.isfinite(measured) and measured > 0.0):
        return bound(rate * 2.0 ** gain), state
    eta_m = measured / rate
    if weight == 1.0 and not pair:  # the last step alone: sigma / sigma_m as it is
        ratio = min(max(sigma / measured, 0.5), 2.0)
        return bound(rate * ratio ** gain), (eta_m, eta_m, bias)
    est = 0.5 * (eta_m + eta_last) if (pair and math.isfinite(eta_last)) else eta_m
    if weight == 1.0 or not math.isfinite(eta_f):
        eta_f = est
    else:
        eta_f = eta_f + weight * (est - eta_f)
    target = sigma / (eta_f * rate)
    if weight < 1.0 and 0.5 <= target <= 2.0:  # no wind-up while the step is clipped
        bias = min(max(bias + weight * min(max(1.0 - measured / sigma, -1.0), 0.5),
                       -BIAS_MAX), BIAS_MAX)
    ratio = min(max(target, 0.5), 2.0) * math.exp(bias)
    return bound(rate * ratio ** gain), (eta_m, eta_f, bias)

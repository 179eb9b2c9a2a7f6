"""The thruster's first-order lag sampled at T: its decay factor and its mean over a sample.

A thruster whose thrust F follows its static thrust F_s through
``tau dF/dt = F_s - F`` (the plant's ``thrust_time_constant``), with F_s held
over a sample interval of length T, ends the interval at

.. math::

    F(N+1) = F_s + \\alpha \\, (F(N) - F_s), \\qquad \\alpha = e^{-T/\\tau}

and delivers, on average over the interval,

.. math::

    \\bar F = F_s + \\beta(\\alpha) \\, (F(N) - F_s), \\qquad
    \\beta(\\alpha) = \\frac{1}{T}\\int_0^T e^{-t/\\tau} dt
                   = \\frac{1 - \\alpha}{-\\ln \\alpha}

Both are exact for the zero-order hold; eq. 2.2.2 moves the vehicle by the
mean. The plant integrates the lag with :func:`lag_factor`; the estimator's
lag model (Section 7.2: "including the dynamics of the thrusters in the plant
model") and the pole-placement law's design use :func:`mean_fraction`, so the
three agree on what a lag of alpha does in one sample.
"""

import math

__all__ = ["lag_factor", "mean_fraction", "time_constant", "LAG_TIME_CONSTANT_RANGE"]

# [s] the time constants the estimator's lag model spans: below 0.05 s (a
# quarter of T) a lag is invisible at 5 Hz; above 5 s the thruster is broken
LAG_TIME_CONSTANT_RANGE = (0.05, 5.0)


def lag_factor(time_constant: float, step: float) -> float:
    """Exact zero-order-hold decay factor alpha = exp(-step / tau) of the lag (0 when tau = 0)."""
    if time_constant <= 0.0:
        return 0.0
    return math.exp(-step / time_constant)


def mean_fraction(alpha: float) -> float:
    """beta(alpha) = (1 - alpha) / (-ln alpha): the share of F(N) - F_s left in the interval's mean.

    0 at alpha = 0 (no lag), 1 in the limit alpha -> 1.

    Examples
    --------
    A lag of one sample interval (tau = T, alpha = 1/e):

    >>> round(mean_fraction(math.exp(-1.0)), 6)
    0.632121
    """
    if alpha <= 0.0:
        return 0.0
    if alpha >= 1.0:
        return 1.0
    return (1.0 - alpha) / -math.log(alpha)


def time_constant(alpha: float, step: float) -> float:
    """tau = -step / ln(alpha) [s] of a decay factor alpha in [0, 1) (0 when alpha = 0)."""
    if alpha <= 0.0:
        return 0.0
    return -step / math.log(alpha)

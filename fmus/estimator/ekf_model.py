"""What the estimator's EKF and its numpy test oracle share: the constants and the model's setup.

The augmented state z = [b1 a1 a2 b2 c d w] of eq. 4.1.3 (plus e_f when the
thrust map's forward error is identified, plus the lagged thrust when the
thruster lag is modelled); the thesis's weights and start; the argument
checks both filters apply with the same messages. The estimator's EKF is
:mod:`.ekf`; tests/oracles/ekf_numpy.py writes the same equations with numpy.

Thruster lag (``thrust_lag`` > 0; Section 7.2: "including the dynamics of
the thrusters in the plant model"): the thrust follows the map's F_s =
F(u) through tau dF/dt = F_s - F, so the interval moves the vehicle by
the mean thrust of :mod:`..common.thrust_lag` and F is a state::

    m = F_s + beta(alpha) (F - F_s),   d- = d + T w + b1 (m + c),
    w- = a1 w + a2 w |w| + b2 (m + c),  F- = F_s + alpha (F - F_s)

G gains the row of F, [0 ... -(1 - alpha) s (e_f), alpha (F)], and the d
and w rows the column b1 beta, b2 beta of F; e_f's entries in them are
scaled by 1 - beta. M = G P is then 3 x n over the rows d, w, F. F is a
state: its Q is :data:`THRUST_STATE_NOISE` and its gain stays on while
the parameters are frozen. tau itself is given (or fitted outside the
filter, :mod:`.lag_identification`, which says why).

Why e_f and not e_r too: under a controller that inverts the map, the
commands are either past the forward edge (forcing u - e_f + c) or
reverse (u + e_r + c); the dead band itself is almost never commanded.
Two regimes identify two combinations, so with c, e_f and e_r one is
always lost. The reverse set point is taken as known (default 0; the
thesis found only the forward error, Section 6.1.1), which leaves c the
buoyancy and e_f the deficit.

Frozen parameters (``adapt=False``, Table 5.1 "do not adapt"): the parameter
gain rows are zeroed (K[theta] = 0) and no process noise is added to them
(Q_theta skipped), so
theta and its covariance block P_theta,theta are held exactly while the
states still filter. This is the Schmidt "consider" filter: with the Joseph
form the cross-covariance P_theta,x stays consistent, so the state gain
keeps accounting for the parameters' uncertainty.
"""

import math

from ..common.thrust_lag import LAG_TIME_CONSTANT_RANGE, lag_factor, time_constant

__all__ = ["THESIS_Q_DEPTH", "THESIS_R_DEPTH", "POOR_START", "FORWARD_ERROR_BOUNDS",
           "THRUST_STATE_NOISE", "POSITION", "RATE", "FORWARD_ERROR", "PARAMETER_COUNT",
           "STATE_NAMES", "ThrustLagModel", "filter_diagonals", "check_lag",
           "append_lag_entry", "covariance_ceiling"]

# Eq. 4.1.3 order. Section 4.1: "the diagonal elements of Q were chosen to be
# .01, 1, 0.5, 0.1, 1, 1, 1 corresponding to b1, a1, a2, b2, c, d and w";
# "a value of R around 10 giving the best results".
THESIS_Q_DEPTH = (0.01, 1.0, 0.5, 0.1, 1.0, 1.0, 1.0)
THESIS_R_DEPTH = 10.0  # [ft^2] design weight, not the sensor variance
# Section 4.2.3 / 6.1.2: "all parameter estimates were set to zero except for
# a1 which was initialized to 0.5".
POOR_START = (0.0, 0.5, 0.0, 0.0, 0.0)

POSITION = 5  # index of the position d in z
RATE = 6  # index of the rate w in z
FORWARD_ERROR = 7  # index of the forward set-point error e_f in z, when identified
PARAMETER_COUNT = 5  # b1 a1 a2 b2 c
STATE_NAMES = {0: "b1", 1: "a1", 2: "a2", 3: "b2", 4: "c", FORWARD_ERROR: "e_f"}
# Physical range of e_f [lbf]: a driver set point off by more than 5 lbf would
# leave the 5 lbf thrust limit nothing; -2 allows a driver that overshoots.
FORWARD_ERROR_BOUNDS = (-2.0, 5.0)
# [lbf^2] process noise of the lagged-thrust state per sample: the thruster's
# own scatter about its first-order lag, small against the forcing's
THRUST_STATE_NOISE = 1e-4


class ThrustLagModel:
    """The lag model's accessors for both filters (``_lag_index``, ``_alpha``, ``x``, ``T``)."""

    @property
    def thrust_time_constant(self) -> float:
        """tau [s] of the lag model (0 without the lag)."""
        return time_constant(self._alpha, self.T)

    def set_thrust_lag(self, tau: float) -> None:
        """Give the lag model a new tau [s] (within LAG_TIME_CONSTANT_RANGE); F and P kept."""
        if self._lag_index is None:
            raise ValueError("set_thrust_lag: this filter has no lag model (thrust_lag = 0)")
        check_lag(tau)
        self._alpha = lag_factor(tau, self.T)

    @property
    def thrust_state(self) -> float:
        """The lagged thrust F [lbf] at the last sample (nan without the lag)."""
        return float(self.x[self._lag_index]) if self._lag_index is not None else math.nan


def filter_diagonals(q_diagonal, r, sample_time, p0_diagonal, thrust_map, q_forward_error,
                     p0_forward_error):
    """Validate a filter's arguments; return (Q diagonal, P0 diagonal, e_f, e_r) as floats.

    The diagonals get e_f's entries appended when ``q_forward_error`` > 0.
    Shared by the EKF and its numpy oracle, so both refuse the same arguments
    with the same messages.
    """
    q_list = [float(v) for v in q_diagonal]
    if len(q_list) != 7 or any(v < 0 for v in q_list) or \
            not all(math.isfinite(v) for v in q_list):
        raise ValueError(f"Q diagonal = {q_list} must be 7 finite values >= 0")
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"R = {r!r} must be finite and > 0")
    if not (math.isfinite(sample_time) and sample_time > 0):
        raise ValueError(f"sample_time = {sample_time!r} must be > 0")
    forward_error, reverse_error = (float(v) for v in thrust_map)
    if not (math.isfinite(forward_error) and math.isfinite(reverse_error)):
        raise ValueError(f"thrust map (e_f, e_r) = {thrust_map!r} must be finite")
    if not (math.isfinite(q_forward_error) and q_forward_error >= 0):
        raise ValueError(f"Q of e_f = {q_forward_error!r} must be finite and >= 0")
    p0_list = list(q_list) if p0_diagonal is None else [float(v) for v in p0_diagonal]
    if len(p0_list) != 7 or any(not v > 0 for v in p0_list) or \
            not all(math.isfinite(v) for v in p0_list):
        raise ValueError(f"P0 diagonal = {p0_list} must be 7 finite values > 0")
    if q_forward_error > 0.0:
        p0_e = q_forward_error if p0_forward_error is None else float(p0_forward_error)
        if not (math.isfinite(p0_e) and p0_e > 0):
            raise ValueError(f"P0 of e_f = {p0_forward_error!r} must be finite and > 0")
        q_list.append(float(q_forward_error))
        p0_list.append(p0_e)
    return q_list, p0_list, forward_error, reverse_error


def check_lag(tau: float) -> None:
    """ValueError unless ``tau`` [s] is within the lag model's LAG_TIME_CONSTANT_RANGE."""
    low, high = LAG_TIME_CONSTANT_RANGE
    if not (math.isfinite(tau) and low <= tau <= high):
        raise ValueError(f"thrust_lag = {tau!r} s is outside the lag model's {low:g}-{high:g} s")


def append_lag_entry(q_list, p0_list, thrust_lag):
    """Validate ``thrust_lag``; > 0: append F's Q and P0 entries in place, return F's index."""
    if thrust_lag == 0.0:
        return None
    check_lag(thrust_lag)
    q_list.append(THRUST_STATE_NOISE)
    p0_list.append(THRUST_STATE_NOISE)
    return len(q_list) - 1


def covariance_ceiling(p0_diagonal, q_diagonal) -> float:
    """The covariance entry above which P is reset to P0: 1e6 times its scale.

    The scale is the larger of P0's and Q's largest entry: P grows by Q every
    sample, so with a P0 far below Q (adaptation off: P0 ~ 1e-12) a ceiling
    tied to P0 alone reset P at every update and left the states' gains at
    their first-sample values (K_w = 0).
    """
    return 1e6 * float(max(max(p0_diagonal), max(q_diagonal)))

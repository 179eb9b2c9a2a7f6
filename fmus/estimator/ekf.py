"""The estimator's extended Kalman filter (eqs. 4.1.3-4.1.14), in plain Python floats.

:class:`ExtendedKalmanFilter` keeps the state ``x`` as a list of floats and the
symmetric covariance as its packed upper triangle (28 floats for 7 states, 36
for 8), so one sample costs no numpy call: at n = 7 or 8 the per-call overhead
of numpy would be most of the cost. The covariance's per-sample arithmetic
(the prediction's d and w rows, the update) runs as straight-line functions
generated for the filter's size (:mod:`.ekf_unrolled`). Its test oracle, the same
equations as numpy matrix products, is tests/oracles/ekf_numpy.py; the constants
and the argument checks both use are in :mod:`.ekf_model`.
"""

import math

from ..common.angles import wrap_period
from ..common.reduced_model import reduced_model_step
from ..common.thrust_map import delivered_thrust, forward_active
from ..common.thrust_lag import lag_factor
from .ekf_model import (FORWARD_ERROR, PARAMETER_COUNT, POSITION, RATE, THESIS_Q_DEPTH,
                        THESIS_R_DEPTH, ThrustLagModel, append_lag_entry, covariance_ceiling,
                        filter_diagonals)
from .ekf_guards import FilterGuards
from .ekf_lagged import LaggedPrediction
from .ekf_packed import PackedCovarianceViews, packed_index
from .ekf_unrolled import CovariancePrediction, CovarianceTests, MeasurementUpdate
from .guards import EventLog, RingMean

__all__ = ["ExtendedKalmanFilter", "InnovationMonitor"]

_D, _W, _E = POSITION, RATE, FORWARD_ERROR
_N_THETA = PARAMETER_COUNT


class InnovationMonitor(RingMean):
    """The windowed mean of the normalised innovation squared (NIS), on a :class:`.guards.RingMean`.

    For a consistent filter NIS = y^2 / S is chi-square with one degree of
    freedom, so the mean of ``window`` of them is chi2(window) / window. The
    default threshold 3.0 for a 20-sample window is above the 99.99 %
    quantile of chi2(20) / 20 (2.6), so a consistent filter raises a false
    alarm less than once in 10^4 windows; with the thesis's design weight
    R = 10 ft^2 (far above the real sensor variance) the NIS of a healthy
    filter is far smaller still. The once-per-window re-summation uses
    Python's ``sum`` where the numpy oracle uses ``ndarray.sum``, so the mean
    may differ from the oracle's in its last bits.
    """

    def __init__(self, window: int = 20, threshold: float = 3.0):
        super().__init__(window, resum=sum, what="divergence window")
        self.threshold = float(threshold)

    def push(self, nis: float) -> bool:
        """Add one NIS value; return True when the full window's mean exceeds the threshold."""
        mean = RingMean.push(self, nis)
        return self.filled == self.window and mean > self.threshold


class ExtendedKalmanFilter(PackedCovarianceViews, LaggedPrediction, FilterGuards,
                           ThrustLagModel):
    """EKF of eqs. 4.1.3-4.1.14 for the reduced model 2.2.2 (or 6.2.1), in plain floats.

    Parameters
    ----------
    theta0 : sequence of 5 float
        Initial (b1, a1, a2, b2, c), projected onto ``bounds``.
    q_diagonal : sequence of 7 float
        Diagonal of Q for (b1, a1, a2, b2, c, d, w).
    r : float
        Measurement weight R [unit of d squared].
    sample_time : float
        T [s].
    p0_diagonal : sequence of 7 float, optional
        Initial covariance diagonal; default ``q_diagonal`` (the thesis gives
        none: one step's worth of process noise is the natural unit).
    bounds : ParameterBounds, optional
        Box the parameters are projected onto after each update.
    wrap_period : float, optional
        360 for heading: the innovation is wrapped to (-180, 180] so the
        estimate ``d`` stays continuous (unwrapped) across +-180 deg.
    divergence_window, divergence_threshold
        Window and threshold of the :class:`InnovationMonitor`.
    psd_check_interval : int
        Every this many updates a Cholesky factorisation proves P positive
        definite (cheap diagonal checks run every update).
    thrust_map : pair of float, optional
        (e_f, e_r) [lbf] of :mod:`..common.thrust_map`: the initial forward
        set-point error and the (known) reverse one. The model is driven by the
        delivered thrust F(u) instead of the command u. Default (0, 0): F(u) = u.
    q_forward_error : float, optional
        Q entry of e_f. > 0 appends e_f to the state (z has 8 entries) and
        identifies it with the other parameters; 0 (default) keeps it fixed.
    p0_forward_error : float, optional
        Initial variance of e_f [lbf^2]; default ``q_forward_error``.
    bias_when_frozen : bool, optional
        While the parameters are frozen, keep filtering c (its Q and gain row
        stay on): c acts as the disturbance state of an integral action.
    thrust_lag : float, optional
        Thruster time constant tau [s]; > 0 appends the lagged thrust F [lbf]
        to the state (:mod:`.ekf_model`, "Thruster lag"), and
        :meth:`set_thrust_lag` changes tau. 0 (default): no lag, z as above.

    Attributes
    ----------
    x : list of float
        z = [b1 a1 a2 b2 c d w] (+ e_f), written in place.
    P : numpy.ndarray
        The covariance as a new full symmetric n x n array (read: a copy; assign
        a matrix to set it). The filter works on ``P_packed``, the row-major
        upper triangle (entry (i, j), i <= j, at ``packed_index[i][j]``);
        ``P0``, ``P_prior`` and ``P_post`` are views of the same kind.
    K : list of float
        The last gain; ``y``, ``S``, ``nis``, ``predicted_measurement`` floats.
    theta : list of float
        A new list (b1, a1, a2, b2, c).

    Notes
    -----
    Prediction (4.1.6, 4.1.9), F(u) the thrust map, control held over the
    interval::

        d- = d + T w + b1 (F(u) + c)
        w- = a1 w + a2 w |w| + b2 (F(u) + c)

    The Jacobian (4.1.12-4.1.14) is the identity except its rows g_d and g_w
    G), which have 5 and 6 nonzero entries::

        g_d = [F+c, 0, 0, 0, b1, 1, T, -s b1],  g_w = [0, w, w|w|, F+c, b2, 0, a1 + 2 a2 |w|, -s b2]

    (the last entry only when e_f is identified; s = 1 past the forward dead
    band). With m_d = P g_d and m_w = P g_w (sums over the nonzero entries
    only) the new covariance differs from P only in the d and w rows and
    columns::

        P-[i, d] = m_d[i], P-[i, w] = m_w[i]   (i not d, w)
        P-[d, d] = g_d . m_d + Q_d,  P-[d, w] = g_d . m_w,  P-[w, w] = g_w . m_w + Q_w

    Update (4.1.7, 4.1.8, 4.1.10, 4.1.11), H = e_d, p = P-[:, d]::

        S = p_d + R,  K = p / S  (K_theta = 0 while frozen, K_c kept with bias_when_frozen)
        P+_ij = P-_ij + ((S K_i K_j - K_i p_j) - K_j p_i),   i <= j

    the Joseph form (I - K H) P- (I - K H)^T + K R K^T written as a
    symmetric rank-1 correction, evaluated on the n (n + 1) / 2 upper-triangle
    entries only: P stays symmetric by construction (the numpy oracle
    symmetrises a full matrix), and with K_i = K_j = 0 the entry is unchanged
    exactly, so the frozen parameter block is held bit for bit.

    Guards (each recorded in ``events`` for the slave to log): non-finite x or P
    (a sum that is not finite) restores the last finite x and P0; projection
    onto ``bounds`` and the e_f range; the rate limit; an entry above the
    covariance ceiling resets P to P0; a diagonal entry <= 0, or every
    ``psd_check_interval`` updates a failed pure-Python Cholesky, floors the
    eigenvalues (this rare repair uses ``numpy.linalg.eigh``, as the numpy
    oracle does); the windowed NIS mean (:class:`InnovationMonitor`).

    Agreement with the numpy oracle (tests/oracles/ekf_numpy.py) is to round-off,
    not bit for bit: the
    sums of m_d, m_w and the Joseph update run in a different order than
    numpy's matrix products (tests/unit/test_estimator_ekf_float.py replays
    recorded missions through both).

    References
    ----------
    Clauberg (1991), eqs. 4.1.6 (prediction), 4.1.7-4.1.8 (gain, innovation
    covariance), 4.1.9 (covariance prediction), 4.1.10-4.1.11 (update),
    4.1.12-4.1.14 (the Jacobian F).
    """

    def __init__(self, theta0, q_diagonal=THESIS_Q_DEPTH, r=THESIS_R_DEPTH,
                 sample_time=0.2, p0_diagonal=None, bounds=None, wrap_period=0.0,
                 divergence_window=20, divergence_threshold=3.0,
                 psd_check_interval=25, eigenvalue_floor=1e-12, rate_limit=math.inf,
                 thrust_map=(0.0, 0.0), q_forward_error=0.0, p0_forward_error=None,
                 bias_when_frozen=False, thrust_lag=0.0):
        q_diagonal, p0, forward_error, reverse_error = filter_diagonals(
            q_diagonal, r, sample_time, p0_diagonal, thrust_map, q_forward_error,
            p0_forward_error)
        self._lag_index = append_lag_entry(q_diagonal, p0, thrust_lag)
        self._alpha = lag_factor(thrust_lag, sample_time)
        self._states = (_D, _W) + ((self._lag_index,) if self._lag_index is not None else ())
        self.T = float(sample_time)
        self.bias_when_frozen = bool(bias_when_frozen)
        self.reverse_error = reverse_error
        self.identifies_map = q_forward_error > 0.0
        n = len(q_diagonal)
        self.n = n
        self.packed_index = index = packed_index(n)
        self._parameter_index = [i for i in range(n) if i not in self._states]
        # the parameters' noise, and the gains a frozen update sets to zero (c's noise
        # and gain kept with bias_when_frozen)
        bias = {4} if self.bias_when_frozen else set()
        self._update = MeasurementUpdate(n, self._parameter_index, bias,
                                         set(self._parameter_index) - bias)
        self._tests = CovarianceTests(n)  # the guards' (ekf_guards.py)
        # the prediction's d and w rows and columns of P (the lag model's are its own)
        self._prediction = CovariancePrediction(n) if self._lag_index is None else None
        self._others = [i for i in range(n) if i not in self._states]
        self.Q = q_diagonal
        self.R = float(r)
        self._P0 = [0.0] * (n * (n + 1) // 2)
        for i, v in enumerate(p0):
            self._P0[index[i][i]] = v
        self.rate_limit = float(rate_limit)
        self.covariance_ceiling = covariance_ceiling(p0, q_diagonal)
        self.bounds = bounds
        if bounds is not None:
            self._low = tuple(float(v) for v in bounds.low)
            self._high = tuple(float(v) for v in bounds.high)
        self.wrap_period = float(wrap_period)
        self.psd_check_interval = int(psd_check_interval)
        self.eigenvalue_floor = float(eigenvalue_floor)
        self.events = EventLog()
        self.monitor = InnovationMonitor(divergence_window, divergence_threshold)

        self.x = [0.0] * n
        self.x[:_N_THETA] = [float(v) for v in theta0]
        self._fixed_forward_error = forward_error
        if self.identifies_map:
            self.x[_E] = forward_error
        self._clipped = set()
        self._project(sample=0, record=False)
        self.P_packed = self._P0[:]
        self.x_prior = self.x[:]
        self._P_prior = self.P_packed[:]
        self.x_post = self.x[:]
        self._P_post = self.P_packed[:]
        self._last_good_x = self.x[:]
        self._jacobian = (0.0,) * 9
        self._lag_rows = None  # the lag model's sparse Jacobian rows of d, w, F
        self.y = 0.0
        self.S = self.P_packed[index[_D][_D]] + self.R
        self.K = [0.0] * n
        self.nis = 0.0
        self.predicted_measurement = float(self.x[_D])
        self.updates = 0

    @property
    def G(self):
        """Rows d and w of the last prediction's Jacobian, as a 2 x n (3 x n with the lag) ``G``."""
        import numpy as np
        if self._lag_index is not None:
            G = np.zeros((3, self.n))
            for row, entries in enumerate(self._lag_rows or ()):
                for k, value in entries:
                    G[row, k] = value
            return G
        f, b1, T, e_d, w, ww, f66, b2, e_w = self._jacobian
        G = np.zeros((2, self.n))
        G[0, [0, 4, 5, 6]] = f, b1, 1.0, T
        G[1, [1, 2, 3, 4, 6]] = w, ww, f, b2, f66
        if self.identifies_map:
            G[:, _E] = e_d, e_w
        return G

    # -- convenience views -------------------------------------------------------
    @property
    def theta(self):
        """(b1, a1, a2, b2, c) as a new list."""
        return self.x[:_N_THETA]

    @property
    def forward_error(self) -> float:
        """e_f [lbf]: identified (z[7]) or the fixed value of ``thrust_map``."""
        return self.x[_E] if self.identifies_map else self._fixed_forward_error

    def delivered_thrust(self, command: float) -> float:
        """The thrust [lbf] the identified map says ``command`` delivers."""
        return delivered_thrust(command, self.forward_error, self.reverse_error)

    @property
    def position(self) -> float:
        return self.x[_D]

    @property
    def rate(self) -> float:
        return self.x[_W]

    def initialize_state(self, position: float, rate: float = 0.0) -> None:
        """Start the states at the first measurement (rate 0), keep theta and P."""
        self.x[_D] = float(position)
        self.x[_W] = float(rate)
        self.x_post[:] = self.x
        self._last_good_x[:] = self.x

    def set_parameters(self, theta, sample: int = 0) -> None:
        """Overwrite (b1, a1, a2, b2, c), projected onto the bounds; P unchanged."""
        self.x[:_N_THETA] = [float(v) for v in theta]
        self._project(sample)
        self._last_good_x[:] = self.x

    def set_buoyancy(self, c: float, sample: int = 0, forward: bool = False) -> None:
        """Fast buoyancy identification: make the forcing offset say c; P unchanged.

        Once set, c is optimised by the filter again (Section 4.1). A window
        of reverse commands (``forward`` False) measures c itself: c is
        overwritten. A window of commands past the forward dead band measures
        only c - e_f (its thrust is u - e_f): when e_f is identified, the
        correction of that combination, Delta = c - c_hat, is shared between
        c and e_f as their covariance says (the conditional mean of a
        noiseless measurement of c - e_f), so FBI fixes what it measured
        and leaves the split to the filter's evidence::

            s = P_cc - 2 P_ce + P_ee
            c += (P_cc - P_ce) / s * Delta,   e_f += (P_ce - P_ee) / s * Delta
        """
        x = self.x
        c = float(c)
        if forward and self.identifies_map:
            delta = c - x[4]
            P, index = self.P_packed, self.packed_index
            p_cc, p_ce, p_ee = P[index[4][4]], P[index[4][_E]], P[index[_E][_E]]
            spread = p_cc - 2.0 * p_ce + p_ee
            if spread > 0.0:
                x[4] += (p_cc - p_ce) / spread * delta
                x[_E] += (p_ce - p_ee) / spread * delta
            else:
                x[4] = c
        else:
            x[4] = c
        self._project(sample)
        self._last_good_x[:] = x

    def reset_covariance(self, sample: int = 0, reason: str = "requested") -> None:
        """Covariance-only reset: P = P0, estimates kept."""
        self.P_packed = self._P0[:]
        self.monitor.reset()
        self.events.record("covariance_reset", sample, f"EKF covariance reset to P0 ({reason})")

    # -- the filter ----------------------------------------------------------------
    def predict(self, control: float, position_input: float = 0.0) -> None:
        """Eq. 4.1.6 and 4.1.9 (state part and the d, w rows of P) with u held over the interval.

        ``position_input`` [unit of d] is a known move of d over the interval
        from outside eq. 2.2.2 (the pitch term), added to d-; it carries no
        parameter, so F (4.1.12) is unchanged.
        """
        if self._lag_index is not None:
            self._predict_lagged(float(control), position_input)
            return
        x = self.x
        b1, a1, a2, b2, c, d, w = x[:7]
        T = self.T
        # forward_error's own expression (a property read costs a call): every sample
        forward_error = x[_E] if self.identifies_map else self._fixed_forward_error
        control = float(control)  # a numpy scalar would spread through x and P
        forcing = delivered_thrust(control, forward_error, self.reverse_error) + c
        abs_w = abs(w)
        x[_D], x[_W], drag_valid = reduced_model_step(d, w, forcing, b1=b1, a1=a1, a2=a2, b2=b2,
                                                      sample_time=T)
        if drag_valid:
            g_w, g_ww, g_66 = w, w * abs_w, a1 + 2.0 * a2 * abs_w
        else:  # beyond eq. 2.2.2's validity (reduced_model_step): no w terms
            g_w = g_ww = g_66 = 0.0
        # P's d and w rows and columns in place (ekf_unrolled.py: m_d, m_w and g . m)
        if self.identifies_map and forward_active(control, forward_error):
            e_d, e_w = -b1, -b2  # the e_f column of g_d, g_w past the forward dead band
            self._prediction.active(self.P_packed, self.Q, forcing, b1, T, g_w, g_ww, b2, g_66,
                                    e_d, e_w)
        else:
            e_d = e_w = 0.0
            self._prediction.inactive(self.P_packed, self.Q, forcing, b1, T, g_w, g_ww, b2,
                                      g_66)
        self._jacobian = (forcing, b1, T, e_d, g_w, g_ww, g_66, b2, e_w)
        x[_D] += position_input
        self.predicted_measurement = x[_D]

    def update(self, measurement: float, adapt: bool = True, sample: int = 0) -> float:
        """Eqs. 4.1.7, 4.1.8, 4.1.10 (Joseph form, rank-1 on the upper triangle); the innovation."""
        x = self.x
        self.x_prior[:] = x
        # P gains the parameters' noise in place (the prior), then is replaced by the
        # update's new list and never written again: no copy needed
        self._P_prior = P = self.P_packed
        innovation = float(measurement) - x[_D]
        if self.wrap_period:
            innovation = wrap_period(innovation, self.wrap_period)
        # Q on the diagonal, the gain (held at 0 while frozen), x and the Joseph form
        # (ekf_unrolled.py)
        update = self._update.adapting if adapt else self._update.frozen
        self.P_packed, self.K, S = update(P, self.Q, x, innovation, self.R)
        self.y = innovation
        self.S = S
        self.nis = innovation * innovation / S
        self.updates += 1
        self._guard(sample)
        self.x_post[:] = x
        self._P_post = self.P_packed[:]
        return innovation

    def step(self, measurement: float, control: float, adapt: bool = True,
             sample: int = 0) -> float:
        """Predict with u(N-1), update with y(N); returns the innovation."""
        self.predict(control)
        return self.update(measurement, adapt, sample)

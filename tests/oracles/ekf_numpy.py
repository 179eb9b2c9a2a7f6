"""The numpy EKF: the test oracle of the estimator's EKF (seasquirt_fmus.estimator.ekf).

The same equations as the product filter (eqs. 4.1.3-4.1.14 on the augmented
state z = [b1 a1 a2 b2 c d w], the thrust map's e_f, the thruster lag), written
with numpy matrix products where the product writes unrolled sums on plain
floats. The two agree to round-off, not bit for bit:
tests/unit/test_estimator_ekf_float.py replays recorded missions through both,
and benchmarks/bench_estimator.py times them. A filterpy-style class with plain
attributes: ``x`` and ``P`` (current estimate), ``x_prior``/``P_prior`` and
``x_post``/``P_post``, the innovation ``y``, its covariance ``S``, the gain
``K`` and ``nis``.
"""

import math

import numpy as np

from seasquirt_fmus.common.angles import wrap_period
from seasquirt_fmus.common.reduced_model import reduced_model_step
from seasquirt_fmus.common.thrust_lag import lag_factor, mean_fraction
from seasquirt_fmus.common.thrust_map import delivered_thrust, forward_active
from seasquirt_fmus.estimator.ekf_model import (
    FORWARD_ERROR, FORWARD_ERROR_BOUNDS, PARAMETER_COUNT, POSITION, RATE, STATE_NAMES,
    THESIS_Q_DEPTH, THESIS_R_DEPTH, ThrustLagModel, append_lag_entry, covariance_ceiling,
    filter_diagonals)
from seasquirt_fmus.estimator.guards import EventLog, all_finite

__all__ = ["NumpyExtendedKalmanFilter", "NumpyInnovationMonitor"]

_D, _W, _E = POSITION, RATE, FORWARD_ERROR
_N_THETA = PARAMETER_COUNT
_NAMES = STATE_NAMES


class NumpyInnovationMonitor:
    """Mean of the normalised innovation squared over a sliding window, on a numpy buffer.

    For a consistent filter NIS = y^2 / S is chi-square with one degree of
    freedom, so the mean of ``window`` of them is chi2(window) / window. The
    default threshold 3.0 for a 20-sample window is above the 99.99 %
    quantile of chi2(20) / 20 (2.6), so a consistent filter raises a false
    alarm less than once in 10^4 windows; with the thesis's design weight
    R = 10 ft^2 (far above the real sensor variance) the NIS of a healthy
    filter is far smaller still.
    """

    def __init__(self, window: int = 20, threshold: float = 3.0):
        if window < 1:
            raise ValueError(f"divergence window = {window} must be >= 1")
        self.window = int(window)
        self.threshold = float(threshold)
        self.buffer = np.zeros(self.window)
        self.index = 0
        self.filled = 0
        self.total = 0.0

    def reset(self) -> None:
        self.buffer[:] = 0.0
        self.index = 0
        self.filled = 0
        self.total = 0.0

    def push(self, nis: float) -> bool:
        """Add one NIS value; return True when the full window's mean exceeds the threshold."""
        old = self.buffer[self.index]
        self.buffer[self.index] = nis
        self.index = (self.index + 1) % self.window
        if self.index == 0:
            # Recompute the sum once per window so round-off cannot accumulate.
            self.total = float(self.buffer.sum())
        else:
            self.total += nis - old
        self.filled = min(self.filled + 1, self.window)
        return self.filled == self.window and self.mean > self.threshold

    @property
    def mean(self) -> float:
        return self.total / self.filled if self.filled else 0.0


class NumpyExtendedKalmanFilter(ThrustLagModel):
    """EKF of eqs. 4.1.3-4.1.14 for the reduced model 2.2.2 (or 6.2.1).

    Parameters
    ----------
    theta0, q_diagonal, r, sample_time, p0_diagonal, bounds, wrap_period,
    divergence_window, divergence_threshold, psd_check_interval,
    eigenvalue_floor, rate_limit, thrust_map, q_forward_error,
    p0_forward_error, bias_when_frozen, thrust_lag
        As :class:`seasquirt_fmus.estimator.ekf.ExtendedKalmanFilter`, with the same
        validation (:func:`seasquirt_fmus.estimator.ekf_model.filter_diagonals`).

    Notes
    -----
    Prediction (4.1.6) with the control u(N-1) held over the last interval
    (the parameters' share of Q is added at the start of :meth:`update`, once
    the supervisor knows whether sample N adapts; the result is the same P-)::

        d- = d + T w + b1 (F(u) + c)
        w- = a1 w + a2 w |w| + b2 (F(u) + c)
        theta- = theta

    with F the thrust map (identity unless ``thrust_map`` says otherwise).
    F (4.1.12-4.1.14) is the identity except its last two rows
    G = [[F+c, 0, 0, 0, b1, 1, T], [0, w, w|w|, F+c, b2, 0, a1 + 2 a2 |w|]]
    (plus the column -s [b1, b2] of e_f when it is identified, s = 1 where
    the command is past the forward dead band, 0 elsewhere), so F P F^T only
    changes the d and w rows and columns: with M = G P (2 x n),
    P-[5:7, :] = M, P-[:, 5:7] = M^T, then P-[5:7, 5:7] = M G^T.

    The thruster lag's rows (G is then 3 x n over d, w and the lagged thrust F)
    and why e_f and not e_r is identified: :mod:`seasquirt_fmus.estimator.ekf_model`.

    Update (4.1.7-4.1.11) with H = e_d: S = P-_dd + R, K = P-[:, d] / S, and
    the Joseph form P+ = (I - K H) P- (I - K H)^T + K R K^T, which for the
    scalar measurement is P- - K p^T - p K^T + S K K^T with p = P-[:, d]. The
    Joseph form is valid for any gain (needed for the frozen mode below) and
    keeps P symmetric positive semidefinite to round-off; P is symmetrised
    after each step, its diagonal is checked every update and a Cholesky test
    runs every ``psd_check_interval`` updates; a failed test floors the
    eigenvalues at ``eigenvalue_floor`` (logged event ``psd_repair``).

    Guards (each recorded in ``events`` for the slave to log):

    * ``projection``: a parameter left ``bounds`` and was clipped (recorded
      when a parameter enters the clipped condition, not every sample);
    * ``divergence``: the windowed NIS mean exceeded its threshold: P is reset
      to its initial value, estimates are kept (covariance-only reset);
    * ``nonfinite``: x or P stopped being finite: the last finite posterior is
      restored and P reset.

    References
    ----------
    Clauberg (1991), eqs. 3.1.22-3.1.31 and 4.1.3-4.1.14.
    """

    def __init__(self, theta0, q_diagonal=THESIS_Q_DEPTH, r=THESIS_R_DEPTH,
                 sample_time=0.2, p0_diagonal=None, bounds=None, wrap_period=0.0,
                 divergence_window=20, divergence_threshold=3.0,
                 psd_check_interval=25, eigenvalue_floor=1e-12, rate_limit=math.inf,
                 thrust_map=(0.0, 0.0), q_forward_error=0.0, p0_forward_error=None,
                 bias_when_frozen=False, thrust_lag=0.0):
        q_list, p0_list, forward_error, reverse_error = filter_diagonals(
            q_diagonal, r, sample_time, p0_diagonal, thrust_map, q_forward_error,
            p0_forward_error)
        self._lag_index = append_lag_entry(q_list, p0_list, thrust_lag)
        self.T = float(sample_time)
        self.bias_when_frozen = bool(bias_when_frozen)
        self.reverse_error = reverse_error
        self.identifies_map = q_forward_error > 0.0
        q_diagonal = np.asarray(q_list, dtype=float)
        p0 = np.asarray(p0_list, dtype=float)
        n = len(q_diagonal)
        self.n = n
        # the parameters: b1 a1 a2 b2 c (and e_f), i.e. every entry but the states
        self._states = [_D, _W] + ([self._lag_index] if self._lag_index is not None else [])
        self._parameter_index = np.array([i for i in range(n) if i not in self._states])
        self._alpha = lag_factor(thrust_lag, self.T)
        self._parameter_diagonal = (self._parameter_index, self._parameter_index)
        self.Q = q_diagonal
        self.R = float(r)
        self.P0 = np.diag(p0)
        # Guards against a burst of bad measurements (a 10 deg compass noise
        # burst drove the heading rate estimate, then P through F's a2 |w|
        # terms, to overflow): the rate estimate is kept within rate_limit and a
        # covariance entry above covariance_ceiling resets P to P0.
        self.rate_limit = float(rate_limit)
        self.covariance_ceiling = covariance_ceiling(p0_list, q_list)
        self.bounds = bounds
        self.wrap_period = float(wrap_period)
        self.psd_check_interval = int(psd_check_interval)
        self.eigenvalue_floor = float(eigenvalue_floor)
        self.events = EventLog()
        self.monitor = NumpyInnovationMonitor(divergence_window, divergence_threshold)

        self.x = np.zeros(n)
        self.x[:_N_THETA] = theta0
        self._fixed_forward_error = forward_error
        if self.identifies_map:
            self.x[_E] = forward_error
        self._project(sample=0, record=False)
        self.P = self.P0.copy()
        self.x_prior = self.x.copy()
        self.P_prior = self.P.copy()
        self.x_post = self.x.copy()
        self.P_post = self.P.copy()
        self._last_good_x = self.x.copy()
        self.G = np.zeros((len(self._states), n))  # the Jacobian rows of the states
        self.y = 0.0
        self.S = self.P[_D, _D] + self.R
        self.K = np.zeros(n)
        self.nis = 0.0
        self.predicted_measurement = float(self.x[_D])
        self.updates = 0
        self._clipped = set()

    # -- convenience views -------------------------------------------------
    @property
    def theta(self):
        """(b1, a1, a2, b2, c) as a new array."""
        return self.x[:_N_THETA].copy()

    @property
    def forward_error(self) -> float:
        """e_f [lbf]: identified (z[7]) or the fixed value of ``thrust_map``."""
        return float(self.x[_E]) if self.identifies_map else self._fixed_forward_error

    def delivered_thrust(self, command: float) -> float:
        """The thrust [lbf] the identified map says ``command`` delivers."""
        return delivered_thrust(command, self.forward_error, self.reverse_error)

    @property
    def position(self) -> float:
        return float(self.x[_D])

    @property
    def rate(self) -> float:
        return float(self.x[_W])

    def initialize_state(self, position: float, rate: float = 0.0) -> None:
        """Start the states at the first measurement (rate 0), keep theta and P."""
        self.x[_D] = position
        self.x[_W] = rate
        self.x_post[:] = self.x
        self._last_good_x[:] = self.x

    def set_parameters(self, theta, sample: int = 0) -> None:
        """Overwrite (b1, a1, a2, b2, c), projected onto the bounds; P unchanged."""
        self.x[:_N_THETA] = theta
        self._project(sample)
        self._last_good_x[:] = self.x

    def set_buoyancy(self, c: float, sample: int = 0, forward: bool = False) -> None:
        """Fast buoyancy identification, as the product filter's ``set_buoyancy``."""
        if forward and self.identifies_map:
            delta = c - self.x[4]
            P = self.P
            spread = P[4, 4] - 2.0 * P[4, _E] + P[_E, _E]
            if spread > 0.0:
                self.x[4] += (P[4, 4] - P[4, _E]) / spread * delta
                self.x[_E] += (P[4, _E] - P[_E, _E]) / spread * delta
            else:
                self.x[4] = c
        else:
            self.x[4] = c
        self._project(sample)
        self._last_good_x[:] = self.x

    def reset_covariance(self, sample: int = 0, reason: str = "requested") -> None:
        """Covariance-only reset: P = P0, estimates kept."""
        self.P[:] = self.P0
        self.monitor.reset()
        self.events.record("covariance_reset", sample, f"EKF covariance reset to P0 ({reason})")

    # -- the filter ----------------------------------------------------------
    def predict(self, control: float, position_input: float = 0.0) -> None:
        """Eq. 4.1.6 and 4.1.9 (state part) with the control held over the last interval.

        ``position_input`` [unit of d] is a known move of d over the interval
        from outside eq. 2.2.2 (the supervisor's pitch term), added to d-; it
        carries no parameter, so F (4.1.12) is unchanged.
        """
        if self._lag_index is not None:
            self._predict_lagged(control, position_input)
            return
        x = self.x
        b1, a1, a2, b2, c, d, w = x[:7]
        forward_error = self.forward_error
        forcing = delivered_thrust(control, forward_error, self.reverse_error) + c
        abs_w = abs(w)
        x[_D], x[_W], drag_valid = reduced_model_step(d, w, forcing, b1=b1, a1=a1, a2=a2, b2=b2,
                                                      sample_time=self.T)
        G = self.G
        G[0, 0] = forcing
        G[0, 4] = b1
        G[0, 5] = 1.0
        G[0, 6] = self.T
        G[1, 3] = forcing
        G[1, 4] = b2
        if self.identifies_map:
            active = 1.0 if forward_active(control, forward_error) else 0.0
            G[0, _E] = -b1 * active
            G[1, _E] = -b2 * active
        _set_drag_terms(G, drag_valid, w, abs_w, a1, a2)
        P = self.P
        M = G @ P
        P[5:7, :] = M
        P[:, 5:7] = M.T
        P[5:7, 5:7] = M @ G.T
        # The parameters' process noise is added in update(), once the
        # supervisor has decided whether this sample adapts (Table 5.1).
        P[_D, _D] += self.Q[_D]
        P[_W, _W] += self.Q[_W]
        x[_D] += position_input
        self.predicted_measurement = float(x[_D])

    def _predict_lagged(self, control: float, position_input: float) -> None:
        """:meth:`predict` with the thruster lag in the model (class Notes, "Thruster lag")."""
        x = self.x
        b1, a1, a2, b2, c, d, w = x[:7]
        forward_error = self.forward_error
        L = self._lag_index
        alpha = self._alpha
        beta = mean_fraction(alpha)
        static = delivered_thrust(control, forward_error, self.reverse_error)
        lagged = x[L]
        gap = lagged - static  # F - F_s
        forcing = static + beta * gap + c
        abs_w = abs(w)
        x[_D], x[_W], drag_valid = reduced_model_step(d, w, forcing, b1=b1, a1=a1, a2=a2, b2=b2,
                                                      sample_time=self.T)
        x[L] = static + alpha * gap
        G = self.G
        G[0, 0] = forcing
        G[0, 4] = b1
        G[0, 5] = 1.0
        G[0, 6] = self.T
        G[0, L] = b1 * beta
        G[1, 3] = forcing
        G[1, 4] = b2
        G[1, L] = b2 * beta
        G[2, L] = alpha
        if self.identifies_map:
            active = 1.0 if forward_active(control, forward_error) else 0.0
            G[0, _E] = -b1 * (1.0 - beta) * active
            G[1, _E] = -b2 * (1.0 - beta) * active
            G[2, _E] = -(1.0 - alpha) * active
        _set_drag_terms(G, drag_valid, w, abs_w, a1, a2)
        P = self.P
        rows = self._states
        M = G @ P
        P[rows, :] = M
        P[:, rows] = M.T
        P[np.ix_(rows, rows)] = M @ G.T
        P[_D, _D] += self.Q[_D]
        P[_W, _W] += self.Q[_W]
        P[L, L] += self.Q[L]
        x[_D] += position_input
        self.predicted_measurement = float(x[_D])

    def update(self, measurement: float, adapt: bool = True, sample: int = 0) -> float:
        """Eqs. 4.1.7, 4.1.8, 4.1.10 (Joseph form); returns the innovation."""
        x = self.x
        P = self.P
        if adapt:
            P[self._parameter_diagonal] += self.Q[self._parameter_index]
        elif self.bias_when_frozen:
            P[4, 4] += self.Q[4]
        self.x_prior[:] = x
        self.P_prior[:] = P
        innovation = measurement - x[_D]
        if self.wrap_period:
            innovation = wrap_period(innovation, self.wrap_period)
        p = P[:, _D].copy()
        S = p[_D] + self.R
        K = p / S
        if not adapt:
            bias_gain = K[4]
            K[self._parameter_index] = 0.0
            if self.bias_when_frozen:
                K[4] = bias_gain
        KpT = np.outer(K, p)
        P += S * np.outer(K, K) - KpT - KpT.T
        P[:] = 0.5 * (P + P.T)
        x += K * innovation
        self.y = innovation
        self.S = S
        self.K = K
        self.nis = innovation * innovation / S
        self.updates += 1
        self._guard(sample)
        self.x_post[:] = x
        self.P_post[:] = P
        return innovation

    def step(self, measurement: float, control: float, adapt: bool = True,
             sample: int = 0) -> float:
        """Predict with u(N-1), update with y(N); returns the innovation."""
        self.predict(control)
        return self.update(measurement, adapt, sample)

    # -- guards ----------------------------------------------------------------
    def _project(self, sample: int, record: bool = True) -> None:
        if self.bounds is None:
            return
        clipped = set(self.bounds.project(self.x))
        if self.identifies_map:
            low, high = FORWARD_ERROR_BOUNDS
            if not low <= self.x[_E] <= high:
                self.x[_E] = min(max(self.x[_E], low), high)
                clipped.add(_E)
        if record:
            for index in clipped - self._clipped:
                self.events.record("projection", sample,
                                   f"EKF parameter {_NAMES[index]} "
                                   f"clipped to its bound {self.x[index]:.6g}", key=index)
        self._clipped = clipped

    def _guard(self, sample: int) -> None:
        x, P = self.x, self.P
        if not (all_finite(x) and all_finite(P)):
            x[:] = self._last_good_x
            P[:] = self.P0
            self.monitor.reset()
            self.events.record("nonfinite", sample,
                               "EKF estimate or covariance not finite: last finite estimate "
                               "restored, P reset to P0")
            return
        self._project(sample)
        if abs(x[_W]) > self.rate_limit:
            x[_W] = math.copysign(self.rate_limit, x[_W])
            self.events.record("rate_limit", sample, f"EKF rate estimate clipped to "
                               f"+-{self.rate_limit:g}", key="rate")
        if float(np.max(np.abs(P))) > self.covariance_ceiling:
            self.reset_covariance(sample, f"an entry exceeded {self.covariance_ceiling:.3g}")
        if np.any(np.diag(P) <= 0.0) or (self.updates % self.psd_check_interval == 0
                                          and not _is_positive_definite(P)):
            values, vectors = np.linalg.eigh(P)
            np.maximum(values, self.eigenvalue_floor, out=values)
            P[:] = (vectors * values) @ vectors.T
            self.events.record("psd_repair", sample,
                               "EKF covariance lost positive definiteness: eigenvalues "
                               f"floored at {self.eigenvalue_floor:g}")
        if self.monitor.push(self.nis):
            mean = self.monitor.mean
            self.reset_covariance(sample, f"divergence: NIS window mean {mean:.3g} > "
                                          f"{self.monitor.threshold:g}")
            self.events.record("divergence", sample,
                               f"EKF innovations inconsistent with S (NIS mean {mean:.3g})")
        self._last_good_x[:] = x


def _set_drag_terms(G, drag_valid: bool, w: float, abs_w: float, a1: float, a2: float) -> None:
    """The w row's drag entries of G: dw-/d(a1, a2, w), or none beyond eq. 2.2.2's validity."""
    if drag_valid:
        G[1, 1] = w
        G[1, 2] = w * abs_w
        G[1, 6] = a1 + 2.0 * a2 * abs_w
    else:  # reduced_model_step dropped the w terms
        G[1, 1] = 0.0
        G[1, 2] = 0.0
        G[1, 6] = 0.0


def _is_positive_definite(matrix) -> bool:
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True

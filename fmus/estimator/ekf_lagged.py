"""The EKF's prediction with the thruster lag in the model (:mod:`.ekf_model`, "Thruster lag").

A mixin of :class:`.ekf.ExtendedKalmanFilter`: the Jacobian's rows of d, w and
the lagged thrust F as sparse lists, m_r = g_r P over every column, then the
rows and columns of d, w, F take m and their block g_r . m_s. Not the hot path
of the default loop, so written for clarity over the unrolled sums of the
filter's ``predict``.
"""

from ..common.reduced_model import reduced_model_step
from ..common.thrust_lag import mean_fraction
from ..common.thrust_map import delivered_thrust, forward_active
from .ekf_model import FORWARD_ERROR, POSITION, RATE

__all__ = ["LaggedPrediction"]


class LaggedPrediction:
    """``_predict_lagged``: the filter's ``predict`` when it models the thruster lag."""

    def _predict_lagged(self, control: float, position_input: float) -> None:
        """:meth:`predict` with the lag model (ekf.py, "Thruster lag"): sparse rows d, w, F.

        m_r = g_r P over every column, then the rows and columns of d, w, F
        take m and their block g_r . m_s; not the hot path of the default
        loop, so written for clarity over the unrolled sums of :meth:`predict`.
        """
        x = self.x
        b1, a1, a2, b2, c, d, w = x[:7]
        L = self._lag_index
        alpha = self._alpha
        beta = mean_fraction(alpha)
        forward_error = self.forward_error
        static = delivered_thrust(control, forward_error, self.reverse_error)
        gap = x[L] - static
        forcing = static + beta * gap + c
        abs_w = abs(w)
        x[POSITION], x[RATE], drag_valid = reduced_model_step(
            d, w, forcing, b1=b1, a1=a1, a2=a2, b2=b2, sample_time=self.T)
        x[L] = static + alpha * gap
        if drag_valid:
            g_w, g_ww, g_66 = w, w * abs_w, a1 + 2.0 * a2 * abs_w
        else:  # beyond eq. 2.2.2's validity (reduced_model_step): no w terms
            g_w = g_ww = g_66 = 0.0
        row_d = [(0, forcing), (4, b1), (POSITION, 1.0), (RATE, self.T), (L, b1 * beta)]
        row_w = [(1, g_w), (2, g_ww), (3, forcing), (4, b2), (RATE, g_66), (L, b2 * beta)]
        row_l = [(L, alpha)]
        if self.identifies_map and forward_active(control, forward_error):
            row_d.append((FORWARD_ERROR, -b1 * (1.0 - beta)))
            row_w.append((FORWARD_ERROR, -b2 * (1.0 - beta)))
            row_l.append((FORWARD_ERROR, -(1.0 - alpha)))
        rows = self._lag_rows = (row_d, row_w, row_l)
        P, index = self.P_packed, self.packed_index
        m = [[sum(value * P[index[k][j]] for k, value in row) for j in range(self.n)]
             for row in rows]
        states = self._states
        for r, i in enumerate(states):
            for j in self._others:
                P[index[i][j]] = m[r][j]
        for r, i in enumerate(states):
            for s in range(r, len(states)):
                P[index[i][states[s]]] = sum(value * m[s][k] for k, value in rows[r])
        for i in states:
            P[index[i][i]] += self.Q[i]
        x[POSITION] += position_input
        self.predicted_measurement = x[POSITION]

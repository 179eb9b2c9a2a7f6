"""Least-squares fit of the reduced model (eq. 2.2.2 / 6.2.1) to a sampled response.

Notes
-----
With x(N) the position (depth [ft] or yaw [deg]), w(N) its rate and u(N) the
control held over [N T, (N+1) T), eq. 2.2.2 is linear in its parameters once
b2 c and b1 c are taken as intercepts:

.. math::

    w(N+1) = a_1 w + a_2 w|w| + b_2 u + (b_2 c)

    x(N+1) - x(N) - T w(N) = b_1 u + (b_1 c)

Both regressions are solved with numpy.linalg.lstsq; c is the ratio of the
rate equation's intercept to b2 (the rate equation carries the most
information about c). This is how the "true" reduced parameters of the six-dof
plant are obtained for a scenario (tests/unit/test_plant_fit.py reports them).

References
----------
Clauberg (1991), eqs. 2.2.2, 6.2.1, A3.27.
"""

import numpy as np

from ..common.reduced_model import ReducedParameters, reduced_step

__all__ = ["fit_reduced_model", "one_step_errors"]


def fit_reduced_model(positions, rates, controls, sample_time: float) -> ReducedParameters:
    """Fit b1, a1, a2, b2, c to samples x(N), w(N), u(N), N = 0..n (u[n] unused)."""
    x = np.asarray(positions, dtype=float)
    w = np.asarray(rates, dtype=float)
    u = np.asarray(controls, dtype=float)
    if not (x.shape == w.shape == u.shape) or x.size < 6:
        raise ValueError("positions, rates and controls need the same length >= 6")
    ones = np.ones(x.size - 1)
    rate_regressors = np.column_stack([w[:-1], w[:-1] * np.abs(w[:-1]), u[:-1], ones])
    (a1, a2, b2, b2c), *_ = np.linalg.lstsq(rate_regressors, w[1:], rcond=None)
    increment = x[1:] - x[:-1] - sample_time * w[:-1]
    (b1, _), *_ = np.linalg.lstsq(np.column_stack([u[:-1], ones]), increment, rcond=None)
    return ReducedParameters(b1=float(b1), a1=float(a1), a2=float(a2), b2=float(b2),
                             c=float(b2c / b2))


def one_step_errors(parameters: ReducedParameters, positions, rates, controls,
                    sample_time: float) -> np.ndarray:
    """x(N+1) minus the model's one-step prediction from the true x(N), w(N)."""
    x = np.asarray(positions, dtype=float)
    w = np.asarray(rates, dtype=float)
    predicted = np.array([reduced_step(x[i], w[i], controls[i], parameters, sample_time)[0]
                          for i in range(x.size - 1)])
    return x[1:] - predicted

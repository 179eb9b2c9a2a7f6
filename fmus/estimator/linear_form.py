"""Regressors of the generic linear plant, eq. 3.1.2, for RLS, NLMS and OEM.

y(N+1) = sum_{i<n} a_i y(N-i) + sum_{i<m} b_i u(N-i), theta = [a_1..a_n b_1..b_m]
(eq. 3.1.3). The equation-error regressor is X(N) = [y(N)..y(N-n+1)
u(N)..u(N-m+1)] (3.1.4); the output-error regressor replaces the measured
outputs by the model's own predictions (3.1.18). Used for the Chapter 4
comparison on the plant of eq. 4.1.1 (Fig. 4.1).
"""

import numpy as np

__all__ = ["LinearRegressor", "identify_linear"]


class LinearRegressor:
    """Histories of y, y_hat and u for the n, m of eq. 3.1.2."""

    def __init__(self, n: int, m: int):
        if n < 0 or m < 1:
            raise ValueError(f"linear form needs n >= 0 and m >= 1, got n = {n}, m = {m}")
        self.n, self.m = n, m
        self.y = np.zeros(n)
        self.y_hat = np.zeros(n)
        self.u = np.zeros(m)

    def push(self, y: float, y_hat: float, u: float) -> None:
        """Record y(N), the model's prediction y_hat(N) and u(N)."""
        if self.n:
            self.y[1:] = self.y[:-1].copy()
            self.y[0] = y
            self.y_hat[1:] = self.y_hat[:-1].copy()
            self.y_hat[0] = y_hat
        self.u[1:] = self.u[:-1].copy()
        self.u[0] = u

    def equation_error(self):
        """X(N) of eq. 3.1.4."""
        return np.concatenate((self.y, self.u))

    def output_error(self):
        """X_hat(N) of eq. 3.1.18."""
        return np.concatenate((self.y_hat, self.u))


def identify_linear(algorithm, outputs, inputs, n: int, m: int, output_error: bool = False):
    """Run ``algorithm`` (RLS, NLMS or OEM object) over a record of eq. 3.1.2.

    ``outputs[k]`` is y(k), ``inputs[k]`` u(k). Returns the parameter history
    (len(outputs) - 1, n + m).
    """
    regressor = LinearRegressor(n, m)
    history = np.empty((len(outputs) - 1, n + m))
    regressor.push(outputs[0], outputs[0], inputs[0])
    for k in range(1, len(outputs)):
        X = regressor.output_error() if output_error else regressor.equation_error()
        prediction = algorithm.predict(X)
        algorithm.update(X, outputs[k], sample=k)
        regressor.push(outputs[k], prediction, inputs[k])
        history[k - 1] = algorithm.theta
    return history

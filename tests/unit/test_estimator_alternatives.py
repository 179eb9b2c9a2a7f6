"""RLS, NLMS and OEM: the generic linear form 3.1.2 (plant 4.1.1, Fig. 4.1) and the Sea Squirt form."""

import numpy as np
import pytest

from seasquirt_fmus.estimator.linear_form import LinearRegressor, identify_linear
from seasquirt_fmus.estimator.nlms import NormalizedLeastMeanSquares
from seasquirt_fmus.estimator.oem import OutputErrorMinimization
from seasquirt_fmus.estimator.regression import (make_regression_identifier,
                                                 physical_to_theta, theta_to_physical)
from seasquirt_fmus.estimator.rls import RecursiveLeastSquares
from seasquirt_fmus.estimator.guards import DEPTH_BOUNDS

# Eq. 4.1.1: y(N) = 1.5 y(N-1) - .7 y(N-2) + u(N-1) + .5 u(N-2) + e(N); in the
# form 3.1.2 theta = [a1 a2 b1 b2] = [1.5 -.7 1 .5].
THETA_411 = np.array([1.5, -0.7, 1.0, 0.5])


def plant_411(samples, noise, seed):
    """PRBS +-1 input (as in [13] and Section 4.1) and output of eq. 4.1.1."""
    rng = np.random.default_rng(seed)
    u = rng.choice([-1.0, 1.0], size=samples)
    y = np.zeros(samples)
    clean = np.zeros(samples)
    for k in range(2, samples):
        clean[k] = 1.5 * clean[k - 1] - 0.7 * clean[k - 2] + u[k - 1] + 0.5 * u[k - 2]
    y = clean + noise * rng.standard_normal(samples)
    return y, u


def test_linear_regressor_is_eq_3_1_4():
    regressor = LinearRegressor(2, 2)
    regressor.push(1.0, 1.1, 10.0)
    regressor.push(2.0, 2.2, 20.0)
    np.testing.assert_array_equal(regressor.equation_error(), [2.0, 1.0, 20.0, 10.0])
    np.testing.assert_array_equal(regressor.output_error(), [2.2, 1.1, 20.0, 10.0])


def test_rls_recovers_plant_411_without_noise():
    y, u = plant_411(500, 0.0, seed=0)
    history = identify_linear(RecursiveLeastSquares(np.zeros(4), p0=1e6), y, u, 2, 2)
    np.testing.assert_allclose(history[-1], THETA_411, atol=5e-3)


def _fig_4_1_runs(samples, noise, seed=1):
    y, u = plant_411(samples, noise, seed)
    runs = {
        "rls": identify_linear(RecursiveLeastSquares(np.zeros(4), p0=1e3), y, u, 2, 2),
        "nlms": identify_linear(NormalizedLeastMeanSquares(np.zeros(4), mu=0.5), y, u, 2, 2),
        "oem": identify_linear(OutputErrorMinimization(np.zeros(4), mu=0.05, normalized=True),
                               y, u, 2, 2, output_error=True),
    }
    return {m: float(np.linalg.norm(h[-1] - THETA_411)) for m, h in runs.items()}


def test_fig_4_1_comparison_on_plant_411():
    """Same start (zeros), PRBS input, noise added to the measurement (Fig. 4.1)."""
    clean_500 = _fig_4_1_runs(500, 0.0)
    clean_3000 = _fig_4_1_runs(3000, 0.0)
    noisy_3000 = _fig_4_1_runs(3000, 1.0)
    print(f"Fig. 4.1 final error norms: 500 it. noise-free {clean_500}; 3000 it. noise-free "
          f"{clean_3000}; 3000 it. noise std 1 {noisy_3000}")
    assert clean_500["rls"] < 0.01 and clean_500["nlms"] < 0.01
    assert clean_3000["oem"] < 0.01  # "slower convergence than other methods" (Table 3.1)
    # RLS and NLMS are biased under output noise, OEM is not (Table 3.1).
    assert noisy_3000["oem"] < 0.5 * min(noisy_3000["rls"], noisy_3000["nlms"])


def test_unnormalised_oem_divergence_is_caught():
    """Eq. 3.1.19-3.1.20 with a mu too large for poles near the unit circle (Section 3.1.3)."""
    y, u = plant_411(500, 0.0, seed=1)
    oem = OutputErrorMinimization(np.zeros(4), mu=0.01, n_poles=2)
    with np.errstate(over="ignore", invalid="ignore"):
        history = identify_linear(oem, y, u, 2, 2, output_error=True)
    assert np.all(np.isfinite(history)) and np.max(np.abs(history)) <= 1e6
    assert oem.events.count("divergence") > 0


def test_rls_forgetting_windup_guard_caps_the_covariance():
    rls = RecursiveLeastSquares(np.zeros(2), p0=1.0, forgetting=0.9, trace_limit=1e4)
    for k in range(400):
        rls.update(np.array([1.0, 0.0]), 2.0, sample=k)  # the second direction never excited
    assert np.trace(rls.P) <= 1e4 * (1 + 1e-12)
    assert rls.events.count("windup") > 0
    assert rls.theta[0] == pytest.approx(2.0)


def test_nlms_rejects_mu_outside_0_2():
    with pytest.raises(ValueError, match="3.1.17"):
        NormalizedLeastMeanSquares(np.zeros(2), mu=2.0)


def test_theta_physical_round_trip_eq_3_1_11():
    params = np.array([0.002, 0.9, -0.2, 0.02, -0.5])
    theta = physical_to_theta(params, 0.2)
    assert theta[4] == pytest.approx((0.02 * 0.2 + 0.002) * -0.5)
    np.testing.assert_allclose(theta_to_physical(theta, 0.2), params)


@pytest.mark.parametrize("method", ["rls", "nlms", "oem"])
def test_sea_squirt_regression_predicts_exactly_with_true_parameters(method):
    """Noise-free, unquantized: with the true theta the one-step residual is the
    first-difference approximation error b1 (u(N-2) - u(N-1)) ... of 3.1.14 only."""
    from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
    true = DEPTH_IDENTIFIED.as_tuple()
    ident = make_regression_identifier(method, true, "depth", 0.2, DEPTH_BOUNDS)
    d = w = 0.0
    ident.initialize_state(d)
    u_prev = 0.0
    previous = d
    residuals = []
    for n in range(1, 400):
        u = 0.5 + np.sin(n / 10.0)
        d, w = reduced_step(d, w, u_prev, DEPTH_IDENTIFIED, 0.2)
        residuals.append(ident.step(d, u_prev, adapt=False, sample=n))
        assert ident.rate == pytest.approx((d - previous) / 0.2)  # first difference, 3.1.14
        previous = d
        assert ident.position == pytest.approx(d, abs=1e-12)
        u_prev = u
    np.testing.assert_allclose(ident.theta, true, rtol=1e-12)  # frozen
    # the regression's only error is the first-difference rate (3.1.14), of order b1 du / T
    assert np.max(np.abs(residuals[5:])) < 0.01

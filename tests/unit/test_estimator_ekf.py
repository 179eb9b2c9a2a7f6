"""The numpy EKF (the oracle, tests/oracles/ekf_numpy.py) against the dense algebra of eqs.
4.1.3-4.1.14: sparse algebra, Joseph form, frozen mode, guards, wrap. The estimator's EKF is
checked against this oracle in test_estimator_ekf_float.py."""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.reduced_model import DEPTH_IDENTIFIED, reduced_step
from seasquirt_fmus.estimator.ekf_model import POOR_START, THESIS_Q_DEPTH, THESIS_R_DEPTH
from seasquirt_fmus.estimator.guards import DEPTH_BOUNDS

from tests.oracles.ekf_numpy import NumpyExtendedKalmanFilter as ExtendedKalmanFilter
from tests.support import T


def dense_jacobian(x, u):
    """F of eqs. 4.1.12-4.1.14, written out in full."""
    b1, a1, a2, b2, c, d, w = x
    F = np.eye(7)
    F[5, :] = [u + c, 0, 0, 0, b1, 1, T]
    F[6, :] = [0, w, w * abs(w), u + c, b2, 0, a1 + 2 * a2 * abs(w)]
    return F


def random_spd(rng, n=7):
    A = rng.standard_normal((n, n))
    return A @ A.T + n * np.eye(n)


def make_filter(**kwargs):
    return ExtendedKalmanFilter(POOR_START, THESIS_Q_DEPTH, THESIS_R_DEPTH, T, **kwargs)


def test_sparse_prediction_equals_dense_f_p_ft_plus_q():
    rng = np.random.default_rng(0)
    ekf = make_filter()
    for _ in range(20):
        ekf.x[:] = [0.003, 0.8, -0.3, 0.02, -0.4, rng.normal(), rng.normal()]
        ekf.P[:] = random_spd(rng)
        x, P = ekf.x.copy(), ekf.P.copy()
        u = rng.normal()
        ekf.predict(u)
        # the parameter process noise is added when update() learns the sample adapts
        F = dense_jacobian(x, u)
        expected = F @ P @ F.T + np.diag(np.r_[np.zeros(5), THESIS_Q_DEPTH[5:]])
        np.testing.assert_allclose(ekf.P, expected, rtol=1e-12, atol=1e-12)
        # state prediction = the reduced model with the estimated parameters
        params = type(DEPTH_IDENTIFIED)(*x[:5])
        d, w = reduced_step(x[5], x[6], u, params, T)
        assert ekf.x[5] == pytest.approx(d, abs=1e-14) and ekf.x[6] == pytest.approx(w, abs=1e-14)


def test_joseph_update_equals_textbook_update_for_the_optimal_gain():
    rng = np.random.default_rng(1)
    ekf = make_filter()
    ekf.x[:] = [0.003, 0.8, -0.3, 0.02, -0.4, 1.0, 0.1]
    P = random_spd(rng)
    ekf.P[:] = P
    ekf.update(1.3, adapt=True)
    P_minus = P + np.diag(np.r_[THESIS_Q_DEPTH[:5], 0, 0])
    H = np.zeros((1, 7))
    H[0, 5] = 1
    S = H @ P_minus @ H.T + THESIS_R_DEPTH
    K = P_minus @ H.T / S
    np.testing.assert_allclose(ekf.P, (np.eye(7) - K @ H) @ P_minus, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ekf.K, K.ravel(), rtol=1e-12)
    assert ekf.S == pytest.approx(S.item())


def test_covariance_stays_symmetric_positive_definite_over_a_long_run():
    rng = np.random.default_rng(2)
    ekf = make_filter(bounds=DEPTH_BOUNDS)
    d = w = 0.0
    ekf.initialize_state(0.0)
    min_eig = math.inf
    for n in range(3000):
        u = 3.0 * np.sign(math.sin(n / 40.0)) + 0.5
        d, w = reduced_step(d, w, u, DEPTH_IDENTIFIED, T)
        ekf.step(0.05 * round(d / 0.05), u, adapt=(n // 500) % 2 == 0, sample=n)
        assert np.array_equal(ekf.P, ekf.P.T)
        min_eig = min(min_eig, np.linalg.eigvalsh(ekf.P).min())
    assert min_eig > 0
    assert ekf.events.count("psd_repair") == 0 and ekf.events.count("nonfinite") == 0


def test_frozen_mode_holds_parameters_and_their_covariance_but_filters_states():
    rng = np.random.default_rng(3)
    ekf = make_filter()
    ekf.x[:] = [0.002, 0.9, -0.2, 0.02, -0.5, 0.0, 0.0]
    ekf.P[:] = random_spd(rng) * 0.01
    theta, P_theta = ekf.theta, ekf.P[:5, :5].copy()
    d = w = 0.0
    for n in range(200):
        u = 1.0 if n < 100 else -0.2
        d, w = reduced_step(d, w, u, DEPTH_IDENTIFIED, T)
        ekf.step(d + 0.3, u, adapt=False, sample=n)  # a 0.3 ft offset for the states to absorb
    np.testing.assert_array_equal(ekf.theta, theta)
    np.testing.assert_array_equal(ekf.P[:5, :5], P_theta)
    assert ekf.position == pytest.approx(d + 0.3, abs=0.05)
    assert np.all(ekf.K[:5] == 0.0) and ekf.K[5] > 0


def test_projection_keeps_parameters_in_bounds_and_records_the_event():
    ekf = make_filter(bounds=DEPTH_BOUNDS)
    assert ekf.theta[3] == DEPTH_BOUNDS.low[3]  # b2 = 0 start projected to b2 >= .001
    ekf.set_parameters([0.0, 1.5, 0.3, -1.0, 50.0], sample=7)
    assert DEPTH_BOUNDS.contains(ekf.theta)
    np.testing.assert_allclose(ekf.theta, [0.0, 0.999, 0.0, 1e-3, 10.0])
    assert ekf.events.count("projection") == 4  # a1, a2, b2, c entered their bounds
    messages = [text for _, kind, text in ekf.events.drain() if kind == "projection"]
    assert any("a1" in m for m in messages)


def test_divergence_resets_covariance_only():
    ekf = make_filter(bounds=DEPTH_BOUNDS)
    ekf.initialize_state(0.0)
    ekf.x[:5] = [0.002, 0.9, -0.2, 0.02, -0.5]
    ekf.P[:] = np.eye(7) * 1e-6  # overconfident
    ekf.Q[:] = 1e-9
    theta_before = ekf.theta
    resets = []
    for n in range(40):
        ekf.step(20.0, 0.0, adapt=False, sample=n)  # a measurement 20 ft off the prediction
        if ekf.events.count("divergence"):
            resets.append(n)
            break
    assert resets, "divergence not detected"
    assert resets[0] == 19  # after one full 20-sample NIS window
    np.testing.assert_allclose(ekf.P, ekf.P0)
    np.testing.assert_array_equal(ekf.theta, theta_before)  # estimates kept (frozen here)
    assert ekf.events.count("covariance_reset") == 1


def test_nonfinite_recovers_last_good_estimate():
    ekf = make_filter()
    ekf.initialize_state(1.0)
    ekf.step(1.0, 0.0, sample=1)
    good = ekf.x.copy()
    ekf.P[0, 0] = math.inf
    with np.errstate(invalid="ignore", over="ignore"):
        ekf.step(1.0, 0.0, sample=2)
    assert np.all(np.isfinite(ekf.x)) and np.all(np.isfinite(ekf.P))
    np.testing.assert_array_equal(ekf.x, good)
    assert ekf.events.count("nonfinite") == 1


def test_heading_innovation_wraps_and_estimate_stays_continuous():
    ekf = ExtendedKalmanFilter((0.24, 0.95, -0.0073, 2.4, 0.0),
                               q_diagonal=(3.24, 1, 0.0015, 32.4, 1, 324, 324), r=3240.0,
                               sample_time=T, wrap_period=360.0)
    ekf.initialize_state(179.0, 0.0)
    ekf.x[6] = 10.0  # turning clockwise at 10 deg/s
    ekf.predict(0.0)
    assert ekf.x[5] == pytest.approx(181.0)
    innovation = ekf.update(-178.5)  # compass wrapped: 181.5 deg
    assert innovation == pytest.approx(0.5)
    assert 181.0 < ekf.position < 181.5  # continuous, unwrapped
    # the opposite direction
    ekf.initialize_state(-179.0, 0.0)
    ekf.predict(0.0)
    assert ekf.update(179.0) == pytest.approx(-2.0, abs=1e-3)  # c moved a little above


def test_rejects_bad_weights():
    with pytest.raises(ValueError, match="R"):
        ExtendedKalmanFilter(POOR_START, THESIS_Q_DEPTH, 0.0)
    with pytest.raises(ValueError, match="Q diagonal"):
        ExtendedKalmanFilter(POOR_START, (1, 1, 1), 10.0)

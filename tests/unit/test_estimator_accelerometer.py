"""The accelerometer-aided depth filter (accelerometer_filter.py) and its estimator option.

The vehicle is written here: a depth swinging +-2 ft on a 40 s period, a gauge
with white noise before its 10-bit A/D, and an accelerometer that reads the
exact mean acceleration of each interval plus a constant bias and white noise.
"""

import math

import numpy as np
import pytest
import scipy.linalg

from seasquirt_fmus.estimator.accelerometer_filter import AccelerometerDepthFilter
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from seasquirt_fmus.plant.sensors import quantize
from tests.support import T

STEP = 60.0 / 1023.0  # [ft] the gauge's A/D step
GAUGE_NOISE = 0.04  # [ft] the noisiest learning vehicles' gauge
ACCELEROMETER_NOISE = 0.003  # [ft/s^2] one interval's mean
BIAS = 0.2  # [ft/s^2] the accelerometer's
SAMPLES = 2000  # 400 s
AMPLITUDE, PERIOD = 2.0, 40.0  # [ft], [s]


def _depth(t):
    return 10.0 + AMPLITUDE * math.sin(2.0 * math.pi * t / PERIOD)  # [ft]


def _rate(t):
    return AMPLITUDE * 2.0 * math.pi / PERIOD * math.cos(2.0 * math.pi * t / PERIOD)  # [ft/s]


def _fly(seed=3):
    """(true depth, true rate, gauge, accelerometer) per sample."""
    rng = np.random.default_rng(seed)
    rows = []
    for n in range(SAMPLES):
        t = n * T
        mean_acceleration = (_rate(t) - _rate(t - T)) / T if n else 0.0
        rows.append((_depth(t), _rate(t),
                     quantize(_depth(t) + GAUGE_NOISE * rng.standard_normal(), STEP),
                     mean_acceleration + BIAS + ACCELEROMETER_NOISE * rng.standard_normal()))
    return rows


def _filter(**changes):
    arguments = dict(accelerometer_noise=ACCELEROMETER_NOISE, bias_drift=1e-4,
                     gauge_floor=STEP * STEP / 12.0, gauge_noise_time=60.0, sample_time=T,
                     initial_bias_std=0.5, position_noise=1e-3)
    arguments.update(changes)
    return AccelerometerDepthFilter(**arguments)


def _run(rows, aided=None):
    aided = aided or _filter()
    estimates = []
    for n, (_, _, gauge, acceleration) in enumerate(rows):
        if n == 0:
            aided.initialize(gauge)
        else:
            aided.predict(acceleration)
            aided.update(gauge)
        estimates.append((aided.depth, aided.rate, aided.bias, aided.r))
    return aided, np.array(estimates)


def test_the_bias_is_identified_and_both_states_beat_the_gauge():
    rows = _fly()
    _, estimates = _run(rows)
    truth = np.array(rows)
    late = slice(500, None)  # after 100 s
    assert np.all(np.abs(estimates[late, 2] - BIAS) < 0.003)  # 0.0006 measured
    depth_error = estimates[late, 0] - truth[late, 0]
    rate_error = estimates[late, 1] - truth[late, 1]
    gauge_error = truth[late, 2] - truth[late, 0]
    # the gauge's own error is 0.04 ft; the accelerometer carries the depth
    # between readings, so the filter's is a fraction of it: 0.012 ft measured
    assert np.std(depth_error) < 0.35 * np.std(gauge_error)
    # the rate differenced from the gauge would be 0.04 * sqrt(2) / 0.2 = 0.28
    # ft/s; the filter's is 0.0032 ft/s (measured)
    assert np.sqrt(np.mean(rate_error ** 2)) < 0.006
    # and the gauge's noise is read through the vehicle's own motion
    assert estimates[-1, 3] == pytest.approx(GAUGE_NOISE ** 2 + STEP ** 2 / 12.0, rel=0.1)


def test_the_covariance_is_the_riccati_solution():
    """With readings on the prediction and r at its floor, P- is scipy's DARE solution."""
    aided = _filter(gauge_noise_time=1e6)
    aided.initialize(0.0)
    for _ in range(4000):
        aided.predict(0.0)
        prior = [row[:] for row in aided.P]
        aided.update(aided.x_prior[0])
    A, Q = np.array(aided.A), np.array(aided.Q)
    H = np.array([[1.0, 0.0, 0.0]])
    P = scipy.linalg.solve_discrete_are(A.T, H.T, Q, np.array([[aided.gauge_floor]]))
    np.testing.assert_allclose(prior, P, rtol=1e-8)
    assert aided.r == pytest.approx(aided.gauge_floor)


def test_the_prediction_is_the_kinematics_of_the_mean_acceleration():
    aided = _filter()
    aided.initialize(10.0)
    aided.x = [10.0, 0.5, 0.1]
    aided.predict(1.1)
    # a - beta = 1 ft/s^2 over T: d + T v + T^2 / 2, v + T
    assert aided.x_prior == pytest.approx([10.0 + 0.1 + 0.02, 0.7, 0.1], abs=1e-15)


def _supervisor(accelerometer_noise):
    # R fixed either way: with the accelerometer the depth EKF keeps its set R (the
    # default's R follows the gauge's noise only without it), so the EKF is the same
    return EstimatorSupervisor(EstimatorConfig(
        channel="depth", accelerometer_noise=accelerometer_noise, excitation_enable=False,
        r_noise_reference=0.0))


def test_off_ignores_the_accelerometer_bit_for_bit():
    rows = _fly()[:400]
    outputs = []
    for scale in (0.0, 1.0):
        supervisor = _supervisor(0.0)
        trace = []
        for _, _, gauge, acceleration in rows:
            supervisor.sample(gauge, 1.0, 10.0, acceleration=scale * acceleration)
            trace.append((supervisor.state_estimate, supervisor.rate_estimate, supervisor.b2,
                          supervisor.c, supervisor.residual))
        outputs.append(trace)
    assert outputs[0] == outputs[1]


def test_on_the_laws_get_the_aided_depth_and_rate_and_the_identification_is_unchanged():
    rows = _fly()[:600]
    traces = {}
    for noise in (0.0, ACCELEROMETER_NOISE):
        supervisor = _supervisor(noise)
        trace = []
        for _, _, gauge, acceleration in rows:
            supervisor.sample(gauge, 1.0, 10.0, acceleration=acceleration)
            trace.append((supervisor.state_estimate, supervisor.rate_estimate,
                          supervisor.parameters))
        traces[noise] = trace
        if noise:
            aided = supervisor.part("accelerometer").filter
            assert trace[-1][:2] == (aided.depth, aided.rate)
    assert [row[2] for row in traces[0.0]] == [row[2] for row in traces[ACCELEROMETER_NOISE]]
    truth = np.array(rows)[300:, 1]
    rate_errors = {noise: np.sqrt(np.mean((np.array([row[1] for row in trace[300:]])
                                           - truth) ** 2)) for noise, trace in traces.items()}
    assert rate_errors[ACCELEROMETER_NOISE] < 0.3 * rate_errors[0.0]


def test_accelerometer_noise_needs_the_depth_channel():
    with pytest.raises(ValueError, match="accelerometer_noise"):
        EstimatorSupervisor(EstimatorConfig(channel="heading", accelerometer_noise=0.01))

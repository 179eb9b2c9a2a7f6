"""The gyro-aided heading filter (gyro_filter.py) and its estimator option (parts/gyro.py).

The vehicle is written here: a heading swinging through +-180 deg at a known
yaw rate, a compass with white noise (and a 5 deg burst) and a gyro with a
constant bias and white noise.
"""

import math

import numpy as np
import pytest
import scipy.linalg

from seasquirt_fmus.common.angles import wrap_deg
from seasquirt_fmus.estimator.gyro_filter import GyroHeadingFilter
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from tests.support import T

BIAS = 0.8  # [deg/s] the gyro's bias
GYRO_NOISE = 0.1  # [deg/s]
COMPASS_NOISE = 0.3  # [deg]
SAMPLES = 1500  # 300 s
BURST = (150.0, 170.0)  # [s] compass noise burst
BURST_NOISE = 5.0  # [deg]


def _rate(t):
    return 25.0 * math.sin(2.0 * math.pi * t / 40.0)  # [deg/s] +-160 deg swings


def _fly(seed=5, burst=False):
    """(true heading unwrapped, compass, gyro) per sample; the heading starts at 170 deg."""
    rng = np.random.default_rng(seed)
    rows, psi, substeps = [], 170.0, 20
    for n in range(SAMPLES):
        t = n * T
        noise = BURST_NOISE if burst and BURST[0] <= t < BURST[1] else COMPASS_NOISE
        rows.append((psi, wrap_deg(psi + noise * rng.standard_normal()),
                     _rate(t) + BIAS + GYRO_NOISE * rng.standard_normal()))
        psi += sum(_rate(t + (k + 0.5) * T / substeps) for k in range(substeps)) * T / substeps
    return rows


def _filter():
    return GyroHeadingFilter(GYRO_NOISE, 0.01, COMPASS_NOISE, compass_noise_time=5.0,
                             sample_time=T, initial_bias_std=2.0)


def _run(rows):
    gyro_filter = _filter()
    estimates = []
    for n, (_, compass, gyro) in enumerate(rows):
        if n == 0:
            gyro_filter.initialize(compass, gyro)
        else:
            gyro_filter.predict(gyro)
            gyro_filter.update(compass)
        estimates.append((gyro_filter.heading, gyro_filter.bias))
    return gyro_filter, np.array(estimates)


def test_the_bias_is_identified_and_the_heading_beats_the_compass():
    rows = _fly()
    _, estimates = _run(rows)
    truth = np.array([r[0] for r in rows])
    late = slice(300, None)  # after 60 s
    assert np.all(np.abs(estimates[late, 1] - BIAS) < 0.1)
    error = np.array([wrap_deg(e) for e in estimates[:, 0] - truth])
    rms = float(np.sqrt(np.mean(error[late] ** 2)))
    # the gyro carries the heading between readings: well under the compass's own noise
    assert rms < 0.5 * COMPASS_NOISE
    # continuous across +-180 (the truth swings 170 -> -30 -> 330 ...)
    assert np.max(np.abs(np.diff(estimates[:, 0]))) < 10.0


def test_the_covariance_is_the_riccati_solution():
    """With a consistent compass (zero innovations) r stays at its floor: P- is scipy's DARE."""
    gyro_filter = _filter()
    gyro_filter.initialize(0.0, 0.0)
    for _ in range(3000):
        gyro_filter.predict(0.0)
        prior = [row[:] for row in gyro_filter.P]
        gyro_filter.update(gyro_filter.x[0])
    A = np.array([[1.0, -T], [0.0, 1.0]])
    Q = np.diag([gyro_filter.q_heading, gyro_filter.q_bias])
    H = np.array([[1.0, 0.0]])
    P = scipy.linalg.solve_discrete_are(A.T, H.T, Q, np.array([[COMPASS_NOISE ** 2]]))
    np.testing.assert_allclose(prior, P, rtol=1e-9)
    assert gyro_filter.r == pytest.approx(COMPASS_NOISE ** 2)


def test_a_compass_noise_burst_is_weighted_down():
    rows = _fly(burst=True)
    gyro_filter, estimates = _run(rows)
    truth = np.array([r[0] for r in rows])
    t = np.arange(SAMPLES) * T
    burst = (t >= BURST[0]) & (t < BURST[1])
    error = np.abs([wrap_deg(e) for e in estimates[:, 0] - truth])
    compass_error = np.abs([wrap_deg(r[1] - r[0]) for r in rows])
    # with the weight fixed at the calm compass's the burst moves the estimate by
    # 2.3 deg (measured); the running estimate of the compass's variance raises
    # the weight within the burst: 0.56 deg
    assert compass_error[burst].max() > 10.0
    assert error[burst].max() < 1.0
    assert error[~burst & (t > 60.0)].max() < 1.0


def _supervisor(gyro_noise, **changes):
    return EstimatorSupervisor(EstimatorConfig(
        channel="heading", gyro_noise=gyro_noise, compass_noise=COMPASS_NOISE,
        gyro_bias_drift=0.01, excitation_enable=False, **changes))


def test_off_ignores_the_gyro_bit_for_bit():
    rows = _fly()[:400]
    outputs = []
    for scale in (0.0, 1.0):
        supervisor = _supervisor(0.0)
        trace = []
        for _, compass, gyro in rows:
            supervisor.sample(compass, 0.0, 0.0, rate_measurement=scale * gyro)
            trace.append((supervisor.state_estimate, supervisor.rate_estimate, supervisor.b2,
                          supervisor.c, supervisor.residual))
        outputs.append(trace)
    assert outputs[0] == outputs[1]


def test_on_the_laws_get_the_fused_heading_and_the_gyro_rate():
    rows = _fly(burst=True)
    errors, rate_errors = {}, {}
    t = np.arange(SAMPLES) * T
    for gyro_noise in (0.0, GYRO_NOISE):
        supervisor = _supervisor(gyro_noise)
        error, rate_error, adapting_in_burst = [], [], []
        for n, (psi, compass, gyro) in enumerate(rows):
            supervisor.sample(compass, 0.0, 0.0, rate_measurement=gyro)
            error.append(wrap_deg(supervisor.state_estimate - psi))
            rate_error.append(supervisor.rate_estimate - _rate(n * T))
            if BURST[0] + 3.0 <= n * T < BURST[1]:
                adapting_in_burst.append(supervisor.adapting)
        late = t > 60.0
        errors[gyro_noise] = float(np.sqrt(np.mean(np.square(error)[late])))
        rate_errors[gyro_noise] = float(np.sqrt(np.mean(np.square(rate_error)[late])))
        if gyro_noise:
            # the burst makes the compass suspect: nothing is adapted from it
            assert supervisor.part("gyro").compass_suspect is False  # trusted again after the burst
            assert not any(adapting_in_burst)
    assert errors[GYRO_NOISE] < 0.25 * errors[0.0]
    assert rate_errors[GYRO_NOISE] < 0.3


def test_gyro_noise_needs_the_heading_channel():
    with pytest.raises(ValueError, match="gyro_noise"):
        EstimatorSupervisor(EstimatorConfig(channel="depth", gyro_noise=0.1))

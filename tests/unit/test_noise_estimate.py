"""The gauge-noise estimate and the depth EKF's R that follows it (noise_estimate.py)."""

import numpy as np
import pytest

from seasquirt_fmus.estimator.noise_estimate import SecondDifferenceNoise
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor
from tests.support import T

COUNT = 60.0 / 1023.0  # [ft] the gauge's A/D step


def _depth(n):
    """A vehicle moving smoothly: 1 ft steps eased over 4 s, a 0.2 ft/s drift between."""
    t = np.arange(n) * T
    return 5.0 + 0.5 * np.sin(2.0 * np.pi * t / 40.0) + 0.02 * t


@pytest.mark.parametrize("sigma", [0.01, 0.03, 0.05])
def test_white_noise_variance_on_a_moving_vehicle(sigma):
    rng = np.random.default_rng(7)
    readings = _depth(3000) + sigma * rng.standard_normal(3000)
    estimate = SecondDifferenceNoise(T, time_constant=1e9)  # the plain mean over 600 s
    for y in readings:
        variance = estimate.observe(y)
    # 2998 squared second differences (correlated at lag 1-2): a few % of sampling error
    assert variance == pytest.approx(sigma ** 2, rel=0.1)


def test_the_floor_holds_for_a_quiet_gauge():
    estimate = SecondDifferenceNoise(T, time_constant=60.0, floor=COUNT ** 2 / 12.0)
    for y in np.round(_depth(500) / COUNT) * COUNT:  # quantized, no noise
        variance = estimate.observe(y)
    assert variance == COUNT ** 2 / 12.0


def _supervisor(reference):
    return EstimatorSupervisor(EstimatorConfig(channel="depth", r_noise_reference=reference,
                                               excitation_enable=False))


def test_r_scales_with_the_gauge_noise_and_off_is_fixed():
    rng = np.random.default_rng(3)
    quantization = COUNT ** 2 / 12.0
    for sigma in (0.01, 0.05):
        readings = np.round((_depth(1500) + sigma * rng.standard_normal(1500)) / COUNT) * COUNT
        on, off = _supervisor(0.02), _supervisor(0.0)
        for y in readings:
            on.sample(float(y), 0.0, 5.0)
            off.sample(float(y), 0.0, 5.0)
        assert off.identifier.R == 10.0
        # quantization and noise add as variances once the noise dithers the A/D step;
        # a gauge quieter than the reference keeps the set R
        expected = 10.0 * max(1.0, (sigma ** 2 + quantization) / (0.02 ** 2 + quantization))
        assert on.identifier.R == pytest.approx(expected, rel=0.1)  # 10 and 42.8 measured


def test_r_noise_reference_needs_the_depth_ekf():
    with pytest.raises(ValueError, match="r_noise_reference"):
        EstimatorSupervisor(EstimatorConfig(channel="heading", r_noise_reference=0.5))


def test_the_estimate_is_settled_once_its_time_constant_of_readings_has_passed():
    estimate = SecondDifferenceNoise(T, time_constant=60.0)
    samples = []
    for n, y in enumerate(_depth(400)):
        estimate.observe(float(y))
        samples.append(estimate.settled)
    # the first reading starts no difference, the second and third the first one:
    # k second differences after k + 2 readings, settled at k = tau / T = 300
    assert samples.index(True) == 300 + 1
    assert all(samples[301:]) and not any(samples[:301])


def test_r_follows_the_noise_in_the_holds_only_and_not_before_the_estimate_settles():
    rng = np.random.default_rng(5)
    sigma = 0.05  # [ft]
    supervisor = EstimatorSupervisor(EstimatorConfig(channel="depth", excitation_enable=False))
    config = supervisor.config
    assert config.r_noise_reference == 0.01 and config.r_noise_hold_band == 0.01  # [ft]
    quantization = COUNT ** 2 / 12.0
    scaled = 10.0 * (sigma ** 2 + quantization) / (0.01 ** 2 + quantization)  # about 73
    # a hold, then a 1 ft step of the command and its hold (no vehicle: the readings
    # stay at 5 ft; R's switching follows the reference model alone)
    commands = [5.0] * 400 + [6.0] * 100
    history = []
    for command in commands:
        y = round((5.0 + sigma * rng.standard_normal()) / COUNT) * COUNT
        supervisor.sample(y, 0.0, command)
        history.append((supervisor.identifier.R, abs(supervisor.reference - supervisor.desired)))
    # the first tau = 60 s: the set R, whatever the readings say
    assert all(r == 10.0 for r, _ in history[:300])
    # a settled estimate in the hold: R scaled by the noise
    assert history[399][0] == pytest.approx(scaled, rel=0.25)
    # the step: the set R while the reference model moves (the band is read a sample late)
    moving = [r for (r, _), (_, gap) in zip(history[401:], history[400:]) if gap > 0.01]
    assert moving and all(r == 10.0 for r in moving)
    # and scaled again once it holds within the band
    assert history[-1][1] <= 0.01 and history[-1][0] > 5.0 * 10.0

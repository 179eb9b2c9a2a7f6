"""RunningMean: the plain mean while k <= tau / T, then a first-order low-pass."""
import math

import numpy as np
import pytest

from seasquirt_fmus.common.running_mean import RunningMean


def test_it_is_the_sample_mean_until_tau_has_passed():
    samples = np.random.default_rng(3).normal(2.0, 0.5, 50)
    mean = RunningMean(sample_time=0.2, time_constant=10.0)  # tau / T = 50 samples
    for k, sample in enumerate(samples, start=1):
        assert mean.update(sample) == pytest.approx(samples[:k].mean(), rel=1e-12)


def test_then_a_step_decays_with_the_time_constant():
    mean = RunningMean(sample_time=0.2, time_constant=2.0)  # weight 0.1 from sample 10
    for _ in range(10):
        mean.update(0.0)
    for _ in range(50):
        value = mean.update(1.0)
    # a first-order low-pass of weight 0.1: 1 - 0.9^50 after 50 samples of the step
    assert value == pytest.approx(1.0 - 0.9 ** 50, rel=1e-12)
    assert math.isclose(mean.count, 60)

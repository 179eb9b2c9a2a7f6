"""The plant's vertical accelerometer (sensors.py; beyond Table 2.1)."""

import math

import numpy as np
import pytest

from seasquirt_fmus.common.ports import PLANT_OUTPUTS
from seasquirt_fmus.plant.slave import SeaSquirtPlant
from tests.support import T


def _plant(**parameters):
    plant = SeaSquirtPlant(instance_name="plant")
    plant.setup_experiment(0.0)
    for name, value in dict(seed=4, depth_noise_std=0.02, heading_noise_std=0.2,
                            **parameters).items():
        setattr(plant, name, value)
    plant.exit_initialization_mode()
    return plant


def _drive(plant, steps=150):
    outputs = []
    for n in range(steps):
        plant.thrust_vertical = 2.0 * math.sin(n / 9.0)
        plant.thrust_port, plant.thrust_starboard = 1.68 + 0.4 * math.sin(n / 23.0), 1.68
        assert plant.do_step(n * T, T)
        outputs.append({p.name: getattr(plant, p.name) for p in PLANT_OUTPUTS})
    return outputs


def test_the_plant_accelerometer_reads_the_mean_acceleration_of_the_interval_plus_its_bias():
    outputs = _drive(_plant(accelerometer_bias=0.05))
    rates = np.array([row["depth_rate"] for row in outputs])
    readings = np.array([row["vertical_acceleration_measured"] for row in outputs])
    np.testing.assert_allclose(readings[1:], np.diff(rates) / T + 0.05, rtol=0, atol=1e-12)


def test_the_accelerometer_noise_is_its_own_stream():
    """On or off, every other reading is the same; on, its noise has the std it was given."""
    quiet = _drive(_plant())
    noisy = _drive(_plant(accelerometer_noise_std=0.01, accelerometer_bias_drift=0.001))
    others = [p.name for p in PLANT_OUTPUTS if p.name != "vertical_acceleration_measured"]
    assert [[row[name] for name in others] for row in quiet] == \
        [[row[name] for name in others] for row in noisy]
    difference = np.array([a["vertical_acceleration_measured"] - b["vertical_acceleration_measured"]
                           for a, b in zip(noisy, quiet)])
    # white noise of 0.01 plus a bias walk of 0.001 sqrt(T) per sample (~0.004 over 30 s)
    assert 0.008 < np.std(np.diff(difference)) / math.sqrt(2.0) < 0.012
    again = _drive(_plant(accelerometer_noise_std=0.01, accelerometer_bias_drift=0.001))
    assert again == noisy  # seeded


@pytest.mark.parametrize("name, value", [("accelerometer_noise_std", -0.1),
                                         ("accelerometer_bias_drift", -1.0),
                                         ("accelerometer_bias", float("nan"))])
def test_bad_accelerometer_parameters_fail_naming_them(name, value):
    plant = _plant(**{name: value})
    assert plant._failed is not None and name in plant._failed

"""The estimator's beyond-the-thesis options, one module each (interface: :mod:`.base`).

``PARTS`` is their order: the order of their parameters in the FMU (after the
core's), of their checks and of their hooks within each point of a sample.
Adding an option is its module here, one entry below, its readme section and
its tests.
"""

from .accelerometer import AccelerometerAiding
from .base import Part, PartHooks, SampleInputs
from .gauge_noise import GaugeNoiseR
from .gyro import GyroAiding
from .pitch import PitchTerm
from .speed_schedule import SpeedSchedule
from .thrust_lag import ThrustLag

__all__ = ["PARTS", "Part", "PartHooks", "SampleInputs"]

PARTS = (PitchTerm, GaugeNoiseR, GyroAiding, AccelerometerAiding, ThrustLag, SpeedSchedule)

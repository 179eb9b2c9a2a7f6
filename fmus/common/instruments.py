"""Constants of the vehicle's instruments that the plant and the estimator must agree on.

The plant's sensors produce readings with them (plant/sensors.py); the estimator
knows them as the vehicle's documented hardware, not by reading the plant.
"""

__all__ = ["DEPTH_GAUGE_RANGE", "ADC_CODES"]

DEPTH_GAUGE_RANGE = 60.0  # [ft] pressure gauge full scale (Table 2.1)
ADC_CODES = 1023  # [-] 10-bit A/D: full scale / 1023 per step (Section 2.1.2)
